"""Live side-by-side with an installed YADE (``pytest -m yade``): same balls, same bonds."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.yade, pytest.mark.slow,
              pytest.mark.skipif(shutil.which("yade") is None, reason="YADE not installed")]

SCRIPT = Path(__file__).parent / "data" / "make_yade_reference.py"


def test_live_yade_bonds_equal(tmp_path):
    # today's YADE makes the stored reference, array for array; test_agglomerates.py checks
    # rockfill's builder against that reference, case by case
    subprocess.run(["yade", "-n", "-x", str(SCRIPT)], cwd=tmp_path, check=True,
                   capture_output=True, timeout=600)
    ref = np.load(tmp_path / "yade_agglomerates.npz")
    stored = np.load(SCRIPT.parent / "yade_agglomerates.npz")
    assert sorted(ref.files) == sorted(stored.files)
    for key in ref.files:
        np.testing.assert_array_equal(ref[key], stored[key])
