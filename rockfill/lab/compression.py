"""One-dimensional (oedometer) compression: NCL, yield stress, post-yield slope, E_s.

From a :class:`~rockfill.records.CompressionRecord` (lab table read by
:func:`read_compression_records`, or a virtual oedometer test; :func:`compression_records_table`
writes records back in that table's layout): the normal compression line
e–σ_v on log–log axes (thesis Figs. V.9b, V.12b, V.16b), the yield stress at maximum curvature
(:func:`find_yield_point`), the post-yield slope by regression (:func:`fit_post_yield_slope`)
and its prediction 1/(2b), b = 3/m, from the size-hardening law (Eq. V.17,
:func:`post_yield_slope_prediction`), and the modulus of compressibility E_s = Δσ_v/Δε_v per
load step (:func:`compressibility_modulus`). :func:`analyse_compression` gives all at once.

All quantities SI: stresses [Pa], strains as fractions, compression positive.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from rockfill.errors import InputError
from rockfill.lab.io import Column, read_table
from rockfill.records import CompressionRecord

_COLUMNS = [
    Column("test_id"),
    Column("vertical_stress", "stress", "kPa", positive=True),
    Column("void_ratio", "strain", "-", positive=True),
    Column("vertical_strain", "strain", "%", required=False),
]

#: Methods of :func:`find_yield_point`.
YIELD_METHODS = ("smooth-bilinear", "spline", "bilinear")
#: Plots on which :func:`find_yield_point` looks for the maximum curvature.
YIELD_AXES = ("loglog", "semilog")


# --------------------------------------------------------------------------------------------
# reading

def compression_records_table(records) -> pd.DataFrame:
    """Compression records as the long table :func:`read_compression_records` reads, in SI.

    Columns ``test_id, vertical_stress [Pa], void_ratio, vertical_strain [-]``, one row per
    load step: a virtual oedometer test written so goes through ``rockfill lab compression``
    as a measured one does.
    """
    cols = ["test_id", "vertical_stress [Pa]", "void_ratio", "vertical_strain [-]"]
    parts = [pd.DataFrame(dict(zip(cols, (str(r.test_id), r.vertical_stress, r.void_ratio, r.vertical_strain))))
             for r in records]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


def read_compression_records(path) -> list[CompressionRecord]:
    """Read oedometer loading curves from a long table (CSV or Excel), one row per load step.

    Parameters
    ----------
    path : str or Path
        Table with columns ``test_id, vertical_stress [kPa], void_ratio`` and optionally
        ``vertical_strain [%]`` (compression positive; derived from the void ratio if absent).
        A header without brackets is taken in the unit shown here.

    Returns
    -------
    list of CompressionRecord
        One per ``test_id`` in order of first appearance, in SI.

    Raises
    ------
    InputError
        Missing column, unknown unit, empty or non-finite value, non-positive stress or void
        ratio, stress not increasing within a test (loading branch only), fewer than 3 steps.
    """
    src = Path(path).name
    df = read_table(path, _COLUMNS)
    has_strain = "vertical_strain" in df.columns
    out = []
    for test_id, rows in df.groupby("test_id", sort=False):
        rownum = rows.index.to_numpy() + 1
        if len(rows) < 3:
            raise InputError("a test needs at least 3 load steps", source=src, row=int(rownum[0]),
                             field="test_id", value=test_id, allowed=">= 3 rows per test")
        s = rows["vertical_stress"].to_numpy()
        step = np.flatnonzero(np.diff(s) <= 0)
        if step.size:
            k = step[0] + 1
            raise InputError(f"vertical stress not increasing in test {test_id!r}", source=src,
                             row=int(rownum[k]), field="vertical_stress", value=float(s[k] / 1e3),
                             allowed=f"> {s[k - 1] / 1e3:g} kPa (previous row; loading branch only)")
        out.append(CompressionRecord(
            test_id=str(test_id), vertical_stress=s, void_ratio=rows["void_ratio"].to_numpy(),
            vertical_strain=rows["vertical_strain"].to_numpy() if has_strain else None,
            origin="lab", meta={"source": src},
        ))
    return out


def _record_iv(record: CompressionRecord, min_points: int = 3):
    src = record.test_id or "<record>"
    s, e = record.vertical_stress, record.void_ratio
    if s.size < min_points:
        raise InputError("too few load steps", source=src, field="vertical_stress",
                         value=int(s.size), allowed=f">= {min_points}")
    for name, a in (("vertical_stress", s), ("void_ratio", e), ("vertical_strain", record.vertical_strain)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError("not a finite number", source=src, row=int(bad[0]) + 1, field=name,
                             value=float(a[bad[0]]), allowed="finite numbers")
    for name, a in (("vertical_stress", s), ("void_ratio", e)):
        bad = np.flatnonzero(a <= 0)
        if bad.size:
            raise InputError("must be positive (log axes)", source=src, row=int(bad[0]) + 1,
                             field=name, value=float(a[bad[0]]), allowed="> 0")
    step = np.flatnonzero(np.diff(s) <= 0)
    if step.size:
        k = int(step[0]) + 1
        raise InputError("vertical stress not increasing", source=src, row=k + 1,
                         field="vertical_stress", value=float(s[k]),
                         allowed=f"> {s[k - 1]:g} Pa (previous step; loading branch only)")


# --------------------------------------------------------------------------------------------
# yield at maximum curvature

@dataclass(frozen=True)
class YieldPoint:
    """Yield point of a compression curve.

    Attributes
    ----------
    stress : float
        σ_y [Pa], where the compression curve bends most (maximum curvature).
    void_ratio : float
        e_y [-] on the smoothed curve at σ_y.
    curvature : float
        The maximum curvature [1/decade] of log10 e (``axes="loglog"``) or e
        (``axes="semilog"``) against log10 σ_v.
    method : str
        One of :data:`YIELD_METHODS`.
    pre_slope, post_slope : float
        −d log e/d log σ_v (log–log) or −de/d log σ_v (semi-log, the compression index) of
        the two branches of the smooth-bilinear or bilinear fit (NaN for ``"spline"``).
    axes : str
        One of :data:`YIELD_AXES`.
    """

    stress: float
    void_ratio: float
    curvature: float
    method: str
    pre_slope: float = float("nan")
    post_slope: float = float("nan")
    axes: str = "loglog"


def _curvature(d1, d2):
    # bending toward steeper descent (the yield knee) is d2 < 0 for y = log e decreasing
    return -d2 / (1.0 + d1 * d1) ** 1.5


def _bilinear(x, y):
    """Continuous two-segment fit; breakpoint scanned on a fine grid between the 2nd and n−1th points."""
    n = x.size
    best = None
    for xb in np.linspace(x[1], x[-2], 400):
        a = np.column_stack([np.ones(n), -(x - xb), -np.maximum(0.0, x - xb)])
        coef = np.linalg.lstsq(a, y, rcond=None)[0]
        r = y - a @ coef
        sse = float(r @ r)
        if best is None or sse < best[0]:
            best = (sse, coef, xb)
    _, (c, s1, ds), xb = best
    return float(c), float(s1), float(s1 + ds), float(xb)


def _smooth_bilinear_model(p, x):
    c, s1, s2, xb, logw = p
    w = np.exp(logw)
    return c - s1 * (x - xb) - (s2 - s1) * w * np.logaddexp(0.0, (x - xb) / w)


def find_yield_point(record: CompressionRecord, *, method: str = "smooth-bilinear",
                     smoothing: float | None = None, axes: str = "loglog") -> YieldPoint:
    """Yield stress at the maximum curvature of the compression curve.

    Parameters
    ----------
    record : CompressionRecord
        Loading branch, σ_v strictly increasing, at least 6 steps.
    method : {"smooth-bilinear", "spline", "bilinear"}
        How the curvature is estimated (see Notes).
    axes : {"loglog", "semilog"}
        The plot whose bend is sought: log e against log σ_v (Figs. V.9b, V.12b, V.16b) or e
        against log σ_v (the classic e–log σ plot of Casagrande and of McDowell & Humphreys
        2002, whose "maximum curvature at σ_v/σ_0 ≈ 0.1–0.3" the thesis quotes for Fig. V.17b).
        Where the compression index −de/d log σ_v settles after yield while the log–log slope
        keeps growing (e falls, so the same Δe is a larger Δ log e), the semi-log knee lies at a
        lower stress than the log–log one.
    smoothing : float, optional
        ``lam`` of the smoothing spline (``"spline"`` only); None chooses it by generalised
        cross-validation.

    Returns
    -------
    YieldPoint

    Raises
    ------
    InputError
        Bad record, unknown method, or a curve that never steepens (no yield in the range).

    Notes
    -----
    Curvature κ = −y''/(1 + y'²)^{3/2} of y = log10 e (``"loglog"``; y = e for
    ``"semilog"``) against x = log10 σ_v, i.e. on a plot with equal units per decade on both
    axes. κ depends on this choice of axes; ln on both axes gives the same location only where
    y' is small. On a simulated d_n = 2.5 mm NCL (30 kPa → 16 MPa) the log–log knee lies at
    5.8 MPa and the semi-log one at 2.3 MPa, the first breakages at 1.4 MPa.

    - ``"smooth-bilinear"`` (default): least-squares fit of two straight branches joined by a
      softplus of width w (in decades), y = c − s1 (x − x_b) − (s2 − s1) w ln(1 + e^{(x − x_b)/w}),
      started from the best bilinear fit; σ_y is the maximum of κ of the fitted curve. Five
      parameters, so it works from ~6 to hundreds of steps and averages noise out; with a sharp
      knee (w → 0) it tends to the bilinear intersection. For this model the maximum of κ lies
      slightly below x_b, because y' grows through the knee (≈ 0.96 σ_b for slopes 0.02 → 0.54,
      w = 0.1).
    - ``"spline"``: GCV smoothing spline (:func:`scipy.interpolate.make_smoothing_spline`),
      κ from its derivatives. Model-free but needs the knee to be sampled: with a doubling load
      sequence (~0.3 decade per step) it can miss σ_y by tens of percent; use it with dense
      records (simulations, ≳ 30 points).
    - ``"bilinear"``: intersection of two straight lines (Casagrande-like construction for
      sparse data); curvature reported as inf.
    """
    if method not in YIELD_METHODS:
        raise InputError("unknown yield method", field="method", value=method,
                         allowed=", ".join(YIELD_METHODS))
    if axes not in YIELD_AXES:
        raise InputError("unknown axes for the yield point", field="axes", value=axes,
                         allowed=", ".join(YIELD_AXES))
    _record_iv(record, min_points=6)
    x = np.log10(record.vertical_stress)
    e_of = (lambda v: 10.0 ** v) if axes == "loglog" else (lambda v: v)
    y = np.log10(record.void_ratio) if axes == "loglog" else np.asarray(record.void_ratio, dtype=float)
    src = record.test_id or "<record>"
    grid = np.linspace(x[0], x[-1], 4001)
    pre = post = float("nan")
    if method == "bilinear":
        c, s1, s2, xb = _bilinear(x, y)
        if not s2 - s1 > 1e-3:
            raise InputError("no yield: the compression curve does not steepen", source=src,
                             field="void_ratio")
        return YieldPoint(stress=float(10 ** xb), void_ratio=float(e_of(c)), curvature=float("inf"),
                          method=method, pre_slope=s1, post_slope=s2, axes=axes)
    if method == "spline":
        from scipy.interpolate import make_smoothing_spline

        spl = make_smoothing_spline(x, y, lam=smoothing)
        yy, d1, d2 = spl(grid), spl.derivative(1)(grid), spl.derivative(2)(grid)
    else:
        c, s1, s2, xb = _bilinear(x, y)
        span = x[-1] - x[0]
        lo = [-np.inf, -np.inf, -np.inf, x[0], np.log(1e-3 * span)]
        hi = [np.inf, np.inf, np.inf, x[-1], np.log(0.5 * span)]
        best = None
        # a few starting widths: the cost has local minima when the knee lies between steps
        for w0 in (0.01 * span, 0.05 * span, 0.2 * span):
            r = least_squares(lambda p: _smooth_bilinear_model(p, x) - y, [c, s1, s2, xb, np.log(w0)],
                              bounds=(lo, hi))
            if best is None or r.cost < best.cost:
                best = r
        p = best.x
        pre, post = float(p[1]), float(p[2])
        yy = _smooth_bilinear_model(p, grid)
        d1 = np.gradient(yy, grid)
        d2 = np.gradient(d1, grid)
    kappa = _curvature(d1, d2)
    i = int(np.argmax(kappa))
    # a slope change below 1e-3 per decade is a straight line within fitting noise
    if not kappa[i] > 0 or (method == "smooth-bilinear" and not post - pre > 1e-3):
        raise InputError("no yield: the compression curve does not steepen", source=src,
                         field="void_ratio")
    return YieldPoint(stress=float(10 ** grid[i]), void_ratio=float(e_of(yy[i])),
                      curvature=float(kappa[i]), method=method, pre_slope=pre, post_slope=post, axes=axes)


def yield_stress(record: CompressionRecord, **kwargs) -> float:
    """σ_y [Pa] at maximum curvature; keywords as :func:`find_yield_point`."""
    return find_yield_point(record, **kwargs).stress


# --------------------------------------------------------------------------------------------
# post-yield slope

def post_yield_slope_prediction(m: float | None = None, *, exponent: float | None = None) -> float:
    """Post-yield slope 1/(2b) of the NCL predicted from the Weibull modulus, b = 3/m.

    Parameters
    ----------
    m : float
        Weibull modulus of particle strength [-], > 0.
    exponent : float, optional
        Instead of ``m``: a measured size-effect exponent of ``σ_0 ∝ d^exponent`` (Eq. IV.5),
        < 0; then ``b = −exponent``.

    Returns
    -------
    float
        −d log e / d log σ_v = 1/(2b) = m/6 [-].

    Notes
    -----
    Eq. V.17 (McDowell & de Bono 2013): log e = log e_y − (1/(2b)) log(σ/σ_y), with the
    size-hardening exponent b = 3/m of Eq. V.12. The thesis: m = 3.24, b = 0.93, slope 0.54.

    Examples
    --------
    >>> round(post_yield_slope_prediction(3.24), 2)
    0.54
    >>> round(post_yield_slope_prediction(exponent=-0.5), 2)
    1.0
    """
    if (m is None) == (exponent is None):
        raise InputError("give the Weibull modulus m or the size-effect exponent, not both", field="m",
                         value=f"m={m}, exponent={exponent}", allowed="one of the two")
    if exponent is not None:
        x = float(exponent)
        if not (np.isfinite(x) and x < 0):
            raise InputError("size-effect exponent must be negative (smaller particles stronger)",
                             field="exponent", value=exponent, allowed="< 0")
        return 1.0 / (2.0 * -x)
    m = float(m)
    if not (np.isfinite(m) and m > 0):
        raise InputError("Weibull modulus must be positive", field="m", value=m, allowed="> 0")
    b = 3.0 / m
    return 1.0 / (2.0 * b)


@dataclass(frozen=True)
class PostYieldFit:
    """Straight line log10 e = log10 e_y − slope · log10(σ_v/σ_y) fitted above yield (Eq. V.17).

    Attributes
    ----------
    slope : float
        −d log e / d log σ_v [-] (positive for a compressing sample).
    yield_stress : float
        σ_y [Pa] used as reference.
    yield_void_ratio : float
        e_y [-] of the fitted line at σ_y.
    stress_range : tuple of float
        (lower, upper) σ_v [Pa] of the steps used.
    n_points : int
    r2 : float
    """

    slope: float
    yield_stress: float
    yield_void_ratio: float
    stress_range: tuple
    n_points: int
    r2: float

    def predict(self, stress):
        """Void ratio e [-] on the fitted line at σ_v = ``stress`` [Pa]."""
        s = np.asarray(stress, dtype=float)
        return self.yield_void_ratio * (s / self.yield_stress) ** (-self.slope)


def fit_post_yield_slope(record: CompressionRecord, *, stress_range: tuple | None = None,
                         yield_point: YieldPoint | None = None, start_factor: float = 2.0) -> PostYieldFit:
    """Regression of log e on log σ_v over the post-yield part of the curve.

    Parameters
    ----------
    record : CompressionRecord
    stress_range : (float, float), optional
        σ_v range [Pa] of the steps used (inclusive). Default: from ``start_factor`` · σ_y to the
        last step, falling back to σ_y onward when that leaves fewer than 3 steps.
    yield_point : YieldPoint, optional
        Reference yield; found by :func:`find_yield_point` if omitted.
    start_factor : float
        Where the default range starts, in multiples of σ_y (≥ 1). The NCL bends over a finite
        range and only *approaches* the slope 1/(2b) (thesis Ch. V §4.2), so steps right at yield
        lower the fitted slope; 2 σ_y skips most of the knee.

    Returns
    -------
    PostYieldFit

    Notes
    -----
    Eq. V.17. Compare ``slope`` with :func:`post_yield_slope_prediction`.
    """
    _record_iv(record)
    src = record.test_id or "<record>"
    if not (np.isfinite(start_factor) and start_factor >= 1.0):
        raise InputError("start factor must be >= 1", field="start_factor", value=start_factor,
                         allowed=">= 1")
    yp = find_yield_point(record) if yield_point is None else yield_point
    s, e = record.vertical_stress, record.void_ratio
    if stress_range is None:
        lo = start_factor * yp.stress
        if np.count_nonzero(s >= lo) < 3:
            lo = yp.stress
        hi = float(s[-1])
    else:
        lo, hi = (float(v) for v in stress_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise InputError("stress range must be 0 < lower < upper", source=src,
                             field="stress_range", value=(lo, hi))
    m = (s >= lo * (1 - 1e-12)) & (s <= hi * (1 + 1e-12))
    if np.count_nonzero(m) < 3:
        raise InputError("fewer than 3 steps in the post-yield range", source=src,
                         field="stress_range", value=(lo, hi), allowed=">= 3 steps")
    x, y = np.log10(s[m]), np.log10(e[m])
    k, c = np.polyfit(x, y, 1)
    r = y - (k * x + c)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(r @ r) / ss if ss > 0 else 1.0
    ey = 10 ** (c + k * np.log10(yp.stress))
    return PostYieldFit(slope=float(-k), yield_stress=yp.stress, yield_void_ratio=float(ey),
                        stress_range=(float(s[m][0]), float(s[m][-1])), n_points=int(m.sum()), r2=r2)


# --------------------------------------------------------------------------------------------
# modulus of compressibility

@dataclass(frozen=True)
class CompressibilityModulus:
    """Modulus of compressibility E_s = Δσ_v/Δε_v of each load step.

    Attributes
    ----------
    stress_lower, stress_upper : ndarray
        σ_v at the start and end of each step [Pa].
    modulus : ndarray
        E_s of each step [Pa]; NaN where the step gives no strain (Δε_v ≤ 0).
    """

    stress_lower: np.ndarray
    stress_upper: np.ndarray
    modulus: np.ndarray

    @property
    def stress_mid(self) -> np.ndarray:
        """Geometric mean stress of each step [Pa] (the natural midpoint on log axes)."""
        return np.sqrt(self.stress_lower * self.stress_upper)

    def plot(self, ax=None):
        """E_s [MPa] against σ_v [kPa] on log axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ax.loglog(self.stress_mid / 1e3, self.modulus / 1e6, "o-")
        ax.set_xlabel("vertical stress σ_v [kPa]")
        ax.set_ylabel("modulus of compressibility E_s [MPa]")
        return ax


def compressibility_modulus(record: CompressionRecord) -> CompressibilityModulus:
    """E_s = Δσ_v/Δε_v per load step (the slope of the σ_v–ε_v curve, thesis Ch. V §4.2).

    Parameters
    ----------
    record : CompressionRecord
        ``vertical_strain`` is used (derived from e as (e0 − e)/(1 + e0) if not given).

    Returns
    -------
    CompressibilityModulus
    """
    _record_iv(record, min_points=2)
    s, ev = record.vertical_stress, record.vertical_strain
    ds, de = np.diff(s), np.diff(ev)
    with np.errstate(divide="ignore", invalid="ignore"):
        mod = np.where(de > 0, ds / de, np.nan)
    return CompressibilityModulus(stress_lower=s[:-1].copy(), stress_upper=s[1:].copy(), modulus=mod)


# --------------------------------------------------------------------------------------------
# all together, and the NCL figure

@dataclass(frozen=True)
class CompressionAnalysis:
    """Yield, post-yield slope and E_s of one compression curve, with its NCL plot.

    Attributes
    ----------
    record : CompressionRecord
    yield_point : YieldPoint
    post_yield : PostYieldFit
    moduli : CompressibilityModulus
    predicted_slope : float or None
        1/(2b) of Eq. V.17 when a Weibull modulus was given.
    """

    record: CompressionRecord = field(repr=False)
    yield_point: YieldPoint
    post_yield: PostYieldFit
    moduli: CompressibilityModulus = field(repr=False)
    predicted_slope: float | None = None

    def plot(self, ax=None, *, scale: str = "loglog"):
        """NCL with the yield point, the fitted post-yield line and the Eq. V.17 slope."""
        ax = plot_ncl([self.record], ax=ax, scale=scale)
        yp, pf = self.yield_point, self.post_yield
        ax.plot(yp.stress / 1e3, yp.void_ratio, "kv", label=f"yield σ_y = {yp.stress / 1e3:.3g} kPa")
        ss = np.geomspace(pf.yield_stress, self.record.vertical_stress[-1], 20)
        ax.plot(ss / 1e3, pf.predict(ss), "k-", lw=0.8, label=f"post-yield slope {pf.slope:.3f}")
        if self.predicted_slope is not None:
            ax.plot(ss / 1e3, pf.yield_void_ratio * (ss / pf.yield_stress) ** (-self.predicted_slope),
                    "k--", lw=0.8, label=f"Eq. V.17: 1/(2b) = {self.predicted_slope:.3f}")
        ax.legend(fontsize="small")
        return ax


def analyse_compression(record: CompressionRecord, *, weibull_modulus: float | None = None,
                        method: str = "smooth-bilinear", stress_range: tuple | None = None) -> CompressionAnalysis:
    """Yield point, post-yield slope and E_s of one record (see the functions used).

    Parameters
    ----------
    record : CompressionRecord
    weibull_modulus : float, optional
        m of the particle strength, for the Eq. V.17 slope 1/(2b), b = 3/m.
    method : str
        Yield method of :func:`find_yield_point`.
    stress_range : (float, float), optional
        Post-yield regression range [Pa] of :func:`fit_post_yield_slope`.
    """
    yp = find_yield_point(record, method=method)
    pf = fit_post_yield_slope(record, stress_range=stress_range, yield_point=yp)
    pred = None if weibull_modulus is None else post_yield_slope_prediction(weibull_modulus)
    return CompressionAnalysis(record=record, yield_point=yp, post_yield=pf,
                               moduli=compressibility_modulus(record), predicted_slope=pred)


def plot_ncl(records, ax=None, *, scale: str = "loglog"):
    """Normal compression lines e–σ_v: ``"loglog"`` (Fig. V.12b) or ``"semilog"`` (e linear).

    Parameters
    ----------
    records : iterable of CompressionRecord
    ax : matplotlib Axes, optional
    scale : {"loglog", "semilog"}

    Returns
    -------
    Axes
    """
    if scale not in ("loglog", "semilog"):
        raise InputError("unknown NCL scale", field="scale", value=scale, allowed="loglog, semilog")
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    for rec in records:
        ax.plot(rec.vertical_stress / 1e3, rec.void_ratio, "o-", ms=3, label=rec.test_id)
    ax.set_xscale("log")
    if scale == "loglog":
        ax.set_yscale("log")
    ax.set_xlabel("vertical stress σ_v [kPa]")
    ax.set_ylabel("void ratio e [-]")
    return ax
