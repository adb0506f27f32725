"""The shared table reader and error type: every bad input is one line naming where and what."""

import numpy as np
import pytest

from rockfill.errors import InputError
from rockfill.lab.io import Column, parse_header, read_table
from rockfill.units import from_si, to_si

COLS = [Column("particle_id"), Column("force", "force", "N", min_value=0.0),
        Column("diameter", "length", "mm", positive=True)]


def write(tmp_path, text, name="t.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_units_convert_once_to_si():
    assert to_si(1.5, "force", "kN") == 1500.0
    assert np.allclose(to_si([1, 2], "length", "mm"), [1e-3, 2e-3])
    assert from_si(2e6, "stress", "MPa") == 2.0


def test_header_units_are_read_and_converted(tmp_path):
    p = write(tmp_path, "particle_id,force [kN],diameter [mm]\na,1.5,7.0\nb,0,8\n")
    df = read_table(p, COLS)
    assert df["force"].tolist() == [1500.0, 0.0]
    assert df["diameter"].tolist() == pytest.approx([7e-3, 8e-3])


def test_header_without_unit_takes_the_default(tmp_path):
    p = write(tmp_path, "particle_id,force,diameter\na,3,7\n")
    df = read_table(p, COLS)
    assert df["force"].iloc[0] == 3.0 and df["diameter"].iloc[0] == pytest.approx(7e-3)


@pytest.mark.parametrize("text, expect", [
    ("particle_id,force [kN]\na,1\n", "field 'diameter': missing column"),
    ("particle_id,force [kN],diameter [mm]\na,-1,7\n", "row 1, field 'force': below the allowed minimum"),
    ("particle_id,force [kN],diameter [mm]\na,1,7\nb,nan,7\n", "row 2, field 'force': not a finite number"),
    ("particle_id,force [kN],diameter [mm]\na,1,0\n", "row 1, field 'diameter': must be positive"),
    ("particle_id,force [kips],diameter [mm]\na,1,7\n", "unknown force unit (got 'kips'); allowed: N, kN, MN"),
    ("particle_id,force [kN],diameter [mm]\na,abc,7\n", "not a finite number (got 'abc')"),
])
def test_bad_input_is_one_line_naming_file_row_and_field(tmp_path, text, expect):
    p = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_table(p, COLS)
    msg = str(info.value)
    assert msg.startswith("t.csv")
    assert expect in msg
    assert "\n" not in msg


def test_malformed_and_missing_files(tmp_path):
    p = write(tmp_path, 'particle_id,force,diameter\na,1,7\nb,"2,8\n')
    with pytest.raises(InputError, match="malformed table"):
        read_table(p, COLS)
    with pytest.raises(InputError, match="file not found"):
        read_table(tmp_path / "nope.csv", COLS)
    with pytest.raises(InputError, match="unknown file type"):
        read_table(write(tmp_path, "x", "t.json"), COLS)


def test_parse_header():
    assert parse_header("force [kN]") == ("force", "kN")
    assert parse_header(" void_ratio ") == ("void_ratio", None)


def test_atomic_write_leaves_old_file_when_the_writer_fails(tmp_path):
    from rockfill.atomic import atomic_savez, atomic_write, atomic_write_text

    target = tmp_path / "result.txt"
    atomic_write_text(target, "old")

    def broken(p):
        p.write_text("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["result.txt"]  # no temporary left behind
    atomic_savez(tmp_path / "state.ckpt", a=np.arange(3))  # any suffix: numpy must not append .npz
    assert np.load(tmp_path / "state.ckpt")["a"].tolist() == [0, 1, 2]


def test_figures_are_saved_in_the_formats_rockfill_figure_formats_names(tmp_path, monkeypatch, capsys):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.cli.__main__ import main
    from rockfill.report.output import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    assert [p.suffix for p in save_figure(fig, tmp_path / "a")] == [".png", ".svg"]  # the default
    monkeypatch.setenv("ROCKFILL_FIGURE_FORMATS", "png, SVG,pdf")
    fig, ax = plt.subplots()
    files = save_figure(fig, tmp_path / "b")
    assert [p.suffix for p in files] == [".png", ".svg", ".pdf"]
    assert (tmp_path / "b.pdf").read_bytes()[:5] == b"%PDF-"
    # a format not offered, or no svg (the pages link the SVGs): one line, before any command runs
    for bad in ("png,svg,docx", "png,pdf"):
        monkeypatch.setenv("ROCKFILL_FIGURE_FORMATS", bad)
        assert main(["lab", "gradation", str(tmp_path / "nosuch.csv")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "ROCKFILL_FIGURE_FORMATS" in err and "nosuch" not in err
