"""Seating rule of the virtual crushing test: flawed coarse agglomerates get loaded (C2)."""

import numpy as np
import pytest

from rockfill.errors import InputError
from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest

D = 7.5e-3


def _flawed(builder, min_contacts, max_strain=0.003, seed=0):
    # seed 0: one of the three balls under the apex is deleted, the apex rests on two
    return CrushingConfig.from_dict({
        "agglomerate": {"ball_diameter": 0.75e-3, "flaw_volume_ratio": 0.10, "seed": seed, "builder": builder},
        "run": {"max_strain": max_strain, "record_every": 50},
        "seating": {"min_contacts": min_contacts}})


@pytest.mark.parametrize("builder", ["yade", "lattice"])
def test_flawed_agglomerate_is_loaded_within_the_first_tenth_of_the_travel(builder):
    # the first 10 % of the 3 % travel (22.5 µm)
    seated = SingleParticleCrushingTest(_flawed(builder, 3)).run()
    loose = SingleParticleCrushingTest(_flawed(builder, 0)).run()
    assert seated.removed_balls >= 1 and loose.removed_balls == 0
    assert seated.n_balls == loose.n_balls - seated.removed_balls
    # without the rule the apex ball rolls off the frictionless platen: no load at all
    assert loose.history["force"].max() < 1.0
    # with it the platen bears on the body from the start: a stiff linear rise
    h = seated.history
    assert h["force"].iloc[-1] > 20.0
    half = h[h["displacement"] >= 0.5 * 0.003 * D]["force"].iloc[0]
    assert half == pytest.approx(0.5 * h["force"].iloc[-1], rel=0.25)


def test_seating_load_moves_the_zero_not_the_physics():
    base = {"agglomerate": {"ball_diameter": 1.0e-3}, "run": {"loading_rate": 0.05, "max_strain": 0.016,
                                                                "record_every": 20}}
    plain = SingleParticleCrushingTest(base).run()
    fs_stress = 1.0e6  # F_s = 56.25 N
    cfg = CrushingConfig.from_dict({**base, "seating": {"stress": fs_stress}})
    test = SingleParticleCrushingTest(cfg)
    seated = test.run()
    assert test.seating_force() == pytest.approx(fs_stress * D ** 2)
    assert seated.seated and seated.seat > 0
    # the seat is where the plain run's force crosses F_s (interpolated)
    u, f = plain.history["travel"].to_numpy(), plain.history["force"].to_numpy()
    i = int(np.argmax(f >= test.seating_force()))
    assert u[i - 1] <= seated.seat <= u[i]
    # the same run, the zero moved: the peak is the same force, its displacement shorter by the seat
    assert seated.peak_force == pytest.approx(plain.peak_force, rel=1e-9)
    assert seated.displacement_at_peak == pytest.approx(plain.displacement_at_peak - seated.seat, abs=2e-9)
    # the test still runs max_strain beyond the seat, and the record starts at the seat
    rec = seated.record
    assert rec.displacement[0] >= 0 and rec.force[0] >= test.seating_force()
    assert rec.displacement[-1] == pytest.approx(0.016 * D, rel=1e-3)
    assert seated.steps > plain.steps
    h = seated.history
    np.testing.assert_allclose(h["travel"] - h["displacement"], seated.seat)


def test_not_seated_is_flagged():
    cfg = {"agglomerate": {"ball_diameter": 1.9e-3}, "run": {"loading_rate": 0.1, "max_strain": 0.001},
           "seating": {"stress": 5e8, "max_approach": 0.002}}
    res = SingleParticleCrushingTest(cfg).run()
    assert not res.seated
    assert res.seat == pytest.approx(0.002 * D)
    assert res.history["travel"].iloc[-1] == pytest.approx(0.003 * D, rel=5e-3)


def test_resume_with_a_seating_load_is_exact(tmp_path):
    cfg = CrushingConfig.from_dict({"agglomerate": {"ball_diameter": 1.0e-3},
                                    "run": {"loading_rate": 0.1, "max_strain": 0.01, "checkpoint_every": 1500},
                                    "seating": {"stress": 2.0e6}})
    ref = SingleParticleCrushingTest(cfg).run()
    ck = tmp_path / "ck.npz"
    assert SingleParticleCrushingTest(cfg).run(checkpoint=ck, stop_at_step=1500) is None
    res = SingleParticleCrushingTest(cfg).run(checkpoint=ck)
    assert res.seat == ref.seat and res.steps == ref.steps
    np.testing.assert_array_equal(res.record.force, ref.record.force)
    assert res.pieces_history.equals(ref.pieces_history)


@pytest.mark.parametrize("data, field", [({"seating": {"min_contacts": -1}}, "seating.min_contacts"),
                                         ({"seating": {"stress": -1.0}}, "seating.stress"),
                                         ({"seating": {"max_approach": 0.0}}, "seating.max_approach")])
def test_bad_seating_config(data, field):
    with pytest.raises(InputError, match=field):
        CrushingConfig.from_dict(data)
