"""Calibration by the scaling of Eq. IV.16: t, c, E × k → σ_f × k, matched from one reference run."""

import numpy as np
import pytest

from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.calibration import calibrate_strength, scale_bond_parameters, target_strength_from_records
from rockfill.experiments.single_crushing import CrushingConfig
from rockfill.records import CrushingRecord


def small():
    """~100 balls (d = 4 mm, d_e = 0.6 mm) at 0.16 m/s."""
    return with_overrides(CrushingConfig(), {
        "agglomerate.diameter": 4.0e-3, "agglomerate.carve_diameter": 4.0e-3, "agglomerate.ball_diameter": 0.6e-3,
        "run.loading_rate": 0.16, "run.record_every": 20})


def test_scaling_touches_t_c_e_only():
    cfg = small()
    s = scale_bond_parameters(cfg, 0.5)
    assert (s.material.tensile_strength, s.material.cohesion, s.material.young) == (10.3e6, 103e6, 3.0e9)
    assert s.platen.young == 30e9  # platens stay ten times stiffer than the balls
    assert s.run == cfg.run and s.agglomerate == cfg.agglomerate and s.material.poisson == 0.3
    assert scale_bond_parameters(cfg, 4.0, scale_rate=True).run.loading_rate == pytest.approx(0.32)
    with pytest.raises(InputError, match="factor"):
        scale_bond_parameters(cfg, -1.0)


def test_target_from_a_lab_record():
    u = np.linspace(0, 0.3e-3, 31)
    f = np.where(u <= 0.15e-3, u / 0.15e-3 * 640.0, 50.0)
    rec = CrushingRecord("No.1", 7.5e-3, u, f, size_class="5-10 mm")
    assert target_strength_from_records(rec) == pytest.approx(640.0 / 7.5e-3**2)  # 11.38 MPa
    with pytest.raises(InputError, match="statistic"):
        target_strength_from_records(rec, "mode")


def test_calibration_matches_the_target_on_a_small_agglomerate():
    target = 6.0e6
    res = calibrate_strength(small(), target, tolerance=0.03)
    assert abs(res.reference_strength / target - 1) > 0.3  # the reference is far off: the test can fail
    assert res.matched and abs(res.strength / target - 1) <= 0.03
    assert res.factor == pytest.approx(res.tensile_strength / 20.6e6)
    assert res.cohesion / res.tensile_strength == pytest.approx(10.0)  # c/t kept (Eq. IV.16)
    assert res.young / res.tensile_strength == pytest.approx(6e9 / 20.6e6)  # E/t kept
    assert len(res.runs) in (2, 3) and res.runs["run"].iloc[0] == "reference"


def test_calibration_with_scaled_rate_is_exact():
    res = calibrate_strength(small(), 30.0e6, max_checks=1, scale_rate=True, tolerance=0.005)
    # similar in exact arithmetic; only float rounding differs (amplified by the breakage cascade)
    assert res.matched and abs(res.relative_error) < 0.005
    assert res.config.run.loading_rate == pytest.approx(0.16 * np.sqrt(res.factor))


def test_scaled_rate_power_of_two_is_bit_for_bit():
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    ref = SingleParticleCrushingTest(small()).run()
    res = calibrate_strength(small(), 4.0 * ref.strength, max_checks=1, scale_rate=True)
    assert res.factor == 4.0 and res.strength == 4.0 * ref.strength


def test_bad_target():
    with pytest.raises(InputError, match="target_strength"):
        calibrate_strength(small(), -5.0)


def test_scaling_t_and_c_only_keeps_the_moduli():
    from rockfill.experiments.calibration import scale_bond_parameters
    from rockfill.experiments.single_crushing import CrushingConfig

    c = CrushingConfig()
    s = scale_bond_parameters(c, 0.5, scale_young=False, scale_rate=True)
    assert (s.material.tensile_strength, s.material.cohesion) == (0.5 * 20.6e6, 0.5 * 206e6)
    assert (s.material.young, s.platen.young, s.run.loading_rate) == (6e9, 60e9, 0.02)
    full = scale_bond_parameters(c, 0.5)
    assert (full.material.young, full.platen.young) == (3e9, 30e9)


def test_shipped_lattice_config_is_the_eq_iv16_scaling_of_table_iv3():
    from pathlib import Path

    import rockfill
    from rockfill.experiments.single_crushing import CrushingConfig

    cfg = Path(rockfill.__file__).parent / "data" / "configs" / "single_crushing_lattice.toml"
    lat = CrushingConfig.from_toml(cfg)
    ref = CrushingConfig()
    assert lat.agglomerate.builder == "lattice" and ref.agglomerate.builder == "yade"
    k = lat.material.tensile_strength / ref.material.tensile_strength
    assert 0.3 < k < 1.0
    # every group of Eq. IV.16 kept: E/t, c/t, platen/ball stiffness
    assert lat.material.young / lat.material.tensile_strength == pytest.approx(6e9 / 20.6e6, rel=1e-12)
    assert lat.material.cohesion / lat.material.tensile_strength == pytest.approx(10.0, rel=1e-12)
    assert lat.platen.young / lat.material.young == pytest.approx(10.0, rel=1e-12)
    assert lat.run == ref.run and lat.seating == ref.seating
