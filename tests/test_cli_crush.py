"""``rockfill crush``: a tiny test writes its files, bad configs are one line + exit 2, resume, study, calibrate."""

import json

import pandas as pd
import pytest

from rockfill.cli.__main__ import main
from rockfill.config import load_config
from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest

TINY = """
[agglomerate]
diameter = 3.0e-3
carve_diameter = 3.0e-3
ball_diameter = 0.6e-3

[run]
loading_rate = 0.16
record_every = 20
checkpoint_every = 2000
"""


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def test_run_writes_its_files(tmp_path, tiny):
    out = tmp_path / "out"
    assert main(["crush", "run", str(tiny), "--out", str(out), "--vtk-every", "1000", "--quiet"]) == 0
    for f in ("crush_record.csv", "crush_history.csv", "crush_breaks.csv", "crush_fragments.csv", "crush.json",
              "crush_force_displacement.png", "crush_force_displacement.svg", "crush_broken_bonds.svg",
              "crush.html", "vtk/crush.pvd"):
        assert (out / f).stat().st_size > 0, f
    summary = json.loads((out / "crush.json").read_text())["summary"]
    assert summary["n_balls"] == 45 and summary["strength"] == pytest.approx(summary["peak_force"] / 3e-3**2)
    # the record is in the layout the lab analysis reads: same σ_f both ways
    from rockfill.lab.crushing import crushing_strength, read_crushing_records

    lab = crushing_strength(read_crushing_records(out / "crush_record.csv"))
    assert lab["strength"].iloc[0] == pytest.approx(summary["strength"], rel=1e-4)


@pytest.mark.parametrize("text, field", [
    ("[agglomerate]\nball_diameter = -1.0\n", "agglomerate.ball_diameter"),
    ("[run]\nloading_rat = 0.1\n", "run.loading_rat"),
    ("[material]\ntensile_strength = 'strong'\n", "material.tensile_strength"),
    ("[agglomerate\n", None),
])
def test_bad_config_is_one_line_and_exit_2(tmp_path, capsys, text, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    assert main(["crush", "run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.toml" in err
    if field:
        assert f"field '{field}'" in err
    assert not (tmp_path / "o").exists()


def test_resume_finishes_an_interrupted_run(tmp_path, tiny):
    cfg = load_config(CrushingConfig, tiny)
    fresh = SingleParticleCrushingTest(cfg).run()
    out = tmp_path / "out"
    assert SingleParticleCrushingTest(cfg).run(checkpoint=out / "checkpoint.npz", stop_at_step=2000) is None
    assert main(["crush", "run", str(tiny), "--out", str(out), "--resume", "--quiet"]) == 0
    summary = json.loads((out / "crush.json").read_text())["summary"]
    assert summary["steps"] == fresh.steps and summary["peak_force"] == pytest.approx(fresh.peak_force, rel=1e-12)
    assert main(["crush", "run", str(tiny), "--out", str(tmp_path / "empty"), "--resume"]) == 2


def test_resume_with_a_larger_max_strain_continues_the_run(tmp_path, tiny, capsys):
    cfg = load_config(CrushingConfig, tiny)
    longer = SingleParticleCrushingTest(cfg.model_copy(update={"run": cfg.run.model_copy(
        update={"max_strain": 0.05})})).run()
    out = tmp_path / "out"
    assert main(["crush", "run", str(tiny), "--out", str(out), "--quiet"]) == 0
    first = json.loads((out / "crush.json").read_text())["summary"]
    assert first["steps"] < longer.steps
    assert main(["crush", "run", str(tiny), "--out", str(out), "--resume", "--quiet",
                 "--set", "run.max_strain=0.05"]) == 0
    summary = json.loads((out / "crush.json").read_text())["summary"]
    assert summary["steps"] == longer.steps and summary["peak_force"] == pytest.approx(longer.peak_force, rel=1e-12)
    # anything else changed is refused, one line, exit 2
    capsys.readouterr()
    assert main(["crush", "run", str(tiny), "--out", str(out), "--resume", "--set", "run.loading_rate=0.2"]) == 2
    assert "different config" in capsys.readouterr().err


def test_study_and_calibrate_commands(tmp_path, tiny, capsys):
    out = tmp_path / "study"
    assert main(["crush", "study", "orientation", "--config", str(tiny), "--scheduler", "serial",
                 "--out", str(out), "--quiet"]) == 0
    assert (out / "orientation.html").exists() and (out / "orientation_curves.png").exists()
    assert len(list((out / "rows").glob("*.json"))) == 4
    assert main(["crush", "study", "nonsense", "--out", str(out)]) == 2
    assert "unknown study" in capsys.readouterr().err
    part = tmp_path / "part"
    assert main(["crush", "study", "orientation", "--config", str(tiny), "--scheduler", "serial",
                 "--out", str(part), "--quiet", "--where", "orientation>=60"]) == 0
    assert sorted(pd.read_csv(part / "orientation_runs.csv")["orientation"]) == [60.0, 90.0]
    assert main(["crush", "study", "orientation", "--config", str(tiny), "--out", str(part),
                 "--where", "angle=30"]) == 2
    err = capsys.readouterr().err
    assert "where" in err and "angle=30" in err and "orientation" in err and len(err.strip().splitlines()) == 1
    cal = tmp_path / "cal"
    assert main(["crush", "calibrate", str(tiny), "--target-strength", "8", "--out", str(cal), "--quiet"]) == 0
    got = json.loads((cal / "calibration.json").read_text())["summary"]
    assert got["matched"] and got["strength"] == pytest.approx(8e6, rel=0.03)
    new = load_config(CrushingConfig, cal / "calibrated.toml")
    assert new.material.tensile_strength == pytest.approx(got["tensile_strength"])
    assert new.material.cohesion / new.material.tensile_strength == pytest.approx(10.0)
    assert main(["crush", "calibrate", str(tiny), "--out", str(cal)]) == 2
