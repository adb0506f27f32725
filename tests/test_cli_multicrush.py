"""``rockfill multicrush``: one quick test writes its files, a study writes Figs. V.4–V.5 and resumes, bad input."""

import json

import pandas as pd
import pytest

from rockfill.cli.__main__ import main

QUICK = ["--set", "pack.n_balls=24", "--set", "pack.container_diameter=25e-3", "--set", "pack.container_height=50e-3",
         "--set", "agglomerate.ball_diameter=1.1e-3", "--set", "run.loading_rate=0.2"]


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


def test_run_writes_its_files(tmp_path, capsys):
    out = tmp_path / "out"
    cfg = tmp_path / "multi.toml"
    cfg.write_text("[agglomerate]\nreplaced = 12\n")
    assert main(["multicrush", "run", str(cfg), "--out", str(out), "--vtk-every", "40000", "--quiet", *QUICK]) == 0
    said = capsys.readouterr().out
    assert "ball 12 of pack 0" in said and "failed" in said and "CN =" in said
    for f in ("multi_history.csv", "multi_neighbours.csv", "multi_breaks.csv", "multi_summary.json",
              "multi_history.png", "multi_history.svg"):
        assert (out / f).exists(), f
    s = json.loads((out / "multi_summary.json").read_text())
    assert s["summary"]["failed"] and s["summary"]["replaced"] == 12 and s["config"]["pack"]["n_balls"] == 24
    page = (out / "multi.html").read_text()
    assert "multi_history.svg" in page and f"{s['summary']['q_peak']:.4g}" in page
    assert len(list((out / "vtk").glob("*.vtu"))) >= 3


def test_study_writes_the_figures_and_resumes(tmp_path, capsys):
    out = tmp_path / "study"
    args = ["multicrush", "study", "--quick", "--packs", "1", "--per-pack", "2", "--scheduler", "serial",
            "--out", str(out), "--quiet"]
    assert main(args) == 0
    said = capsys.readouterr().out
    assert "2 tests" in said and "single-particle σ_f" in said
    for f in ("multi_runs.csv", "multi_cn.csv", "multi_by_cn.csv", "multi_study.json", "multi_study.html",
              "multi_fig_V4a_cn.svg", "multi_fig_V4b_indexes.svg", "multi_fig_V5_pq.svg"):
        assert (out / f).exists(), f
    runs = pd.read_csv(out / "multi_runs.csv")
    assert len(runs) == 2 and set(runs["pack_seed"]) == {0}
    meta = json.loads((out / "multi_study.json").read_text())
    assert meta["reference"]["p_s"] == pytest.approx(2 / 3.141592653589793 * meta["reference"]["strength"])
    # a rerun reads the finished tests back: same table, nothing run again (the rows are untouched)
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "rows").glob("*.json")}
    assert len(stamps) == 3
    assert main(args) == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "rows").glob("*.json")} == stamps
    assert pd.read_csv(out / "multi_runs.csv").equals(runs)
    # (another config in the same folder gets rows of its own: its keys differ,
    # tests/experiments/test_multi_crushing.py::test_study_rows_draw_distinct_balls_per_pack)


@pytest.mark.parametrize("args, field", [
    (["multicrush", "run", "nosuch.toml"], "config file not found"),
    (["multicrush", "run", "{cfg}", "--set", "run.speed=1"], "run.speed"),
    (["multicrush", "study", "--workers", "0"], "--workers"),
    (["multicrush", "study", "--p-s-from", "middle", "--scheduler", "serial", "--packs", "1", "--per-pack", "1"],
     "p_s_from"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, field):
    cfg = tmp_path / "m.toml"
    cfg.write_text("")
    args = [a.replace("{cfg}", str(cfg)) for a in args]
    if args[1] == "study":
        args += ["--out", str(tmp_path / "s")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]
