"""The size-effect study of the virtual triaxial test (SPEC C7): sizes × σ_3, with and without breakage.

Room: experiments, the virtual triaxial test (see :mod:`.triaxial`). Builds the rows (seed ×
nominal size × confining stress × breakage on/off), runs them through
:func:`rockfill.sweep.ensemble.run_ensemble` (local processes or a Dask scheduler; a finished
test is read back from its folder and an interrupted one carried on from its checkpoint), then
passes every record through the lab's own triaxial analysis: the indexes table of
:func:`rockfill.lab.triaxial.tabulate_triaxial_indexes`, the size-effect lines of
:func:`rockfill.lab.triaxial.fit_index_size_trend` (as Figs. III.10–III.13 fit the measured
ones), and the lab's figures: the curves of each σ_3 (Fig. III.8) and φ_f against the size
(Fig. III.10b), plus Hardin's B_r against the size. Over several seeds, the mean and standard
deviation of each case, and what breakage does on each deposit (the crushable test against
the rigid one of the same seed). May touch :mod:`.triaxial`,
:mod:`rockfill.lab`, :mod:`rockfill.sweep`, :mod:`rockfill.report`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.triaxial import TriaxialResult, TriaxialTest, read_triaxial_result
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.experiments.run_folder import run_folder_state

__all__ = ["QUICK", "TriaxialStudyResult", "paired_breakage_effect", "run_triaxial_in_folder", "run_triaxial_study",
           "seed_statistics", "triaxial_rows"]

#: the quick variant: fewer balls, 4 % of axial strain in 1 % increments
QUICK = {"sample.n_balls": 250, "loading.final_strain": 0.04, "loading.strain_increment": 0.01,
         "breakage.quiet_time": 2e-4}

#: the thesis's lab confining stresses (Fig. III.8)
LAB_CONFINING = (300e3, 600e3, 1000e3, 1500e3)


def _label(d_n, sigma_3, breakage, seed):
    return f"dn{d_n * 1e3:g}mm_s3_{sigma_3 / 1e3:g}kPa_{'crushable' if breakage else 'rigid'}_seed{seed}"


def _seed_list(config, seeds):
    seeds = [config.sample.seed] if seeds is None else list(seeds)
    bad = [s for s in seeds if isinstance(s, bool) or not isinstance(s, numbers.Integral) or s < 0]
    if not seeds or bad:
        raise InputError("needs one or more seeds, whole numbers >= 0", field="seeds",
                         value=bad[0] if bad else seeds, allowed="e.g. 1,2,3")
    if len(set(seeds)) < len(seeds):
        raise InputError("a seed given twice", field="seeds", value=seeds, allowed="distinct seeds")
    return seeds


def triaxial_rows(config: TriaxialConfig, sizes, confining, breakage=(True, False), seeds=None) -> list[dict]:
    """One row per seed, nominal size [m], σ_3 [Pa] and breakage flag, each with its own config (a dict).

    ``seeds``: the realisations (each its own deposit, and the crushable and rigid tests of
    one seed share it); ``None``: the config's ``sample.seed`` alone.
    """
    sizes, confining, breakage = list(sizes), list(confining), list(breakage)
    if not sizes or not confining or not breakage:
        raise InputError("needs at least one size, one confining stress and one breakage setting",
                         field="sizes" if not sizes else "confining" if not confining else "breakage")
    rows = []
    # seeds outermost: a study stopped part-way holds whole realisations; the sizes innermost:
    # the workers that start together deposit different samples, and the later tests of a
    # size find its deposit in the cache
    for seed in _seed_list(config, seeds):
        for s3 in confining:
            for b in breakage:
                for d in sizes:
                    name = _label(d, s3, b, seed)
                    over = {"name": name, "sample.nominal_diameter": float(d), "loading.confining_stress": float(s3),
                            "breakage.enabled": bool(b), "sample.seed": int(seed)}
                    rows.append(dict(key=name, config=with_overrides(config, over).model_dump(mode="json")))
    return rows


def run_triaxial_in_folder(cfg: TriaxialConfig, folder, deposit=None, progress=None) -> tuple[TriaxialResult, str]:
    """Run ``cfg`` in ``folder`` (tables, ``checkpoint/``), or read back what a study left there.

    Returns ``(result, how)``: ``"reused"`` (the folder holds the finished run of this config),
    ``"resumed"`` (carried on from its checkpoint, which :meth:`TriaxialTest.run` accepts only
    for this config or this config with another final strain, naming the field that differs)
    or ``"ran"``. A finished run of another config without a checkpoint is refused, naming the
    field: results are not overwritten. The test's VTK frames go to ``folder/vtk``.
    """
    folder = Path(folder)
    cfg = with_overrides(cfg, {"output.directory": str(folder)})
    how = run_folder_state(folder, cfg)
    if how == "reused":
        return read_triaxial_result(folder), "reused"
    ck = folder / "checkpoint"
    resume = how == "resumed"
    res = TriaxialTest(cfg).run(checkpoint=ck, resume=resume, progress=progress, deposit_cache=deposit)
    res.write(folder)
    return res, "resumed" if resume else "ran"


def _task(config, folder, deposit):
    """One test (a picklable ensemble task); the summary's scalars."""
    cfg = TriaxialConfig.model_validate(config)
    res, how = run_triaxial_in_folder(cfg, folder, deposit)
    return dict(res.summary(), how=how)


#: the columns that name a case (with the breakage flag, a test; with the seed, one realisation of it)
CASE = ["nominal_diameter [mm]", "confining_stress [kPa]"]
#: the indexes averaged over the seeds
SEED_COLUMNS = ["friction_angle [deg]", "failure_deviator [kPa]", "failure_stress_ratio [-]", "secant_modulus [MPa]",
                "relative_breakage_hardin", "volumetric_strain_end [%]", "n_final"]


def seed_statistics(frame: pd.DataFrame, by, columns) -> pd.DataFrame:
    """Mean and sample standard deviation over the realisations of each case.

    Parameters
    ----------
    frame : DataFrame
        One row per realisation (a ``seed`` column and the columns of ``by`` and ``columns``).
    by : list of str
        The columns that name a case (size, σ_3, breakage flag).
    columns : list of str
        The quantities to average.

    Returns
    -------
    DataFrame
        One row per case: ``by``, ``seeds`` (how many realisations), then ``<q> mean`` and
        ``<q> std`` (``ddof = 1``: NaN for a case of one realisation) per quantity. A NaN
        value (a test without that index) is left out of its mean and std.
    """
    missing = [c for c in [*by, "seed", *columns] if c not in frame.columns]
    if missing:
        raise InputError("missing column", field=missing[0], allowed=", ".join(frame.columns))
    g = frame.groupby(list(by), sort=True)
    out = g["seed"].nunique().rename("seeds").reset_index()
    for c in columns:
        out[f"{c} mean"] = g[c].mean().to_numpy()
        out[f"{c} std"] = g[c].std(ddof=1).to_numpy()
    return out


def paired_breakage_effect(table: pd.DataFrame) -> pd.DataFrame:
    """What breakage does to each realisation: the crushable test against the rigid one on the same deposit.

    Rows of the study's indexes table are paired on size, σ_3 and seed (the two tests of a pair
    start from one deposit, consolidated the same way, so the scatter of one sample to another
    cancels). One row per pair: ``friction_angle_loss [deg]`` (φ_f rigid − φ_f crushable),
    ``stress_ratio_ratio [-]`` (M_f crushable / M_f rigid), ``volumetric_strain_gain [%]``
    (ε_v at the end, crushable − rigid; contraction positive) and the crushable test's
    ``relative_breakage_hardin``. Cases run with one flag only give no pair.
    """
    key = [*CASE, "seed"]
    cols = ["friction_angle [deg]", "failure_stress_ratio [-]", "volumetric_strain_end [%]"]
    c = table[table["breakage"].astype(bool)].set_index(key)
    r = table[~table["breakage"].astype(bool)].set_index(key)
    both = c.index.intersection(r.index).sort_values()
    c, r = c.loc[both], r.loc[both]
    out = pd.DataFrame({
        "friction_angle_loss [deg]": r[cols[0]] - c[cols[0]],
        "stress_ratio_ratio [-]": c[cols[1]] / r[cols[1]],
        "volumetric_strain_gain [%]": c[cols[2]] - r[cols[2]],
        "relative_breakage_hardin": c["relative_breakage_hardin"]}, index=both)
    return out.reset_index()


@dataclass
class TriaxialStudyResult:
    """The study's tables: ``runs`` (how each test was had), ``indexes`` (the lab's indexes per
    test, with its seed), ``trends`` (the lab's size lines, through every realisation),
    ``seed_means`` (:func:`seed_statistics` of the indexes per size, σ_3 and breakage flag),
    ``pairs`` (:func:`paired_breakage_effect`: crushable against rigid on each deposit),
    ``breakage_effect`` (the pairs' seed statistics per size and σ_3); ``results`` the tests by
    name, ``files`` what was written."""

    runs: pd.DataFrame
    indexes: pd.DataFrame
    trends: pd.DataFrame
    results: dict
    files: tuple
    seed_means: pd.DataFrame | None = None
    breakage_effect: pd.DataFrame | None = None
    pairs: pd.DataFrame | None = None


def _trend_table(indexes_by_flag) -> pd.DataFrame:
    """Lines ``index = slope · d_M + intercept`` per σ_3 and breakage flag (the lab's fit, Figs. III.10–III.13)."""
    from rockfill.lab.triaxial import fit_index_size_trend

    out = []
    for flag, ixs in indexes_by_flag.items():
        if len({ix.max_size for ix in ixs}) < 2:
            continue
        for q, scale, unit in (("friction_angle", 180 / math.pi, "deg"), ("failure_deviator", 1e-3, "kPa"),
                               ("secant_modulus", 1e-6, "MPa"), ("failure_stress_ratio", 1.0, "-")):
            try:
                f = fit_index_size_trend(ixs, q)
            except InputError:
                continue  # a level with fewer than two sizes
            for s, a, b, r2 in zip(f.levels, f.slope, f.intercept, f.r2):
                out.append({"breakage": flag, "index": q, "sigma_3 [kPa]": s / 1e3,
                            f"slope [{unit}/mm]": a * scale * 1e-3, f"intercept [{unit}]": b * scale, "r2": r2})
    return pd.DataFrame(out)


def run_triaxial_study(config: TriaxialConfig | None = None, *, out_dir, sizes=(2.5e-3, 5e-3, 10e-3),
                       confining=LAB_CONFINING, breakage=(True, False), seeds=None, quick: bool = False,
                       scheduler: str | None = None, n_workers: int | None = None,
                       progress: bool = True) -> TriaxialStudyResult:
    """Run the triaxial test per size, σ_3 and breakage flag; analyse them as the lab's tests.

    Parameters
    ----------
    config : TriaxialConfig, optional
        Base config (default: the shipped defaults); with ``quick``, :data:`QUICK` on top.
    out_dir : path
        Each test in ``<out_dir>/<name>`` (a rerun reads back the finished tests and carries on
        the interrupted ones); deposits shared in ``<out_dir>/deposit``. A remote ``scheduler``
        needs it on a file system its workers share.
    sizes, confining, breakage
        Nominal sizes [m] (Table V.2 rows: 2.5, 5, 10 mm), σ_3 [Pa] (the lab's 300–1500 kPa),
        and which of crushable / rigid particles.
    seeds : iterable of int, optional
        Realisations: each seed deposits its own samples (its crushable and rigid tests share
        them). Default: the config's ``sample.seed`` alone. With several, the tables
        ``triaxial_seed_means.csv`` and ``triaxial_breakage_effect.csv`` give mean and standard
        deviation per case, and the size-effect figure draws the means with ±1 std.
    scheduler, n_workers, progress
        See :func:`rockfill.sweep.ensemble.run_ensemble`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.lab.triaxial import plot_triaxial_curves, tabulate_triaxial_indexes
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.lab_strength import lab_strength_section
    from rockfill.report.output import save_figure, write_csv
    from rockfill.sweep.ensemble import run_ensemble

    config = config or TriaxialConfig()
    if quick:
        config = with_overrides(config, QUICK)
    # absolute: the workers of a remote scheduler (on a shared file system) may start elsewhere
    out = Path(out_dir).resolve()
    rows = [dict(r, folder=str(out / r["key"]), deposit=str(out / "deposit"))
            for r in triaxial_rows(config, sizes, confining, breakage, seeds)]
    runs = run_ensemble(_task, rows, scheduler=scheduler, n_workers=n_workers, progress=progress,
                        description="triaxial tests")
    runs = runs.drop(columns=[c for c in ("config", "deposit") if c in runs.columns])
    # one analysis for lab and simulation: every record read back from its folder and passed
    # through the lab's functions
    results = {r["key"]: read_triaxial_result(r["folder"]) for r in rows}
    ixs = {k: v.indexes() for k, v in results.items()}
    table = tabulate_triaxial_indexes(ixs.values())
    table.insert(1, "nominal_diameter [mm]", [results[k].config.sample.nominal_diameter * 1e3 for k in ixs])
    table.insert(2, "breakage", [results[k].config.breakage.enabled for k in ixs])
    table.insert(3, "seed", [results[k].config.sample.seed for k in ixs])
    table["relative_breakage_hardin"] = [results[k].relative_breakage() for k in ixs]
    table["n_final"] = [int(results[k].diameters.size) for k in ixs]
    table["volumetric_strain_end [%]"] = [100 * results[k].curve["eps_v"].iloc[-1] for k in ixs]
    # the consolidated sample's bulk order (random: about 0.42): a crystal carries several times the deviator
    table["q6_start"] = [results[k].curve["q6"].iloc[0] if "q6" in results[k].curve else float("nan") for k in ixs]
    by_flag = {}
    for k, ix in ixs.items():
        by_flag.setdefault("crushable" if results[k].config.breakage.enabled else "rigid", []).append(ix)
    trends = _trend_table(by_flag)
    means = seed_statistics(table, [*CASE, "breakage"], SEED_COLUMNS)
    pairs = paired_breakage_effect(table)
    effect = seed_statistics(pairs, CASE, [c for c in pairs.columns if c not in (*CASE, "seed")])
    files = [write_csv(out / "triaxial_runs.csv", runs), write_csv(out / "triaxial_indexes.csv", table),
             write_csv(out / "triaxial_seed_means.csv", means)]
    if not pairs.empty:
        files += [write_csv(out / "triaxial_breakage_pairs.csv", pairs),
                  write_csv(out / "triaxial_breakage_effect.csv", effect)]
    if not trends.empty:
        files.append(write_csv(out / "triaxial_size_trends.csv", trends))
    figs = []
    levels = sorted({results[k].record.confining_stress for k in results})
    # the curves of one realisation (all of them would be unreadable); the others are in the tables
    first = min(results[k].config.sample.seed for k in results)
    several = len({results[k].config.sample.seed for k in results}) > 1
    for s3 in levels:
        fig, axes = plt.subplots(2, 1, figsize=(6.2, 7.0), sharex=True)
        recs = [results[k].record for k in results
                if results[k].record.confining_stress == s3 and results[k].config.sample.seed == first]
        plot_triaxial_curves(recs, axes=axes)
        axes[0].set_title(f"Virtual triaxial tests, σ_3 = {s3 / 1e3:g} kPa (cf. Fig. III.8)"
                          + (f", seed {first}" if several else ""))
        axes[0].legend(fontsize=6)
        fig.tight_layout()
        figs += save_figure(fig, out / f"fig_curves_s3_{s3 / 1e3:g}kPa")
        plt.close(fig)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    # from the tables: B_r computed once per test, not again for the figure; the seed means
    # with ±1 std (no bar for a single seed)
    nseeds = int(table["seed"].nunique())
    # one colour per σ_3, crushable solid and rigid dashed
    colour = {s3: f"C{i}" for i, s3 in enumerate(sorted(means["confining_stress [kPa]"].unique()))}
    for (flag, s3), g in means.groupby(["breakage", "confining_stress [kPa]"], sort=True):
        name, mark = ("crushable", "o-") if flag else ("rigid", "s--")
        d = g["nominal_diameter [mm]"]
        ax1.errorbar(d, g["friction_angle [deg] mean"], yerr=g["friction_angle [deg] std"], fmt=mark, capsize=3,
                     color=colour[s3], label=f"{name}, σ_3 = {s3:g} kPa")
        if flag:
            ax2.errorbar(d, g["relative_breakage_hardin mean"], yerr=g["relative_breakage_hardin std"], fmt="o-",
                         capsize=3, color=colour[s3], label=f"σ_3 = {s3:g} kPa")
    seeds_txt = f" (mean ± std of {nseeds} seeds)" if nseeds > 1 else ""
    ax1.set_xlabel("nominal particle size d_n [mm]")
    ax1.set_ylabel("φ_f [deg] (failure after ASTM D7181)" + seeds_txt)
    ax1.set_title("Friction angle at failure against size (cf. Fig. III.10b)")
    ax1.legend(fontsize=6)
    ax2.set_xlabel("nominal particle size d_n [mm]")
    ax2.set_ylabel("Hardin's relative breakage B_r [-]" + seeds_txt)
    ax2.set_title("Breakage at the end of the shear")
    if ax2.lines:
        ax2.legend(fontsize=6)
    fig.tight_layout()
    figs += save_figure(fig, out / "fig_size_effect")
    plt.close(fig)
    files += figs
    text = (f"{len(results)} virtual drained triaxial tests: d_n = "
            f"{', '.join(f'{d * 1e3:g}' for d in sorted(set(sizes)))} mm, σ_3 = "
            f"{', '.join(f'{s / 1e3:g}' for s in levels)} kPa, "
            f"{' and '.join('crushable' if b else 'rigid' for b in breakage)} particles, "
            f"{nseeds} realisation{'s' if nseeds > 1 else ''} (seed{'s' if nseeds > 1 else ''} "
            f"{', '.join(str(x) for x in sorted(table['seed'].unique()))}); "
            f"{config.sample.n_balls} balls each, sheared to ε_a = {config.loading.final_strain * 100:g} %. The records "
            "went through the lab's triaxial analysis (failure after ASTM D7181, φ_f, E_1, K_1, M_f, M_d) and its "
            "size-effect fits. What breakage does is read on pairs: the crushable and the rigid test of one seed "
            "start from the same deposit.")
    tables = [("indexes per test (the lab's analysis)", table), ("mean and std over the seeds", means)]
    if not pairs.empty:
        tables.append(("breakage effect: crushable against rigid on the same deposit, over the seeds", effect))
    if not trends.empty:
        tables.append(("size-effect lines (the lab's fits, through every realisation)", trends))
    sections = [Section("Summary", text, tables=tables, figures=[p for p in figs if Path(p).suffix == ".svg"])]
    strength = lab_strength_section(out)
    files.append(write_html_report(out / "triaxial_study.html", "Virtual triaxial tests with particle breakage",
                                   sections + ([strength] if strength is not None else []),
                                   note="rockfill triaxial study"))
    return TriaxialStudyResult(runs, table, trends, results, tuple(Path(f) for f in files), means, effect, pairs)
