"""Fractal dimension of a gradation, by mass (Eq. III.6 / V.18) or by count (Eq. V.19).

A fractal gradation has ``F(d) = (d/d_M)^(3−D)`` passing by mass, equivalently
``N_cum(d) ∝ d^(−D)`` particles not smaller than ``d``. Fits from a sieve curve
(:func:`fractal_dimension_mass`) or from a list of particle sizes
(:func:`fractal_dimension_count`), the ultimate fractal curve (:func:`fractal_gradation`) and
the size range where a crushed population has developed its fractal part
(:func:`developed_size_range`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.errors import InputError
from rockfill.lab.gradation import _TOL, Gradation, _ro


@dataclass(frozen=True, eq=False)
class FractalFit:
    """Fractal dimension from a log–log regression.

    Attributes
    ----------
    D : float
        Fractal dimension [-].
    slope, intercept : float
        Of the regression line in natural logs (``ln y = intercept + slope ln x``).
    r2 : float
        Coefficient of determination of the log–log regression.
    d_range : tuple of float
        Sizes [m] of the smallest and largest point used.
    n_points : int
    basis : str
        ``"mass"`` (Eq. III.6: ``y = F``, ``x = d/d_M``, D = 3 − slope) or ``"count"``
        (Eq. V.19: ``y = N_cum``, ``x = d``, D = −slope).
    x, y : ndarray
        The points fitted (for the plot).
    """

    D: float
    slope: float
    intercept: float
    r2: float
    d_range: tuple
    n_points: int
    basis: str
    x: np.ndarray
    y: np.ndarray

    def plot(self, ax=None):
        """Points and fitted line on log–log axes; return the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ax.loglog(self.x, self.y, "o", ms=3, label="data")
        xx = np.geomspace(self.x.min(), self.x.max(), 50)
        ax.loglog(xx, np.exp(self.intercept) * xx**self.slope, "-", label=f"D = {self.D:.3f}")
        ax.set_xlabel("d / d_M [-]" if self.basis == "mass" else "d [m]")
        ax.set_ylabel("F [-]" if self.basis == "mass" else "N_cum [-]")
        ax.legend()
        return ax


def _loglog_fit(x, y):
    lx, ly = np.log(x), np.log(y)
    if np.unique(lx).size < 2:
        raise InputError("too few points for a log-log fit", field="d_range", value=int(lx.size),
                         allowed="at least 2 distinct sizes")
    slope, intercept = np.polyfit(lx, ly, 1)
    res = ly - (intercept + slope * lx)
    tot = ly - ly.mean()
    ss = float(tot @ tot)
    r2 = 1.0 - float(res @ res) / ss if ss > 0 else 1.0
    return float(slope), float(intercept), r2


def _range_mask(d, d_range):
    if d_range is None:
        return np.ones(d.shape, bool)
    lo, hi = (float(v) for v in d_range)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo <= 0 or hi <= lo:
        raise InputError("bad size range", field="d_range", value=d_range, allowed="0 < d_lo < d_hi [m]")
    return (d >= lo * (1 - 1e-12)) & (d <= hi * (1 + 1e-12))


def fractal_dimension_mass(grad: Gradation, d_range=None) -> FractalFit:
    """Fractal dimension D from percent passing, ``F(d) = (d/d_M)^(3−D)``.

    Regresses ln F on ln(d/d_M) over the sieves with 0 < F and d ≤ d_M (the points above
    d_M all pass 100 % and carry no information), optionally only those in ``d_range``.

    Parameters
    ----------
    grad : Gradation
    d_range : (float, float), optional
        Smallest and largest size [m] to fit (inclusive).

    Returns
    -------
    FractalFit
        ``D = 3 − slope``; the intercept is free (0 for an exact fractal curve).

    Notes
    -----
    Eq. III.6 (and V.18), after Tyler & Wheatcraft (1989).

    Examples
    --------
    >>> round(fractal_dimension_mass(fractal_gradation(0.06, D=2.5)).D, 6)
    2.5
    """
    d_max = grad.d_max
    keep = (grad.passing > _TOL) & (grad.sizes <= d_max * (1 + 1e-12)) & _range_mask(grad.sizes, d_range)
    d, f = grad.sizes[keep], grad.passing[keep] / 100.0
    if d.size < 2:
        raise InputError("too few points for a fractal fit", field=grad.name or "d_range", value=int(d.size),
                         allowed="at least 2 sieves with 0 < passing, d <= d_M")
    x = d / d_max
    slope, intercept, r2 = _loglog_fit(x, f)
    return FractalFit(3.0 - slope, slope, intercept, r2, (float(d.min()), float(d.max())), int(d.size),
                      "mass", _ro(x), _ro(f))


def fractal_dimension_count(diameters, d_range=None) -> FractalFit:
    """Fractal dimension D from particle counts, ``N_cum(d) ∝ d^(−D)``.

    ``N_cum(d)`` is the number of particles not smaller than ``d``, evaluated at each
    distinct particle diameter; ln N_cum is regressed on ln d.

    Parameters
    ----------
    diameters : array_like
        Particle diameters [m].
    d_range : (float, float), optional
        Sizes [m] to fit (inclusive). The few largest particles make a noisy tail; a
        range that stops short of it gives a steadier D.

    Returns
    -------
    FractalFit
        ``D = −slope``.

    Notes
    -----
    Eq. V.19 (Turcotte, 1986).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> d = 1e-3 * rng.random(50_000) ** (-1 / 2.5)  # N(>d) ∝ d^-2.5
    >>> round(fractal_dimension_count(d, d_range=(1e-3, 1e-2)).D, 1)
    2.5
    """
    d = np.asarray(diameters, dtype=float).ravel()
    if d.size == 0:
        raise InputError("no particles", field="diameters")
    bad = ~(np.isfinite(d) & (d > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError("particle diameter must be positive and finite", field="diameters", row=i + 1,
                         value=float(d[i]), allowed="> 0")
    s = np.sort(d)
    u, first = np.unique(s, return_index=True)
    ncum = s.size - first  # particles with size >= u
    keep = _range_mask(u, d_range)
    u, ncum = u[keep], ncum[keep].astype(float)
    if u.size < 2:
        raise InputError("too few points for a fractal fit", field="d_range", value=int(u.size),
                         allowed="at least 2 distinct sizes")
    slope, intercept, r2 = _loglog_fit(u, ncum)
    return FractalFit(-slope, slope, intercept, r2, (float(u.min()), float(u.max())), int(u.size),
                      "count", _ro(u), _ro(ncum))


def fractal_gradation(d_max: float, D: float = 2.7, d_min: float = 0.074e-3, n: int = 50,
                      name: str = "") -> Gradation:
    """The (ultimate) fractal gradation ``F(d) = 100 (d/d_M)^(3−D)`` on ``n`` log-spaced sieves.

    Parameters
    ----------
    d_max : float
        Largest size d_M [m].
    D : float
        Fractal dimension, < 3 (2.7 for the ultimate gradation of the thesis's rockfill).
    d_min : float
        Smallest sieve [m] (default 0.074 mm, Hardin's floor); the curve is truncated there,
        not forced to 0.
    n : int
        Number of sieves (≥ 2).

    Notes
    -----
    Eq. III.6 / V.18; D = 2.7 from Xiao et al. (2020) as adopted in Ch. III §6.1.
    """
    d_max, D, d_min = float(d_max), float(D), float(d_min)
    if not np.isfinite(d_max) or d_max <= 0:
        raise InputError("d_max must be positive", field="d_max", value=d_max, allowed="> 0")
    if not np.isfinite(D) or D >= 3:
        raise InputError("fractal dimension must be below 3", field="D", value=D, allowed="< 3")
    if not np.isfinite(d_min) or d_min <= 0 or d_min >= d_max:
        raise InputError("d_min must be in (0, d_max)", field="d_min", value=d_min, allowed=f"0 < d_min < {d_max:g}")
    if int(n) < 2:
        raise InputError("too few sieves", field="n", value=n, allowed=">= 2")
    d = np.geomspace(d_min, d_max, int(n))
    d[-1] = d_max
    return Gradation(d, np.minimum(100.0 * (d / d_max) ** (3.0 - D), 100.0), name or f"fractal D={D:g}")


def developed_size_range(diameters, *, top: float, ratio: float = 2.0 ** (1.0 / 3.0)) -> tuple:
    """Sizes over which a crushed population has developed: the "right-hand section" of N_cum.

    Counts the particles below ``top`` in geometric size classes of width ``ratio`` (the
    classes hang down from ``top``) and returns ``(lower edge of the most numerous class,
    top)``. Above that class each smaller class holds more particles than the one above it, as
    a fractal population must (a class of width ``ratio`` holds ∝ d^(−D) particles); below it
    the counts fall, i.e. breakage has not yet filled the small sizes.

    Parameters
    ----------
    diameters : array_like
        Particle diameters [m].
    top : float
        Upper end [m], e.g. the smallest initial size, so that the unbroken particles of a
        uniform sample (a step in N_cum, not part of the fractal) stay out.
    ratio : float
        Width of a size class, > 1. The default 2^(1/3) is one generation of the two-fragment
        replacement rule (each fragment has 2^(−1/3) of its parent's diameter), so each class
        holds one generation.

    Returns
    -------
    (float, float)
        ``d_range`` for :func:`fractal_dimension_count` [m].

    Notes
    -----
    Thesis Ch. V §4.2 (Fig. V.13b): "the right-hand sections of the PSDs become linear with the
    slope close to the fractal dimension ... The left-hand section still diverges ... since the
    breakage of small particles has still not been well developed." This function makes "right
    hand" a rule rather than a choice of axis range.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> d = 1e-3 * rng.random(20_000) ** (-1 / 2.5)              # fractal above 1 mm
    >>> d = np.concatenate([d, rng.uniform(0.5e-3, 1e-3, 300)])  # an undeveloped tail below
    >>> lo, hi = developed_size_range(d, top=8e-3)
    >>> round(lo * 1e3, 2), hi * 1e3
    (1.0, 8.0)
    """
    d = np.asarray(diameters, dtype=float).ravel()
    top, ratio = float(top), float(ratio)
    if not (np.isfinite(top) and top > 0):
        raise InputError("top size must be positive", field="top", value=top, allowed="> 0 [m]")
    if not (np.isfinite(ratio) and ratio > 1):
        raise InputError("size-class ratio must exceed 1", field="ratio", value=ratio, allowed="> 1")
    d = d[np.isfinite(d) & (d > 0) & (d < top)]
    if d.size < 2:
        raise InputError("fewer than 2 particles below the top size", field="diameters", value=int(d.size),
                         allowed=f">= 2 particles below {top:g} m")
    k = np.floor(np.log(top / d) / np.log(ratio)).astype(np.int64)  # class 0 just below top
    counts = np.bincount(k)
    peak = int(np.argmax(counts))
    return (top / ratio ** (peak + 1), top)
