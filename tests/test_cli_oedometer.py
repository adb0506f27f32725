"""``rockfill oedometer run``: a quick run writes its tables and VTK frames; config overrides and bad
options from the command line."""

import json
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import pytest

from rockfill.cli.__main__ import main
from rockfill.experiments.oedometer_report import ncl_fits
from rockfill.lab.compression import find_yield_point, read_compression_records

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"
LAB = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "examples" / "compression_synthetic.csv"


@pytest.mark.parametrize("item, field", [("loading.bogus=1", "loading.bogus"),
                                         ("loading.final_stress=-1", "loading.final_stress")])
def test_bad_override_is_one_line_and_exit_2(item, field, tmp_path, capsys):
    assert main(["oedometer", "run", str(CONFIG), "--out", str(tmp_path), "--set", item]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


def test_a_quick_run_writes_its_tables_and_vtk_frames_and_the_lab_analyses_its_record(tmp_path, capsys):
    out = tmp_path / "oed"
    assert main(["oedometer", "run", str(CONFIG), "--quick", "--vtk-every", "4", "--out", str(out)]) == 0
    curve = pd.read_csv(out / "curve.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert curve["sigma_v"].max() >= 4e6 * 0.99 and summary
    # the NCL in the lab's layout: read back, it is the curve; `rockfill lab compression` analyses it
    (rec,) = read_compression_records(out / "compression_record.csv")
    assert rec.origin == "lab" and rec.void_ratio.size == len(curve)
    assert np.allclose(rec.vertical_stress, curve["sigma_v"], rtol=1e-5) and np.allclose(rec.void_ratio, curve["e"],
                                                                                          rtol=1e-5)
    capsys.readouterr()
    assert main(["lab", "compression", str(out / "compression_record.csv"), "--out", str(tmp_path / "lab")]) == 0
    lab = pd.read_csv(tmp_path / "lab" / "compression_summary.csv")
    assert lab["sigma_y [kPa]"].iloc[0] * 1e3 == pytest.approx(find_yield_point(rec).stress, rel=1e-5)  # 6 digits
    # the run's own analysis, figures and page: its yield is the lab's (e against log σ_v) on its record
    row = pd.read_csv(out / "analysis.csv").iloc[0]
    row_yield = row["yield_stress"]
    assert row_yield == pytest.approx(find_yield_point(rec, axes="semilog").stress, rel=1e-5)
    assert row["particles"] == len(pd.read_csv(out / "diameters.csv"))
    page = (out / "oedometer.html").read_text()
    assert "fig_compression.svg" in page and (out / "fig_gradation.png").stat().st_size > 10_000
    assert "q_0 = 15.37 MPa at d_n (Table V.2), Weibull m = 3.24, q_0 ∝ d^-0.926" in page
    # `rockfill oedometer report` writes the same analysis again from the tables alone
    first = pd.read_csv(out / "analysis.csv")
    (out / "analysis.csv").unlink()
    (out / "oedometer.html").unlink()
    assert main(["oedometer", "report", str(out), "--lab", str(LAB)]) == 0
    again = pd.read_csv(out / "analysis.csv")
    assert "vs_lab.svg" in (out / "oedometer.html").read_text()
    assert list(pd.read_csv(out / "ncl_lab.csv")["origin"]) == ["simulation", "lab", "lab", "lab"]
    # to the digit (the NCL is read back in full precision); only the wall time is summed from 6-digit rows
    pd.testing.assert_frame_equal(again.drop(columns="wall_time"), first.drop(columns="wall_time"), check_exact=True)
    assert again["wall_time"].iloc[0] == pytest.approx(first["wall_time"].iloc[0], rel=1e-5)
    # a folder of runs is a study: each run's page and the study's table
    study = tmp_path / "study"
    study.mkdir()
    (study / "again").symlink_to(out, target_is_directory=True)
    (study / "stray").symlink_to(out, target_is_directory=True)
    # the study's own record of its runs and title (run_study writes it): a stray run is left out
    (study / "study.json").write_text(json.dumps({"title": "My study", "variants": {"again": {}}}))
    assert main(["oedometer", "report", str(study), "--lab", str(LAB)]) == 0
    assert list(pd.read_csv(study / "summary.csv")["run"]) == ["again"]
    assert "<title>My study</title>" in (study / "oedometer_study.html").read_text()
    assert (study / "study.svg").exists()
    # the measured NCLs beside the run, through the same fits (one analysis for lab and simulation)
    ncl = pd.read_csv(study / "ncl_lab.csv")
    lab = read_compression_records(LAB)
    assert list(ncl["origin"]) == ["simulation"] + ["lab"] * len(lab)
    for rec, (_, row) in zip(lab, ncl.iloc[1:].iterrows()):
        y, line = ncl_fits(rec)
        assert row["test_id"] == rec.test_id and row["yield_stress"] == pytest.approx(y.stress, rel=1e-5)
        assert row["slope"] == pytest.approx(line.slope, rel=1e-5)
    assert ncl["yield_stress"].iloc[0] == pytest.approx(row_yield, rel=1e-5)
    assert "study_vs_lab.svg" in (study / "oedometer_study.html").read_text()
    frames = sorted((out / "vtk").glob("oedometer_particles_*.vtu"))
    assert len(frames) == int(((curve["level"] > 0) & (curve["level"] % 4 == 0)).sum()) == 2  # levels 4 and 8
    last = meshio.read(frames[-1])
    n = len(pd.read_csv(out / "diameters.csv"))
    assert len(last.points) == n and {"generation", "strength", "radius"} <= set(last.point_data)
    assert np.all(last.point_data["generation"] >= 0)
    # the force network of each frame: lines between touching centres, with their normal forces
    nets = sorted((out / "vtk").glob("oedometer_contacts_*.vtu"))
    assert len(nets) == len(frames)
    net = meshio.read(nets[-1])
    fn = net.cell_data["normal_force"][0]
    assert len(net.points) == n and np.all(fn > 0) and 0 < net.cell_data["strong"][0].mean() < 1
    lines = net.cells_dict["line"]
    gap = np.linalg.norm(last.points[lines[:, 0]] - last.points[lines[:, 1]], axis=1)
    r = last.point_data["radius"]
    assert np.all(gap < r[lines[:, 0]] + r[lines[:, 1]])  # touching: centres closer than the radii


def test_a_vtk_frame_every_zero_levels_is_one_line(tmp_path, capsys):
    assert main(["oedometer", "run", str(CONFIG), "--out", str(tmp_path), "--vtk-every", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--vtk-every" in err
    assert not any(tmp_path.iterdir())


def test_a_report_of_a_folder_without_runs_is_one_line(tmp_path, capsys):
    for folder in (tmp_path, tmp_path / "nosuch"):
        assert main(["oedometer", "report", str(folder)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(folder) in err
    assert not any(tmp_path.iterdir())


def test_a_bad_lab_file_is_one_line_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("test_id,vertical_stress [kPa],void_ratio\na,100,0.7\na,-5,0.6\n")
    out = tmp_path / "study"
    for argv in (["study", "sizes", "--quick", "--out", str(out), "--lab", str(bad)],
                 ["run", str(CONFIG), "--quick", "--out", str(out), "--lab", str(bad)],
                 ["report", str(tmp_path), "--lab", str(tmp_path / "nosuch.csv")]):
        assert main(["oedometer", *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and ("bad.csv" in err or "nosuch.csv" in err)
    assert not out.exists()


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


CRUSHING = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "examples" / "crushing_synthetic.csv"


def test_a_run_takes_its_strength_law_from_crushing_tests(tmp_path, capsys):
    from rockfill.breakage.lab_strength import strength_from_crushing_tests

    out = tmp_path / "oed"
    assert main(["oedometer", "run", str(CONFIG), "--quick", "--set", "loading.final_stress=2e6", "--out", str(out),
                 "--strength-from", str(CRUSHING), "--size-hardening", "lab"]) == 0
    # the example's classes are 5–40 mm: the 2.5 mm sample's σ_0 is extrapolated, and said so
    assert "rockfill: note:" in capsys.readouterr().err
    with pytest.warns(RuntimeWarning):
        law = strength_from_crushing_tests(CRUSHING, 2.5e-3, hardening="lab")
    saved = json.loads((out / "lab_strength.json").read_text())
    breakage = json.loads((out / "summary.json").read_text())["config"]["breakage"]
    for key, value in law.overrides().items():
        assert breakage[key.split(".")[1]] == value == saved["overrides"][key]
    # the run used that law: the mean strength line of its particle-stress table is the law's (Eq. V.20)
    ps = pd.read_csv(out / "particle_stress.csv")
    assert np.allclose(ps["q_m"], law.law.mean(ps["d_mid"].to_numpy()), rtol=1e-5)
    row = pd.read_csv(out / "analysis.csv").iloc[0]
    assert row["sigma_0"] == pytest.approx(law.sigma0_nominal, rel=1e-5)
    assert row["slope_predicted"] == pytest.approx(1 / (2 * -law.size_fit.b), rel=1e-5)
    page = (out / "oedometer.html").read_text()
    assert "Strength law from crushing tests" in page and "fig_lab_strength.svg" in page
    assert f"q_0 ∝ d^{law.law.exponent:.3f} (breakage.size_exponent" in page


def test_bad_strength_options_are_one_line_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "oed"
    for extra, said in ((["--strength-from", str(tmp_path / "nosuch.csv")], "nosuch.csv"),
                        (["--strength-from", str(CRUSHING), "--strength-fit", "ml"], "--strength-fit"),
                        (["--strength-from", str(CRUSHING), "--size-hardening", "x"], "--size-hardening"),
                        (["--strength-from", str(CRUSHING), "--set", "breakage.q_s=5e6"], "breakage.q_s")):
        for argv in (["run", str(CONFIG)], ["study", "sizes"]):
            assert main(["oedometer", *argv, "--quick", "--out", str(out), *extra]) == 2
            err = capsys.readouterr().err.strip()
            assert len(err.splitlines()) == 1 and said in err
    assert not out.exists()
