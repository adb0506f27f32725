"""Density scaling leaves the oedometer's NCL unchanged (issue 5): a slow check on 80 balls to 8 MPa.

The full comparison (200 balls to 8 MPa, NCL and gradation) is
``validation/oedometer_density_scaling.py``.
"""

import numpy as np
import pytest

from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
from rockfill.experiments.oedometer_studies import QUICK, compare_runs
from rockfill.config import with_overrides


@pytest.mark.slow
def test_scaled_and_unscaled_runs_give_the_same_ncl(tmp_path):
    # to 8 MPa, not QUICK's 4: this sample crushes only 6 particles by 4 MPa (69-86 by 8)
    base = with_overrides(OedometerConfig(), QUICK | {"sample.container_diameter": 25e-3 * (80 / 600) ** (1 / 3),
                                                      "output.vtk_every": 0, "loading.final_stress": 8e6})
    runs = {}
    for scaling in (True, False):
        cfg = with_overrides(base, {"breakage.density_scaling": scaling})
        runs[scaling] = OedometerTest(cfg).run(deposit_cache=tmp_path)
    scaled, unscaled = runs[True], runs[False]
    assert unscaled.curve["broken_total"].iloc[-1] >= 20  # enough crushing to matter
    # the step stays at the initial one with scaling and shrinks with the fragments without
    assert np.all(scaled.curve["dt"] == scaled.curve["dt"].iloc[0])
    assert unscaled.curve["dt"].iloc[-1] < 0.9 * unscaled.curve["dt"].iloc[0]
    cmp = compare_runs(scaled, unscaled, sizes=np.array([0.5, 0.7, 0.9]) * 2.5e-3)
    # level by level the two runs crush at different moments (a run with breakage is chaotic:
    # a 0.1 % change of the step alone moves e by up to 5 % at some level on 200 balls), so
    # the check is on the curve as a whole and on its end
    assert cmp.e_rel.mean() < 0.05 and cmp.e_rel[-1] < 0.05
