"""``rockfill density``: a small run writes its files and resumes, a study of two gradations through the lab
analysis, and bad input gets one line."""

import json

import pandas as pd
import pytest

from rockfill.cli.__main__ import main

SMALL = ["--set", "sample.fill_solid_fraction=0.3", "--set", "vibration.duration=0.1", "--set",
         "vibration.record_every=2", "--set", "run.settle_max_time=0.6"]


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


def test_run_writes_its_files(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["density", "run", "--out", str(out), "--vtk-every", "2", "--quiet", *SMALL]) == 0
    said = capsys.readouterr().out
    assert "H10 (d_M = 10 mm)" in said and "vibrated" in said and "Z_m" in said
    for f in ("summary.json", "history.csv", "diameters.csv", "compaction.png", "compaction.svg",
              "checkpoint/state.json"):
        assert (out / f).exists(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["rho_d_vibrated"] > s["rho_d_static"] and s["config"]["vibration"]["duration"] == 0.1
    assert len(list((out / "vtk").glob("*.vtu"))) >= 3


def test_study_of_two_gradations_goes_through_the_lab_analysis_and_resumes(tmp_path, capsys):
    grads = tmp_path / "g.csv"
    # two small samples: d_M 8 and 10 mm
    grads.write_text("sieve_size [mm],A [%],B [%]\n2,10,8\n5,30,25\n8,100,60\n10,100,100\n")
    out = tmp_path / "study"
    args = ["density", "study", "--gradations", f"{grads}:A,{grads}:B", "--scheduler", "serial", "--out", str(out),
            "--quiet", *SMALL]
    assert main(args) == 0
    said = capsys.readouterr().out
    assert "dry density per gradation" in said
    for f in ("density_runs.csv", "density_table.csv", "density_table_lab_format.csv", "fig_III6_density.svg",
              "density_study.html", "lab_analysis/density_summary.csv"):
        assert (out / f).exists(), f
    t = pd.read_csv(out / "density_table.csv")
    assert list(t["d_max [mm]"]) == [8.0, 10.0]
    assert (t["rho_dmax [g/cm3]"] > t["rho_dmin [g/cm3]"]).all()
    lab = pd.read_csv(out / "lab_analysis/density_summary.csv")
    # the lab's void ratio of the simulated ρ_dM (G_s = 2.68)
    assert lab["e_min"].to_numpy() == pytest.approx(2.68 / t["rho_dmax [g/cm3]"].to_numpy() - 1.0)
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "rows").glob("*.json")}
    assert len(stamps) == 2
    assert main(args) == 0
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (out / "rows").glob("*.json")}
    # a study of fewer gradations reads its rows back too (a row's key holds its own curve only)
    one = ["density", "study", "--gradations", f"{grads}:A", "--scheduler", "serial", "--out", str(out), "--quiet",
           *SMALL]
    assert main(one) == 0
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (out / "rows").glob("*.json")}
    assert list(pd.read_csv(out / "density_table.csv")["test_id"]) == ["A"]


def test_bad_input_gets_one_line(tmp_path, capsys):
    assert main(["density", "run", "--out", str(tmp_path), "--set", "vibration.amplitude=-1"]) == 2
    err = capsys.readouterr().err
    assert "vibration.amplitude" in err and len(err.strip().splitlines()) == 1
    assert main(["density", "study", "--gradations", "H7", "--out", str(tmp_path), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err
    assert "sample.gradation" in err and "H7" in err
