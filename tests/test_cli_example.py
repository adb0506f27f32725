"""``rockfill example --simulations``: three small virtual tests written as lab tables and put through
the lab reports that analyse the measured example data."""

import json
import warnings

import numpy as np
import pandas as pd
import pytest

from rockfill.breakage.lab_strength import strength_from_crushing_tests
from rockfill.cli.__main__ import main
from rockfill.experiments import oedometer_studies, triaxial_study
from rockfill.lab.compression import read_compression_records
from rockfill.lab.crushing import crushing_strength, read_crushing_records
from rockfill.lab.triaxial import read_triaxial_records


def test_the_example_analyses_virtual_tests_as_lab_data(tmp_path, monkeypatch):
    # smaller runs than the example's own (the quick oedometer to 3 MPa, 150 balls to 2 % in the triaxial)
    monkeypatch.setattr(oedometer_studies, "QUICK", {**oedometer_studies.QUICK, "loading.final_stress": 3e6})
    monkeypatch.setattr(triaxial_study, "QUICK", {**triaxial_study.QUICK, "sample.n_balls": 150,
                                                  "loading.final_strain": 0.02, "breakage.q_s": 7e6})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # three particles: a small-sample Weibull warning, as for lab data
        assert main(["example", "--simulations", "--particles", "3", "--out", str(tmp_path), "--quiet"]) == 0
    html = (tmp_path / "index.html").read_text()
    for name in ("crushing", "compression", "triaxial"):
        assert f"<h2>{name}</h2>" in html and f"<h2>{name} (simulated:" in html
    sim = tmp_path / "simulated"
    # the Weibull set: the lab report's strengths are those of the study's own runs
    runs = pd.read_csv(sim / "crushing_runs" / "weibull_runs.csv")
    lab = pd.read_csv(tmp_path / "crushing_simulated" / "crushing_particles.csv")
    assert len(lab) == 3 and np.allclose(np.sort(lab["strength"]), np.sort(runs["strength"]), rtol=1e-5)
    records = sim / "crushing_runs" / "weibull_crushing_records.csv"  # the study's own table
    assert np.allclose(crushing_strength(read_crushing_records(records))["strength"], lab["strength"], rtol=1e-5)
    # the bonded particles' Weibull set as the population balance model's strength law (--strength-from):
    # the lab report's σ_0 and m, carried to d_n by −3/m (Eq. V.12), q_0 = (6/π)σ_0 (Eq. V.11)
    weibull = pd.read_csv(tmp_path / "crushing_simulated" / "crushing_weibull.csv").iloc[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        law = strength_from_crushing_tests(records, 2.5e-3)
    m, s0, d_av = weibull["m (LSQ)"], weibull["sigma0 (LSQ) [MPa]"] * 1e6, weibull["d_av [mm]"] * 1e-3
    assert law.m == pytest.approx(m, rel=1e-5)
    assert law.law.q0_ref == pytest.approx(6 / np.pi * s0 * (2.5e-3 / d_av) ** (-3 / m), rel=1e-4)
    # the oedometer and triaxial runs: their records, read as lab tables, are their curves
    (ncl,) = read_compression_records(sim / "oedometer" / "compression_record.csv")
    curve = pd.read_csv(sim / "oedometer" / "curve.csv")
    assert ncl.vertical_stress[-1] == pytest.approx(curve["sigma_v"].iloc[-1], rel=1e-5)
    assert ncl.vertical_stress[-1] >= 3e6 * 0.99
    # its own page, whose NCL and gradation figures the index shows in the simulated section
    assert (sim / "oedometer" / "oedometer.html").exists()
    assert "simulated/oedometer/fig_compression.svg" in html and "simulated/oedometer/fig_gradation.svg" in html
    (tx,) = read_triaxial_records(sim / "triaxial" / "triaxial_record.csv")
    summary = json.loads((sim / "triaxial" / "summary.json").read_text())["summary"]
    indexes = pd.read_csv(tmp_path / "triaxial_simulated" / "triaxial_indexes.csv")
    assert tx.axial_strain[-1] == pytest.approx(0.02)
    assert indexes["friction_angle [deg]"].iloc[0] == pytest.approx(summary["friction_angle_deg"], rel=1e-5)


def test_too_few_particles_or_workers_is_one_line(tmp_path, capsys):
    for argv, field in ((["--particles", "2"], "--particles"), (["--workers", "0"], "--workers")):
        assert main(["example", "--simulations", *argv, "--out", str(tmp_path / "x"), "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and field in err
        assert not (tmp_path / "x").exists()  # refused before the lab examples ran
