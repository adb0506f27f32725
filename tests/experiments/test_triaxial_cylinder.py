"""The triaxial test on a cylindrical sample: a radius servo holds σ_3 (``sample.shape = "cylinder"``),
or the same sample is sheared in a flexible membrane (``"membrane"``).

Checks that the cylinder consolidates the sample isotropically, holds σ_3 through the shear and
through breakage, that its volumetric strain is the one its void ratio gives, and that a resumed
run is the uninterrupted one (the cylinder's radius and servo state are in the checkpoint). The
membrane sample shares the cylinder's deposit; the membrane holds σ_3 through the shear and the
breakage, the sample barrels between its rough platens, its ε_v is the one the void ratio of the
volume the membrane encloses gives, the rigid cylinder is out of play, and a resumed run is the
uninterrupted one (the membrane's forces are in the checkpoint); the VTK frames draw the membrane
round the balls. A squat membrane sample (H/D = 1) stands between frictionless platens.
"""

import math

import numpy as np
import pandas as pd
import pytest

from rockfill.config import with_overrides
from rockfill.experiments.packing import place_in_cylinder
from rockfill.experiments.triaxial import CYLINDER_WALL, TriaxialTest
from rockfill.experiments.triaxial_config import TriaxialConfig

#: as test_triaxial.SMALL, in a cylinder (150 balls of 10 mm: about 4.5 balls across)
SMALL = {"sample.shape": "cylinder", "sample.n_balls": 150, "loading.deposit_gravity": 200.0,
         "loading.inertial_number": 1e-3, "loading.strain_increment": 0.01, "loading.final_strain": 0.03,
         "breakage.enabled": True, "breakage.q_s": 10e6, "loading.confining_stress": 1e6,
         "breakage.quiet_time": 2e-4, "breakage.expansion_time": 2.19e-5}
#: the same sample sheared in the membrane; weaker balls, so that one breaks in the shear (at
#: q_s = 10 MPa none does)
MEMBRANE = {**SMALL, "sample.shape": "membrane", "breakage.q_s": 7e6}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    deposit = tmp_path_factory.mktemp("cyl_deposit")
    ck = tmp_path_factory.mktemp("cyl_ck")
    cfg = with_overrides(TriaxialConfig(), SMALL)
    test = TriaxialTest(cfg)
    return cfg, test.run(deposit_cache=deposit, checkpoint=ck), deposit, ck, test


@pytest.fixture(scope="module")
def membrane_run(run, tmp_path_factory):
    deposit = run[2]  # the cylinder's deposit, the same key
    ck = tmp_path_factory.mktemp("mem_ck")
    cfg = with_overrides(TriaxialConfig(), MEMBRANE)
    test = TriaxialTest(cfg)
    return cfg, test.run(deposit_cache=deposit, checkpoint=ck), deposit, ck, test


def test_place_in_cylinder_keeps_spheres_apart_and_inside():
    r = np.full(60, 1e-3)
    pos = place_in_cylinder(r, 6e-3, 20e-3, np.random.default_rng(0), grow=2e-3)
    assert np.all(np.hypot(pos[:, 0], pos[:, 1]) <= 6e-3 - 1e-3 + 1e-15) and np.all(pos[:, 2] >= 1e-3)
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(60)
    assert dist.min() >= 2e-3 - 1e-12


def test_the_cylinder_consolidates_isotropically_and_holds_sigma_3_through_shear_and_breakage(run):
    cfg, res, _, _, test = run
    c = res.curve
    s3 = cfg.loading.confining_stress
    tol = cfg.loading.stress_tolerance
    assert abs(c["sigma_1"].iloc[0] - s3) < tol * s3
    assert np.all(np.abs(c["sigma_3"] - s3) < tol * s3)
    assert (c["sigma_x"] == c["sigma_3"]).all() and (c["width_x"] == c["width_y"]).all()
    assert np.allclose(c["eps_a"], [0.0, 0.01, 0.02, 0.03], atol=1e-12, rtol=0)
    assert c["settled"].all()
    assert c["q"].iloc[1] > 0.2 * s3
    # the radius moved: the sample's diameter at σ_3 is not the deposit's cylinder
    w = test.scene.wall_arrays
    assert w.radius[1] != pytest.approx(test.scene.walls[1].radius, rel=1e-3)
    # through the breakage the cylinder kept σ_3 (it is no loading wall: never paused)
    hit = c[(c["broken"] > 0) & (c["reading"] > 0)]  # reading 0's breakage is the consolidation's
    assert len(hit) and np.all(np.abs(hit["sigma_3_after_breakage"] - s3) < 0.05 * s3)
    assert res.diameters.size == cfg.sample.n_balls + c["broken_total"].iloc[-1]
    v0 = math.pi / 6 * (res.initial_diameters ** 3).sum()
    assert np.allclose(c["solid_volume"], v0, rtol=1e-12, atol=0)


def test_the_cylinders_volumetric_strain_agrees_with_its_void_ratio(run):
    _, res, _, _, _ = run
    c = res.curve
    # V = V_s (1 + e), the solid volume conserved through the breakage: ε_v from the radius and
    # the platen is the one the void ratio of the spheres inside the cylinder gives
    assert c["eps_v"].iloc[-1] > 0.005
    assert np.allclose(1 - (1 + c["e"]) / (1 + c["e"].iloc[0]), c["eps_v"], rtol=0, atol=2e-4)


@pytest.mark.parametrize("which", ["run", "membrane_run"])
def test_a_resumed_cylinder_or_membrane_run_is_the_uninterrupted_one(which, request, tmp_path):
    cfg, full, deposit, _, _ = request.getfixturevalue(which)
    ck = tmp_path / "ck"
    first = TriaxialTest(cfg).run(deposit_cache=deposit, checkpoint=ck, max_readings=1)
    assert len(first.curve) == 2
    rest = TriaxialTest(cfg).run(checkpoint=ck, resume=True)
    cols = [k for k in full.curve.columns if not k.startswith("wall")]
    # bit for bit, the radius and the servo's state (the membrane's forces) carried by the checkpoint
    pd.testing.assert_frame_equal(rest.curve[cols], full.curve[cols], check_exact=True)
    assert np.array_equal(rest.diameters, full.diameters)


def test_a_membrane_sample_shares_the_cylinders_deposit():
    cyl = with_overrides(TriaxialConfig(), SMALL)
    mem = with_overrides(TriaxialConfig(), MEMBRANE)
    assert TriaxialTest(cyl).deposit_key() == TriaxialTest(mem).deposit_key()


def test_the_membrane_holds_sigma_3_through_shear_and_breakage(membrane_run):
    cfg, res, _, _, test = membrane_run
    c = res.curve
    s3 = cfg.loading.confining_stress
    # reading 0: consolidated isotropically, the membrane closed round the sample
    assert abs(c["sigma_1"].iloc[0] - s3) < cfg.loading.stress_tolerance * s3
    # the pressure its forces stand for: σ_3 but for the balls that moved since its last update
    assert np.all(np.abs(c["sigma_3"] - s3) < 0.01 * s3)
    assert (c["membrane_balls"] > 0.25 * c["n_particles"]).all()
    # the sample barrels between its rough platens as it is sheared
    assert c["bulge"].iloc[-1] > c["bulge"].iloc[0]
    assert np.allclose(c["eps_a"], [0.0, 0.01, 0.02, 0.03], atol=1e-12, rtol=0)
    assert c["settled"].all()
    assert c["q"].iloc[1] > 0.2 * s3
    # the rigid cylinder stands clear: no ball touches it
    assert not np.any(test.scene.wall_contacts.j == CYLINDER_WALL)
    hit = c[(c["broken"] > 0) & (c["reading"] > 0)]
    assert len(hit) and np.all(np.abs(hit["sigma_3_after_breakage"] - s3) < 0.05 * s3)
    v0 = math.pi / 6 * (res.initial_diameters ** 3).sum()
    assert np.allclose(c["solid_volume"], v0, rtol=1e-12, atol=0)


def test_the_membranes_volumetric_strain_agrees_with_its_void_ratio(membrane_run):
    _, res, _, _, test = membrane_run
    c = res.curve
    # V = V_s (1 + e) with V the membrane's volume: the solid volume (cut by the platens only) is
    # conserved through the breakage, so ε_v and e tell the same story
    assert abs(c["eps_v"].iloc[-1]) > 1e-3
    assert np.allclose(1 - (1 + c["e"]) / (1 + c["e"].iloc[0]), c["eps_v"], rtol=0, atol=2e-4)
    # the membrane wraps the balls that touched the cylinder: at reading 0 the mean diameter of the
    # volume it encloses is within a few percent of the cylinder's at the end of the consolidation
    # (the cylinder was then moved out to three times that), and inside it: the membrane does not
    # reach into the gaps between the balls that touched the cylinder's wall
    d_cyl = 2.0 * test.scene.walls[CYLINDER_WALL].radius / 3.0
    assert 0.96 * d_cyl < c["width_x"].iloc[0] < d_cyl


def test_the_membrane_is_drawn_in_the_vtk_frames_round_its_balls(membrane_run, tmp_path):
    import meshio

    cfg, _, deposit, _, _ = membrane_run
    cfg = with_overrides(cfg, {"output.vtk_every": 1, "output.directory": str(tmp_path)})
    test = TriaxialTest(cfg)
    test.run(deposit_cache=deposit, max_readings=1)
    walls = sorted((tmp_path / "vtk").glob("triaxial_walls_*.vtu"))
    balls = sorted((tmp_path / "vtk").glob("triaxial_particles_*.vtu"))
    assert walls and len(walls) == len(balls)
    mesh = meshio.read(walls[-1])
    wid = mesh.cell_data["wall_id"][0]
    tri = mesh.cells_dict["triangle"]
    skin = mesh.points[np.unique(tri[wid == wid.max()])]  # the membrane: the last surface
    frame = meshio.read(balls[-1])
    pos, radius = frame.points, frame.point_data["radius"]
    # from platen to platen (surfaces 0 and 1; the cylinder, moved clear, is not drawn), round
    # the balls (no ball's outer edge beyond it), each point on the rim of a ball
    platen = [mesh.points[np.unique(tri[wid == k]), 2] for k in (0, 1)]
    assert wid.max() == 2 and np.ptp(platen[0]) == 0.0 and np.ptp(platen[1]) == 0.0
    assert skin[:, 2].min() == pytest.approx(platen[0][0], rel=0, abs=1e-15)
    assert skin[:, 2].max() == pytest.approx(platen[1][0], rel=0, abs=1e-15)
    assert len(np.unique(skin[:, 2])) > 10  # the slices' bounds
    r_skin = np.hypot(skin[:, 0], skin[:, 1])
    assert r_skin.max() <= (np.hypot(pos[:, 0], pos[:, 1]) + radius).max() * (1 + 1e-12)
    rim = np.linalg.norm(skin[:, None, :2] - pos[None, :, :2], axis=2) - radius[None, :]
    assert np.abs(rim).min(axis=1).max() < 1e-12


def test_a_squat_membrane_sample_stands_between_frictionless_platens(tmp_path):
    # lubricated ends want H/D = 1, as in the lab: the sample then settles at every reading and its
    # ends stay above one another (twice as high, the same balls lean over by 2 % axial strain,
    # q < 0, the top fifth's centroid 20 mm beside the bottom fifth's: a column with free ends)
    over = {**MEMBRANE, "loading.membrane_platen_friction": 0.0, "sample.slenderness": 1.0,
            "loading.final_strain": 0.05, "breakage.enabled": False}
    cfg = with_overrides(TriaxialConfig(), over)
    test = TriaxialTest(cfg)
    c = test.run(deposit_cache=tmp_path).curve
    assert c["settled"].all()
    assert (c["q"].iloc[1:] > 0.3 * cfg.loading.confining_stress).all()
    p = test.scene.particles
    z = p.pos[:, 2]
    low, high = z < np.quantile(z, 0.2), z > np.quantile(z, 0.8)
    offset = np.hypot(*(p.pos[high, :2].mean(axis=0) - p.pos[low, :2].mean(axis=0)))
    assert offset < 0.5 * cfg.sample.nominal_diameter
    # the platens are frictionless: nothing but the membrane holds the sample sideways
    wc = test.scene.wall_contacts
    assert wc.fn.size and np.abs(wc.shear_force).max() <= 1e-12 * wc.fn.max()


def test_a_slender_membrane_sample_between_frictionless_platens_is_warned_of():
    slender = {**MEMBRANE, "loading.membrane_platen_friction": 0.0}
    with pytest.warns(RuntimeWarning, match="lean over"):
        TriaxialTest(with_overrides(TriaxialConfig(), slender))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TriaxialTest(with_overrides(TriaxialConfig(), {**slender, "sample.slenderness": 1.0}))
        TriaxialTest(with_overrides(TriaxialConfig(), MEMBRANE))  # rough platens


def test_the_mean_cn_counts_the_membrane_as_the_breakage_criteria_do(membrane_run):
    # the balls the membrane pushes have it as one more contact, as the cylinder's balls have
    # the wall: the CN behind the curve's mean_cn is, ball for ball, the criteria's
    from rockfill.breakage.processor import compute_sphere_stresses

    _, res, _, _, test = membrane_run
    held = np.any(test.scene.particles.ext_force != 0.0, axis=1)
    assert held.sum() > 10
    cn = test.coordination_numbers()
    assert np.array_equal(cn, compute_sphere_stresses(test.scene).state.cn)
    bare = compute_sphere_stresses(test.scene, include_walls=False).state.cn
    assert np.all(cn[held] > bare[held])
