"""Live side-by-side with an installed YADE (``pytest -m yade``): same balls, same bonds."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rockfill.breakage.agglomerates import build_agglomerate_yade

pytestmark = [pytest.mark.yade, pytest.mark.slow,
              pytest.mark.skipif(shutil.which("yade") is None, reason="YADE not installed")]

SCRIPT = Path(__file__).parent / "data" / "make_yade_reference.py"


def test_live_yade_bonds_equal(tmp_path):
    subprocess.run(["yade", "-n", "-x", str(SCRIPT)], cwd=tmp_path, check=True,
                   capture_output=True, timeout=600)
    ref = np.load(tmp_path / "yade_agglomerates.npz")
    for name, d, d_e in (("d7.76_de0.36", 7.76e-3, 0.36e-3), ("d7.76_de0.75", 7.76e-3, 0.75e-3),
                         ("d7.50_de0.36", 7.50e-3, 0.36e-3), ("d8.924_de0.36", 8.924e-3, 0.36e-3),
                         ("d10.088_de0.36", 10.088e-3, 0.36e-3)):
        agg = build_agglomerate_yade(d, d_e)
        np.testing.assert_array_equal(agg.positions, ref[name + "_positions"])
        np.testing.assert_array_equal(agg.bonds, ref[name + "_bonds"].astype(np.int64))
