"""``rockfill triaxial``: a small run writes its files, a study of two sizes and two seeds (rigid particles)
goes through the lab's triaxial analysis and reads its tests back, and bad input gets one line."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rockfill.cli.__main__ import main

CRUSHING = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "examples" / "crushing_synthetic.csv"

#: 150 balls, a fast fall and platen, 1 % increments to 2 %, rigid particles
SMALL = ["--set", "sample.n_balls=150", "--set", "loading.deposit_gravity=200", "--set",
         "loading.inertial_number=1e-3", "--set", "loading.strain_increment=0.01", "--set",
         "loading.final_strain=0.02", "--set", "breakage.enabled=false"]


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


def test_run_writes_its_files(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["triaxial", "run", "--out", str(out), "--quiet", "--vtk-every", "1", *SMALL]) == 0
    said = capsys.readouterr().out
    assert "σ_3 = 300 kPa" in said and "φ_f" in said and "E_1" in said
    for f in ("curve.csv", "gradation.csv", "diameters.csv", "events.csv", "summary.json", "triaxial.png",
              "checkpoint/state.json"):
        assert (out / f).exists(), f
    s = json.loads((out / "summary.json").read_text())["summary"]
    c = pd.read_csv(out / "curve.csv")
    assert len(c) == 3 and s["failure_deviator"] == pytest.approx(c["q"].max(), rel=1e-5)
    page = (out / "triaxial.html").read_text()
    assert "triaxial.svg" in page and f"q_f = {s['failure_deviator'] / 1e3:.4g} kPa" in page
    assert len(list((out / "vtk").glob("*.vtu"))) >= 2
    # the record in the lab's layout: `rockfill lab triaxial` gives the run's own failure
    assert main(["lab", "triaxial", str(out / "triaxial_record.csv"), "--out", str(tmp_path / "lab")]) == 0
    lab = pd.read_csv(tmp_path / "lab" / "triaxial_indexes.csv")
    assert lab["failure_deviator [kPa]"].iloc[0] * 1e3 == pytest.approx(s["failure_deviator"], rel=1e-5)
    assert lab["friction_angle [deg]"].iloc[0] == pytest.approx(s["friction_angle_deg"], rel=1e-5)


def test_study_of_two_sizes_and_two_seeds_through_the_lab_analysis(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["triaxial", "study", "--sizes", "5,10", "--confining", "300", "--no-crushable", "--seeds", "2",
            "--scheduler", "serial", "--out", str(out), "--quiet", *SMALL]
    assert main(args) == 0
    ix = pd.read_csv(out / "triaxial_indexes.csv")
    assert sorted(zip(ix["nominal_diameter [mm]"], ix["seed"])) == [(5, 1), (5, 2), (10, 1), (10, 2)]
    # each seed its own deposit
    assert ix.groupby("nominal_diameter [mm]")["friction_angle [deg]"].nunique().eq(2).all()
    tr = pd.read_csv(out / "triaxial_size_trends.csv")
    phi = tr[tr["index"] == "friction_angle"].iloc[0]
    # the lab's size line through the four tests' φ_f
    d, f = ix["nominal_diameter [mm]"].to_numpy(), ix["friction_angle [deg]"].to_numpy()
    assert phi["slope [deg/mm]"] == pytest.approx(np.polyfit(d, f, 1)[0], rel=1e-4)
    means = pd.read_csv(out / "triaxial_seed_means.csv").set_index("nominal_diameter [mm]")
    for size, g in ix.groupby("nominal_diameter [mm]"):
        assert means.loc[size, "seeds"] == 2
        angles = g["friction_angle [deg]"]
        assert means.loc[size, "friction_angle [deg] mean"] == pytest.approx(angles.mean(), rel=1e-5)
        # the std of the table's 6-digit angles
        assert means.loc[size, "friction_angle [deg] std"] == pytest.approx(angles.std(), abs=1e-3)
    for name in ("fig_size_effect.png", "fig_curves_s3_300kPa.png", "triaxial_study.html"):
        assert (out / name).exists(), name
    # rigid only: nothing to pair
    assert not (out / "triaxial_breakage_effect.csv").exists()
    # run again: the tests read back from their folders, the same table
    assert main(args) == 0
    pd.testing.assert_frame_equal(pd.read_csv(out / "triaxial_indexes.csv"), ix)
    assert np.all(pd.read_csv(out / "triaxial_runs.csv")["how"] == "reused")


def test_a_size_without_a_table_v2_row_runs_on_a_law_from_crushing_tests(tmp_path, capsys):
    from rockfill.breakage.lab_strength import strength_from_crushing_tests

    out = tmp_path / "out"
    small = SMALL[:-2]  # with breakage
    assert main(["triaxial", "run", "--out", str(out), "--quiet", *small, "--set", "sample.nominal_diameter=8e-3",
                 "--set", "sample.d_min=7.2e-3", "--set", "sample.d_max=8.8e-3", "--strength-from", str(CRUSHING)]) == 0
    assert "rockfill: note:" not in capsys.readouterr().err  # 8 mm lies among the example's classes
    law = strength_from_crushing_tests(CRUSHING, 8e-3)
    breakage = json.loads((out / "summary.json").read_text())["config"]["breakage"]
    assert breakage["enabled"] and breakage["q_s"] == law.law.q0_ref and breakage["strength_diameter"] == 8e-3
    assert "Strength law from crushing tests" in (out / "triaxial.html").read_text()
    assert (out / "fig_lab_strength.png").exists()


@pytest.mark.parametrize("args, said", [
    (["triaxial", "run", "--set", "loading.confining_stres=3e5"], "loading.confining_stres"),
    (["triaxial", "run", "--set", "sample.nominal_diameter=7e-3"], "Table V.2"),
    (["triaxial", "study", "--confining", "300,abc"], "--confining"),
    (["triaxial", "study", "--sizes", "-5"], "--sizes"),
    (["triaxial", "study", "--no-crushable", "--no-rigid"], "nothing to run"),
    (["triaxial", "study", "--seeds", "0"], "--seeds"),
    (["triaxial", "run", "--vtk-every", "0"], "--vtk-every"),
    (["triaxial", "run", "--strength-from", "nosuch.csv"], "nosuch.csv"),
    (["triaxial", "study", "--strength-from", "nosuch.csv"], "nosuch.csv"),
    (["triaxial", "run", "--strength-from", str(CRUSHING), "--size-hardening", "x"], "--size-hardening"),
    (["triaxial", "run", "--strength-from", str(CRUSHING), "--set", "breakage.weibull_modulus=3"],
     "breakage.weibull_modulus"),
])
def test_bad_input_gets_one_line(args, said, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and said in err
