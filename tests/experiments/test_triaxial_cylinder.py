"""The triaxial test on a cylindrical sample (``sample.shape = "cylinder"``): a radius servo holds σ_3.

Checks that the cylinder consolidates the sample isotropically, holds σ_3 through the shear and
through breakage, that its volumetric strain is the one its void ratio gives, and that a resumed
run is the uninterrupted one (the cylinder's radius and servo state are in the checkpoint).
"""

import math

import numpy as np
import pandas as pd
import pytest

from rockfill.config import with_overrides
from rockfill.experiments.packing import place_in_cylinder
from rockfill.experiments.triaxial import TriaxialTest
from rockfill.experiments.triaxial_config import TriaxialConfig

#: as test_triaxial.SMALL, in a cylinder (150 balls of 10 mm: about 4.5 balls across)
SMALL = {"sample.shape": "cylinder", "sample.n_balls": 150, "loading.deposit_gravity": 200.0,
         "loading.inertial_number": 1e-3, "loading.strain_increment": 0.01, "loading.final_strain": 0.03,
         "breakage.enabled": True, "breakage.q_s": 10e6, "loading.confining_stress": 1e6,
         "breakage.quiet_time": 2e-4, "breakage.expansion_time": 2.19e-5}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    deposit = tmp_path_factory.mktemp("cyl_deposit")
    ck = tmp_path_factory.mktemp("cyl_ck")
    cfg = with_overrides(TriaxialConfig(), SMALL)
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


def test_a_resumed_cylinder_run_is_the_uninterrupted_one(run, tmp_path):
    cfg, full, deposit, _, _ = run
    ck = tmp_path / "ck"
    first = TriaxialTest(cfg).run(deposit_cache=deposit, checkpoint=ck, max_readings=1)
    assert len(first.curve) == 2
    rest = TriaxialTest(cfg).run(checkpoint=ck, resume=True)
    cols = [k for k in full.curve.columns if not k.startswith("wall")]
    # bit for bit, the radius and the servo's state carried by the checkpoint
    pd.testing.assert_frame_equal(rest.curve[cols], full.curve[cols], check_exact=True)
    assert np.array_equal(rest.diameters, full.diameters)
