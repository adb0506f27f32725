"""Vectorised Weibull estimators over many sample sets at once (regression, MLE, A²).

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds :func:`fit_weibull_lsq_batch`, :func:`fit_weibull_mle_batch` (ASTM C1239 likelihood
equation, safeguarded Newton) and the Anderson–Darling statistic on ``(n_sets, N)`` arrays: the
engines of the single fits and of the pivotal Monte Carlo. May touch :mod:`.law` only.
"""

from __future__ import annotations

import numpy as np

from rockfill.lab.weibull.law import _mean_rank_y

__all__ = ["fit_weibull_lsq_batch", "fit_weibull_mle_batch"]


def fit_weibull_lsq_batch(samples, *, _sorted: bool = False):
    """Thesis regression (Eq. IV.3) on many sets at once.

    Parameters
    ----------
    samples : array_like, shape (n_sets, N)
        Positive strengths, one set per row.

    Returns
    -------
    m : ndarray, shape (n_sets,)
    ln_sigma0 : ndarray, shape (n_sets,)
        Natural log of σ0 (log of the strengths' unit).
    """
    x = np.log(np.asarray(samples, dtype=float))
    if not _sorted:
        x = np.sort(x, axis=1)
    y = _mean_rank_y(x.shape[1])
    xc = x - x.mean(axis=1, keepdims=True)
    yc = y - y.mean()
    m = (xc @ yc) / np.einsum("ij,ij->i", xc, xc)
    ln_s0 = x.mean(axis=1) - y.mean() / m
    return m, ln_s0


# maximum likelihood (ASTM C1239)

def fit_weibull_mle_batch(samples, *, tol: float = 1e-12, max_iter: int = 100):
    """Maximum-likelihood ``m`` and ``σ0`` (location 0) of many sets at once.

    Solves the ASTM C1239 likelihood equation for m,
    ``Σ σ_i^m ln σ_i / Σ σ_i^m − (1/N) Σ ln σ_i − 1/m = 0``, then
    ``σ0 = [(1/N) Σ σ_i^m]^(1/m)``, by safeguarded Newton iterations on the whole
    ``(n_sets, N)`` array (the left side increases with m, so the root is unique and a
    bracket is kept; a step leaving the bracket is replaced by bisection).

    Parameters
    ----------
    samples : array_like, shape (n_sets, N)
        Positive strengths, one set per row (each with at least two distinct values).

    Returns
    -------
    m : ndarray, shape (n_sets,)
    sigma0 : ndarray, shape (n_sets,)
        In the unit of the samples.
    """
    lx = np.log(np.asarray(samples, dtype=float))
    if lx.ndim != 2:
        raise ValueError("samples must be 2-D (n_sets, N)")
    # shifting by the row maximum keeps exp(m z) in (0, 1]: no overflow for large m
    top = lx.max(axis=1)
    z = lx - top[:, None]
    zbar = z.mean(axis=1)
    sd = z.std(axis=1)
    m = np.pi / (np.sqrt(6.0) * sd)  # moment estimator of the log-Gumbel law: a close start
    lo = np.zeros_like(m)
    hi = np.full_like(m, np.inf)
    active = np.arange(m.size)
    for _ in range(max_iter):
        if active.size == 0:
            break
        ma, za = m[active], z[active]
        w = np.exp(ma[:, None] * za)
        sw = w.sum(axis=1)
        a = (w * za).sum(axis=1) / sw
        b = (w * za * za).sum(axis=1) / sw
        g = a - zbar[active] - 1.0 / ma
        dg = (b - a * a) + 1.0 / ma**2
        la = np.where(g < 0, ma, lo[active])
        ha = np.where(g >= 0, ma, hi[active])
        lo[active], hi[active] = la, ha
        new = ma - g / dg
        outside = (new < la) | (new > ha)
        new = np.where(outside, np.where(np.isfinite(ha), 0.5 * (la + ha), 2.0 * ma), new)
        done = (np.abs(new - ma) <= tol * ma) | (g == 0)
        m[active] = new
        active = active[~done]
    w = np.exp(m[:, None] * z)
    sigma0 = np.exp(top) * w.mean(axis=1) ** (1.0 / m)
    return m, sigma0


# goodness of fit

def _ad_statistic_batch(x_sorted: np.ndarray, m: np.ndarray, ln_s0: np.ndarray) -> np.ndarray:
    """A² of each sorted row against its own Weibull fit."""
    n = x_sorted.shape[1]
    # F = 1 − exp(−u), u = (x/σ0)^m; work with u so ln F and ln(1 − F) = −u stay accurate
    u = np.exp(m[:, None] * (np.log(x_sorted) - ln_s0[:, None]))
    ln_f = np.log(-np.expm1(-u))
    ln_1mf_rev = -u[:, ::-1]
    k = 2.0 * np.arange(1, n + 1) - 1.0
    return -n - ((ln_f + ln_1mf_rev) @ k) / n
