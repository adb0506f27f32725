"""The PBM strength law from crushing tests (:mod:`rockfill.breakage.lab_strength`).

The crushing tables are made so that their answer is known: each class's strengths sit at the
mean-rank Weibull quantiles of a given m and σ_0, so the thesis's regression (Eq. IV.3) gives m
and σ_0 back to rounding, and the σ_0 of the classes follow σ_0 ∝ d^b exactly (Eq. IV.5).
"""

import math
import warnings

import numpy as np
import pytest

from rockfill.breakage.lab_strength import strength_from_crushing_tests
from rockfill.breakage.strength import WeibullStrength
from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.oedometer_config import OedometerConfig
from rockfill.experiments.oedometer_report import characteristic_stress, predicted_slope, strength_at_nominal_size
from rockfill.experiments.oedometer_studies import TABLE_V4, _variant
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.lab.crushing import crushing_strength, fit_weibull_by_class, read_crushing_records
from rockfill.lab.weibull import mean_weibull_modulus

M, B, S_REF, D_REF = 4.0, -0.3, 12e6, 5e-3  # the tables' Weibull modulus and size effect
SIZES = (5e-3, 10e-3, 20e-3)


def sigma0_of(d):
    return S_REF * (d / D_REF) ** B


def quantile_strengths(sigma0, m, n):
    """Strengths at the mean-rank survival probabilities 1 − i/(n+1) of a Weibull law."""
    ps = 1.0 - np.arange(1, n + 1) / (n + 1)
    return sigma0 * np.log(1.0 / ps) ** (1.0 / m)


def write_crushing_table(path, classes):
    """A crushing table in the lab's layout: ``classes`` = [(label, d [m], strengths [Pa])].

    Each particle loads linearly to F = σ d² at 2 % of d, then drops to a tenth of it."""
    lines = ["particle_id,size_class,diameter [mm],displacement [mm],force [kN]"]
    for label, d, strengths in classes:
        for k, s in enumerate(strengths):
            f = float(s * d * d / 1e3)
            u = 0.02 * d * 1e3
            for x, y in ((0, 0), (u / 2, f / 2), (u, f), (1.05 * u, 0.1 * f), (1.1 * u, 0.1 * f)):
                lines.append(f"p{k:03d},{label},{d * 1e3!r},{x!r},{y!r}")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    p = tmp_path_factory.mktemp("lab") / "crushing.csv"
    return write_crushing_table(p, [(f"{d * 1e3:g} mm", d, quantile_strengths(sigma0_of(d), M, 25)) for d in SIZES])


def test_the_tables_weibull_fits_are_the_laws_they_were_made_from(table):
    fits = fit_weibull_by_class(crushing_strength(read_crushing_records(table)), "lsq")
    for d, f in zip(SIZES, fits.values()):
        assert f.m == pytest.approx(M, rel=1e-9) and f.sigma0 == pytest.approx(sigma0_of(d), rel=1e-9)


def test_weibull_hardening_is_anchored_at_d_n_on_the_tests_own_line(table):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # d_n = 10 mm lies among the classes: no warning
        s = strength_from_crushing_tests(table, 10e-3)
    assert s.m == pytest.approx(M, rel=1e-9) and not s.extrapolated
    assert s.size_fit.b == pytest.approx(B, rel=1e-9)
    assert s.sigma0_nominal == pytest.approx(sigma0_of(10e-3), rel=1e-9)
    law = s.law
    assert law.d_ref == 10e-3 and law.size_exponent is None and law.exponent == pytest.approx(-3 / M)
    assert law.q0_ref == pytest.approx(6 / math.pi * sigma0_of(10e-3), rel=1e-9)  # Eq. V.11
    # fragments harden by −3/m from the anchor (Eq. V.12), not along the tests' weaker line
    assert law.characteristic(5e-3) == pytest.approx(law.q0_ref * 2 ** (3 / M), rel=1e-12)
    assert s.overrides() == {"breakage.q_s": law.q0_ref, "breakage.strength_diameter": 10e-3,
                             "breakage.weibull_modulus": s.m, "breakage.size_exponent": None}


def test_lab_hardening_is_the_tests_own_line_at_every_size(table):
    with pytest.warns(RuntimeWarning, match="2.5 mm lies outside the crushing tests' sizes 5–20 mm"):
        s = strength_from_crushing_tests(table, 2.5e-3, hardening="lab")
    assert s.extrapolated and s.law.exponent == pytest.approx(B, rel=1e-9)
    for d in (0.5e-3, 2.5e-3, 7e-3, 40e-3):
        assert s.law.characteristic(d) == pytest.approx(6 / math.pi * sigma0_of(d), rel=1e-9)
    assert s.sigma0_nominal == pytest.approx(sigma0_of(2.5e-3), rel=1e-9)
    assert s.q0_nominal == pytest.approx(6 / math.pi * sigma0_of(2.5e-3), rel=1e-9)


def test_the_mle_fit_averages_the_unbiased_moduli(tmp_path):
    rng = np.random.default_rng(7)
    p = write_crushing_table(tmp_path / "c.csv", [(f"{d * 1e3:g} mm", d, sigma0_of(d) * rng.weibull(M, 400))
                                                  for d in SIZES])
    s = strength_from_crushing_tests(p, 10e-3, method="mle")
    fits = fit_weibull_by_class(crushing_strength(read_crushing_records(p)), "mle")
    assert s.m == pytest.approx(mean_weibull_modulus(fits.values(), unbiased=True), rel=1e-12)
    assert s.m == pytest.approx(M, rel=0.06)  # 400 particles a class
    assert s.size_fit.b == pytest.approx(B, abs=0.05)
    assert list(s.classes["m"]) == pytest.approx([f.m_unbiased for f in fits.values()])


def test_one_size_class_hardens_by_minus_3_over_m_and_cannot_give_the_labs_line(tmp_path):
    p = write_crushing_table(tmp_path / "one.csv", [("5 mm", 5e-3, quantile_strengths(S_REF, M, 25))])
    with pytest.warns(RuntimeWarning):
        s = strength_from_crushing_tests(p, 2.5e-3)
    assert s.size_fit is None
    assert s.sigma0_nominal == pytest.approx(S_REF * 0.5 ** (-3 / M), rel=1e-9)
    with pytest.raises(InputError) as e:
        strength_from_crushing_tests(p, 5e-3, hardening="lab")
    assert "\n" not in str(e.value) and "two sizes" in str(e.value) and "one.csv" in str(e.value)


def test_tests_without_size_hardening_cannot_give_the_labs_line(tmp_path):
    p = write_crushing_table(tmp_path / "flat.csv", [(f"{d * 1e3:g} mm", d, quantile_strengths(S_REF * (d / D_REF) ** 0.1,
                                                                                              M, 25)) for d in SIZES])
    with pytest.raises(InputError, match=r"no size hardening \(b = \+0.100\)"):
        strength_from_crushing_tests(p, 10e-3, hardening="lab")
    assert strength_from_crushing_tests(p, 10e-3).law.exponent == pytest.approx(-3 / M)


@pytest.mark.parametrize("kw, field", [({"method": "ml"}, "method"), ({"hardening": "none"}, "hardening"),
                                       ({"nominal_diameter": -1.0}, "nominal_diameter")])
def test_bad_choices_are_one_line(table, kw, field):
    args = {"nominal_diameter": 10e-3} | kw
    with pytest.raises(InputError) as e:
        strength_from_crushing_tests(table, **args)
    assert "\n" not in str(e.value) and field in str(e.value)


def test_a_config_takes_the_law_and_every_size_of_a_study_follows_it(table):
    s = strength_from_crushing_tests(table, 10e-3)
    cfg = with_overrides(OedometerConfig(sample={"nominal_diameter": 10e-3}), s.overrides())
    assert cfg.strength_law() == s.law
    assert characteristic_stress(cfg) == pytest.approx(sigma0_of(10e-3), rel=1e-9)
    assert predicted_slope(cfg) == pytest.approx(M / 6, rel=1e-9)
    # a size study's 2.5 mm sample: the same law, anchored at 10 mm
    small = with_overrides(cfg, {"sample.nominal_diameter": 2.5e-3})
    assert strength_at_nominal_size(small) == pytest.approx(s.law.q0_ref * 4 ** (3 / M), rel=1e-12)
    # Table V.4's q_s is the strength at d_n, wherever the base's law is anchored
    case = _variant(small, "case02_qs5", TABLE_V4["case02_qs5"], False, table.parent)
    assert case.strength_law().d_ref == 2.5e-3 and strength_at_nominal_size(case) == 5e6
    lab = with_overrides(cfg, strength_from_crushing_tests(table, 10e-3, hardening="lab").overrides())
    assert predicted_slope(lab) == pytest.approx(1 / (2 * -B), rel=1e-9)
    assert math.isnan(predicted_slope(with_overrides(lab, {"breakage.size_exponent": 0.0})))  # no size effect
    tri = with_overrides(TriaxialConfig(), s.overrides())
    assert tri.strength_law() == s.law


def test_without_a_law_from_tests_the_strengths_are_table_v2s_bit_for_bit():
    from rockfill.dem.portable import log1p, power

    cfg = OedometerConfig()
    law = cfg.strength_law()
    assert law == WeibullStrength.from_table_v2(2.5e-3) and law.size_exponent is None
    # Eq. V.12 as it was computed before the size exponent existed: q_0 (d/d_ref)^(−3/m)
    d = np.geomspace(0.05e-3, 3e-3, 7)
    assert np.array_equal(law.characteristic(d), law.q0_ref * power(d / 2.5e-3, -3.0 / 3.24))
    assert np.array_equal(law.draw(d, seed=5), law.q0_ref * power(d / 2.5e-3, -3.0 / 3.24)
                          * power(-log1p(-np.random.default_rng(5).random(d.size)), 1 / 3.24))


@pytest.mark.parametrize("over, field", [({"breakage.strength_diameter": 5e-3}, "strength_diameter"),
                                         ({"breakage.size_exponent": 0.2}, "size_exponent")])
def test_bad_strength_fields_are_one_line(over, field):
    with pytest.raises(InputError) as e:
        with_overrides(OedometerConfig(), over)
    assert "\n" not in str(e.value) and field in str(e.value)
