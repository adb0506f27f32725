"""Single-particle crushing tests: reading records, peak force, tensile strength σ_f = F_f/d².

A particle is compressed between two platens (thesis Ch. III §3, INSTRON 8031 at 1 mm/min);
the force–displacement record shows small precursor peaks (asperities breaking, the
particle seating) and then a large peak followed by a sudden drop when the particle splits
into two or three main pieces (Fig. III.4). This module

* reads records (:func:`read_crushing_records`) from one long table or a folder of
  one-file-per-particle tables, units in header brackets, defaults mm and kN;
* finds the global-failure peak (:func:`find_failure`, :func:`peak_force`) by the rule
  documented in :func:`find_failure`;
* computes the tensile strength σ_f = F_f/d² (Eq. IV.4) with d the initial diameter or
  the platen gap at failure (:func:`crushing_strength`), giving a per-particle table
  (a DataFrame), summarised and Weibull-fitted per class (:func:`summarise_classes`,
  :func:`fit_weibull_by_class`);
* converts a record to a stress–strain curve (:func:`stress_strain`, Fig. IV.2).

Everything is SI inside: [m], [N], [Pa].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.errors import InputError
from rockfill.lab.io import Column, read_table
from rockfill.records import CrushingRecord

__all__ = [
    "read_crushing_records", "crushing_records_table", "find_failure", "peak_force", "crushing_strength",
    "stress_strain",
    "summarise_classes", "fit_weibull_by_class", "plot_strengths", "plot_force_displacement",
    "Failure", "StressStrainCurve", "SIZE_MODES", "STRENGTH_COLUMNS",
    "DEFAULT_DROP", "DEFAULT_RECOVERY", "DEFAULT_FLOOR",
]

#: ``size`` choices of :func:`crushing_strength`: initial diameter or platen gap at failure.
SIZE_MODES = ("initial", "gap")

#: A drop to below (1 − DEFAULT_DROP) of the running maximum is a candidate main failure.
DEFAULT_DROP = 0.3
#: ... unless the force climbs back to that maximum within this fraction of d of further
#: platen travel (then it was a precursor: a corner broke, the particle re-seated). Kept
#: short because the fragments of a split particle, compacted between the platens, can also
#: carry more than the failure load — but only after more travel.
DEFAULT_RECOVERY = 0.01
#: Drops while the running maximum is below this fraction of the record's maximum are
#: seating noise, not failure.
DEFAULT_FLOOR = 0.1

_LONG_COLUMNS = [
    Column("particle_id"),
    Column("size_class", required=False),
    Column("diameter", "length", "mm", positive=True),
    Column("displacement", "length", "mm"),
    Column("force", "force", "kN", min_value=0.0),
]
_FILE_COLUMNS = [
    Column("particle_id", required=False),
    Column("size_class", required=False),
    Column("diameter", "length", "mm", positive=True),
    Column("displacement", "length", "mm"),
    Column("force", "force", "kN", min_value=0.0),
]
_TABLE_SUFFIXES = (".csv", ".txt", ".xlsx", ".xlsm", ".xls")


# --------------------------------------------------------------------------------------------
# reading

def crushing_records_table(records) -> pd.DataFrame:
    """Crushing records as the long table :func:`read_crushing_records` reads, in SI.

    Columns ``particle_id, size_class, diameter [m], displacement [m], force [N]``, one row
    per point of each record: a simulated test written so goes through ``rockfill lab
    crushing`` as a measured one does.
    """
    cols = ["particle_id", "size_class", "diameter [m]", "displacement [m]", "force [N]"]
    parts = [pd.DataFrame(dict(zip(cols, (str(r.particle_id), str(r.size_class), r.diameter, r.displacement, r.force))))
             for r in records]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


def read_crushing_records(path, *, origin: str = "lab") -> list[CrushingRecord]:
    """Read single-particle crushing records from a long table or a folder of tables.

    Parameters
    ----------
    path : str or Path
        * a file (CSV or Excel): one long table with columns
          ``particle_id, size_class, diameter [mm], displacement [mm], force [kN]``, one row
          per reading, rows of a particle in time order (``size_class`` optional);
        * a folder: one file per particle (``*.csv``, ``*.xlsx``, searched recursively) with
          columns ``diameter, displacement, force`` and optionally ``particle_id`` (default:
          the file name without suffix) and ``size_class`` (default: the name of the
          sub-folder the file sits in, ``""`` for files at the top).

        Units are declared in header brackets (``force [N]``); a bare header takes the
        default shown. The diameter is the initial particle height between the platens and
        must be the same on every row of a particle.
    origin : str
        Stored on each record (``"lab"`` or ``"simulation"``).

    Returns
    -------
    list of CrushingRecord
        In SI ([m], [N]); long table: one per (``size_class``, ``particle_id``) pair — ids
        may repeat across classes, as the thesis numbers particles within a class — in order
        of first appearance; folder: in sorted file order. ``meta["source"]`` names the file, ``meta["rows"]``
        the 1-based data rows of the particle.

    Raises
    ------
    InputError
        Missing file or column, malformed table, unknown unit, non-finite or empty value,
        negative force, non-positive diameter, a diameter that changes within a particle,
        a displacement not smaller than the diameter, or a particle with fewer than 3 rows.
    """
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.rglob("*") if p.is_file() and p.suffix.lower() in _TABLE_SUFFIXES)
        if not files:
            raise InputError("folder holds no crushing tables", source=path,
                             allowed="files " + ", ".join(_TABLE_SUFFIXES))
        records = []
        for f in files:
            default_class = "" if f.parent == path else f.parent.relative_to(path).as_posix()
            records.extend(_read_one_table(f, _FILE_COLUMNS, default_id=f.stem,
                                           default_class=default_class, origin=origin))
        _check_unique_ids(records)
        return records
    return _read_one_table(path, _LONG_COLUMNS, default_id=None, default_class="", origin=origin)


def _check_unique_ids(records):
    seen = {}
    for r in records:
        key = (r.size_class, r.particle_id)
        if key in seen:
            raise InputError("particle_id appears in two files", source=r.meta.get("source"),
                             field="particle_id", value=r.particle_id,
                             allowed=f"ids unique within a size class (also in {seen[key]})")
        seen[key] = r.meta.get("source")


def _read_one_table(path: Path, columns, *, default_id, default_class, origin):
    src = path.name
    df = read_table(path, columns)
    n = len(df)
    ids = df["particle_id"].to_numpy() if "particle_id" in df else np.full(n, default_id, dtype=object)
    classes = df["size_class"].to_numpy() if "size_class" in df else np.full(n, default_class, dtype=object)
    if "particle_id" in df and default_id is not None and len(set(ids)) > 1:
        raise InputError("one file per particle holds several particle_id values", source=src,
                         field="particle_id", value=sorted(set(map(str, ids)))[:3],
                         allowed="a single particle per file in a folder")
    d = df["diameter"].to_numpy()
    disp = df["displacement"].to_numpy()
    force = df["force"].to_numpy()

    # particles are numbered within a class in the thesis (No.1 … No.30 in each): the key is
    # (size_class, particle_id)
    keys = pd.MultiIndex.from_arrays([classes.astype(str), ids.astype(str)])
    codes, _ = pd.factorize(keys, sort=False)
    order = np.argsort(codes, kind="stable")
    bounds = np.flatnonzero(np.diff(codes[order])) + 1
    records = []
    for rows in np.split(order, bounds):
        pid = str(ids[rows[0]])
        cls = classes[rows]
        excel_rows = rows + 1
        dd = d[rows]
        if (dd != dd[0]).any():
            j = int(np.flatnonzero(dd != dd[0])[0])
            raise InputError(f"diameter changes within particle {pid!r}", source=src,
                             row=int(excel_rows[j]), field="diameter", value=float(dd[j]),
                             allowed=f"{dd[0]:g} m on every row of the particle")
        dp = disp[rows]
        if (dp >= dd[0]).any():
            j = int(np.flatnonzero(dp >= dd[0])[0])
            raise InputError(f"displacement reaches the diameter of particle {pid!r}", source=src,
                             row=int(excel_rows[j]), field="displacement", value=float(dp[j]),
                             allowed=f"< diameter ({dd[0]:g} m)")
        if rows.size < 3:
            raise InputError(f"particle {pid!r} has only {rows.size} readings", source=src,
                             row=int(excel_rows[0]), field="force", allowed=">= 3 rows per particle")
        records.append(CrushingRecord(
            particle_id=pid, diameter=float(dd[0]), displacement=dp, force=force[rows],
            size_class=str(cls[0]), origin=origin,
            meta={"source": src, "rows": (int(excel_rows[0]), int(excel_rows[-1]))},
        ))
    return records


# --------------------------------------------------------------------------------------------
# peak force

@dataclass(frozen=True)
class Failure:
    """The global failure point of one crushing record.

    Attributes
    ----------
    index : int
        Index of the peak in the record.
    force : float
        Peak (failure) force F_f [N].
    displacement : float
        Platen displacement at the peak δ_f [m].
    gap : float
        Platen gap at failure d_f = d − δ_f [m].
    rule : str
        ``"main drop"`` (a qualifying drop was found) or ``"global max"`` (fallback).
    """

    index: int
    force: float
    displacement: float
    gap: float
    rule: str


def _failure_params_iv(drop, recovery, floor):
    if not (0.0 < float(drop) < 1.0):
        raise InputError("drop must lie strictly between 0 and 1", field="drop", value=drop,
                         allowed="fraction of the running maximum, e.g. 0.3")
    if not (float(recovery) >= 0.0):
        raise InputError("recovery must be >= 0", field="recovery", value=recovery,
                         allowed="fraction of the diameter, e.g. 0.05")
    if not (0.0 <= float(floor) < 1.0):
        raise InputError("floor must lie in [0, 1)", field="floor", value=floor,
                         allowed="fraction of the maximum force, e.g. 0.1")


def _record_iv(record: CrushingRecord):
    src = record.meta.get("source") if isinstance(record.meta, dict) else None
    name = f"particle {record.particle_id!r}"
    if not (np.isfinite(record.diameter) and record.diameter > 0):
        raise InputError(f"{name}: diameter must be positive", source=src, field="diameter",
                         value=record.diameter, allowed="> 0")
    f, u = record.force, record.displacement
    if f.size < 3:
        raise InputError(f"{name}: too few readings", source=src, field="force", value=int(f.size),
                         allowed=">= 3")
    bad = ~np.isfinite(f) | (f < 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}: force #{i + 1} must be finite and >= 0", source=src, field="force",
                         value=float(f[i]), allowed=">= 0")
    bad = ~np.isfinite(u) | (u >= record.diameter)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}: displacement #{i + 1} must be finite and below the diameter",
                         source=src, field="displacement", value=float(u[i]),
                         allowed=f"< {record.diameter:g} m")
    if f.max() <= 0:
        raise InputError(f"{name}: force is zero throughout", source=src, field="force",
                         allowed="a record that reaches failure")


def find_failure(record: CrushingRecord, *, drop: float = DEFAULT_DROP,
                 recovery: float = DEFAULT_RECOVERY, floor: float = DEFAULT_FLOOR) -> Failure:
    """Global failure of a crushing record: the largest force before the main drop.

    Parameters
    ----------
    record : CrushingRecord
    drop : float
        Relative size of a main drop: the force falls below ``(1 − drop)·M`` with ``M`` the
        running maximum (default 0.3, i.e. a loss of more than 30 % of the load carried).
    recovery : float
        Platen travel, as a fraction of the diameter, within which a drop that is followed by
        the force climbing back to ``M`` counts as a precursor (default 0.01).
    floor : float
        Drops while ``M`` is below ``floor`` × (maximum force of the record) are ignored
        (seating noise at the start; default 0.1).

    Returns
    -------
    Failure

    Notes
    -----
    The rule. Let ``M_k = max(F_0 … F_k)``. Scanning forward, each point where the force
    first falls below ``(1 − drop)·M_k`` (with ``M_k ≥ floor·max F``) starts a drop event.
    An event is a precursor if the force is back to ``M_k`` within ``recovery·d`` of further
    displacement; the first event that is not a precursor is the main failure, and the peak
    is the largest force before it. Later rises (the fragments loaded again between the
    platens, which can exceed the failure load) are ignored. If no event qualifies —
    smooth records, or a test stopped at the peak — the global maximum is used
    (``rule = "global max"``). Small sawtooth drops of asperities (thesis Fig. III.4B, D)
    stay above ``(1 − drop)·M`` and never trigger.
    """
    _failure_params_iv(drop, recovery, floor)
    _record_iv(record)
    f, u, d = record.force, record.displacement, record.diameter
    run_max = np.maximum.accumulate(f)
    below = (f < (1.0 - drop) * run_max) & (run_max >= floor * f.max())
    starts = np.flatnonzero(below & ~np.concatenate(([False], below[:-1])))
    if starts.size:
        # index reaching M again after each event start, found for all events at once
        ends = np.searchsorted(u, u[starts] + recovery * d, side="right") if recovery > 0 else starts
        for k, e in zip(starts, ends):
            target = run_max[k]
            window = f[k:max(e, k + 1)]
            if window.size and window.max() >= target and recovery > 0:
                continue
            i = int(np.argmax(f[:k]))
            return Failure(i, float(f[i]), float(u[i]), float(d - u[i]), "main drop")
    i = int(np.argmax(f))
    return Failure(i, float(f[i]), float(u[i]), float(d - u[i]), "global max")


def peak_force(record: CrushingRecord, **kwargs) -> float:
    """Failure force F_f [N] of a record: the largest force before the main drop.

    Keyword arguments go to :func:`find_failure`, which documents the rule.
    """
    return find_failure(record, **kwargs).force


# --------------------------------------------------------------------------------------------
# strength table

#: Columns of the per-particle table returned by :func:`crushing_strength`.
STRENGTH_COLUMNS = ("particle_id", "size_class", "diameter", "peak_force", "displacement_at_peak",
                    "gap_at_failure", "rule", "source", "strength_initial", "strength_gap", "strength")


def crushing_strength(records, size: str = "initial", **peak_kwargs) -> pd.DataFrame:
    """Tensile strength σ_f = F_f/d² of every particle (Eq. IV.4), one row per particle.

    Parameters
    ----------
    records : iterable of CrushingRecord
    size : {"initial", "gap"}
        ``d`` is the initial diameter, or the platen gap at failure ``d − δ_f``. Both
        strengths are in the table; this picks the ``strength`` column.
    **peak_kwargs
        ``drop``, ``recovery``, ``floor`` for :func:`find_failure`.

    Returns
    -------
    DataFrame
        Columns ``particle_id, size_class, diameter`` [m], ``peak_force`` [N],
        ``displacement_at_peak`` [m], ``gap_at_failure`` [m], ``rule`` (how the peak was
        found), ``source`` (file), ``strength_initial = F_f/d²``, ``strength_gap = F_f/d_f²``
        and ``strength`` (the one chosen by ``size``) [Pa]; ``attrs["size"]`` records the
        choice. Per class: :func:`summarise_classes`, :func:`fit_weibull_by_class`.

    Notes
    -----
    Eq. IV.4 (Jaeger 1967), Eq. II.25 (Lee 1992). The thesis writes d as "the distance
    between two platens during the test" in Eq. IV.4 and "the particle diameter at failure"
    in Eq. V.10, but uses d_int for the size-effect fits (Ch. IV §2.3), so both are kept.
    """
    if size not in SIZE_MODES:
        raise InputError("unknown size choice", field="size", value=size, allowed=", ".join(SIZE_MODES))
    records = list(records)
    if not records:
        raise InputError("no crushing records", field="records", allowed="at least one record")
    rows = []
    for r in records:
        fl = find_failure(r, **peak_kwargs)
        rows.append((r.particle_id, r.size_class, r.diameter, fl.force, fl.displacement, fl.gap,
                     fl.rule, (r.meta or {}).get("source", "")))
    t = pd.DataFrame(rows, columns=list(STRENGTH_COLUMNS[:8]))
    t["strength_initial"] = t["peak_force"] / t["diameter"] ** 2
    t["strength_gap"] = t["peak_force"] / t["gap_at_failure"] ** 2
    t["strength"] = t["strength_initial"] if size == "initial" else t["strength_gap"]
    t.attrs["size"] = size
    return t


def _table_iv(table) -> pd.DataFrame:
    if not isinstance(table, pd.DataFrame) or not {"size_class", "strength", "diameter"} <= set(table.columns):
        raise InputError("expected the table of crushing_strength()", field="table",
                         allowed="DataFrame with size_class, diameter, strength columns")
    return table


def summarise_classes(table: pd.DataFrame) -> pd.DataFrame:
    """Per size class of a :func:`crushing_strength` table: ``n``, mean initial diameter
    ``d_av`` [m], mean gap at failure ``d_f_av`` [m], mean peak force [N], mean strength [Pa]."""
    g = _table_iv(table).groupby("size_class", sort=False)
    return pd.DataFrame({
        "n": g.size(),
        "d_av": g["diameter"].mean(),
        "d_f_av": g["gap_at_failure"].mean(),
        "peak_force_mean": g["peak_force"].mean(),
        "strength_mean": g["strength"].mean(),
    })


def fit_weibull_by_class(table: pd.DataFrame, method: str = "lsq", **kwargs) -> dict:
    """Weibull fit of every size class of a :func:`crushing_strength` table.

    Parameters
    ----------
    table : DataFrame
    method : {"lsq", "mle"}
        Thesis regression (Eq. IV.3) or ASTM C1239 maximum likelihood.
    **kwargs
        Passed to the fit (``confidence=``).

    Returns
    -------
    dict
        ``{size_class: WeibullFit}`` in order of first appearance. A class with fewer than 3
        particles raises InputError naming it and its file; fewer than 20 warns.
    """
    from rockfill.lab.weibull import fit_weibull_lsq, fit_weibull_mle

    fits = {"lsq": fit_weibull_lsq, "mle": fit_weibull_mle}
    if method not in fits:
        raise InputError("unknown Weibull method", field="method", value=method, allowed="lsq, mle")
    out = {}
    for cls, t in _table_iv(table).groupby("size_class", sort=False):
        sources = ", ".join(pd.unique(t["source"].astype(str))) if "source" in t else ""
        out[cls] = fits[method](t["strength"].to_numpy(), label=str(cls) or "(no class)",
                                source=sources or None, **kwargs)
    return out


def plot_strengths(table: pd.DataFrame, ax=None, *, unit: str = "MPa"):
    """Strength of every particle against its initial diameter, by class. Returns the Axes."""
    import matplotlib.pyplot as plt

    from rockfill.units import factor

    table = _table_iv(table)
    if ax is None:
        _, ax = plt.subplots()
    f = factor("stress", unit)
    for cls, t in table.groupby("size_class", sort=False):
        ax.plot(t["diameter"] * 1e3, t["strength"] / f, "o", mfc="none", label=cls or "all")
    ax.set_xlabel("initial diameter d [mm]")
    ax.set_ylabel(f"σ_f = F_f/d² [{unit}]  (d: {table.attrs.get('size', 'initial')})")
    ax.legend()
    return ax


def plot_force_displacement(records, ax=None, *, mark_failure: bool = True, **peak_kwargs):
    """Force–displacement curves (Fig. III.4) in kN and mm, failure peaks marked.
    Returns the Axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    for r in records:
        line, = ax.plot(r.displacement * 1e3, r.force / 1e3, lw=1,
                        label=f"{r.size_class} {r.particle_id}".strip())
        if mark_failure:
            fl = find_failure(r, **peak_kwargs)
            ax.plot(fl.displacement * 1e3, fl.force / 1e3, "o", color=line.get_color())
    ax.set_xlabel("displacement δ [mm]")
    ax.set_ylabel("force F [kN]")
    ax.legend(fontsize="small")
    return ax


# --------------------------------------------------------------------------------------------
# stress–strain

@dataclass(frozen=True)
class StressStrainCurve:
    """Stress–strain curve of one crushing test (Fig. IV.2).

    Attributes
    ----------
    strain : ndarray
        δ/d, platen displacement over initial diameter [-].
    stress : ndarray
        F/d² [Pa], d the initial diameter or the current platen gap d − δ.
    failure_index : int
        Index of the failure peak (:func:`find_failure`).
    particle_id, size_class, size : str
    """

    strain: np.ndarray = field(repr=False)
    stress: np.ndarray = field(repr=False)
    failure_index: int
    particle_id: str = ""
    size_class: str = ""
    size: str = "initial"

    @property
    def strength(self) -> float:
        """σ_f, the stress at the failure peak [Pa]."""
        return float(self.stress[self.failure_index])

    def plot(self, ax=None, *, unit: str = "MPa"):
        """Stress against strain (in %), failure peak marked. Returns the Axes."""
        import matplotlib.pyplot as plt

        from rockfill.units import factor

        if ax is None:
            _, ax = plt.subplots()
        f = factor("stress", unit)
        line, = ax.plot(self.strain * 100, self.stress / f,
                        label=f"{self.size_class} {self.particle_id}".strip())
        ax.plot(self.strain[self.failure_index] * 100, self.strength / f, "o", color=line.get_color())
        ax.set_xlabel("strain δ/d [%]")
        ax.set_ylabel(f"stress F/d² [{unit}]")
        ax.legend()
        return ax


def stress_strain(record: CrushingRecord, size: str = "initial", **peak_kwargs) -> StressStrainCurve:
    """Convert a force–displacement record to stress–strain (Fig. IV.2, Eq. IV.4).

    ``size="initial"``: σ = F/d0²; ``size="gap"``: σ = F/(d0 − δ)², the platen distance
    during the test as Eq. IV.4 words it. Strain is δ/d0 in both cases.
    """
    if size not in SIZE_MODES:
        raise InputError("unknown size choice", field="size", value=size, allowed=", ".join(SIZE_MODES))
    fl = find_failure(record, **peak_kwargs)
    d0 = record.diameter
    d = d0 if size == "initial" else d0 - record.displacement
    return StressStrainCurve(strain=record.displacement / d0, stress=record.force / d**2,
                             failure_index=fl.index, particle_id=record.particle_id,
                             size_class=record.size_class, size=size)
