"""The two Weibull fits of one class: the thesis's regression (Eq. IV.3) and the ASTM C1239 MLE.

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds :func:`fit_weibull_lsq` and :func:`fit_weibull_mle`, each returning a
:class:`~.results.WeibullFit` with pivotal bounds and the unbiased m. May touch
:mod:`.validate`, :mod:`.law`, :mod:`.batch`, :mod:`.pivotal`, :mod:`.results`.
"""

from __future__ import annotations

import numpy as np

from rockfill.lab.weibull.batch import fit_weibull_lsq_batch, fit_weibull_mle_batch
from rockfill.lab.weibull.law import _mean_rank_y
from rockfill.lab.weibull.pivotal import _pivotal_table, pivotal_quantiles, unbiasing_factor
from rockfill.lab.weibull.results import WeibullFit
from rockfill.lab.weibull.validate import _confidence_iv, _strengths_iv

__all__ = ["fit_weibull_lsq", "fit_weibull_mle"]


def _regression_r2(x: np.ndarray, y: np.ndarray, slope: float, intercept: float) -> float:
    res = y - (intercept + slope * x)
    return float(1.0 - (res @ res) / ((y - y.mean()) @ (y - y.mean())))


def fit_weibull_lsq(strengths, confidence: float = 0.90, *, label: str = "", source=None) -> WeibullFit:
    """Weibull modulus and characteristic strength by the thesis's regression (Eq. IV.3).

    Parameters
    ----------
    strengths : array_like
        Strengths σ_f [Pa] of one size class (≥ 3; warns under 20).
    confidence : float
        Level of the two-sided bounds on m and σ0 (an addition to the thesis, below).
    label : str
        Size-class label carried into the result and messages.
    source : str, optional
        File the strengths came from, for error messages.

    Returns
    -------
    WeibullFit
        ``method="lsq"``; ``m`` the slope of ``ln ln(1/P_s)`` on ``ln σ``, ``σ0`` where the
        line crosses ``ln ln(1/P_s) = 0``, ``r2`` of the line — the thesis's numbers.
        ``m_unbiased = m/E[m̂/m]`` and the bounds use the pivotal quantities of this
        estimator (simulated like the MLE's).

    Notes
    -----
    Eqs. IV.2–IV.3: mean ranks ``P_s = 1 − i/(N+1)``, ordinary least squares of y on x.
    Other plotting positions or regressing x on y give other values (lab_standards §1.1).
    This regression underestimates m: E[m̂/m] is 0.87 at N = 10, 0.91 at N = 30 and 0.95
    at N = 100 (this module's Monte Carlo), against 1.17, 1.05, 1.01 for the MLE.
    """
    c = _confidence_iv(confidence)
    s = _strengths_iv(strengths, label, source)
    m, lns0 = fit_weibull_lsq_batch(s[None, :], _sorted=True)
    m, s0 = float(m[0]), float(np.exp(lns0[0]))
    x = np.log(s)
    y = _mean_rank_y(s.size)
    r2 = _regression_r2(x, y, m, -m * np.log(s0))
    alpha = 1.0 - c
    (q_lo, q_hi), (t_lo, t_hi) = pivotal_quantiles(s.size, [alpha / 2, 1 - alpha / 2], estimator="lsq")
    return WeibullFit(m=m, sigma0=s0, method="lsq", strengths=s, r2=r2,
                      m_unbiased=m / _pivotal_table(s.size, "lsq")[3],
                      m_bounds=(m / q_hi, m / q_lo),
                      sigma0_bounds=(s0 * np.exp(-t_hi / m), s0 * np.exp(-t_lo / m)),
                      confidence=c, label=label)


def fit_weibull_mle(strengths, confidence: float = 0.90, *, label: str = "", source=None) -> WeibullFit:
    """Weibull parameters by maximum likelihood per ASTM C1239 / ISO 20501.

    Parameters
    ----------
    strengths : array_like
        Strengths σ_f [Pa] of one size class (≥ 3; warns under 20).
    confidence : float
        Two-sided confidence level of the bounds on m and σ0 (ASTM C1239 uses 0.90).
    label, source : str, optional
        Size-class label and file, for the result and messages.

    Returns
    -------
    WeibullFit
        ``method="mle"``: ``m`` the MLE m̂ (biased, as the standard reports it next to the
        unbiased value), ``m_unbiased = UF(N)·m̂``, ``sigma0`` (needs no correction), and
        ``m_bounds``, ``sigma0_bounds`` at ``confidence``.

    Notes
    -----
    Location fixed at 0 (two-parameter law); ``scipy.stats.weibull_min.fit(x, floc=0)``
    gives the same m̂, σ̂0 — without ``floc=0`` scipy fits a three-parameter law.
    Bounds (ASTM C1239 §8): with ``q_p``, ``t_p`` the p-percentiles of the pivotal
    quantities and ``α = 1 − confidence``,
    ``m̂/q_(1−α/2) ≤ m ≤ m̂/q_(α/2)`` and
    ``σ̂0 exp(−t_(1−α/2)/m̂) ≤ σ0 ≤ σ̂0 exp(−t_(α/2)/m̂)``.
    """
    c = _confidence_iv(confidence)
    s = _strengths_iv(strengths, label, source)
    m, s0 = fit_weibull_mle_batch(s[None, :])
    m, s0 = float(m[0]), float(s0[0])
    alpha = 1.0 - c
    (q_lo, q_hi), (t_lo, t_hi) = pivotal_quantiles(s.size, [alpha / 2, 1 - alpha / 2])
    x = np.log(s)
    r2 = _regression_r2(x, _mean_rank_y(s.size), m, -m * np.log(s0))
    return WeibullFit(
        m=m, sigma0=s0, method="mle", strengths=s, r2=r2,
        m_unbiased=unbiasing_factor(s.size) * m,
        m_bounds=(m / q_hi, m / q_lo),
        sigma0_bounds=(s0 * np.exp(-t_hi / m), s0 * np.exp(-t_lo / m)),
        confidence=c, label=label,
    )
