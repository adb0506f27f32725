"""Calibration of the oedometer's particle strength to a yield stress (:mod:`rockfill.experiments.oedometer_calibration`)."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rockfill.cli.__main__ import main
from rockfill.errors import InputError
from rockfill.experiments.oedometer_calibration import (next_factor, scale_strength_and_stiffness,
                                                        target_yield_from_records)
from rockfill.experiments.oedometer_config import OedometerConfig
from rockfill.records import CompressionRecord

CONFIG = Path(__file__).resolve().parents[2] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"


def test_scaling_multiplies_the_strength_at_every_size_and_the_moduli():
    base = OedometerConfig()
    k = 1.7
    cfg = scale_strength_and_stiffness(base, k)
    d = np.geomspace(0.05e-3, 3e-3, 9)
    assert np.allclose(cfg.strength_law().characteristic(d), k * base.strength_law().characteristic(d), rtol=1e-14)
    assert cfg.material.young == k * base.material.young and cfg.material.wall_young == k * base.material.wall_young
    assert cfg.strength_law().m == base.strength_law().m
    assert cfg.model_dump(exclude={"breakage": {"q_s"}, "material": {"young", "wall_young"}}) == \
        base.model_dump(exclude={"breakage": {"q_s"}, "material": {"young", "wall_young"}})
    # a law anchored elsewhere keeps its anchor; keep_young leaves the moduli
    lab = OedometerConfig(breakage={"q_s": 30e6, "strength_diameter": 7.8e-3, "size_exponent": -0.2})
    s = scale_strength_and_stiffness(lab, 0.5, scale_young=False)
    assert s.breakage.strength_diameter == 7.8e-3 and s.breakage.q_s == 15e6 and s.material == lab.material
    with pytest.raises(InputError, match="factor"):
        scale_strength_and_stiffness(base, -1.0)


def test_the_next_factor_follows_a_power_law_of_the_yield():
    assert next_factor([1.0], [2e6], 3e6) == pytest.approx(1.5)  # σ_y ∝ k to begin with
    # σ_y = 2 MPa · k^1.5: the secant of any two runs lands on the target at once
    for ks in ([1.0, 1.5], [1.5, 1.2], [0.8, 2.0]):
        k = next_factor(ks, [2e6 * x**1.5 for x in ks], 3e6)
        assert 2e6 * k**1.5 == pytest.approx(3e6, rel=1e-12)
    # a flat or reversed secant is held to p in [0.25, 4]
    assert next_factor([1.0, 1.5], [2e6, 2e6 * 1.5**10], 3e6) == pytest.approx(1.5 * (3e6 / (2e6 * 1.5**10)) ** 0.25)


def _knee(test_id, knee=2e6):
    """An NCL flat (slope 0.02 per decade) up to the knee, then steep (0.3 per decade)."""
    s = np.geomspace(30e3, 16e6, 40)
    x = np.log10(s / knee)
    e = 0.8 - 0.02 * x - 0.28 * np.where(x > 0, x, 0.0)
    return CompressionRecord(test_id, s, e)


def test_the_target_is_the_yield_of_the_measured_ncl_and_one_test_is_named():
    y, rec = target_yield_from_records([_knee("a"), _knee("b", 4e6)], "b")
    assert rec.test_id == "b" and y == pytest.approx(4e6, rel=0.1)
    for args, said in ((([_knee("a"), _knee("b")],), "--test-id"), (([_knee("a")], "c"), "--test-id")):
        with pytest.raises(InputError) as e:
            target_yield_from_records(*args)
        assert said in str(e.value) and "\n" not in str(e.value)
    flat = CompressionRecord("flat", np.geomspace(30e3, 16e6, 20), np.linspace(0.8, 0.75, 20))
    with pytest.raises(InputError, match="no yield point"):
        target_yield_from_records([flat])


def test_calibrate_matches_the_yield_and_a_rerun_reads_the_runs_back(tmp_path, capsys):
    out = tmp_path / "cal"
    args = ["oedometer", "calibrate", str(CONFIG), "--quick", "--set", "loading.increment=0.25e6", "--set",
            "loading.final_stress=6e6", "--target-yield", "3.0", "--tolerance", "0.08", "--max-checks", "3",
            "--out", str(out)]
    assert main(args) == 0
    runs = pd.read_csv(out / "calibration.csv")
    ref = runs.iloc[0]
    assert ref["run"] == "reference" and ref["factor"] == 1.0
    # the first check run scales q_s and the moduli by σ_target/σ_ref, the next by the secant of the last two
    assert runs["factor"].iloc[1] == pytest.approx(3e6 / ref["yield_stress"], rel=1e-5)
    if len(runs) > 2:
        assert runs["factor"].iloc[2] == pytest.approx(
            next_factor(list(runs["factor"].iloc[:2]), list(runs["yield_stress"].iloc[:2]), 3e6), rel=1e-4)
    for _, r in runs.iterrows():
        assert r["q_s"] == pytest.approx(r["factor"] * ref["q_s"], rel=1e-5)
        assert r["young"] == pytest.approx(r["factor"] * ref["young"], rel=1e-5)
        assert r["relative_error"] == pytest.approx(r["yield_stress"] / 3e6 - 1, rel=1e-4, abs=1e-6)
    summary = json.loads((out / "calibration.json").read_text())
    assert summary["matched"] and abs(summary["relative_error"]) <= 0.08
    last = json.loads((out / runs["run"].iloc[-1] / "summary.json").read_text())["config"]
    assert last["breakage"]["q_s"] == summary["overrides"]["breakage.q_s"]
    assert (out / "calibration.html").exists() and (out / "reference" / "oedometer.html").exists()
    # run again: every run read back, the same table
    assert main(args) == 0
    again = pd.read_csv(out / "calibration.csv")
    assert (again["how"] == "reused").all()
    pd.testing.assert_frame_equal(again.drop(columns="how"), runs.drop(columns="how"))


@pytest.mark.parametrize("extra, said", [([], "--lab / --target-yield"),
                                         (["--target-yield", "3", "--lab", "x.csv"], "--lab / --target-yield"),
                                         (["--target-yield", "3", "--test-id", "a"], "--test-id"),
                                         (["--target-yield", "-3"], "target_yield")])
def test_bad_targets_are_one_line_before_anything_runs(extra, said, tmp_path, capsys):
    out = tmp_path / "cal"
    assert main(["oedometer", "calibrate", str(CONFIG), "--quick", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and said in err
    assert not out.exists()
