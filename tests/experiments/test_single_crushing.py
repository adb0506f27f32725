"""Virtual single-particle crushing test (C2) on small agglomerates."""

import math

import numpy as np
import pytest

from rockfill.errors import InputError
from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest
from rockfill.lab.crushing import crushing_strength, find_failure

# ~250 balls: d_e = 1 mm in the 7.76 mm carving sphere
SMALL = {"agglomerate": {"ball_diameter": 1.0e-3}, "run": {"loading_rate": 0.05}}


@pytest.fixture(scope="module")
def res600():
    """The ≈600-ball particle (d_e = 0.75 mm), Table IV.3 otherwise."""
    cfg = CrushingConfig.from_dict({"agglomerate": {"ball_diameter": 0.75e-3}})
    return SingleParticleCrushingTest(cfg).run()


def test_defaults_are_table_iv3():
    c = CrushingConfig()
    assert (c.agglomerate.diameter, c.agglomerate.carve_diameter, c.agglomerate.ball_diameter) == (7.5e-3, 7.76e-3,
                                                                                                   0.36e-3)
    assert (c.material.young, c.material.poisson, c.material.density, c.material.friction_angle) == (6e9, 0.3, 2680,
                                                                                                     0.5)
    assert (c.material.tensile_strength, c.material.cohesion, c.agglomerate.gamma_int) == (20.6e6, 206e6, 1.0)
    assert (c.platen.young, c.platen.poisson, c.platen.friction_angle) == (60e9, 0.45, 0.0)
    assert (c.run.loading_rate, c.run.max_strain, c.run.damping) == (0.02, 0.03, 0.8)
    # the thesis's scene: 6433 balls, 15,728 bonds, dt = 6.0e-8 s and 187,034 iterations
    t = SingleParticleCrushingTest(c)
    scene, top, bottom = t.build_scene()
    assert (scene.particles.n, scene.bonds.list.k) == (6433, 15728)
    assert scene.dt == pytest.approx(6.0e-8, rel=0.005)
    assert t.n_steps(scene.dt) == pytest.approx(187034, abs=10)


def test_600_ball_test_gives_a_record_the_lab_functions_read(res600):
    r = res600
    assert r.n_balls == 603 and r.n_bonds == 1855  # YADE's counts for this scene
    rec = r.record
    assert rec.origin == "simulation" and rec.diameter == 7.5e-3
    assert rec.displacement[-1] == pytest.approx(0.03 * 7.5e-3, rel=1e-3)
    f = find_failure(rec)
    assert r.peak_force == f.force and r.displacement_at_peak == f.displacement
    assert r.strength == pytest.approx(f.force / 7.5e-3 ** 2)
    tab = crushing_strength([rec])
    assert tab["strength"].iloc[0] == pytest.approx(r.strength)
    # linear elastic loading before failure (Fig. IV.13), then a sharp drop
    h = r.history
    pre = h[(h["displacement"] > 0.2 * r.displacement_at_peak) & (h["displacement"] < 0.8 * r.displacement_at_peak)]
    k = np.polyfit(pre["displacement"], pre["force"], 1)[0]
    assert k * r.displacement_at_peak == pytest.approx(r.peak_force, rel=0.15)
    after = h[h["displacement"] > r.displacement_at_peak + 0.01e-3]
    assert after["force"].min() < 0.3 * r.peak_force
    # YADE 2023.02a on the same scene: 123.08 N at 0.0957 mm, 13 tensile cracks, none in shear
    assert r.peak_force == pytest.approx(123.08, rel=0.02)
    assert r.displacement_at_peak == pytest.approx(0.0957e-3, rel=0.02)
    # bonds break, all in tension, and the particle comes apart
    assert len(r.breaks) > 0 and set(r.breaks["mode"]) == {"tensile"}
    assert np.all(np.diff(r.breaks["step"].to_numpy()) >= 0)
    assert r.fragments.n_fragments >= 2 and r.fragments.ball_counts.sum() == r.n_balls
    assert sum(r.broken_at_peak) <= len(r.breaks)
    assert h["tensile"].iloc[-1] == (r.breaks["mode"] == "tensile").sum()
    assert r.steps == SingleParticleCrushingTest(CrushingConfig.from_dict(
        {"agglomerate": {"ball_diameter": 0.75e-3}})).n_steps(r.dt)


def _scaled(factor, builder):
    return CrushingConfig.from_dict({
        "agglomerate": {"diameter": 7.5e-3 * factor, "carve_diameter": 7.76e-3 * factor,
                        "ball_diameter": 1.0e-3 * factor, "builder": builder},
        "run": {"loading_rate": 0.05}})


def test_strength_constant_when_d_and_de_scaled_together():
    # Eq. IV.16: same E/t, c/t, μ, ν, R/L, γ_int -> same σ_f; the force scales as d²
    r1 = SingleParticleCrushingTest(_scaled(1.0, "lattice")).run()
    r2 = SingleParticleCrushingTest(_scaled(2.0, "lattice")).run()
    assert r1.n_balls == r2.n_balls and r1.n_bonds == r2.n_bonds
    assert 100 <= r1.n_balls <= 300
    assert r2.peak_force == pytest.approx(4.0 * r1.peak_force, rel=0.10)
    assert r2.strength == pytest.approx(r1.strength, rel=0.10)
    assert r1.steps == r2.steps


def test_resume_is_exact(tmp_path):
    cfg = CrushingConfig.from_dict({**SMALL, "run": {"loading_rate": 0.1, "checkpoint_every": 2500}})
    ref = SingleParticleCrushingTest(cfg).run()
    ck = tmp_path / "crush.npz"
    part = SingleParticleCrushingTest(cfg).run(checkpoint=ck, stop_at_step=6000)
    assert part is None and ck.exists()
    res = SingleParticleCrushingTest(cfg).run(checkpoint=ck, vtk_dir=tmp_path / "vtk", vtk_every=2000)
    np.testing.assert_array_equal(res.record.force, ref.record.force)
    np.testing.assert_array_equal(res.record.displacement, ref.record.displacement)
    assert res.breaks[["step", "mode"]].equals(ref.breaks[["step", "mode"]])
    np.testing.assert_array_equal(res.fragments.labels, ref.fragments.labels)
    assert res.steps == ref.steps
    assert (tmp_path / "vtk" / "crush.pvd").exists()
    assert len(list((tmp_path / "vtk").glob("crush_particles_*.vtu"))) >= 2
    # a different config cannot resume this checkpoint
    other = CrushingConfig.from_dict({**SMALL, "run": {"loading_rate": 0.2, "checkpoint_every": 2500}})
    with pytest.raises(InputError, match="different config"):
        SingleParticleCrushingTest(other).run(checkpoint=ck)


def test_a_finished_run_continues_to_a_larger_strain_exactly(tmp_path):
    def cfg(strain):
        return CrushingConfig.from_dict({**SMALL, "run": {"loading_rate": 0.1, "checkpoint_every": 2500,
                                                          "max_strain": strain}})

    ref = SingleParticleCrushingTest(cfg(0.02)).run()
    ck = tmp_path / "crush.npz"
    first = SingleParticleCrushingTest(cfg(0.01)).run(checkpoint=ck)
    assert first.steps < ref.steps
    res = SingleParticleCrushingTest(cfg(0.02)).run(checkpoint=ck)
    assert res.steps == ref.steps
    np.testing.assert_array_equal(res.history["force"], ref.history["force"])
    assert res.breaks[["step", "mode", "bond"]].equals(ref.breaks[["step", "mode", "bond"]])
    np.testing.assert_array_equal(res.crack_pieces.labels, ref.crack_pieces.labels)
    # only max_strain may change, and only upwards
    with pytest.raises(InputError, match="max_strain"):
        SingleParticleCrushingTest(cfg(0.015)).run(checkpoint=ck)
    with pytest.raises(InputError, match="different config"):
        SingleParticleCrushingTest(CrushingConfig.from_dict(
            {**SMALL, "run": {"loading_rate": 0.2, "checkpoint_every": 2500, "max_strain": 0.03}})).run(checkpoint=ck)


def test_result_reports_bonded_share_and_crack_plane(res600):
    from rockfill.breakage.agglomerates import build_agglomerate_yade

    agg = build_agglomerate_yade(7.76e-3, 0.75e-3)
    assert res600.n_touching == agg.n_touching > res600.n_bonds
    assert res600.bonded_share == pytest.approx(res600.n_bonds / agg.n_touching)
    s = res600.summary()
    assert s["bonded_share"] == res600.bonded_share and s["failed"] == (res600.rule != "global max")
    if len(res600.breaks) >= 3:
        assert 0.0 <= s["crack_axis_angle"] <= 90.0 and s["crack_thickness"] >= 0.0
    else:
        assert res600.crack_plane is None and math.isnan(s["crack_axis_angle"])


@pytest.mark.parametrize("data, field", [
    ({"agglomerate": {"ball_diameter": 5e-3}}, "agglomerate.ball_diameter"),
    ({"agglomerate": {"ball_diameter": -1.0}}, "agglomerate.ball_diameter"),
    ({"material": {"tensile_strength": float("nan")}}, "material.tensile_strength"),
    ({"material": {"young": 0.0}}, "material.young"),
    ({"run": {"damping": 1.0}}, "run.damping"),
    ({"run": {"loading_rate": -0.02}}, "run.loading_rate"),
    ({"platen": {"shape": "sphere"}}, "platen.shape"),
    ({"agglomerate": {"gamma_int": 0.9}}, "agglomerate.gamma_int"),
    ({"run": {"typo": 1}}, "run.typo"),
    ({"agglomerate": {"builder": "yade", "lattice_offset": [0, 0, 0.3]}}, "agglomerate.lattice_offset"),
    ({"agglomerate": {"builder": "lattice", "lattice_offset": [0, 0, 5.0]}}, "agglomerate.lattice_offset"),
])
def test_bad_config_is_one_line_error_naming_the_field(data, field):
    with pytest.raises(InputError) as e:
        SingleParticleCrushingTest(data)
    msg = str(e.value)
    assert field in msg and "\n" not in msg


def test_toml_config(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[agglomerate]\nball_diameter = 0.75e-3\n[run]\nloading_rate = 0.04\n")
    c = CrushingConfig.from_toml(p)
    assert c.agglomerate.ball_diameter == 0.75e-3 and c.run.loading_rate == 0.04
    p.write_text("[agglomerate]\nball_diameter = 0.01\n")
    with pytest.raises(InputError, match="agglomerate.ball_diameter"):
        CrushingConfig.from_toml(p)
    assert math.isclose(c.material.cohesion / c.material.tensile_strength, 10.0)
