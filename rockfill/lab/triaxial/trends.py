"""Size effect of triaxial indexes: lines in d_M per σ3 and the two-level fits (Eqs. III.4, III.5, III.9).

Room: lab, drained triaxial tests (see :mod:`.triaxial`; numpy/pandas only, never dem).
Holds :class:`SizeTrendFit` (:func:`fit_size_trend`, :func:`fit_index_size_trend`) and
:class:`TwoLevelFit` (:func:`fit_two_level_trend`), with the reference size and pressure of
the thesis. May touch :mod:`.analysis` (the index names), :mod:`rockfill.errors`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.errors import InputError
from rockfill.lab.triaxial.analysis import _TABLE

__all__ = ["ATMOSPHERIC_PRESSURE", "REFERENCE_SIZE", "SizeTrendFit", "fit_size_trend", "fit_index_size_trend",
           "TwoLevelFit", "fit_two_level_trend"]

#: Atmospheric pressure p_a [Pa] as the thesis takes it in Eqs. III.4–III.5 ("100 kPa").
ATMOSPHERIC_PRESSURE = 100e3
#: Reference particle size d_r [m] of Eqs. III.1, III.4, III.5, III.9.
REFERENCE_SIZE = 1e-3


# size-effect fits

def _line_fit(x, y):
    slope, intercept = np.polyfit(x, y, 1)
    res = y - (slope * x + intercept)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / ss if ss > 0 else 1.0
    return float(slope), float(intercept), r2


@dataclass(frozen=True)
class SizeTrendFit:
    """Index linear in the maximum particle size, one line per confining stress.

    ``value = slope · d_M + intercept`` for each σ3 (thesis Figs. III.9a, III.10, III.11a, III.13).

    Attributes
    ----------
    quantity : str
        Name of the fitted index (e.g. ``"failure_deviator"``).
    levels : ndarray
        The σ3 levels [Pa], ascending.
    slope : ndarray
        d(value)/d(d_M) per level [value unit per m].
    intercept : ndarray
        Value at d_M = 0 per level [value unit].
    r2 : ndarray
        Coefficient of determination per level.
    max_size, confining_stress, values : ndarray
        The data fitted (SI).
    """

    quantity: str
    levels: np.ndarray
    slope: np.ndarray
    intercept: np.ndarray
    r2: np.ndarray
    max_size: np.ndarray
    confining_stress: np.ndarray
    values: np.ndarray

    def predict(self, max_size, level):
        """Value at d_M = ``max_size`` [m] on the line of σ3 = ``level`` [Pa] (one of ``levels``)."""
        k = np.flatnonzero(np.isclose(self.levels, level, rtol=1e-6))
        if not k.size:
            raise InputError("no fitted line at this confining stress", field="level", value=level,
                             allowed=", ".join(f"{s:g}" for s in self.levels))
        return self.slope[k[0]] * np.asarray(max_size, dtype=float) + self.intercept[k[0]]

    def plot(self, ax=None, *, value_scale: float = 1.0, value_label: str | None = None):
        """Data and fitted lines against d_M [mm], one colour per σ3."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        dd = np.linspace(0.0, self.max_size.max() * 1.05, 50)
        for s, k, b in zip(self.levels, self.slope, self.intercept):
            m = np.isclose(self.confining_stress, s, rtol=1e-6)
            pts, = ax.plot(self.max_size[m] * 1e3, self.values[m] * value_scale, "o",
                           label=f"σ3 = {s / 1e3:g} kPa")
            ax.plot(dd * 1e3, (k * dd + b) * value_scale, "--", color=pts.get_color())
        ax.set_xlabel("maximum particle size d_M [mm]")
        ax.set_ylabel(value_label or self.quantity)
        ax.legend(fontsize="small")
        return ax


def fit_size_trend(max_size, confining_stress, values, *, quantity: str = "value") -> SizeTrendFit:
    """Fit ``value = slope · d_M + intercept`` separately for each confining stress.

    Parameters
    ----------
    max_size : array_like
        d_M of each test [m], > 0.
    confining_stress : array_like
        σ3 of each test [Pa], > 0; tests within 1e-6 relative are one level.
    values : array_like
        The index of each test (SI); NaN entries are left out.
    quantity : str
        Name kept in the result.

    Returns
    -------
    SizeTrendFit

    Raises
    ------
    InputError
        Arrays of unequal length, non-positive sizes or stresses, or a level with fewer than two
        distinct sizes.
    """
    d = np.asarray(max_size, dtype=float).ravel()
    s = np.asarray(confining_stress, dtype=float).ravel()
    y = np.asarray(values, dtype=float).ravel()
    if not d.size == s.size == y.size:
        raise InputError("max_size, confining_stress and values must have equal length",
                         field=quantity, value=(d.size, s.size, y.size))
    keep = np.isfinite(y)
    d, s, y = d[keep], s[keep], y[keep]
    for name, a in (("max_size", d), ("confining_stress", s)):
        if not np.all(np.isfinite(a) & (a > 0)):
            bad = a[~(np.isfinite(a) & (a > 0))][0]
            raise InputError("must be positive and finite", field=name, value=float(bad), allowed="> 0")
    levels = []
    for v in np.sort(s):
        if not levels or not np.isclose(v, levels[-1], rtol=1e-6):
            levels.append(float(v))
    if not levels:
        raise InputError("no finite values to fit", field=quantity)
    slopes, inters, r2s = [], [], []
    for lev in levels:
        m = np.isclose(s, lev, rtol=1e-6)
        if np.unique(d[m]).size < 2:
            raise InputError("a size trend needs at least two sizes per confining stress",
                             field=quantity, value=f"{lev / 1e3:g} kPa",
                             allowed=">= 2 distinct d_M per level")
        k, b, r2 = _line_fit(d[m], y[m])
        slopes.append(k)
        inters.append(b)
        r2s.append(r2)
    return SizeTrendFit(quantity=quantity, levels=np.array(levels), slope=np.array(slopes),
                        intercept=np.array(inters), r2=np.array(r2s), max_size=d,
                        confining_stress=s, values=y)


def fit_index_size_trend(indexes, quantity: str = "failure_deviator") -> SizeTrendFit:
    """:func:`fit_size_trend` of one attribute of a set of :class:`TriaxialIndexes`.

    ``quantity`` is an attribute name (``"failure_deviator"``, ``"friction_angle"``,
    ``"secant_modulus"``, ``"failure_stress_ratio"``, ``"dilatancy_stress_ratio"``, ...);
    tests where it is None or NaN (no phase transformation) are left out.
    """
    indexes = list(indexes)
    if not indexes:
        raise InputError("no tests to fit", field=quantity)
    if not hasattr(indexes[0], quantity):
        raise InputError("unknown index", field="quantity", value=quantity,
                         allowed=", ".join(n for n in _TABLE if n not in ("max_size", "confining_stress",
                                                                           "failure_criterion")))
    vals = [np.nan if getattr(ix, quantity) is None else getattr(ix, quantity) for ix in indexes]
    return fit_size_trend([ix.max_size for ix in indexes], [ix.confining_stress for ix in indexes],
                          vals, quantity=quantity)


@dataclass(frozen=True)
class TwoLevelFit:
    """Size trend whose slope and intercept are linear in σ3/p_a (Eqs. III.4, III.5, III.9).

    ``value = scale · (a · d_M/d_r + b)`` with ``a = a0 + a1 · σ3/p_a`` and
    ``b = b0 + b1 · σ3/p_a``.

    Attributes
    ----------
    quantity : str
    a : tuple of float
        (a0, a1) of the size coefficient (a_f, a_E, a_B of the thesis) [-].
    b : tuple of float
        (b0, b1) of the intercept coefficient (b_f, b_E, b_B) [-].
    r2_a, r2_b : float
        Coefficient of determination of the two second-level lines.
    scale : float
        Unit of the value [value unit]: p_a/100 = 1 kPa for stresses and moduli (Eqs. III.4,
        III.5), 1 for dimensionless indexes (Eq. III.9).
    reference_size : float
        d_r [m].
    reference_pressure : float
        p_a [Pa].
    trend : SizeTrendFit
        The first-level fit.
    """

    quantity: str
    a: tuple
    b: tuple
    r2_a: float
    r2_b: float
    scale: float
    reference_size: float
    reference_pressure: float
    trend: SizeTrendFit

    def level_coefficients(self):
        """First-level (a, b) per σ3 level in the thesis's normalised units, arrays."""
        a = self.trend.slope * self.reference_size / self.scale
        b = self.trend.intercept / self.scale
        return a, b

    def predict(self, max_size, confining_stress):
        """Value [SI] at d_M [m] and σ3 [Pa] (arrays broadcast)."""
        x = np.asarray(confining_stress, dtype=float) / self.reference_pressure
        a = self.a[0] + self.a[1] * x
        b = self.b[0] + self.b[1] * x
        return self.scale * (a * np.asarray(max_size, dtype=float) / self.reference_size + b)

    def plot(self, axes=None):
        """First-level coefficients and the second-level lines against σ3/p_a (Figs. III.9b,c)."""
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(1, 2, figsize=(9, 3.5))
        x = self.trend.levels / self.reference_pressure
        xx = np.linspace(0.0, x.max() * 1.1, 50)
        for ax, coef, c, name in zip(axes, self.level_coefficients(), (self.a, self.b),
                                     ("slope a", "intercept b")):
            ax.plot(x, coef, "o")
            ax.plot(xx, c[0] + c[1] * xx, "--")
            ax.set_xlabel("σ3 / p_a [-]")
            ax.set_ylabel(f"{name} of {self.quantity}")
        return axes


def fit_two_level_trend(trend: SizeTrendFit, *, scale: float | None = None,
                        reference_size: float = REFERENCE_SIZE,
                        reference_pressure: float = ATMOSPHERIC_PRESSURE) -> TwoLevelFit:
    """Fit the slope and the intercept of a size trend linearly in σ3/p_a.

    Parameters
    ----------
    trend : SizeTrendFit
        First-level lines, at least two σ3 levels.
    scale : float, optional
        Unit of the value: default p_a/100 (= 1 kPa with p_a = 100 kPa), as Eqs. III.4, III.5
        write it; pass 1.0 for a dimensionless index such as B_r (Eq. III.9).
    reference_size : float
        d_r [m], default 1 mm.
    reference_pressure : float
        p_a [Pa], default 100 kPa.

    Returns
    -------
    TwoLevelFit

    Notes
    -----
    Eq. III.4: (σ1 − σ3)_f = (p_a/100)(a_f d_M/d_r + b_f); Eq. III.5: E_1 = (p_a/100)(a_E d_M/d_r
    + b_E); Eq. III.9: B_r = a_B d_M/d_r + b_B. The thesis fits the first-level slopes and
    intercepts linearly in σ3/p_a (Figs. III.9b,c, III.11b,c, III.20b,c) and takes p_a = 100 kPa
    ("atmospheric pressure, 100 kPa"), not 101.325 kPa. The second-level coefficients are not
    printed in the thesis.
    """
    if trend.levels.size < 2:
        raise InputError("a two-level fit needs at least two confining stresses", field="trend",
                         value=int(trend.levels.size), allowed=">= 2 levels")
    for name, v in (("reference_size", reference_size), ("reference_pressure", reference_pressure)):
        if not (np.isfinite(v) and v > 0):
            raise InputError("must be positive", field=name, value=v, allowed="> 0")
    scale = reference_pressure / 100.0 if scale is None else float(scale)
    if not (np.isfinite(scale) and scale > 0):
        raise InputError("must be positive", field="scale", value=scale, allowed="> 0")
    x = trend.levels / reference_pressure
    a_lev = trend.slope * reference_size / scale
    b_lev = trend.intercept / scale
    a1, a0, r2a = _line_fit(x, a_lev)
    b1, b0, r2b = _line_fit(x, b_lev)
    return TwoLevelFit(quantity=trend.quantity, a=(a0, a1), b=(b0, b1), r2_a=r2a, r2_b=r2b,
                       scale=scale, reference_size=reference_size,
                       reference_pressure=reference_pressure, trend=trend)
