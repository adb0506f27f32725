"""Oedometer compression (A9): Eq. V.17, yield at maximum curvature, post-yield slope, E_s, reading."""

import numpy as np
import pandas as pd
import pytest

from rockfill.errors import InputError
from rockfill.lab.compression import (
    analyse_compression, compressibility_modulus, find_yield_point, fit_post_yield_slope,
    plot_ncl, post_yield_slope_prediction, read_compression_records, yield_stress,
)
from rockfill.records import CompressionRecord

SIGMA_Y = 1.0e6  # [Pa]


def two_branch(stress, s1=0.02, s2=0.54, sigma_y=SIGMA_Y, delta=0.15, e_y=0.45):
    """Two power-law branches e ∝ σ^-s1, e ∝ σ^-s2 joined smoothly at σ_y.

    In x = log10 σ the joint is a hyperbola of half-width ``delta`` decades (a different shape
    from the softplus joint of the smooth-bilinear estimator, so the test is not circular).
    """
    u = np.log10(stress / sigma_y)
    return e_y * 10 ** (-s1 * u - (s2 - s1) / 2 * (u + np.sqrt(u * u + delta * delta)))


def analytic_max_curvature(f, lo=1e4, hi=5e7):
    x = np.linspace(np.log10(lo), np.log10(hi), 200001)
    y = np.log10(f(10**x))
    d1 = np.gradient(y, x)
    d2 = np.gradient(d1, x)
    return 10 ** x[np.argmax(-d2 / (1 + d1**2) ** 1.5)]


def curve_record(n, noise=0.0, seed=0, lo=1e4, hi=5e7, **kw):
    s = np.geomspace(lo, hi, n)
    e = two_branch(s, **kw)
    if noise:
        e = e * (1 + noise * np.random.default_rng(seed).standard_normal(n))
    return CompressionRecord(test_id=f"syn{n}", vertical_stress=s, void_ratio=e)


# ---------------------------------------------------------------- Eq. V.17

def test_eq_V17_thesis_value():
    # b = 3/m = 3/3.24 = 0.926 (printed 0.93), slope 1/(2b) = 0.54 (Ch. V §4.2)
    assert post_yield_slope_prediction(3.24) == pytest.approx(0.54, abs=1e-12)
    assert post_yield_slope_prediction(6.0) == pytest.approx(1.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="Weibull modulus"):
            post_yield_slope_prediction(bad)


# ---------------------------------------------------------------- yield at maximum curvature

def test_analytic_max_curvature_is_near_the_joint():
    # the reference itself: maximum curvature of the synthetic curve sits within 5 % of σ_y
    assert analytic_max_curvature(two_branch) / SIGMA_Y == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("n, noise", [(10, 0.0), (10, 0.003), (13, 0.002), (40, 0.003), (130, 0.003)])
def test_yield_found_within_10_percent(n, noise):
    yp = find_yield_point(curve_record(n, noise, seed=n))
    assert yp.stress / SIGMA_Y == pytest.approx(1.0, abs=0.10)
    assert yp.method == "smooth-bilinear"
    assert yp.post_slope == pytest.approx(0.54, abs=0.03)
    assert yp.void_ratio == pytest.approx(float(two_branch(yp.stress)), rel=0.02)


def test_yield_methods_agree_on_dense_clean_curve():
    rec = curve_record(130)
    ref = analytic_max_curvature(two_branch)
    assert yield_stress(rec, method="spline") == pytest.approx(ref, rel=0.05)
    assert yield_stress(rec, method="smooth-bilinear") == pytest.approx(ref, rel=0.05)
    assert yield_stress(rec, method="bilinear") == pytest.approx(SIGMA_Y, rel=0.10)


def test_yield_tracks_sigma_y():
    for sy in (3e5, 3e6):
        rec = CompressionRecord("s", np.geomspace(1e4, 5e7, 25), two_branch(np.geomspace(1e4, 5e7, 25), sigma_y=sy))
        assert yield_stress(rec) / sy == pytest.approx(1.0, abs=0.10)


def test_semilog_yield_finds_the_e_log_sigma_knee():
    # bilinear in e–log σ (compression index 0.05 then 0.5, knee at 2 MPa): the semi-log knee is
    # found; on log–log axes the same curve keeps steepening (e falls), so its knee lies higher
    s = np.geomspace(3e4, 1.6e7, 60)
    x, xb = np.log10(s), np.log10(2e6)
    e = 0.85 - 0.05 * (x - x[0]) - 0.45 * np.maximum(0.0, x - xb)
    rec = CompressionRecord("semi", s, e)
    semi = find_yield_point(rec, axes="semilog")
    assert semi.axes == "semilog"
    assert semi.stress / 2e6 == pytest.approx(1.0, abs=0.05)
    assert semi.post_slope == pytest.approx(0.5, abs=0.02)
    assert semi.void_ratio == pytest.approx(float(np.interp(np.log10(semi.stress), x, e)), abs=0.01)
    assert find_yield_point(rec, axes="semilog", method="bilinear").stress / 2e6 == pytest.approx(1.0, abs=0.05)
    assert find_yield_point(rec).stress > 1.2 * semi.stress
    with pytest.raises(InputError, match="axes"):
        find_yield_point(rec, axes="linear")


def test_no_yield_on_a_straight_or_flattening_curve():
    s = np.geomspace(1e4, 1e7, 20)
    for e in (0.8 * (s / 1e4) ** -0.05, two_branch(s, s1=0.3, s2=0.02)):
        with pytest.raises(InputError, match="no yield"):
            find_yield_point(CompressionRecord("flat", s, e))


# ---------------------------------------------------------------- post-yield slope

def test_post_yield_slope_recovered():
    rec = curve_record(40, noise=0.002, seed=5)
    fit = fit_post_yield_slope(rec)
    assert fit.slope == pytest.approx(0.54, abs=0.02)
    assert fit.stress_range[0] >= 2 * fit.yield_stress * (1 - 1e-12)
    assert fit.r2 > 0.99
    # the fitted line passes through the data above yield
    s = rec.vertical_stress[-1]
    assert fit.predict(s) == pytest.approx(rec.void_ratio[-1], rel=0.02)


def test_post_yield_slope_exact_on_power_law_range():
    # above 5 σ_y the synthetic branch is e ∝ σ^-0.54 to < 0.1 %; a chosen range gives it exactly
    rec = curve_record(60, delta=0.02)
    fit = fit_post_yield_slope(rec, stress_range=(5e6, 5e7))
    assert fit.slope == pytest.approx(0.54, abs=1e-3)
    assert fit.slope == pytest.approx(post_yield_slope_prediction(3.24), abs=1e-3)


def test_post_yield_range_validated():
    rec = curve_record(20)
    with pytest.raises(InputError, match="fewer than 3 steps"):
        fit_post_yield_slope(rec, stress_range=(4.9e7, 5e7))
    with pytest.raises(InputError, match="lower < upper"):
        fit_post_yield_slope(rec, stress_range=(5e7, 1e6))


# ---------------------------------------------------------------- E_s

def test_compressibility_modulus_linear_curve():
    # ε_v = (σ − σ_0)/E gives E_s = E on every step; e = e0 − (1 + e0) ε_v, strain from step 1
    s = np.array([50e3, 100e3, 200e3, 400e3, 800e3, 1600e3])
    e0, modulus = 0.5, 80e6
    e = e0 - (1 + e0) * (s - s[0]) / modulus
    m = compressibility_modulus(CompressionRecord("lin", s, e))
    np.testing.assert_allclose(m.modulus, modulus, rtol=1e-10)
    np.testing.assert_allclose(m.stress_mid, np.sqrt(s[:-1] * s[1:]))


def test_compressibility_modulus_from_given_strain_and_zero_step():
    s = np.array([100e3, 200e3, 400e3, 800e3])
    ev = np.array([0.0, 0.002, 0.002, 0.006])
    m = compressibility_modulus(CompressionRecord("g", s, [0.5, 0.49, 0.49, 0.47], vertical_strain=ev))
    assert m.modulus[0] == pytest.approx(100e3 / 0.002)
    assert np.isnan(m.modulus[1])
    assert m.modulus[2] == pytest.approx(400e3 / 0.004)


# ---------------------------------------------------------------- reading, bad input

def _csv(tmp_path, text):
    p = tmp_path / "oed.csv"
    p.write_text(text)
    return p


def _good():
    s = np.geomspace(10, 50000, 12)  # kPa
    e = two_branch(s * 1e3)
    return "test_id,vertical_stress [kPa],void_ratio\n" + "".join(f"O1,{a:.6g},{b:.6g}\n" for a, b in zip(s, e))


def test_read_and_analyse(tmp_path):
    (rec,) = read_compression_records(_csv(tmp_path, _good()))
    assert rec.vertical_stress[0] == pytest.approx(10e3)
    assert rec.vertical_strain[0] == 0.0
    res = analyse_compression(rec, weibull_modulus=3.24)
    assert res.yield_point.stress / SIGMA_Y == pytest.approx(1.0, abs=0.10)
    assert res.predicted_slope == pytest.approx(0.54)
    assert res.post_yield.slope == pytest.approx(0.54, abs=0.03)


def test_read_excel(tmp_path):
    df = pd.read_csv(_csv(tmp_path, _good()))
    p = tmp_path / "oed.xlsx"
    df.to_excel(p, index=False)
    (rec,) = read_compression_records(p)
    assert rec.void_ratio.size == 12


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace(",void_ratio", ",e"), "missing column"),
    (lambda t: t.replace("\nO1,", "\nO1,nan,", 1).replace("nan,10,", "nan,"), "not a finite number"),
    (lambda t: t.replace("[kPa]", "[psi]"), "unknown stress unit"),
    (lambda t: t.replace("\nO1,10,", "\nO1,1e9,", 1), "not increasing"),
    (lambda t: t.replace("\nO1,10,", "\nO1,-10,", 1), "must be positive"),
])
def test_bad_input_one_line_error(tmp_path, edit, match):
    text = edit(_good())
    with pytest.raises(InputError, match=match) as err:
        read_compression_records(_csv(tmp_path, text))
    assert "\n" not in str(err.value) and "oed.csv" in str(err.value)


def test_bad_record_and_method():
    s = np.geomspace(1e4, 1e7, 10)
    e = two_branch(s)
    with pytest.raises(InputError, match="not a finite number"):
        find_yield_point(CompressionRecord("x", s, np.where(s == s[4], np.nan, e)))
    with pytest.raises(InputError, match="too few"):
        find_yield_point(CompressionRecord("x", s[:5], e[:5]))
    with pytest.raises(InputError, match="unknown yield method"):
        find_yield_point(CompressionRecord("x", s, e), method="casagrande")


# ---------------------------------------------------------------- figures

def test_ncl_plots():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = analyse_compression(curve_record(30), weibull_modulus=3.24)
    ax = res.plot()
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log" and len(ax.lines) == 4
    ax = plot_ncl([res.record], scale="semilog")
    assert ax.get_yscale() == "linear"
    res.moduli.plot()
    with pytest.raises(InputError, match="scale"):
        plot_ncl([res.record], scale="lin")
    plt.close("all")
