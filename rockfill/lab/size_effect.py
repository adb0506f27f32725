"""Size hardening of particle strength: σ0 = k σ_ref (d/d_ref)^b (Eq. IV.5).

:func:`fit_size_hardening` fits the law on log–log axes from the characteristic strengths
of several size classes; :func:`size_effect_exponents` gives the Weibull predictions of the
exponent, −3/m for bulk (volume) fracture (McDowell & Amon 2000, Eq. IV.6) and −2/m for
surface fracture (Lim et al. 2004, Eq. IV.7); :func:`classify_size_effect` names the
strength of the effect by the thesis's bands (Ch. IV §2.3).

Sizes [m], strengths [Pa]; the exponent b is dimensionless and unit-free.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from rockfill.errors import InputError

__all__ = [
    "SizeHardeningFit", "SizeEffectExponents", "fit_size_hardening",
    "fit_size_hardening_from_fits", "size_effect_exponents", "classify_size_effect",
    "WEAK_LIMIT", "STRONG_LIMIT",
]

#: |b| below this: weak size effect (thesis Ch. IV §2.3).
WEAK_LIMIT = 0.4
#: |b| above this: strong size effect; in between (limits included): medium.
STRONG_LIMIT = 0.7


def classify_size_effect(b) -> str:
    """Name the size effect of an exponent b: ``"weak"``, ``"medium"`` or ``"strong"``.

    Bands of the thesis (Ch. IV §2.3): weak |b| < 0.4, medium 0.4 < |b| < 0.7, strong
    |b| > 0.7. The thesis leaves the limits themselves unassigned; here |b| = 0.4 and
    |b| = 0.7 count as medium (so ballast C of Table IV.1, b = −0.40, is medium).
    """
    b = float(b)
    if not np.isfinite(b):
        raise InputError("size-effect exponent must be finite", field="b", value=b)
    a = abs(b)
    if a < WEAK_LIMIT:
        return "weak"
    if a <= STRONG_LIMIT:
        return "medium"
    return "strong"


class SizeEffectExponents(NamedTuple):
    """Weibull predictions of the size-hardening exponent for a modulus m.

    Attributes
    ----------
    volume : float or ndarray
        −3/m, bulk fracture, σ0 ∝ d^(−3/m) (Eq. IV.6, Eq. II.30).
    surface : float or ndarray
        −2/m, surface fracture, σ0 ∝ d^(−2/m) (Eq. IV.7).
    """

    volume: float
    surface: float


def size_effect_exponents(m) -> SizeEffectExponents:
    """The exponents −3/m (Eq. IV.6) and −2/m (Eq. IV.7) for Weibull modulus ``m``.

    Parameters
    ----------
    m : float or array_like
        Weibull modulus [-], > 0.

    Returns
    -------
    SizeEffectExponents
        ``(volume=−3/m, surface=−2/m)``, floats or arrays like ``m``.

    Notes
    -----
    Reproduces the −3/m and −2/m columns of Table IV.1 from its m column.
    """
    arr = np.asarray(m, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InputError("Weibull modulus must be a finite positive number", field="m", value=m,
                         allowed="> 0")
    vol, surf = -3.0 / arr, -2.0 / arr
    if arr.ndim == 0:
        return SizeEffectExponents(float(vol), float(surf))
    return SizeEffectExponents(vol, surf)


@dataclass(frozen=True)
class SizeHardeningFit:
    """Fitted size-hardening law σ0 = k σ_ref (d/d_ref)^b (Eq. IV.5).

    Attributes
    ----------
    b : float
        Size-effect exponent [-] (negative: smaller is stronger).
    k : float
        Prefactor [-]: the fitted line gives k·σ_ref at d = d_ref.
    r2 : float
        R² of the log–log regression (1 for two points).
    d_ref : float
        Reference size [m].
    sigma_ref : float
        Reference strength [Pa].
    d, sigma0 : ndarray
        The data fitted [m], [Pa].
    """

    b: float
    k: float
    r2: float
    d_ref: float
    sigma_ref: float
    d: np.ndarray = field(repr=False)
    sigma0: np.ndarray = field(repr=False)

    @property
    def classification(self) -> str:
        """``"weak"``, ``"medium"`` or ``"strong"`` (:func:`classify_size_effect`)."""
        return classify_size_effect(self.b)

    def predict(self, d):
        """σ0 [Pa] at size ``d`` [m] by the fitted law."""
        return self.k * self.sigma_ref * (np.asarray(d, dtype=float) / self.d_ref) ** self.b

    def compare(self, m: float) -> dict:
        """The fitted b beside the Weibull predictions −3/m and −2/m for modulus ``m``
        (the columns of Table IV.1)."""
        e = size_effect_exponents(m)
        return {"m": float(m), "b": self.b, "-3/m": e.volume, "-2/m": e.surface,
                "b - (-3/m)": self.b - e.volume, "b - (-2/m)": self.b - e.surface}

    def plot(self, ax=None, *, unit: str = "MPa", m: float | None = None):
        """σ0 against d on log–log axes with the fitted line; with ``m`` given, also the
        slopes −3/m and −2/m through the reference point. Returns the Axes."""
        import matplotlib.pyplot as plt

        from rockfill.units import factor

        if ax is None:
            _, ax = plt.subplots()
        f = factor("stress", unit)
        ax.loglog(self.d * 1e3, self.sigma0 / f, "o", label="σ0 of each class")
        dd = np.geomspace(self.d.min(), self.d.max(), 50)
        ax.loglog(dd * 1e3, self.predict(dd) / f, "-",
                  label=f"b = {self.b:.2f}, k = {self.k:.3f}, R² = {self.r2:.3f} ({self.classification})")
        if m is not None:
            e = size_effect_exponents(m)
            s_ref = self.k * self.sigma_ref
            for slope, name in ((e.volume, "−3/m"), (e.surface, "−2/m")):
                ax.loglog(dd * 1e3, s_ref * (dd / self.d_ref) ** slope / f, "--", lw=0.8,
                          label=f"{name} = {slope:.2f}")
        ax.set_xlabel("particle size d [mm]")
        ax.set_ylabel(f"characteristic strength σ0 [{unit}]")
        plain_log_ticks(ax)
        ax.legend()
        return ax


def plain_log_ticks(ax):
    """Plain-number ticks on log axes that span less than a decade or two (the usual case
    for three size classes), where matplotlib would label only powers of ten."""
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator, ScalarFormatter

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        lo, hi = sorted(lim)
        if lo <= 0 or hi / lo > 100:
            continue
        ticks = [t for t in MaxNLocator(6).tick_values(lo, hi) if lo <= t <= hi and t > 0]
        axis.set_major_locator(FixedLocator(ticks))
        axis.set_minor_locator(NullLocator())
        fmt = ScalarFormatter()
        fmt.set_scientific(False)
        axis.set_major_formatter(fmt)


def fit_size_hardening(d, sigma0, d_ref=None, sigma_ref=None) -> SizeHardeningFit:
    """Fit σ0 = k σ_ref (d/d_ref)^b by least squares of ln σ0 on ln d (Eq. IV.5).

    Parameters
    ----------
    d : array_like
        Particle sizes of the classes [m] (e.g. average initial diameters d_av), > 0, at
        least two distinct.
    sigma0 : array_like
        Characteristic strengths of the classes [Pa], > 0.
    d_ref : float, optional
        Reference size [m]; default the smallest ``d``.
    sigma_ref : float, optional
        Reference strength [Pa]; default the ``sigma0`` of the class at ``d_ref`` if there is
        one, else the fitted line's value there (k = 1).

    Returns
    -------
    SizeHardeningFit
        ``b`` the slope on log–log axes, ``k`` = (fitted σ0 at d_ref)/σ_ref, ``r2``.

    Notes
    -----
    Eq. IV.5 (Lee 1992; Lim et al. 2004). b is the slope of log σ0 on log d, independent of
    d_ref, σ_ref, of the log base and of units; k only says how far the reference point lies
    from the line.
    """
    d = np.asarray(d, dtype=float).ravel()
    s = np.asarray(sigma0, dtype=float).ravel()
    if d.shape != s.shape:
        raise InputError("d and sigma0 must have the same length", field="sigma0",
                         value=f"{d.size} sizes, {s.size} strengths")
    for name, arr in (("d", d), ("sigma0", s)):
        bad = ~np.isfinite(arr) | (arr <= 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"{name} #{i + 1} must be a finite positive number", field=name,
                             value=float(arr[i]), allowed="> 0")
    if np.unique(d).size < 2:
        raise InputError("need at least two distinct sizes", field="d", value=d.tolist(),
                         allowed=">= 2 size classes")
    x, y = np.log(d), np.log(s)
    xc = x - x.mean()
    b = float(xc @ (y - y.mean()) / (xc @ xc))
    a = float(y.mean() - b * x.mean())
    res = y - (a + b * x)
    sst = (y - y.mean()) @ (y - y.mean())
    r2 = float(1.0 - (res @ res) / sst) if sst > 0 else 1.0
    if d_ref is None:
        d_ref = float(d.min())
    d_ref = float(d_ref)
    if not (np.isfinite(d_ref) and d_ref > 0):
        raise InputError("d_ref must be positive", field="d_ref", value=d_ref, allowed="> 0")
    line_at_ref = float(np.exp(a + b * np.log(d_ref)))
    if sigma_ref is None:
        hit = np.isclose(d, d_ref, rtol=1e-12, atol=0.0)
        sigma_ref = float(s[hit][0]) if hit.any() else line_at_ref
    sigma_ref = float(sigma_ref)
    if not (np.isfinite(sigma_ref) and sigma_ref > 0):
        raise InputError("sigma_ref must be positive", field="sigma_ref", value=sigma_ref, allowed="> 0")
    return SizeHardeningFit(b=b, k=line_at_ref / sigma_ref, r2=r2, d_ref=d_ref, sigma_ref=sigma_ref,
                            d=d, sigma0=s)


def fit_size_hardening_from_fits(fits, sizes, **kwargs) -> SizeHardeningFit:
    """Size hardening from per-class Weibull fits: σ0 of each fit against its size.

    Parameters
    ----------
    fits : dict of {class: WeibullFit} or sequence of WeibullFit
    sizes : dict of {class: float} or sequence of float
        Size of each class [m] (e.g. ``CrushingResult.summary()["d_av"]``).
    """
    if isinstance(fits, dict):
        keys = list(fits)
        try:
            d = [float(sizes[k]) for k in keys]
        except KeyError as exc:
            raise InputError("no size given for a class", field="sizes", value=exc.args[0],
                             allowed=", ".join(map(repr, keys))) from None
        s0 = [fits[k].sigma0 for k in keys]
    else:
        fits = list(fits)
        d = list(sizes)
        if len(d) != len(fits):
            raise InputError("one size per fit needed", field="sizes", value=f"{len(d)} for {len(fits)} fits")
        s0 = [f.sigma0 for f in fits]
    return fit_size_hardening(d, s0, **kwargs)
