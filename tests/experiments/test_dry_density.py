"""The virtual dry density test by vibration (SPEC C6): sizes, config, the test, resume, the study."""

import math

import numpy as np
import pandas as pd
import pytest

from rockfill.config import load_config, with_overrides
from rockfill.errors import InputError
from rockfill.experiments.dry_density import DryDensityTest, gradation_from_spec, sizes_from_gradation
from rockfill.experiments.dry_density_config import DryDensityConfig
from rockfill.lab.gradation import Gradation

CONFIGS = __import__("pathlib").Path(__file__).parents[2] / "rockfill" / "data" / "configs"

#: a small H10 sample: half the poured mass, 0.2 s of vibration (a few seconds of run)
SMALL = {"sample.fill_solid_fraction": 0.3, "vibration.duration": 0.2, "vibration.record_every": 2,
         "run.settle_max_time": 0.6}


def _small(**more):
    return with_overrides(DryDensityConfig(), {**SMALL, **more})


def test_sizes_follow_the_gradation_by_volume_and_the_fines_become_balls():
    g = Gradation(np.array([1e-3, 5e-3, 10e-3, 20e-3]), np.array([10.0, 30.0, 60.0, 100.0]), "G")
    v_s = 2e-3
    d = sizes_from_gradation(g, v_s, 5e-3, np.random.default_rng(3))
    v = math.pi / 6 * d ** 3
    fines = d == 5e-3
    # 30 % of the volume below 5 mm, as balls of 5 mm (to one ball)
    assert abs(v[fines].sum() - 0.30 * v_s) <= math.pi / 6 * 5e-3 ** 3 / 2
    for lo, hi, share in ((5e-3, 10e-3, 0.30), (10e-3, 20e-3, 0.40)):
        sel = (d > lo) & (d <= hi) & ~fines
        assert d[sel].min() >= lo and d[sel].max() <= hi
        # within half of the largest particle of the class
        assert abs(v[sel].sum() - share * v_s) <= math.pi / 6 * hi ** 3 / 2
    assert np.all(np.diff(d) <= 0)
    assert np.array_equal(d, sizes_from_gradation(g, v_s, 5e-3, np.random.default_rng(3)))
    with pytest.raises(InputError, match="fines_size"):
        sizes_from_gradation(g, v_s, 25e-3, np.random.default_rng(3))


def test_gradations_by_name_or_file_and_clear_errors(tmp_path):
    g = gradation_from_spec("H20")
    assert g.name == "H20" and g.d_max == pytest.approx(20e-3)
    f = tmp_path / "g.csv"
    f.write_text("sieve_size [mm],mine [%]\n5,20\n10,50\n12,100\n")
    assert gradation_from_spec(f"{f}:mine").d_max == pytest.approx(12e-3)
    with pytest.raises(InputError, match="sample.gradation.*H7"):
        gradation_from_spec("H7")
    with pytest.raises(InputError, match="no such gradation file"):
        gradation_from_spec(str(tmp_path / "none.csv") + ":x")


def test_the_toml_holds_the_defaults_and_bad_fields_are_named(tmp_path):
    cfg = load_config(DryDensityConfig, CONFIGS / "dry_density.toml")
    d = DryDensityConfig()
    assert (cfg.sample, cfg.material, cfg.vibration, cfg.run) == (d.sample, d.material, d.vibration, d.run)
    # the thesis's numbers
    assert (d.vibration.amplitude, d.vibration.frequency, d.vibration.phase) == (2e-3, 50.0, math.pi / 2)
    assert (d.material.young, d.material.poisson, d.material.density) == (60e6, 0.45, 2680.0)
    assert (d.sample.mould_diameter, d.sample.mould_height, d.sample.fines_size) == (0.303, 0.418, 5e-3)
    bad = tmp_path / "bad.toml"
    bad.write_text("[vibration]\nfrequency = -50.0\n")
    with pytest.raises(InputError, match="vibration.frequency"):
        load_config(DryDensityConfig, bad)
    with pytest.raises(InputError, match="fines_size"):
        DryDensityConfig.from_dict({"sample": {"fines_size": 0.07}})


def test_the_plate_strokes_down_into_the_sample_from_where_it_rests():
    t = DryDensityTest(_small())
    vib = t._vibration()
    tau = np.linspace(0.0, 0.04, 401)
    u = np.array([vib.displacement(x + 1e-12) for x in tau])  # start = 0: u(τ) along the normal (down)
    # Z(t) = A sin(ωt + π/2) = A cos ωt, taken from its start: the plate goes down by up to 2A, back at each cycle
    A, w = 2e-3 / 6, 100 * math.pi
    assert u == pytest.approx(-(A * np.cos(w * tau) - A), abs=1e-12)
    assert u.min() >= -1e-15 and u.max() == pytest.approx(2 * A, rel=1e-6)


def test_the_pour_cache_key_holds_the_mould_and_the_gradation(tmp_path):
    key = DryDensityTest(_small()).pour_key()
    assert DryDensityTest(_small(**{"vibration.scale_with_size": False})).pour_key() != key
    assert DryDensityTest(_small(**{"run.threads": 1})).pour_key() == key
    f = tmp_path / "g.csv"
    f.write_text("sieve_size [mm],H10 [%]\n5,30\n10,100\n")
    assert DryDensityTest(_small(**{"sample.gradation": f"{f}:H10"})).pour_key() != key
    f.write_text("sieve_size [mm],H10 [%]\n5,20\n10,100\n")
    assert DryDensityTest(_small(**{"sample.gradation": f"{f}:H10"})).pour_key() != key


def test_the_mould_amplitude_and_pressure_scale_with_d_max():
    t = DryDensityTest(_small())
    assert t.f == pytest.approx(10 / 60)
    assert 2 * t.rc == pytest.approx(0.303 / 6) and t.mould_height == pytest.approx(0.418 / 6)
    assert t._vibration().amplitude == pytest.approx(2e-3 / 6)
    off = DryDensityTest(_small(**{"vibration.scale_with_size": False}))
    assert off.f == 1.0 and 2 * off.rc == pytest.approx(0.303)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dd")
    test = DryDensityTest(_small(), cache=out / "poured")
    return test, test.run(checkpoint=out / "ck"), out


def test_vibration_compacts_the_sample_and_the_plate_rests_on_its_load(small_run):
    test, res, _ = small_run
    s = res.summary
    assert s["n_particles"] == test.diameters().size
    assert s["rho_d_vibrated"] > s["rho_d_static"] > 0.9 * s["rho_d_poured"]
    assert s["rho_d_vibrated"] > 1.01 * s["rho_d_static"]  # 10 cycles: 1.8 % denser
    # the density is the solid mass over the volume under the plate
    assert s["rho_d_vibrated"] == pytest.approx(s["solid_mass"] / (math.pi * test.rc ** 2 * s["height_vibrated"]))
    assert s["solid_mass"] == pytest.approx(2680.0 * math.pi / 6 * np.sum(test.diameters() ** 3), rel=1e-12)
    assert s["e_vibrated"] == pytest.approx(2.68e3 / s["rho_d_vibrated"] - 1.0)
    # at rest the plate carries its own weight: the pressure × f over the mould's area
    assert test.plate_force() == pytest.approx(s["pressure"] * math.pi * test.rc ** 2, rel=0.03)
    assert 3.0 < s["z_m"] < 8.0
    assert s["settled_poured"] and s["settled_static"] and s["settled_vibrated"]
    # the core (below the top d_M) is denser than the whole: the loose layer under the plate
    assert s["rho_d_core_vibrated"] > s["rho_d_vibrated"]
    h = res.history
    # rows hold the plate's mean push over their cycles: near its load (it lifts off part of a cycle)
    load = s["pressure"] * math.pi * test.rc ** 2
    assert h["plate_force_mean"].iloc[1:].mean() == pytest.approx(load, rel=0.15)
    assert (h["plate_force_min"].iloc[1:] < 0.2 * load).all() and (h["plate_force_max"].iloc[1:] > 2 * load).all()
    assert h["cycle"].iloc[-1] == pytest.approx(10.0) and h["time"].iloc[-1] == pytest.approx(0.2, abs=1e-4)
    assert (h["rho_d"] > 0).all()


def test_a_killed_run_resumes_to_the_same_result(small_run, tmp_path):
    _, full, _ = small_run

    class Kill(Exception):
        pass

    def stop_at_third(row):
        if row["cycle"] >= 6:
            raise Kill

    ck = tmp_path / "ck"
    with pytest.raises(Kill):
        DryDensityTest(_small(), cache=small_run[2] / "poured").run(checkpoint=ck, progress=stop_at_third)
    res = DryDensityTest(_small()).run(checkpoint=ck, resume=True)
    assert res.summary["rho_d_vibrated"] == full.summary["rho_d_vibrated"]
    pd.testing.assert_frame_equal(res.history, full.history)
    with pytest.raises(InputError, match="vibration.duration"):
        DryDensityTest(_small(**{"vibration.duration": 0.3})).run(checkpoint=ck, resume=True)


def test_the_poured_sample_is_cached_bit_for_bit(small_run):
    test, _, out = small_run
    again = DryDensityTest(_small(), cache=out / "poured")
    s = again.pour()
    fresh = DryDensityTest(_small()).pour()
    assert np.array_equal(s.particles.pos, fresh.particles.pos)
    assert len(list((out / "poured").glob("*.npz"))) == 1


def test_results_are_written(small_run, tmp_path):
    _, res, _ = small_run
    files = res.write(tmp_path)
    names = {f.name for f in files}
    assert {"summary.json", "history.csv", "diameters.csv", "compaction.png", "density.html"} <= names
    page = (tmp_path / "density.html").read_text()
    assert "compaction.svg" in page and f"{res.summary['rho_d_vibrated']:.4g}" in page
