"""Analysis of multi-particle crushing tests: Figs. V.4 and V.5 of the thesis (Ch. V §2.2–3).

Room: experiments, multi-particle crushing (see :mod:`.multi_crushing`). Pure pandas/NumPy/
matplotlib on the table of failure states (one row per agglomerate, the ``summary`` of
:class:`~.multi_crushing.MultiCrushingResult`: ``failed``, ``cn``, ``nsf``, ``p``, ``q``,
``q_oct``, ``sigma1``, ``sigma_fm`` [Pa]). Holds :func:`cn_frequency` (Fig. V.4a),
:func:`mean_index_by_cn` (Fig. V.4b), :class:`FailureLine` and :func:`fit_failure_line` (the
regression of Fig. V.5 over ``p > p_s``), and one plotting function per figure. Nothing here
runs a simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from rockfill.errors import InputError

__all__ = ["STRESS_INDEXES", "FailureLine", "cn_frequency", "mean_index_by_cn", "fit_failure_line",
           "plot_cn_frequency", "plot_index_by_cn", "plot_failure_states"]

#: the stress indexes of Fig. V.4b: column → label (Eqs. V.2–V.5 and the major principal stress)
STRESS_INDEXES = {"sigma_fm": "σ_Fm = F_max/d²", "sigma1": "σ_1", "q_oct": "q_oct", "p": "p", "q": "q"}


def _failed(table: pd.DataFrame) -> pd.DataFrame:
    need = {"failed", "cn"}
    missing = need - set(table.columns)
    if missing:
        raise InputError("not a table of multi-particle crushing tests", field=sorted(missing)[0],
                         allowed="columns failed, cn, p, q, ... (MultiCrushingResult.summary)")
    return table[table["failed"].astype(bool)]


def cn_frequency(table: pd.DataFrame) -> pd.DataFrame:
    """Frequency of the agglomerates' coordination number at failure (Fig. V.4a).

    Returns
    -------
    DataFrame
        ``cn``, ``count``, ``frequency`` (fraction of the failed tests), one row per CN present.
    """
    f = _failed(table)
    counts = f["cn"].astype(int).value_counts().sort_index()
    n = int(counts.sum())
    return pd.DataFrame({"cn": counts.index.astype(int), "count": counts.to_numpy(),
                         "frequency": counts.to_numpy() / n if n else counts.to_numpy() * 0.0})


def mean_index_by_cn(table: pd.DataFrame, indexes=tuple(STRESS_INDEXES)) -> pd.DataFrame:
    """Mean and standard deviation of each stress index at failure, per CN (Fig. V.4b).

    Returns
    -------
    DataFrame
        ``cn``, ``count`` and ``<index>_mean``, ``<index>_std`` [Pa] for each index.
    """
    f = _failed(table)
    for k in indexes:
        if k not in f.columns:
            raise InputError("stress index missing from the table", field=k, allowed=", ".join(STRESS_INDEXES))
    g = f.groupby(f["cn"].astype(int))
    out = pd.DataFrame({"cn": sorted(g.groups), "count": g.size().to_numpy()})
    for k in indexes:
        out[f"{k}_mean"] = g[k].mean().to_numpy()
        out[f"{k}_std"] = g[k].std(ddof=1).fillna(0.0).to_numpy()
    return out


@dataclass(frozen=True)
class FailureLine:
    """Least-squares line ``q = q_0 + slope · p`` through the failure states with ``p > p_s``.

    Attributes
    ----------
    slope : float
        ``Δq/Δp`` [-], the thesis's ``M_t`` read from the multi-particle tests (Fig. V.5).
    intercept : float
        ``q_0`` [Pa].
    p_s : float
        Lower bound of the fitted zone [Pa] (Eq. V.9).
    r2 : float
        Coefficient of determination.
    n : int
        Failure states fitted.
    n_below : int
        Failed tests with ``p <= p_s`` (left out; the thesis sees some, Ch. V §3.1).
    """

    slope: float
    intercept: float
    p_s: float
    r2: float
    n: int
    n_below: int

    def q_at(self, p):
        """``q`` of the line at mean stress ``p`` [Pa]."""
        return self.intercept + self.slope * np.asarray(p, float)


def fit_failure_line(table: pd.DataFrame, p_s: float) -> FailureLine:
    """Regression of ``q`` on ``p`` over the failed tests with ``p > p_s`` (Fig. V.5).

    Parameters
    ----------
    table : DataFrame
        Failure states (``failed``, ``p``, ``q`` [Pa]).
    p_s : float
        ``p_s = q_s/M_s`` [Pa] (Eqs. V.9, V.11): the mean stress of the single-particle test,
        ``(2/π) σ_f``.

    Notes
    -----
    Ch. V §3.1: "only the data points in the zone with ``p > p_s`` (shaded area in Fig. V.5)
    are used for the linear regression"; its slope is compared there with ``M`` of Eq. V.8.
    """
    if not (np.isfinite(p_s) and p_s >= 0):
        raise InputError("must be >= 0 [Pa]", field="p_s", value=p_s)
    f = _failed(table)
    above = f[f["p"] > p_s]
    if len(above) < 2:
        raise InputError("too few failure states above p_s for a line", field="p_s", value=float(p_s),
                         allowed=f"at least 2 failed tests with p > p_s (have {len(above)})")
    p, q = above["p"].to_numpy(float), above["q"].to_numpy(float)
    slope, intercept = np.polyfit(p, q, 1)
    res = q - (intercept + slope * p)
    ss = float(((q - q.mean()) ** 2).sum())
    r2 = 1.0 - float((res ** 2).sum()) / ss if ss > 0 else 1.0
    return FailureLine(float(slope), float(intercept), float(p_s), r2, int(len(above)), int(len(f) - len(above)))


def plot_cn_frequency(table: pd.DataFrame, ax=None):
    """Bar chart of the CN at failure (Fig. V.4a). Returns the Axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.6))
    fr = cn_frequency(table)
    ax.bar(fr["cn"], 100 * fr["frequency"], color="0.6", edgecolor="k")
    ax.set(xlabel="coordination number CN", ylabel="frequency [%]",
           title=f"CN of {int(fr['count'].sum())} agglomerates at failure (Fig. V.4a)")
    return ax


def plot_index_by_cn(table: pd.DataFrame, ax=None):
    """Mean stress index at failure against CN (Fig. V.4b). Returns the Axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 3.8))
    m = mean_index_by_cn(table)
    for k, label in STRESS_INDEXES.items():
        ax.errorbar(m["cn"], m[f"{k}_mean"] / 1e6, yerr=m[f"{k}_std"] / 1e6, marker="o", capsize=3, label=label)
    ax.set(xlabel="coordination number CN", ylabel="mean stress index at failure [MPa]",
           title="stress indexes at failure (Fig. V.4b)")
    ax.legend(fontsize=8)
    return ax


def plot_failure_states(table: pd.DataFrame, p_s: float | None = None, line: FailureLine | None = None,
                        m: float | None = None, ax=None):
    """``p``–``q`` at failure coloured by CN, the fitted line and the zone ``p > p_s`` (Fig. V.5)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4.2))
    f = _failed(table)
    sc = ax.scatter(f["p"] / 1e6, f["q"] / 1e6, c=f["cn"], cmap="viridis", s=22, edgecolor="k", lw=0.3)
    plt.colorbar(sc, ax=ax, label="CN")
    pmax = 1.1 * max(float(f["p"].max()) if len(f) else 1.0, 1.1 * p_s if p_s is not None else 0.0)
    pp = np.linspace(0.0, pmax, 50)
    if p_s is not None:
        ax.axvspan(p_s / 1e6, pmax / 1e6, color="0.9", zorder=-1, label=f"p > p_s = {p_s / 1e6:.3g} MPa (fitted)")
    if line is not None:
        x = pp[pp >= line.p_s]
        ax.plot(x / 1e6, line.q_at(x) / 1e6, "k--",
                label=f"q = {line.intercept / 1e6:.2f} MPa + {line.slope:.2f} p (r² = {line.r2:.2f})")
    if m is not None:
        ax.plot(pp / 1e6, m * pp / 1e6, ":", color="C3", label=f"q = M p, M = {m:.2f}")
    ax.set(xlabel="p [MPa]", ylabel="q [MPa]", title="stress state at failure (Fig. V.5)", xlim=(0, pmax / 1e6))
    ax.legend(fontsize=8)
    return ax
