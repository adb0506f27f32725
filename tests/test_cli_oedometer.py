"""``rockfill oedometer run``: a quick run writes its tables and VTK frames; config overrides and bad
options from the command line."""

import json
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import pytest

from rockfill.cli.__main__ import main

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"


@pytest.mark.parametrize("item, field", [("loading.bogus=1", "loading.bogus"),
                                         ("loading.final_stress=-1", "loading.final_stress")])
def test_bad_override_is_one_line_and_exit_2(item, field, tmp_path, capsys):
    assert main(["oedometer", "run", str(CONFIG), "--out", str(tmp_path), "--set", item]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


def test_a_quick_run_writes_its_tables_and_vtk_frames(tmp_path):
    out = tmp_path / "oed"
    assert main(["oedometer", "run", str(CONFIG), "--quick", "--set", "loading.final_stress=1.5e6",
                 "--vtk-every", "1", "--out", str(out)]) == 0
    curve = pd.read_csv(out / "curve.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert curve["sigma_v"].max() >= 1.5e6 * 0.99 and summary
    frames = sorted((out / "vtk").glob("oedometer_particles_*.vtu"))
    assert len(frames) >= 3  # the pre-compressed sample and each level
    last = meshio.read(frames[-1])
    n = len(pd.read_csv(out / "diameters.csv"))
    assert len(last.points) == n and {"generation", "strength", "radius"} <= set(last.point_data)
    assert np.all(last.point_data["generation"] >= 0)


def test_a_vtk_frame_every_zero_levels_is_one_line(tmp_path, capsys):
    assert main(["oedometer", "run", str(CONFIG), "--out", str(tmp_path), "--vtk-every", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--vtk-every" in err
    assert not any(tmp_path.iterdir())


def test_studies_are_listed_and_bad_study_options_are_one_line(capsys, tmp_path):
    assert main(["oedometer", "studies"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines()] == ["sizes", "params", "criteria"]
    for argv, field in ((["nosuch"], "which"), (["sizes", "--workers", "0"], "--workers"),
                        (["sizes", "--set", "loading.bogus=1"], "loading.bogus")):
        assert main(["oedometer", "study", *argv, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and field in err
    assert not any(tmp_path.iterdir())  # nothing ran
