"""``rockfill oedometer run``: config overrides from the command line."""

from pathlib import Path

import pytest

from rockfill.cli.__main__ import main

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"


@pytest.mark.parametrize("item, field", [("loading.bogus=1", "loading.bogus"),
                                         ("loading.final_stress=-1", "loading.final_stress")])
def test_bad_override_is_one_line_and_exit_2(item, field, tmp_path, capsys):
    assert main(["oedometer", "run", str(CONFIG), "--out", str(tmp_path), "--set", item]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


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
