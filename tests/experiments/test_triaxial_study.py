"""The triaxial study's realisations: one row per seed, the seed statistics and the pairs on one deposit."""

import numpy as np
import pandas as pd
import pytest

from rockfill.errors import InputError
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.experiments.triaxial_study import CASE, paired_breakage_effect, seed_statistics, triaxial_rows


def _table():
    """Two sizes × one σ_3 × crushable/rigid × three seeds, with known numbers; 10 mm at 600 kPa crushable only."""
    rng = np.random.default_rng(7)
    rows = []
    for seed in (1, 2, 3):
        for d in (5.0, 10.0):
            phi_r = 24.0 + rng.normal()
            for flag in (True, False):
                rows.append({"test_id": f"{d}-{flag}-{seed}", "nominal_diameter [mm]": d,
                             "confining_stress [kPa]": 300.0, "breakage": flag, "seed": seed,
                             "friction_angle [deg]": phi_r - (0.2 * d if flag else 0.0),
                             "failure_stress_ratio [-]": (0.9 if flag else 1.0) * (1 + 0.01 * seed),
                             "volumetric_strain_end [%]": (1.0 if flag else -2.0) + 0.1 * seed,
                             "relative_breakage_hardin": 0.001 * d * seed if flag else 0.0})
        rows.append({"test_id": f"lone-{seed}", "nominal_diameter [mm]": 10.0, "confining_stress [kPa]": 600.0,
                     "breakage": True, "seed": seed, "friction_angle [deg]": 20.0 + seed,
                     "failure_stress_ratio [-]": 0.7, "volumetric_strain_end [%]": 0.0,
                     "relative_breakage_hardin": 0.01})
    return pd.DataFrame(rows)


def test_seed_statistics_are_the_mean_and_sample_std_of_each_case():
    t = _table()
    m = seed_statistics(t, [*CASE, "breakage"], ["friction_angle [deg]", "relative_breakage_hardin"])
    assert len(m) == 5 and set(m["seeds"]) == {3}
    for _, row in m.iterrows():
        sel = t[(t["nominal_diameter [mm]"] == row["nominal_diameter [mm]"])
                & (t["confining_stress [kPa]"] == row["confining_stress [kPa]"]) & (t["breakage"] == row["breakage"])]
        v = sel["friction_angle [deg]"].to_numpy()
        assert row["friction_angle [deg] mean"] == pytest.approx(v.mean(), rel=1e-12)
        assert row["friction_angle [deg] std"] == pytest.approx(v.std(ddof=1), rel=1e-12)
    # one realisation: a mean, and no std to be had
    one = seed_statistics(t[t["seed"] == 2], [*CASE, "breakage"], ["friction_angle [deg]"])
    assert set(one["seeds"]) == {1} and one["friction_angle [deg] std"].isna().all()
    with pytest.raises(InputError, match="friction"):
        seed_statistics(t.drop(columns="friction_angle [deg]"), CASE, ["friction_angle [deg]"])


def test_pairs_are_the_two_tests_of_one_deposit():
    t = _table()
    p = paired_breakage_effect(t)
    # 2 sizes × 3 seeds; the crushable-only case pairs with nothing
    assert len(p) == 6 and not (p["confining_stress [kPa]"] == 600.0).any()
    # the rigid φ_f of each seed is drawn at random, the loss is not: it cancels in the pair
    np.testing.assert_allclose(p["friction_angle_loss [deg]"], 0.2 * p["nominal_diameter [mm]"], rtol=1e-12)
    np.testing.assert_allclose(p["stress_ratio_ratio [-]"], 0.9, rtol=1e-12)
    np.testing.assert_allclose(p["volumetric_strain_gain [%]"], 3.0, rtol=1e-12)
    np.testing.assert_allclose(p["relative_breakage_hardin"], 0.001 * p["nominal_diameter [mm]"] * p["seed"])
    e = seed_statistics(p, CASE, ["friction_angle_loss [deg]"])
    assert list(e["friction_angle_loss [deg] mean"]) == pytest.approx([1.0, 2.0])
    assert list(e["friction_angle_loss [deg] std"]) == pytest.approx([0.0, 0.0], abs=1e-12)


def test_rows_carry_each_seed_into_name_and_config():
    cfg = TriaxialConfig()
    rows = triaxial_rows(cfg, [5e-3], [300e3], (True, False), seeds=[3, 4])
    assert [r["key"] for r in rows] == ["dn5mm_s3_300kPa_crushable_seed3", "dn5mm_s3_300kPa_rigid_seed3",
                                        "dn5mm_s3_300kPa_crushable_seed4", "dn5mm_s3_300kPa_rigid_seed4"]
    assert [r["config"]["sample"]["seed"] for r in rows] == [3, 3, 4, 4]
    assert [r["config"]["name"] for r in rows] == [r["key"] for r in rows]
    # no seeds given: the config's own
    assert [r["config"]["sample"]["seed"] for r in triaxial_rows(cfg, [5e-3], [300e3], (True,))] == [cfg.sample.seed]
    for bad in ([], [1, 1], [-1], [1.5]):
        with pytest.raises(InputError, match="seeds"):
            triaxial_rows(cfg, [5e-3], [300e3], seeds=bad)
