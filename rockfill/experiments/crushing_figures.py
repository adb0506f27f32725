"""Thesis-style figures of the crushing studies (split from :mod:`.crushing_studies`).

:func:`plot_study` draws, per study, the figure of the thesis it mirrors (Figs. IV.9, IV.10,
IV.12, IV.15–IV.19, and the Weibull plots of Eq. IV.3 / ASTM C1239); matplotlib is imported
inside the functions.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rockfill.experiments.crushing_findings import _fit_power, valid_tests, weibull_records
from rockfill.experiments.crushing_registry import _EXACT_SCALES, STUDIES

__all__ = ["plot_study", "draw_errorbars"]


def _curves_figure(s, runs, curves, label_of):
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for _, row in runs.sort_values("case").iterrows():
        c = curves[row["key"]]
        d = np.asarray(c["curve_displacement"]) * 1e3
        a1.plot(d, c["curve_force"], label=label_of(row))
        a2.plot(d, c["curve_broken"], label=label_of(row))
    a1.set(xlabel="displacement [mm]", ylabel="force [N]", title="(A) force–displacement")
    a2.set(xlabel="displacement [mm]", ylabel="broken bonds", title="(B) broken bonds")
    a1.legend(fontsize=7)
    return fig


def draw_errorbars(ax, s, x, group, xscale=1.0, label_fmt="{}", fmt="o-"):
    """σ_f mean ± std [MPa] against ``x``, one line per value of ``group``."""
    groups = [(None, s)] if group is None else list(s.groupby(group))
    for gv, t in groups:
        t = t.sort_values(x)
        ax.errorbar(t[x] * xscale, t["strength_mean"] / 1e6, yerr=t["strength_std"] / 1e6, fmt=fmt, capsize=3,
                    label=None if gv is None else label_fmt.format(gv))
    if group is not None:
        ax.legend(fontsize=8)


def plot_study(name: str, runs: pd.DataFrame, summary: pd.DataFrame, curves: dict) -> dict:
    """Thesis-style figures of a study: ``{figure key: matplotlib Figure}``."""
    import matplotlib.pyplot as plt

    s = summary
    figs = {}
    if name == "loading_rate":
        figs["curves"] = _curves_figure(s, runs, curves, lambda r: f"{r['loading_rate']:g} m/s")
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.semilogx(s["loading_rate"], s["peak_force_mean"], "o-")
        ax.axvline(0.02, color="0.6", ls=":")
        ax.set(xlabel="loading rate [m/s]", ylabel="peak force F_f [N]", title="Peak force vs loading rate")
        figs["peak"] = fig
    elif name == "orientation":
        figs["curves"] = _curves_figure(s, runs, curves, lambda r: f"{r['orientation']:g}°")
    elif name == "rev":
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for i, (o, t) in enumerate(s.groupby("orientation")):
            t = t.sort_values("n_balls")
            a1.semilogx(t["n_balls"], t["strength_mean"] / 1e6, "-", color=f"C{i}", label=f"HCP {o:g}°")
            a2.plot(t["ball_diameter"] * 1e3, t["strength_mean"] / 1e6, "-", color=f"C{i}", label=f"HCP {o:g}°")
            if "rule" not in runs or "orientation" not in runs:
                continue
            # filled: failed (main drop, bonds broken); open: no failure by max_strain (end force);
            # x: load lost with no bond broken (slipped out between the frictionless platens)
            r = runs[runs["orientation"] == o]
            kinds = {"failed": (r["rule"] != "global max") & (r["broken_end"] > 0),
                     "no failure by max_strain": r["rule"] == "global max",
                     "slipped (no bond broken)": (r["rule"] != "global max") & (r["broken_end"] == 0)}
            for (lab, sel), mk in zip(kinds.items(), ({"marker": "o"}, {"marker": "o", "mfc": "none"},
                                                      {"marker": "x"})):
                q = r[sel]
                a1.plot(q["n_balls"], q["strength"] / 1e6, ls="none", color=f"C{i}", **mk,
                        label=lab if i == 0 else None)
                a2.plot(q["ball_diameter"] * 1e3, q["strength"] / 1e6, ls="none", color=f"C{i}", **mk)
        a1.axvline(5000, color="0.6", ls=":", label="5000 balls")
        a1.set(xlabel="number of balls N_e", ylabel="σ_f [MPa]", title="(A) σ_f against N_e")
        a2.set(xlabel="elementary ball diameter d_e [mm]", ylabel="σ_f [MPa]", title="(B) σ_f against d_e")
        a1.legend(fontsize=8)
        a2.legend(fontsize=8)
        if "bonded_share" in s:
            # the "yade" network bonds a share of the touching pairs that varies with d_e
            a3 = a1.twinx()
            t = s[s["orientation"] == s["orientation"].min()].sort_values("n_balls")
            a3.semilogx(t["n_balls"], t["bonded_share"], "k:", lw=1)
            a3.set_ylim(0, 1.05)
            a3.set_ylabel("bonded share of touching pairs (dotted)")
        fig.tight_layout()  # the twin axis's label would run into panel (B)
        figs["strength"] = fig
    elif name == "rev_offsets":
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        t = s.sort_values("n_balls")
        a1.errorbar(t["n_balls"], t["strength_mean"] / 1e6, yerr=t["strength_std"] / 1e6, fmt="o-", capsize=3,
                    label="mean ± sd over lattice offsets")
        if "strength_mean_crushed" in t:
            a1.errorbar(t["n_balls"] * 1.03, t["strength_mean_crushed"] / 1e6, yerr=t["strength_std_crushed"] / 1e6,
                        fmt="s--", capsize=3, mfc="none", label="over the carvings that crushed")
        if "strength" in runs:
            a1.plot(runs["n_balls"], runs["strength"] / 1e6, ".", color="0.5", label="single carvings")
        a1.axvline(5000, color="0.6", ls=":")
        a1.set(xscale="log", xlabel="number of balls N_e", ylabel="σ_f [MPa]", title="(A) σ_f against N_e")
        a1.legend(fontsize=8)
        if {"top_layer_balls", "strength"} <= set(runs.columns):
            a2.plot(runs["top_layer_balls"], runs["strength"] / 1e6, "o", mfc="none")
        a2.set(xlabel="balls the top platen meets first", ylabel="σ_f [MPa]", title="(B) σ_f against the pole facet")
        fig.tight_layout()
        figs["strength"] = fig
    elif name == "ball_size":
        fig, ax = plt.subplots(figsize=(6, 4.2))
        de = s["ball_diameter"] * 1e3
        ax.plot(de, s["strength_mean"] / 1e6, "o", label="σ_f")
        if len(s) > 2:
            xx = np.linspace(de.min(), de.max(), 100)
            ax.plot(xx, np.polyval(np.polyfit(de, s["strength_mean"] / 1e6, 2), xx), "-", label="quadratic fit")
        ax.set(xlabel="elementary ball diameter d_e [mm]", ylabel="σ_f [MPa]", title="Fig. IV.10")
        ax2 = ax.twinx()
        ax2.semilogy(de, s["n_balls"], "s--", color="C1", label="N_e")
        ax2.set_ylabel("number of balls N_e")
        ax.legend(loc="upper left")
        figs["strength"] = fig
    elif name == "agglomerate_size":
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
        d = s["diameter"] * 1e3
        exact = np.isin(s["scale"].to_numpy(), _EXACT_SCALES)
        for ax, y in ((a1, s["peak_force_mean"]), (a2, s["strength_mean"] / 1e6)):
            ax.plot(d[exact], y[exact], "o", label="×2^k (exact scaling)")
            ax.plot(d[~exact], y[~exact], "o", mfc="none", label="other scale (lattice rounding differs)")
        a, b, r2 = _fit_power(d[exact], s["peak_force_mean"][exact])
        a1.plot(d, a * d ** b, "-", label=f"F_f = {a:.3g} d^{b:.3f} (R² = {r2:.4f})")
        a1.set(xscale="log", yscale="log", xlabel="agglomerate diameter d [mm]", ylabel="F_f [N]",
               title="(A) breakage force")
        a1.legend(fontsize=7)
        a2.set(xlabel="agglomerate diameter d [mm]", ylabel="σ_f [MPa]", title="(B) breakage strength",
               ylim=(0, 1.5 * s["strength_mean"].max() / 1e6))
        figs["scaling"] = fig
    elif name == "size_flaws":
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        draw_errorbars(ax, s, "diameter", "flaw_volume_ratio", 1e3, "flaw volume ratio {:.0%}")
        ax.set(xlabel="agglomerate diameter d [mm]", ylabel="σ_f [MPa]", title="Fig. IV.16")
        ax2 = ax.twinx()
        t = s[s["flaw_volume_ratio"] == 0.0]
        ax2.plot(t["diameter"] * 1e3, t["n_balls"], "k:", label="N_e (intact)")
        ax2.set_ylabel("number of balls N_e")
        figs["strength"] = fig
    elif name in ("flaw_size", "flaw_number", "flaw_ratio"):
        fig, ax = plt.subplots(figsize=(6, 4.2))
        x, grp = STUDIES[name].x, STUDIES[name].group
        fmt = {"flaw_size": "{} flaws (thesis)", "flaw_number": "flaw size {}", "flaw_ratio": "flaw size {}"}[name]
        draw_errorbars(ax, s, x, grp, 100.0 if name == "flaw_ratio" else 1.0, fmt)
        if name == "flaw_number":
            ax.set_xscale("log")
        if name == "flaw_ratio" and len(s) > 2:
            xx = np.linspace(s[x].min(), s[x].max(), 100)
            ax.plot(xx * 100, np.polyval(np.polyfit(s[x], s["strength_mean"] / 1e6, 2), xx), "k--", lw=1,
                    label="quadratic fit")
        xl = {"flaw_size": "flaw size [balls]", "flaw_number": "flaw number", "flaw_ratio": "flaw volume ratio [%]"}
        ax.set(xlabel=xl[name], ylabel="σ_f [MPa]  (mean ± std)", title=STUDIES[name].figure)
        figs["strength"] = fig
    elif name == "weibull":
        from rockfill.lab.crushing import crushing_strength, fit_weibull_by_class

        table = crushing_strength(weibull_records(runs[valid_tests(runs)], curves))
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        fit_weibull_by_class(table, "lsq")["simulation"].plot(ax=a1, label="simulated")
        fit_weibull_by_class(table, "mle")["simulation"].plot(ax=a2, label="simulated")
        a1.set_title("Eq. IV.3 regression")
        a2.set_title("ASTM C1239 MLE")
        figs["weibull"] = fig
    return figs
