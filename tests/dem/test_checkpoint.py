"""Checkpoint/resume is bit for bit; unstable runs stop and keep the last good checkpoint."""

import math

import numpy as np
import pytest

from rockfill.errors import SimulationError
from rockfill.dem import HertzMindlinLaw, LinearLaw, Servo, disc, load_checkpoint, save_checkpoint
from rockfill.dem.testing import gravity_box


def state_arrays(s):
    out = {("p", k): v for k, v in s.particles.arrays().items()}
    out.update({("c", k): v for k, v in s.pairs.arrays().items()})
    out.update({("w", k): v for k, v in s.wall_pairs.arrays().items()})
    out[("wall", "point")] = s.wall_arrays.point
    out[("wall", "force")] = s.wall_arrays.force
    return out


def make(law, threads=None):
    s = gravity_box(law, n=120, seed=4)
    s.threads = threads  # 2: the one-launch parallel step (no bonds)
    # a servo platen pressing from above, so that wall state and servo take part
    s.add_wall(disc([0.05, 0.05, 0.09], [0, 0, -1], 0.04, servo=Servo(500.0, max_speed=0.05)))
    return s


@pytest.mark.parametrize("law,threads", [(LinearLaw(beta_n=0.1, beta_s=0.1), None), (HertzMindlinLaw(0.05, 0.05), None),
                                         (HertzMindlinLaw(0.05, 0.05), 2)])
def test_resume_is_bitwise_identical(tmp_path, law, threads):
    n, k = 8000, 3100
    ref = make(law, threads)
    ref.run(n)
    a = make(law, threads)
    a.run(k)
    path = save_checkpoint(a, tmp_path / "ck.npz")
    del a
    b = load_checkpoint(path)
    b.threads = threads
    assert b.step_count == k
    b.run(n - k)
    assert b.step_count == ref.step_count and b.time == ref.time
    sa, sb = state_arrays(ref), state_arrays(b)
    assert sa.keys() == sb.keys()
    for key in sa:
        # bit for bit (NaN strength slots included)
        assert sa[key].dtype == sb[key].dtype and sa[key].tobytes() == sb[key].tobytes(), key
    assert ref.contacts.fn.size > 10 and ref.wall_contacts.fn.size > 10  # history matters
    assert ref.detector.builds > 5
    assert np.any(ref.pairs.fs_el != 0)


def test_checkpoint_written_atomically_during_run(tmp_path):
    s = make(LinearLaw())
    ck = tmp_path / "run.npz"
    s.run(300, checkpoint=ck, checkpoint_every=100)
    assert ck.exists()
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]
    assert load_checkpoint(ck).step_count == 300


def test_unstable_run_raises_and_keeps_last_good_checkpoint(tmp_path):
    s = gravity_box(LinearLaw(), n=120, seed=4)
    s.run(200)  # settle into contact
    s.check_timestep = False
    s.dt = 4 * s.critical_timestep()  # above critical: the pack blows up within some steps
    ck = tmp_path / "ck.npz"
    with pytest.raises(SimulationError) as err:
        s.run(5000, checkpoint=ck, checkpoint_every=5)
    msg = str(err.value)
    assert "step" in msg and str(ck) in msg
    assert "\n" not in msg
    good = load_checkpoint(ck)
    assert good.step_count < s.step_count
    assert np.isfinite(good.particles.pos).all()


def test_nan_velocity_stops_run_naming_the_step(tmp_path):
    s = gravity_box(LinearLaw(), n=50, seed=2)

    def poison(sc):
        if sc.step_count == 37:
            sc.particles.vel[3, 0] = math.nan

    s.add_recorder(poison, 1)
    with pytest.raises(SimulationError, match="step 38"):
        s.run(100, checkpoint=tmp_path / "c.npz", checkpoint_every=10)
    assert load_checkpoint(tmp_path / "c.npz").step_count == 30
