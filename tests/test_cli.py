"""The command line: every lab command on the shipped example data, and bad input as one line."""

import json

import pytest

from rockfill.cli.__main__ import main
from rockfill.cli.example import example_data_dir

EX = example_data_dir()


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


@pytest.mark.parametrize("args, files", [
    (["crushing", str(EX / "crushing_synthetic.csv")], ["crushing_weibull.csv", "crushing_weibull.svg",
                                                        "crushing_size_effect.png", "crushing.json"]),
    (["gradation", str(EX / "gradations_synthetic.csv")], ["gradation_summary.csv", "gradation_curves.png"]),
    (["breakage", str(EX / "gradations_synthetic.csv"), str(EX / "gradations_after_synthetic.csv")],
     ["breakage_indices.csv", "breakage_trend.svg"]),
    (["scale", str(EX / "prototype_gradation_synthetic.csv"), "--dmax", "60", "--dmax", "20"],
     ["scaling_gradations.csv", "scaling_curves.png"]),
    (["density", str(EX / "density_table_III_1.csv"), "--prototype", "19.61", "1.35", "600"],
     ["density_summary.csv", "density_lambda_fit.png"]),
    (["triaxial", str(EX / "triaxial_synthetic.csv")], ["triaxial_indexes.csv", "triaxial_curves.png"]),
    (["compression", str(EX / "compression_synthetic.csv")], ["compression_summary.csv", "compression_ncl_loglog.svg"]),
])
def test_lab_commands_write_tables_and_figures(tmp_path, args, files):
    rc = main(["lab", *args, "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    for f in files:
        assert (tmp_path / f).stat().st_size > 0, f


def test_crushing_command_recovers_the_synthetic_weibull_law(tmp_path):
    assert main(["lab", "crushing", str(EX / "crushing_synthetic.csv"), "-o", str(tmp_path), "--quiet"]) == 0
    out = json.loads((tmp_path / "crushing.json").read_text())
    weib = {row["size_class"]: row for row in out["tables"]["weibull"]}
    # the data were drawn with sigma0 = 12.27 / 10.66 / 9.55 MPa, m = 3.6 (see make_example_data.py)
    assert weib["5-10 mm"]["sigma0 (MLE) [MPa]"] == pytest.approx(12.27, rel=0.05)
    assert weib["20-40 mm"]["sigma0 (MLE) [MPa]"] == pytest.approx(9.55, rel=0.05)
    assert out["summary"]["b"] == pytest.approx(-0.216, abs=0.03)
    assert all(2.7 < r["m (MLE, unbiased)"] < 4.5 for r in weib.values())


def test_density_command_predicts_the_prototype(tmp_path):
    assert main(["lab", "density", str(EX / "density_table_III_1.csv"), "-o", str(tmp_path),
                 "--prototype", "19.61", "1.35", "600", "--quiet"]) == 0
    out = json.loads((tmp_path / "density.json").read_text())
    assert out["summary"]["prototype"]["lambda"] == pytest.approx(40.4, abs=0.1)
    rho = [r["rho at Dr=0.9 [g/cm3]"] for r in out["tables"]["summary"]]
    assert rho == pytest.approx([1.817, 1.911, 1.945, 1.956, 1.964, 1.992], abs=0.002)  # Table III.1


@pytest.mark.parametrize("content, message", [
    ("particle_id,size_class,diameter [mm],displacement [mm],force [kN]\na,c,7,0,-1\n", "field 'force'"),
    ("particle_id,size_class,diameter [mm],displacement [mm]\na,c,7,0\n", "missing column"),
    ("particle_id,size_class,diameter [in],displacement [mm],force [kN]\na,c,7,0,1\n", "unknown length unit"),
    ('particle_id,size_class\n"a,c\n', "malformed"),
])
def test_bad_input_gives_one_line_and_exit_2(tmp_path, capsys, content, message):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    rc = main(["lab", "crushing", str(p), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and "bad.csv" in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_bad_option_value_is_an_error_not_a_traceback(tmp_path, capsys):
    rc = main(["lab", "compression", str(EX / "compression_synthetic.csv"), "--m", "-1", "-o", str(tmp_path)])
    assert rc == 2 and "Weibull modulus must be positive" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["nosuch"], "No such command 'nosuch'"),
    (["crush", "run"], "Missing argument"),
    (["lab", "crushing", str(EX / "crushing_synthetic.csv"), "--bogus"], "No such option: --bogus"),
    (["lab", "compression", str(EX / "compression_synthetic.csv"), "--m", "abc"], "Invalid value for '--m'"),
])
def test_usage_errors_end_in_a_usage_line_and_exit_2(argv, message, capsys):
    # typer >= 0.2x raises its own copy of click's exceptions: both kinds must be caught
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_help_exits_0(capsys):
    assert main(["--help"]) == 0
    assert "Usage: rockfill" in capsys.readouterr().out


def test_example_writes_an_html_report(tmp_path):
    assert main(["example", "--out", str(tmp_path), "--quiet"]) == 0
    html = (tmp_path / "index.html").read_text()
    for name in ("crushing", "gradation", "breakage", "scaling", "density", "triaxial", "compression"):
        assert f"<h2>{name}</h2>" in html
    assert (tmp_path / "crushing" / "crushing_weibull.svg").exists()


def test_ctrl_c_is_exit_130_with_one_line(monkeypatch, capsys, tmp_path):
    import rockfill.report.lab_reports as lab_reports

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(lab_reports, "crushing_report", interrupted)
    assert main(["lab", "crushing", str(EX / "crushing_synthetic.csv"), "-o", str(tmp_path), "--quiet"]) == 130
    err = capsys.readouterr().err
    assert "rockfill: interrupted" in err and "Traceback" not in err
