"""Particle-size distributions (gradations): D_x, C_u and C_c (fractal dimensions: :mod:`rockfill.lab.fractal`).

A :class:`Gradation` is a sieve curve, sieve sizes [m] ascending and percent passing by
mass [%]. The same object comes from a sieve report (:func:`read_gradations`) and from a
simulation (:meth:`Gradation.from_particles`), so one analysis serves both.

Interpolation between sieves is linear in log(d) by default (the semi-log convention of
sieve charts, R ``geotech``, GRADISTAT); ``method="linear"`` interpolates linearly in d as
some published code does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from rockfill.errors import InputError
from rockfill.lab.io import Column, parse_header, read_raw_table, read_table

#: interpolation methods for D_x and percent passing
METHODS = ("loglinear", "linear")

# percent-passing values closer than this to 0 or 100 are taken as 0 or 100
_TOL = 1e-9


def _ro(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def check_curve(sizes, passing, *, source=None, field=None, rows=None):
    """Validate a sieve curve; return ``(sizes, passing)`` as float arrays.

    Parameters
    ----------
    sizes : array_like
        Sieve sizes [m], positive and strictly increasing.
    passing : array_like
        Percent passing by mass [%], in 0–100 and non-decreasing with size.
    source, field : str, optional
        Named in the error message (file and gradation column).
    rows : array_like of int, optional
        Row number to report for each point (default 1, 2, ...).

    Raises
    ------
    InputError
        Naming the first offending row.
    """
    d = np.asarray(sizes, dtype=float).ravel()
    p = np.asarray(passing, dtype=float).ravel()
    rows = np.arange(1, d.size + 1) if rows is None else np.asarray(rows)
    if d.size != p.size:
        raise InputError("sieve sizes and percent passing differ in length", source=source, field=field,
                         value=(d.size, p.size))
    if d.size < 2:
        raise InputError("a gradation needs at least 2 sieves", source=source, field=field, value=int(d.size))

    def first(mask):
        return int(np.flatnonzero(mask)[0])

    for arr, what in ((d, "sieve size"), (p, "percent passing")):
        if not np.isfinite(arr).all():
            i = first(~np.isfinite(arr))
            raise InputError(f"{what} is not a finite number", source=source, row=int(rows[i]), field=field,
                             value=float(arr[i]), allowed="finite numbers")
    if (d <= 0).any():
        i = first(d <= 0)
        raise InputError("sieve size must be positive", source=source, row=int(rows[i]), field=field,
                         value=float(d[i]), allowed="> 0")
    if (np.diff(d) <= 0).any():
        i = first(np.diff(d) <= 0) + 1
        raise InputError("sieve sizes must be strictly increasing", source=source, row=int(rows[i]),
                         field=field, value=float(d[i]), allowed=f"> {d[i - 1]:g} m")
    out = (p < -_TOL) | (p > 100 + _TOL)
    if out.any():
        i = first(out)
        raise InputError("percent passing out of range", source=source, row=int(rows[i]), field=field,
                         value=float(p[i]), allowed="0 to 100 %")
    if (np.diff(p) < -_TOL).any():
        i = first(np.diff(p) < -_TOL) + 1
        raise InputError("percent passing decreases with sieve size", source=source, row=int(rows[i]),
                         field=field, value=float(p[i]), allowed=f">= {p[i - 1]:g} % (non-decreasing)")
    # rounding noise (100.00000000000001, a 1e-12 dip) is not an error: clip and make monotone
    return d, np.maximum.accumulate(np.clip(p, 0.0, 100.0))


@dataclass(frozen=True, eq=False)  # arrays: compare by identity, not element-wise
class Gradation:
    """A particle-size distribution by mass.

    Parameters
    ----------
    sizes : array_like
        Sieve sizes ``d`` [m], positive and strictly increasing.
    passing : array_like
        Percent passing (finer) by mass at each size [%], 0–100, non-decreasing.
    name : str
        Label (e.g. ``"H60"``).

    Notes
    -----
    Below the smallest sieve the percent passing is held at its value there, and above the
    largest at its value there (100 % for a complete curve): no extrapolation.
    """

    sizes: np.ndarray
    passing: np.ndarray
    name: str = ""

    def __post_init__(self):
        d, p = check_curve(self.sizes, self.passing, field=self.name or None)
        object.__setattr__(self, "sizes", _ro(d))
        object.__setattr__(self, "passing", _ro(p))
        object.__setattr__(self, "name", str(self.name))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_particles(cls, diameters, masses=None, *, sizes=None, by="mass", name=""):
        """Gradation of a set of particles (a simulation, a counted sample).

        Parameters
        ----------
        diameters : array_like
            Particle diameters [m].
        masses : array_like, optional
            Particle masses [kg]; default ∝ d³ (spheres of one density).
        sizes : array_like, optional
            Sieve sizes [m]; default the distinct particle diameters.
        by : {"mass", "count"}
            Percent finer by mass or by number of particles.
        name : str

        Notes
        -----
        A particle of diameter d passes every sieve ``s >= d``.
        """
        d = np.asarray(diameters, dtype=float).ravel()
        if d.size == 0:
            raise InputError("no particles", field="diameters")
        if not np.isfinite(d).all() or (d <= 0).any():
            i = int(np.flatnonzero(~(np.isfinite(d) & (d > 0)))[0])
            raise InputError("particle diameter must be positive and finite", field="diameters", row=i + 1,
                             value=float(d[i]), allowed="> 0")
        if by == "count":
            w = np.ones_like(d)
        elif by == "mass":
            if masses is None:
                w = d**3
            else:
                w = np.asarray(masses, dtype=float).ravel()
                if w.shape != d.shape:
                    raise InputError("masses and diameters differ in length", field="masses",
                                     value=(w.size, d.size))
                if not np.isfinite(w).all() or (w <= 0).any():
                    i = int(np.flatnonzero(~(np.isfinite(w) & (w > 0)))[0])
                    raise InputError("particle mass must be positive and finite", field="masses", row=i + 1,
                                     value=float(w[i]), allowed="> 0")
        else:
            raise InputError("unknown basis", field="by", value=by, allowed="mass, count")
        order = np.argsort(d, kind="stable")
        d, w = d[order], w[order]
        cum = np.cumsum(w)
        if sizes is None:
            s = np.unique(d)
            if s.size == 1:  # one size: a sieve just below it makes a 0-100 step
                s = np.array([s[0] * (1 - 1e-9), s[0]])
        else:
            s = np.asarray(sizes, dtype=float).ravel()
        idx = np.searchsorted(d, s, side="right")
        passed = np.where(idx > 0, cum[np.maximum(idx - 1, 0)], 0.0)
        p = np.clip(100.0 * passed / cum[-1], 0.0, 100.0)
        return cls(s, p, name)

    # ------------------------------------------------------------------ properties
    @property
    def d_max(self) -> float:
        """Largest particle size d_M [m]: the smallest sieve passing 100 % (else the largest sieve)."""
        full = np.flatnonzero(self.passing >= 100.0 - _TOL)
        return float(self.sizes[full[0]] if full.size else self.sizes[-1])

    @property
    def d_min(self) -> float:
        """Smallest particle size [m]: the largest sieve passing 0 % (else the smallest sieve)."""
        empty = np.flatnonzero(self.passing <= _TOL)
        return float(self.sizes[empty[-1]] if empty.size else self.sizes[0])

    def passing_at(self, d, method: str = "loglinear"):
        """Percent passing [%] at size(s) ``d`` [m], interpolated (held constant beyond the sieves)."""
        _check_method(method)
        dd = np.asarray(d, dtype=float)
        if method == "loglinear":
            if (dd <= 0).any():
                raise InputError("size must be positive", field="d", value=float(np.min(dd)), allowed="> 0")
            out = np.interp(np.log(dd), np.log(self.sizes), self.passing)
        else:
            out = np.interp(dd, self.sizes, self.passing)
        return float(out) if np.ndim(out) == 0 else out

    def plot(self, ax=None, **kwargs):
        """Draw the curve on semi-log axes (size [mm], percent passing [%]); return the axes."""
        return plot_gradations([self], ax=ax, **kwargs)


def plot_gradations(gradations: Sequence[Gradation], ax=None, **kwargs):
    """Draw gradations on semi-log axes (log size [mm] against percent passing [%])."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    for g in gradations:
        ax.semilogx(g.sizes * 1e3, g.passing, marker="o", ms=3, label=g.name or None, **kwargs)
    ax.set_xlabel("particle size d [mm]")
    ax.set_ylabel("percent passing [%]")
    ax.set_ylim(0, 100)
    ax.grid(True, which="both", alpha=0.3)
    if any(g.name for g in gradations):
        ax.legend()
    return ax


def _check_method(method):
    if method not in METHODS:
        raise InputError("unknown interpolation method", field="method", value=method, allowed=", ".join(METHODS))


# ---------------------------------------------------------------------- reading
def read_gradations(path, *, sheet=0) -> list[Gradation]:
    """Read a wide gradation table: ``sieve_size [mm]`` then one ``[%]`` column per gradation.

    Parameters
    ----------
    path : str or Path
        CSV or Excel file. The first column must be ``sieve_size`` (unit in brackets, mm
        by default); every other column is a gradation named by its header, percent
        passing (``[%]`` by default, ``[1]`` for fractions). Sieves may be listed in
        ascending or descending order.
    sheet : int or str
        Excel sheet.

    Returns
    -------
    list of Gradation
        Sizes in [m], one per column, in file order.

    Raises
    ------
    InputError
        Missing ``sieve_size`` column, unknown unit, empty or non-numeric cell, negative
        size, sizes not strictly monotone, percent passing outside 0–100 or decreasing with
        size; the message names the file, the row and the column.
    """
    path = Path(path)
    src = path.name
    if path.suffix.lower() in (".xlsx", ".xlsm", ".xls") and path.exists():
        try:
            raw = pd.read_excel(path, sheet_name=sheet)
        except (ValueError, KeyError) as exc:
            raise InputError(f"malformed table: {str(exc).splitlines()[0]}", source=src) from None
    else:
        raw = read_raw_table(path)
    headers = list(raw.columns)
    names = [parse_header(h)[0] for h in headers]
    if not headers or names[0].lower().replace(" ", "_") != "sieve_size":
        raise InputError("missing column", source=src, field="sieve_size",
                         allowed="first column 'sieve_size [mm]' then one '[%]' column per gradation")
    if len(headers) < 2:
        raise InputError("no gradation columns", source=src, allowed="one '[%]' column per gradation")
    raw = raw.rename(columns={headers[0]: "sieve_size" + _unit_suffix(headers[0])})
    cols = [Column("sieve_size", "length", default_unit="mm", positive=True)]
    cols += [Column(n, "percent", default_unit="%") for n in names[1:]]
    table = read_table(path, cols, df=raw)
    d = table["sieve_size"].to_numpy()
    rows = np.arange(1, d.size + 1)
    if d.size >= 2 and (np.diff(d) < 0).all():  # sieve reports often list the largest sieve first
        d, rows = d[::-1], rows[::-1]
    out = []
    for n in names[1:]:
        p = table[n].to_numpy()[rows - 1]
        sizes, passing = check_curve(d, p, source=src, field=n, rows=rows)
        out.append(Gradation(sizes, passing, n))
    return out


def _unit_suffix(header) -> str:
    unit = parse_header(header)[1]
    return f" [{unit}]" if unit is not None else ""


# ---------------------------------------------------------------------- D_x, C_u, C_c
def _as_batch(grad):
    """A Gradation or a sequence of them as ``(list, was_single)``."""
    if isinstance(grad, Gradation):
        return [grad], True
    grads = list(grad)
    if not grads or not all(isinstance(g, Gradation) for g in grads):
        raise InputError("expected a Gradation or a sequence of Gradation", field="grad")
    return grads, False


def _dx_rows(sizes, passing, x, method, names):
    """D_x for rows of ``passing`` (m, n) over one sieve set ``sizes`` (n,); x (k,) → (m, k)."""
    m, n = passing.shape
    x = np.atleast_1d(np.asarray(x, dtype=float))
    # first sieve whose passing reaches x: count of sieves strictly below x
    j = (passing[:, None, :] < x[None, :, None]).sum(axis=2)  # (m, k)
    bad = (j == 0) & (passing[:, :1] > x[None, :]) | (j >= n)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        name = names[r] or None
        lo, hi = passing[r, 0], passing[r, -1]
        raise InputError(f"D{x[c]:g} is outside the measured curve (passing {lo:g} % to {hi:g} %)",
                         field=name, value=float(x[c]), allowed=f"{lo:g} to {hi:g} %")
    j = np.clip(j, 1, n - 1)
    rows = np.arange(m)[:, None]
    p0, p1 = passing[rows, j - 1], passing[rows, j]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(p1 > p0, (x[None, :] - p0) / (p1 - p0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    s = np.log(sizes) if method == "loglinear" else sizes
    v = s[j - 1] + t * (s[j] - s[j - 1])
    return np.exp(v) if method == "loglinear" else v


def d_x(grad, x, method: str = "loglinear"):
    """Size D_x [m] at which ``x`` percent passes (D10, D30, D50, D60, ...).

    Parameters
    ----------
    grad : Gradation or sequence of Gradation
        A sequence is analysed at once (vectorised over gradations that share a sieve set).
    x : float or array_like
        Percent passing [%], e.g. 10 or ``[10, 30, 60]``.
    method : {"loglinear", "linear"}
        Interpolation between sieves: linear in log(d) (convention of semi-log sieve
        charts) or linear in d.

    Returns
    -------
    float or ndarray
        Shape ``x.shape`` for one gradation, ``(len(grad),) + x.shape`` for a sequence.

    Raises
    ------
    InputError
        If ``x`` lies outside the measured curve (no extrapolation).

    Examples
    --------
    >>> g = Gradation([1e-3, 100e-3], [0.0, 100.0])
    >>> round(d_x(g, 50) * 1e3, 6), round(d_x(g, 50, method="linear") * 1e3, 6)
    (10.0, 50.5)
    """
    _check_method(method)
    xs = np.asarray(x, dtype=float)
    if not np.isfinite(xs).all() or ((xs < 0) | (xs > 100)).any():
        raise InputError("percent passing out of range", field="x", value=x, allowed="0 to 100 %")
    grads, single = _as_batch(grad)
    flat = xs.ravel()
    out = np.empty((len(grads), flat.size))
    groups: dict[bytes, list[int]] = {}
    for i, g in enumerate(grads):
        groups.setdefault(g.sizes.tobytes(), []).append(i)
    for idx in groups.values():
        sizes = grads[idx[0]].sizes
        passing = np.stack([grads[i].passing for i in idx])
        out[idx] = _dx_rows(sizes, passing, flat, method, [grads[i].name for i in idx])
    out = out.reshape((len(grads),) + xs.shape)
    if single:
        out = out[0]
        return float(out) if out.ndim == 0 else out
    return out


def uniformity_coefficient(grad, method: str = "loglinear"):
    """Coefficient of uniformity C_u = D60/D10 [-] (one gradation or a sequence)."""
    d = d_x(grad, [10.0, 60.0], method)
    r = d[..., 1] / d[..., 0]
    return float(r) if np.ndim(r) == 0 else r


def curvature_coefficient(grad, method: str = "loglinear"):
    """Coefficient of curvature C_c = D30²/(D10·D60) [-] (one gradation or a sequence)."""
    d = d_x(grad, [10.0, 30.0, 60.0], method)
    r = d[..., 1] ** 2 / (d[..., 0] * d[..., 2])
    return float(r) if np.ndim(r) == 0 else r


# ---------------------------------------------------------------------- fractal dimension


_FRACTAL = ("FractalFit", "developed_size_range", "fractal_dimension_count", "fractal_dimension_mass",
            "fractal_gradation")


def __getattr__(name):
    # the fractal fits lived here first; they stay importable from this module (lazily, since
    # rockfill.lab.fractal itself imports Gradation from here)
    if name in _FRACTAL:
        from rockfill.lab import fractal

        return getattr(fractal, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
