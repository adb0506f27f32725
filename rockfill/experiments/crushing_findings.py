"""Findings of a crushing study: numbers and the thesis's statements checked on its results.

Room: experiments, crushing studies (see :mod:`.crushing_studies`). Holds :func:`assess_study`
(``check_*`` booleans per study), :func:`valid_tests` (the tests a lab would keep) and
:func:`weibull_records` (simulated tests as :class:`~rockfill.records.CrushingRecord`). May touch
:mod:`.crushing_registry`, :mod:`rockfill.records`, and :mod:`rockfill.lab` lazily; no simulation.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from rockfill.experiments.crushing_registry import _EXACT_SCALES, STUDIES

__all__ = ["assess_study", "valid_tests", "weibull_records"]


def _fit_power(x, y):
    """``y = a x^b`` by least squares on logs; (a, b, R²)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0)
    if ok.sum() < 2:
        return float("nan"), float("nan"), float("nan")
    lx, ly = np.log(x[ok]), np.log(y[ok])
    b, la = np.polyfit(lx, ly, 1)
    res = ly - (la + b * lx)
    r2 = 1.0 - res.var() / ly.var() if ly.var() > 0 else 1.0
    return float(np.exp(la)), float(b), float(r2)


def _decreasing(y) -> bool:
    y = np.asarray(y, float)
    return bool(y.size > 1 and y[-1] < y[0])


def _pieces(runs) -> dict:
    counts = runs["main_pieces"].value_counts().sort_index()
    out = {"main_pieces_counts": {int(k): int(v) for k, v in counts.items()},
           "split_in_two_or_three": float(runs["main_pieces"].isin([2, 3]).mean())}
    if "crack_main_pieces" in runs:
        cc = runs["crack_main_pieces"].value_counts().sort_index()
        out["crack_main_pieces_counts"] = {int(k): int(v) for k, v in cc.items()}
        out["crack_split_in_two_or_three"] = float(runs["crack_main_pieces"].isin([2, 3]).mean())
    if "rule" in runs:
        # "global max": no main drop by max_strain, so σ_f is the end force, not a failure
        out["runs_without_failure"] = int((runs["rule"] == "global max").sum())
    if "peak_force" in runs and len(runs):
        # without the seating rule (seating.min_contacts = 0) an apex ball on two supports rolls
        # off the frictionless platen and the body sits a layer spacing lower: never loaded
        out["runs_not_loaded"] = int((runs["peak_force"] < 0.05 * runs["peak_force"].median()).sum())
    return out


def valid_tests(runs: pd.DataFrame) -> pd.Series:
    """Which simulated tests a lab would keep: seated, loaded, and at least one bond broken.

    A test in which no bond broke lost its load because the particle slipped out between
    the frictionless platens (loaded through two single balls not on one vertical), not
    because it failed; a lab discards such a test.
    """
    ok = (runs["broken_end"] > 0) & (runs["peak_force"] > 0)
    if "seated" in runs:
        ok &= runs["seated"].astype(bool)
    return ok


def weibull_records(runs: pd.DataFrame, curves: dict, size_class: str = "simulation"):
    """The simulated tests of a study as :class:`CrushingRecord` (thinned curves), for :mod:`rockfill.lab`."""
    from rockfill.records import CrushingRecord

    out = []
    for _, row in runs.iterrows():
        c = curves[row["key"]]
        out.append(CrushingRecord(particle_id=row["key"], diameter=float(row["diameter"]),
                                  displacement=c["curve_displacement"], force=c["curve_force"],
                                  size_class=size_class, origin="simulation", meta={"n_balls": int(row["n_balls"])}))
    return out


def assess_study(name: str, runs: pd.DataFrame, summary: pd.DataFrame, curves: dict | None = None) -> dict:
    """Numbers and the thesis's qualitative statements checked on a study's results.

    Returns a dict of numbers and ``check_*`` booleans (peak force rising with rate above
    0.02 m/s, σ_f settled at the largest ball numbers, 0° strongest, σ_f falling with flaw
    number and flaw volume ratio, two or three main pieces, ...).
    """
    s = summary
    f: dict = _pieces(runs)
    sm, pk = s["strength_mean"].to_numpy(), s["peak_force_mean"].to_numpy()
    if name == "loading_rate":
        v = s["loading_rate"].to_numpy()
        hi = v >= 0.02 - 1e-12
        lo = v <= 0.02 + 1e-12
        f["peak_force_by_rate"] = dict(zip(map(float, v), map(float, pk)))
        f["check_peak_rises_above_0.02"] = bool(np.all(np.diff(pk[hi]) > 0))
        f["peak_ratio_0.32_to_0.02"] = float(pk[hi][-1] / pk[hi][0]) if hi.sum() > 1 else float("nan")
        f["spread_below_0.02"] = float(np.ptp(pk[lo]) / pk[lo].mean()) if lo.sum() > 1 else float("nan")
    elif name == "ball_size":
        n = s["n_balls"].to_numpy()
        a, b, r2 = _fit_power(s["ball_diameter"], n)
        f.update(ne_power_a=a, ne_power_b=b, ne_power_r2=r2, max_balls=int(n.max()))
        f["quadratic_strength_fit"] = np.polyfit(s["ball_diameter"], sm, 2).tolist() if len(s) > 2 else []
        order = np.argsort(n)
        f["strength_change_last_two"] = float(abs(sm[order[-1]] - sm[order[-2]]) / sm[order[-1]])
        f["check_settled_at_5000"] = bool(n.max() >= 5000 and f["strength_change_last_two"] < 0.1)
    elif name == "rev":
        for o, t in s.groupby("orientation"):
            t = t.sort_values("n_balls")
            n, st = t["n_balls"].to_numpy(), t["strength_mean"].to_numpy()
            key = f"{o:g}deg"
            f[f"strength_by_n_balls_{key}"] = {int(a): float(b) for a, b in zip(n, st)}
            if "bonded_share" in t:
                # the "yade" network's share of bonded touching pairs comes from rounding and
                # varies with d_e; the "lattice" network's is 1
                f[f"bonded_share_by_n_balls_{key}"] = {int(a): float(b) for a, b in zip(n, t["bonded_share"])}
            for lo in (1000, 2000, 5000):
                sel = st[n >= lo]
                f[f"strength_spread_from_{lo}_{key}"] = (float(np.ptp(sel) / sel.mean()) if sel.size > 1
                                                        else float("nan"))
            if n.size > 1:
                f[f"strength_change_last_two_{key}"] = float(abs(st[-1] - st[-2]) / st[-1])
            if o == 0.0:
                f["max_balls"] = int(n.max())
                big = st[n >= 5000]
                f["check_settled_at_5000"] = bool(big.size > 1 and np.ptp(big) / big.mean() < 0.1)
    elif name == "rev_offsets":
        t = s.sort_values("n_balls")
        n, st = t["n_balls"].to_numpy(), t["strength_mean"].to_numpy()
        sd = t["strength_std"].to_numpy()
        f["strength_mean_by_n_balls"] = {int(a): float(b) for a, b in zip(n, st)}
        f["strength_cv_by_n_balls"] = {int(a): float(c / b) for a, b, c in zip(n, st, sd)}
        if {"top_layer_balls", "strength"} <= set(runs.columns) and len(runs) > 2:
            # over all runs: does the facet the top platen meets explain σ_f?
            f["strength_vs_top_layer_spearman"] = float(runs[["top_layer_balls", "strength"]].corr("spearman").iloc[0, 1])
        f["max_balls"] = int(n.max())
        big = st[n >= 5000]
        f["check_settled_at_5000"] = bool(big.size > 1 and np.ptp(big) / big.mean() < 0.1)
        if "strength_mean_crushed" in t:
            # the same over the tests that failed by crushing (tabulate_study): slipped and
            # unfailed carvings (small pole facets) left out, as a lab would
            sc = t["strength_mean_crushed"].to_numpy()
            f["n_crushed_by_n_balls"] = {int(a): int(b) for a, b in zip(n, t["n_crushed"])}
            f["strength_mean_crushed_by_n_balls"] = {int(a): float(b) for a, b in zip(n, sc)}
            bigc = sc[(n >= 5000) & np.isfinite(sc)]
            f["check_settled_at_5000_crushed"] = bool(bigc.size > 1 and np.ptp(bigc) / bigc.mean() < 0.1)
    elif name == "orientation":
        o = s["orientation"].to_numpy()
        f["peak_force_by_orientation"] = dict(zip(map(float, o), map(float, pk)))
        f["strongest_orientation"] = float(o[np.argmax(pk)])
        f["check_0_strongest"] = bool(f["strongest_orientation"] == 0.0)
    elif name == "agglomerate_size":
        a, b, r2 = _fit_power(s["diameter"], pk)
        cv = float(np.std(sm, ddof=1) / np.mean(sm)) if len(s) > 1 else 0.0
        f.update(force_power_b=b, force_power_r2=r2, strength_cv=cv,
                 check_strength_constant=bool(cv < 0.10), check_force_square_law=bool(abs(b - 2.0) < 0.2))
        exact = np.isin(s["scale"].to_numpy(), _EXACT_SCALES)
        if exact.sum() > 1:
            f["strength_cv_power_of_two_scales"] = float(np.std(sm[exact], ddof=1) / np.mean(sm[exact]))
            f["force_power_b_power_of_two_scales"] = _fit_power(s["diameter"][exact], pk[exact])[1]
    elif name == "size_flaws":
        intact = s[s["flaw_volume_ratio"] == 0.0].sort_values("diameter")
        flawed = s[s["flaw_volume_ratio"] > 0.0].sort_values("diameter")
        a, b, r2 = _fit_power(intact["diameter"], intact["n_balls"])

        def largest(t):
            return float(t["strength_mean"].iloc[-1]) if len(t) else float("nan")

        f.update(ne_power_b=b, ne_power_r2=r2, strength_intact_largest=largest(intact),
                 strength_flawed_largest=largest(flawed))
        f["check_flaws_weaken"] = bool(f["strength_flawed_largest"] < f["strength_intact_largest"])
        # Fig. IV.16's text: "when the agglomerate contains more than 5000 balls, a constant σ_f
        # is obtained even though the diameter of agglomerate continues to increase", for both
        # kinds; the sizes are those whose intact carving holds >= 5000 balls (d_e/d <= 0.0514)
        big = intact["diameter"].to_numpy(float)[intact["n_balls"].to_numpy() >= 5000]
        for label, t in (("intact", intact), ("flawed", flawed)):
            f[f"strength_{label}_by_diameter"] = {float(d): float(v) for d, v in zip(t["diameter"], t["strength_mean"])}
            # both kinds of a case take the same diameter value (one _si rounding per size)
            sel = t[t["diameter"].isin(big)]
            # all tests, and (as a lab keeps them) those that failed by crushing, without the
            # realisations that slipped between the platens or did not fail
            for col, tail in (("strength_mean", ""), ("strength_mean_crushed", "_crushed")):
                if col not in sel:
                    continue
                st = sel[col].to_numpy(float)
                st = st[np.isfinite(st)]
                spread = float(np.ptp(st) / st.mean()) if st.size > 1 else float("nan")
                f[f"strength_spread_from_5000_{label}{tail}"] = spread
                f[f"check_settled_at_5000_{label}{tail}"] = bool(spread < 0.1)
        # with realisations, is the largest flawed size weaker than the one before it, beyond the
        # scatter of its seeds? Welch's t-test on the two sizes' σ_f, run by run
        if {"diameter", "flaw_volume_ratio", "strength"} <= set(runs.columns) and big.size > 1:
            from scipy.stats import ttest_ind

            fl = runs[runs["flaw_volume_ratio"] > 0.0]
            before = fl.loc[fl["diameter"] == big[-2], "strength"].to_numpy(float)
            largest = fl.loc[fl["diameter"] == big[-1], "strength"].to_numpy(float)
            if before.size > 1 and largest.size > 1:
                f["strength_change_largest_flawed"] = float(largest.mean() / before.mean() - 1.0)
                f["strength_change_largest_flawed_welch_p"] = float(ttest_ind(largest, before, equal_var=False).pvalue)
    elif name in ("flaw_size", "flaw_number", "flaw_ratio"):
        x = STUDIES[name].x
        grp = STUDIES[name].group
        slopes, falls = {}, []
        for gv, t in s.groupby(grp):
            t = t.sort_values(x)
            xs = np.log10(t[x].to_numpy(float)) if name == "flaw_number" else t[x].to_numpy(float)
            if len(t) > 1:
                slopes[float(gv)] = float(np.polyfit(xs, t["strength_mean"], 1)[0])
                falls.append(slopes[float(gv)] < 0)
        f[f"slope_by_{grp}"] = slopes
        f[f"check_strength_falls_with_{x}"] = bool(falls and all(falls))
        if name == "flaw_ratio":
            f["quadratic_fit"] = np.polyfit(s[x], sm, 2).tolist() if len(s) > 2 else []
    elif name == "weibull" and curves is not None:
        from rockfill.lab.crushing import crushing_strength, fit_weibull_by_class

        ok = valid_tests(runs)
        f["n_runs"], f["n_valid"] = int(len(runs)), int(ok.sum())
        f["n_no_bond_broken"] = int((runs["broken_end"] == 0).sum())
        f["n_not_seated"] = int((~runs["seated"].astype(bool)).sum()) if "seated" in runs else 0
        runs = runs[ok]
        table = crushing_strength(weibull_records(runs, curves))
        for method in ("lsq", "mle"):
            fit = fit_weibull_by_class(table, method)["simulation"]
            f[f"m_{method}"], f[f"sigma0_{method}"], f[f"r2_{method}"] = fit.m, fit.sigma0, fit.r2
            f[f"m_{method}_unbiased"] = fit.m_unbiased
        f["n"] = int(len(table))
        f["strength_mean"] = float(table["strength"].mean())
        f["max_lab_vs_test_strength"] = float(np.max(np.abs(table["strength"].to_numpy() / runs["strength"].to_numpy() - 1)))
    return f
