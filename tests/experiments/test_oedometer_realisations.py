"""Seed realisations of one oedometer setup: the per-run yield, slope and fractal D table."""

from types import SimpleNamespace

import numpy as np
import pytest

from rockfill.experiments.oedometer_report import realisation_table
from rockfill.records import CompressionRecord

TOP = 2.2e-3  # smallest initial diameter of Table V.2, d_n = 2.5 mm [m]
SIGMA0 = 8.05e6  # its characteristic stress [Pa]


def _run(sigma_y, lam, D, *, n=3000, steps=60):
    """A run whose NCL is flat-ish up to ``sigma_y``, then e ∝ σ^(−lam); N_cum(d) ∝ d^(−D) exactly."""
    s = np.geomspace(30e3, 16e6, steps)
    e_y = 0.8 - 0.01 * np.log(sigma_y / 30e3)
    e = np.where(s < sigma_y, 0.8 - 0.01 * np.log(s / 30e3), e_y * (s / sigma_y) ** (-lam))
    d = TOP * np.arange(1, n + 1) ** (-1.0 / D)  # the k-th largest has N_cum = k
    return SimpleNamespace(record=CompressionRecord("x", s, e, origin="simulation"), diameters=d)


def test_realisations_give_their_slope_D_and_yield():
    t = realisation_table({"a": _run(2e6, 0.5, 2.6), "b": _run(3e6, 0.4, 2.4)}, SIGMA0, TOP)
    assert list(t.index) == ["a", "b"]
    # exact power laws past 2 σ_y and over the whole size range: the fits recover them
    assert t.loc["a", "slope"] == pytest.approx(0.5, rel=1e-9)
    assert t.loc["b", "slope"] == pytest.approx(0.4, rel=1e-9)
    assert t.loc["a", "D"] == pytest.approx(2.6, rel=1e-9)
    assert t.loc["b", "D"] == pytest.approx(2.4, rel=1e-9)
    assert t.loc["a", "D_r2"] == pytest.approx(1.0)
    # the bend of e against log σ_v sits at the kink, within the smoothing
    for k, sy in (("a", 2e6), ("b", 3e6)):
        assert t.loc[k, "yield_stress"] == pytest.approx(sy, rel=0.25)
        assert t.loc[k, "yield_ratio"] == t.loc[k, "yield_stress"] / SIGMA0
    assert t.loc["a", "yield_stress"] < t.loc["b", "yield_stress"]
    assert t.loc["a", "d_hi"] == TOP and t.loc["a", "d_lo"] < 0.1 * TOP
    assert t.loc["a", "particles"] == 3000 and t.loc["a", "sigma_v_end"] == pytest.approx(16e6)
    m = t[["slope", "D"]].agg(["mean", "std"])
    assert m.loc["mean", "D"] == pytest.approx(2.5)
    assert m.loc["std", "slope"] == pytest.approx(np.std([0.5, 0.4], ddof=1))


def test_a_run_without_yield_or_fragments_gives_nan_not_an_error():
    short = _run(2e6, 0.5, 2.6, steps=4)  # too few load steps for a yield point
    intact = SimpleNamespace(record=_run(2e6, 0.5, 2.6).record, diameters=np.full(600, TOP))
    t = realisation_table({"short": short, "intact": intact}, SIGMA0, TOP)
    assert np.isnan(t.loc["short", ["yield_stress", "yield_ratio", "slope"]].astype(float)).all()
    assert t.loc["short", "D"] == pytest.approx(2.6, rel=1e-9)
    assert np.isnan(t.loc["intact", ["D", "D_r2", "d_lo", "d_hi"]].astype(float)).all()
    assert t.loc["intact", "slope"] == pytest.approx(0.5, rel=1e-9)
