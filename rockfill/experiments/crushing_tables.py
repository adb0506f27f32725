"""Per-case tables of a crushing study: mean, standard deviation and count per case.

Room: experiments, crushing studies (see :mod:`.crushing_studies`). Turns the ensemble's
per-simulation table into runs, curves and a per-case summary. May touch
:mod:`.crushing_registry` and pandas; no simulation, no plotting.
"""

from __future__ import annotations

import pandas as pd

from rockfill.experiments.crushing_registry import get_study

__all__ = ["tabulate_study"]

_CURVES = ("curve_displacement", "curve_force", "curve_broken")


def _split_curves(table: pd.DataFrame):
    curves = {row["key"]: {c: row[c] for c in _CURVES if c in table.columns} for _, row in table.iterrows()}
    runs = table.drop(columns=[c for c in (*_CURVES, "base", "overrides") if c in table.columns])
    return runs, curves


def tabulate_study(name: str, runs: pd.DataFrame) -> pd.DataFrame:
    """Per case of a study: mean, standard deviation and count of σ_f and F_f.

    ``runs`` is the per-simulation table (one row per realisation). Columns:
    the varied values, ``n``, ``strength_mean``, ``strength_std`` [Pa], ``peak_force_mean``,
    ``peak_force_std`` [N], ``n_balls``, ``n_bonds``, ``broken_at_peak``, ``main_pieces``; and,
    where the runs say whether they failed, ``n_crushed``, ``strength_mean_crushed``,
    ``strength_std_crushed`` over the runs that failed with bonds broken at the peak (NaN where
    none did; the std needs two).
    """
    get_study(name)
    label_cols = [c for c in runs.columns if c not in ("key", "study", "realisation")
                  and c in _label_columns(runs)]
    g = runs.groupby("case", sort=True)
    out = g[label_cols].first()
    out["n"] = g.size()
    for q in ("strength", "peak_force", "displacement_at_peak"):
        out[f"{q}_mean"] = g[q].mean()
        out[f"{q}_std"] = g[q].std(ddof=1).fillna(0.0)
    if {"failed", "broken_at_peak"} <= set(runs.columns):
        # σ_f as a lab reads it: over the tests that failed by crushing. A run that did not fail
        # by the end of its travel gives a lower bound, and a "peak" with no bond broken is a
        # particle that moved between the frictionless platens, not a crushing load.
        crushed = runs["failed"].astype(bool) & (runs["broken_at_peak"] > 0)
        gc = runs[crushed].groupby("case", sort=True)["strength"]
        out["n_crushed"] = crushed.groupby(runs["case"]).sum().astype(int)
        out["strength_mean_crushed"] = gc.mean()
        out["strength_std_crushed"] = gc.std(ddof=1)
    for q in ("n_balls", "n_bonds", "n_touching", "bonded_share", "top_layer_balls", "bottom_layer_balls",
              "broken_at_peak", "main_pieces", "crack_main_pieces"):
        if q in runs:
            out[q] = g[q].mean()
    return out.reset_index()


def _label_columns(runs):
    results = {"peak_force", "strength", "displacement_at_peak", "n_balls", "n_bonds", "n_touching", "bonded_share",
               "top_layer_balls", "bottom_layer_balls",
               "failed", "crack_axis_angle", "crack_axis_offset", "crack_thickness", "broken_tensile_at_peak",
               "broken_shear_at_peak", "broken_tensile_end", "broken_shear_end", "n_fragments", "steps", "dt",
               "wall_time", "rule", "seat", "seated", "removed_balls", "broken_at_peak", "broken_end",
               "main_pieces", "crack_main_pieces", "crack_largest_fraction", "largest_fraction",
               "second_fraction", "third_fraction", "case"}
    return [c for c in runs.columns if c not in results]
