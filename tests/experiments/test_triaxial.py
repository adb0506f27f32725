"""The virtual drained triaxial test with breakage (SPEC C7): boundary, record, breakage, resume, config."""

import math

import numpy as np
import pandas as pd
import pytest

from rockfill.breakage.processor import BreakageProcessor
from rockfill.breakage.strength import WeibullStrength
from rockfill.config import load_config, with_overrides
from rockfill.dem import HertzMindlinLaw, Material, Scene, Servo, plane
from rockfill.errors import InputError
from rockfill.experiments.packing import place_in_box
from rockfill.experiments.triaxial import TriaxialTest, read_triaxial_result
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.lab.triaxial import triaxial_indexes

CONFIGS = __import__("pathlib").Path(__file__).parents[2] / "rockfill" / "data" / "configs"

#: 150 balls of d_n = 10 mm (a box four balls wide), a fast fall, a fast platen, 1 % increments
SMALL = {"sample.n_balls": 150, "loading.deposit_gravity": 200.0, "loading.inertial_number": 1e-3,
         "loading.strain_increment": 0.01, "loading.final_strain": 0.03, "breakage.enabled": False,
         "breakage.quiet_time": 2e-4, "breakage.expansion_time": 2.19e-5}


def _small(**more):
    return with_overrides(TriaxialConfig(), {**SMALL, **more})


@pytest.fixture(scope="module")
def deposit(tmp_path_factory):
    return tmp_path_factory.mktemp("triaxial_deposit")


@pytest.fixture(scope="module")
def rigid(deposit):
    cfg = _small()
    return cfg, TriaxialTest(cfg).run(deposit_cache=deposit)


#: crushable at 1 MPa, q_s = 10 MPa at 10 mm (Table V.2's 4.3 MPa breaks a third of the balls in the
#: consolidation already): nothing breaks at σ_3, a few dozen balls under the first 1 % of shear
CRUSH = {"breakage.enabled": True, "breakage.q_s": 10e6, "loading.confining_stress": 1e6,
         "loading.final_strain": 0.02}


@pytest.fixture(scope="module")
def crushed(deposit, tmp_path_factory):
    ck = tmp_path_factory.mktemp("triaxial_ck")
    cfg = _small(**CRUSH)
    return cfg, TriaxialTest(cfg).run(deposit_cache=deposit, checkpoint=ck), ck


def test_place_in_box_keeps_spheres_apart_and_inside():
    r = np.full(60, 1e-3)
    pos = place_in_box(r, 10e-3, 20e-3, np.random.default_rng(0), grow=2e-3)
    assert np.all(np.abs(pos[:, :2]) <= 5e-3 - 1e-3 + 1e-15) and np.all(pos[:, 2] >= 1e-3)
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(60)
    assert dist.min() >= 2e-3 - 1e-12


def test_the_processor_pauses_the_loading_walls_only():
    s = Scene([Material(1e9, 0.25, 2500.0, 0.3)], HertzMindlinLaw())
    s.add_spheres(np.zeros((1, 3)), np.array([1e-3]))
    s.add_wall(plane((0, 0, -2e-3), (0, 0, 1), servo=Servo(1e5, 1e-4)))
    s.add_wall(plane((-2e-3, 0, 0), (1, 0, 0), servo=Servo(1e5, 1e-4)))
    s.add_wall(plane((0, 0, 2e-3), (0, 0, -1), velocity=(0, 0, -0.01)))
    law = WeibullStrength(5e6, 2e-3, 3.24)
    servos = [w.servo for w in s.walls]
    # a wall named twice is paused once (pausing it again would save its paused state)
    pr = BreakageProcessor(s, law, loading_walls=(0, 2, 0))
    pr._pause_loading()
    assert s.walls[0].servo is None and s.walls[1].servo is servos[1] and s.walls[2].velocity[2] == 0.0
    pr._resume_loading()
    assert [w.servo for w in s.walls] == servos and s.walls[0].servo is servos[0]
    assert s.walls[2].velocity[2] == -0.01
    everything = BreakageProcessor(s, law)
    everything._pause_loading()
    assert s.walls[0].servo is None and s.walls[1].servo is None
    everything._resume_loading()
    assert s.walls[0].servo is servos[0] and s.walls[1].servo is servos[1] and s.walls[2].velocity[2] == -0.01
    with pytest.raises(InputError, match="loading_walls.*0 ... 2"):
        BreakageProcessor(s, law, loading_walls=(3,))


def test_the_bulk_order_of_a_crystal_and_of_the_sample(rigid):
    # an FCC block of 1 mm balls in the six walls of the test: the bulk reads FCC's q6 exactly,
    # although the wall layers, which lack half their shell, read otherwise
    a = 1e-3 * math.sqrt(2.0)
    n = 7
    idx = np.array([(i, j, k) for i in range(n) for j in range(n) for k in range(n)], float)
    basis = np.array([[0, 0, 0], [.5, .5, 0], [.5, 0, .5], [0, .5, .5]])
    pos = (idx[:, None, :] + basis[None]).reshape(-1, 3) * a
    lo, hi = pos.min(0) - 0.5e-3, pos.max(0) + 0.5e-3
    s = Scene([Material(1e9, 0.25, 2500.0, 0.3)], HertzMindlinLaw())
    s.add_spheres(pos, np.full(len(pos), 0.5e-3))
    for point, normal in (((0, 0, lo[2]), (0, 0, 1)), ((lo[0], 0, 0), (1, 0, 0)), ((hi[0], 0, 0), (-1, 0, 0)),
                          ((0, lo[1], 0), (0, 1, 0)), ((0, hi[1], 0), (0, -1, 0)), ((0, 0, hi[2]), (0, 0, -1))):
        s.add_wall(plane(point, normal))
    t = TriaxialTest(_small())
    t.scene = s
    q6, q6_avg = t.bulk_bond_order()
    assert q6 == pytest.approx(0.574524, rel=1e-5)
    assert np.nanmax(np.abs(t.bond_order()[0] - 0.574524)) > 0.1
    # a box four balls wide has no bulk: every sphere is within 3.4 R_max of a wall
    c = rigid[1].curve
    assert c["q6"].isna().all() and c["q6_averaged"].isna().all()


def test_consolidation_is_isotropic_and_the_shear_holds_sigma_3(rigid):
    cfg, res = rigid
    c = res.curve
    s3 = cfg.loading.confining_stress
    tol = cfg.loading.stress_tolerance
    first = c.iloc[0]
    # isotropic: the top and both pairs of side walls at σ_3
    for k in ("sigma_1", "sigma_x", "sigma_y"):
        assert abs(first[k] - s3) < tol * s3
    # every reading of the shear: each side at σ_3, the platen exactly at its strain
    assert np.all(np.abs(c["sigma_x"] - s3) < tol * s3) and np.all(np.abs(c["sigma_y"] - s3) < tol * s3)
    assert np.allclose(c["eps_a"], [0.0, 0.01, 0.02, 0.03], atol=1e-12, rtol=0)
    assert c["settled"].all()
    # a deviator builds up: the sample resists the platen
    assert c["q"].iloc[1] > 0.2 * s3 and c["q"].iloc[-1] > 0.4 * s3
    # rigid particles: nothing breaks, nothing is lost
    assert (c["n_particles"] == 150).all() and np.ptp(c["solid_volume"]) == 0.0
    assert res.relative_breakage() == 0.0


def test_volumetric_strain_agrees_with_the_void_ratio(rigid):
    _, res = rigid
    c = res.curve
    # V = V_s (1 + e), e measured from the spheres inside the walls (the few µm cut off by the
    # walls aside), ε_v from the walls' positions
    assert c["eps_v"].iloc[-1] != 0.0
    assert np.allclose(1 - (1 + c["e"]) / (1 + c["e"].iloc[0]), c["eps_v"], rtol=0, atol=2e-4)


def test_the_record_goes_through_the_lab_analysis(rigid):
    cfg, res = rigid
    rec = res.record
    assert rec.origin == "simulation" and rec.confining_stress == cfg.loading.confining_stress
    ix = triaxial_indexes(rec)
    c = res.curve
    # E_1 at 1 % axial strain: a reading of the record, the lab's formula
    assert ix.secant_modulus == pytest.approx(c["q"].iloc[1] / 0.01, rel=1e-9)
    q_f = ix.failure_deviator
    assert q_f == c["q"].max()
    assert math.sin(ix.friction_angle) == pytest.approx(q_f / (q_f + 2 * rec.confining_stress), rel=1e-12)
    # d_M: the grading's, as the lab's d_M is its gradation's
    assert rec.max_size == cfg.sample.grading()[1]


def test_breakage_conserves_mass_and_the_sides_keep_sigma_3(crushed):
    cfg, res, _ = crushed
    c = res.curve
    n0 = cfg.sample.n_balls
    assert c["broken_total"].iloc[-1] > 0
    # each breakage turns one sphere into two
    assert res.diameters.size == n0 + c["broken_total"].iloc[-1]
    # the solid volume of every reading and of the end is the consolidated sample's, to 1e-12
    v0 = math.pi / 6 * (res.initial_diameters ** 3).sum()
    assert np.allclose(c["solid_volume"], v0, rtol=1e-12, atol=0)
    assert math.pi / 6 * (res.diameters ** 3).sum() == pytest.approx(v0, rel=1e-12)
    # the confining walls were not paused while the processor ran: σ_3 held through the breakage,
    # as the processor leaves the sample (paused, the sides would stand still as the broken sample
    # shrinks, and their stress drop), while the deviator drops, the platen standing still
    s3 = cfg.loading.confining_stress
    hit = c[c["broken"] > 0]
    assert len(hit) and np.all(np.abs(hit["sigma_3_after_breakage"] - s3) < 0.05 * s3)
    assert np.all(hit["q_after_breakage"] < hit["q"])
    assert np.all(np.abs(c["sigma_3"] - s3) < cfg.loading.stress_tolerance * s3)
    assert res.relative_breakage() > 0.0
    d_limit = 0.015 * np.median(res.initial_diameters)
    assert res.diameters.min() >= d_limit
    assert np.isfinite(c[["q", "eps_v", "e"]].to_numpy()).all()


def test_a_resumed_run_is_the_uninterrupted_one(crushed, deposit, tmp_path):
    cfg, full, ck_full = crushed
    ck = tmp_path / "ck"
    # stopped after the consolidation: the resumed part holds the breakage of the shear
    first = TriaxialTest(cfg).run(deposit_cache=deposit, checkpoint=ck, max_readings=0)
    assert len(first.curve) == 1 and full.curve["broken"].iloc[1:].sum() > 0
    rest = TriaxialTest(cfg).run(checkpoint=ck, resume=True)
    cols = [k for k in full.curve.columns if not k.startswith("wall")]
    pd.testing.assert_frame_equal(rest.curve[cols], full.curve[cols])
    pd.testing.assert_frame_equal(rest.gradation, full.gradation)
    assert np.array_equal(rest.diameters, full.diameters) and rest.events == full.events
    # and a run that writes no checkpoint is the same run
    bare = TriaxialTest(cfg).run(deposit_cache=deposit)
    pd.testing.assert_frame_equal(bare.curve[cols], full.curve[cols])
    # carried on further: only the final strain may change
    longer = TriaxialTest(with_overrides(cfg, {"loading.final_strain": 0.03})).run(checkpoint=ck_full, resume=True)
    assert len(longer.curve) == 4 and longer.curve["eps_a"].iloc[-1] == pytest.approx(0.03, abs=1e-12)
    with pytest.raises(InputError, match="confining_stress"):
        TriaxialTest(with_overrides(cfg, {"loading.confining_stress": 2e6})).run(checkpoint=ck, resume=True)
    with pytest.raises(InputError, match="past the final strain"):
        TriaxialTest(with_overrides(cfg, {"loading.final_strain": 0.01})).run(checkpoint=ck, resume=True)
    with pytest.raises(InputError, match="output.checkpoint"):
        TriaxialTest(cfg).run(resume=True)


def test_written_results_read_back(rigid, tmp_path):
    _, res = rigid
    files = res.write(tmp_path)
    assert (tmp_path / "triaxial.png").exists() and len(files) >= 7
    back = read_triaxial_result(tmp_path)
    # the tables hold 6 significant digits
    assert np.allclose(back.record.deviatoric_stress, res.record.deviatoric_stress, rtol=1e-5, atol=0)
    assert back.config == res.config and np.allclose(back.diameters, res.diameters, rtol=1e-5, atol=0)
    assert back.indexes().failure_deviator == pytest.approx(res.indexes().failure_deviator, rel=1e-5)
    with pytest.raises(InputError, match="not a finished triaxial run"):
        read_triaxial_result(tmp_path / "nothing")


def test_config_errors_name_the_field(tmp_path):
    cfg = load_config(TriaxialConfig, CONFIGS / "triaxial.toml")
    d = TriaxialConfig()
    assert (cfg.sample, cfg.material, cfg.loading, cfg.breakage) == (d.sample, d.material, d.loading, d.breakage)
    bad = tmp_path / "bad.toml"
    own_sizes = "[sample]\nnominal_diameter = 7e-3\nd_min = 6.7e-3\nd_max = 7.3e-3\n"
    for text, said in (("[loading]\nconfining_stres = 3e5\n", "loading.confining_stres"),
                       ("[loading]\nfinal_strain = 0.001\nstrain_increment = 0.01\n",
                        "final_strain must be >= strain_increment"),
                       ("[sample]\nnominal_diameter = 7e-3\n", "Table V.2"),
                       # sizes of their own but no strength: refused on load, not after the deposition
                       (own_sizes, "breakage.q_s")):
        bad.write_text(text)
        with pytest.raises(InputError, match=said):
            load_config(TriaxialConfig, bad)
    bad.write_text(own_sizes + "[breakage]\nq_s = 5e6\n")
    assert load_config(TriaxialConfig, bad).strength_law().q0_ref == 5e6
    with pytest.raises(InputError, match="sample.n_balls"):
        TriaxialTest(with_overrides(TriaxialConfig(), {"sample.n_balls": 10})).run()


def test_a_crushable_sample_that_breaks_nothing_runs_as_the_rigid_one(rigid, deposit):
    cfg, res = rigid
    strong = TriaxialTest(with_overrides(cfg, {"breakage.enabled": True, "breakage.q_s": 1e12})).run(
        deposit_cache=deposit)
    assert strong.curve["broken_total"].iloc[-1] == 0
    cols = ["eps_a", "eps_v", "q", "sigma_3", "e", "mean_cn", "steps", "sim_time"]
    pd.testing.assert_frame_equal(strong.curve[cols], res.curve[cols])
