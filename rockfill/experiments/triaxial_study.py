"""The size-effect study of the virtual triaxial test (SPEC C7): sizes × σ_3, with and without breakage.

Room: experiments, the virtual triaxial test (see :mod:`.triaxial`). Builds the rows (nominal
size × confining stress × breakage on/off), runs them through
:func:`rockfill.sweep.ensemble.run_ensemble` (local processes or a Dask scheduler; a finished
test is read back from its folder and an interrupted one carried on from its checkpoint), then
passes every record through the lab's own triaxial analysis: the indexes table of
:func:`rockfill.lab.triaxial.tabulate_triaxial_indexes`, the size-effect lines of
:func:`rockfill.lab.triaxial.fit_index_size_trend` (as Figs. III.10–III.13 fit the measured
ones), and the lab's figures: the curves of each σ_3 (Fig. III.8) and φ_f against the size
(Fig. III.10b), plus Hardin's B_r against the size. May touch :mod:`.triaxial`,
:mod:`rockfill.lab`, :mod:`rockfill.sweep`, :mod:`rockfill.report`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.triaxial import TriaxialResult, TriaxialTest, read_triaxial_result
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.experiments.run_folder import run_folder_state

__all__ = ["QUICK", "TriaxialStudyResult", "run_triaxial_in_folder", "run_triaxial_study", "triaxial_rows"]

#: the quick variant: fewer balls, 4 % of axial strain in 1 % increments
QUICK = {"sample.n_balls": 250, "loading.final_strain": 0.04, "loading.strain_increment": 0.01,
         "breakage.quiet_time": 2e-4}

#: the thesis's lab confining stresses (Fig. III.8)
LAB_CONFINING = (300e3, 600e3, 1000e3, 1500e3)


def _label(d_n, sigma_3, breakage):
    return f"dn{d_n * 1e3:g}mm_s3_{sigma_3 / 1e3:g}kPa_{'crushable' if breakage else 'rigid'}"


def triaxial_rows(config: TriaxialConfig, sizes, confining, breakage=(True, False)) -> list[dict]:
    """One row per nominal size [m], σ_3 [Pa] and breakage flag, each with its own config (a dict)."""
    sizes, confining, breakage = list(sizes), list(confining), list(breakage)
    if not sizes or not confining or not breakage:
        raise InputError("needs at least one size, one confining stress and one breakage setting",
                         field="sizes" if not sizes else "confining" if not confining else "breakage")
    rows = []
    # the sizes innermost: the workers that start together deposit different samples, and the
    # later tests of a size find its deposit in the cache
    for s3 in confining:
        for b in breakage:
            for d in sizes:
                name = _label(d, s3, b)
                over = {"name": name, "sample.nominal_diameter": float(d), "loading.confining_stress": float(s3),
                        "breakage.enabled": bool(b)}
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


@dataclass
class TriaxialStudyResult:
    runs: pd.DataFrame
    indexes: pd.DataFrame
    trends: pd.DataFrame
    results: dict
    files: tuple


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
                       confining=LAB_CONFINING, breakage=(True, False), quick: bool = False,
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
    scheduler, n_workers, progress
        See :func:`rockfill.sweep.ensemble.run_ensemble`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.lab.triaxial import plot_triaxial_curves, tabulate_triaxial_indexes
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv
    from rockfill.sweep.ensemble import run_ensemble

    config = config or TriaxialConfig()
    if quick:
        config = with_overrides(config, QUICK)
    # absolute: the workers of a remote scheduler (on a shared file system) may start elsewhere
    out = Path(out_dir).resolve()
    rows = [dict(r, folder=str(out / r["key"]), deposit=str(out / "deposit"))
            for r in triaxial_rows(config, sizes, confining, breakage)]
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
    table["relative_breakage_hardin"] = [results[k].relative_breakage() for k in ixs]
    table["n_final"] = [int(results[k].diameters.size) for k in ixs]
    table["volumetric_strain_end [%]"] = [100 * results[k].curve["eps_v"].iloc[-1] for k in ixs]
    by_flag = {}
    for k, ix in ixs.items():
        by_flag.setdefault("crushable" if results[k].config.breakage.enabled else "rigid", []).append(ix)
    trends = _trend_table(by_flag)
    files = [write_csv(out / "triaxial_runs.csv", runs), write_csv(out / "triaxial_indexes.csv", table)]
    if not trends.empty:
        files.append(write_csv(out / "triaxial_size_trends.csv", trends))
    figs = []
    levels = sorted({results[k].record.confining_stress for k in results})
    for s3 in levels:
        fig, axes = plt.subplots(2, 1, figsize=(6.2, 7.0), sharex=True)
        recs = [results[k].record for k in results if results[k].record.confining_stress == s3]
        plot_triaxial_curves(recs, axes=axes)
        axes[0].set_title(f"Virtual triaxial tests, σ_3 = {s3 / 1e3:g} kPa (cf. Fig. III.8)")
        axes[0].legend(fontsize=6)
        fig.tight_layout()
        figs += save_figure(fig, out / f"fig_curves_s3_{s3 / 1e3:g}kPa")
        plt.close(fig)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    # from the indexes table: B_r computed once per test, not again for the figure
    for (flag, s3), g in table.sort_values("nominal_diameter [mm]").groupby(
            ["breakage", "confining_stress [kPa]"], sort=True):
        name, mark = ("crushable", "o-") if flag else ("rigid", "s--")
        d = g["nominal_diameter [mm]"]
        ax1.plot(d, g["friction_angle [deg]"], mark, label=f"{name}, σ_3 = {s3:g} kPa")
        if flag:
            ax2.plot(d, g["relative_breakage_hardin"], "o-", label=f"σ_3 = {s3:g} kPa")
    ax1.set_xlabel("nominal particle size d_n [mm]")
    ax1.set_ylabel("φ_f [deg] (failure after ASTM D7181)")
    ax1.set_title("Friction angle at failure against size (cf. Fig. III.10b)")
    ax1.legend(fontsize=6)
    ax2.set_xlabel("nominal particle size d_n [mm]")
    ax2.set_ylabel("Hardin's relative breakage B_r [-]")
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
            f"{' and '.join('crushable' if b else 'rigid' for b in breakage)} particles; "
            f"{config.sample.n_balls} balls each, sheared to ε_a = {config.loading.final_strain * 100:g} %. The records "
            "went through the lab's triaxial analysis (failure after ASTM D7181, φ_f, E_1, K_1, M_f, M_d) and its "
            "size-effect fits.")
    files.append(write_html_report(out / "triaxial_study.html", "Virtual triaxial tests with particle breakage", [
        Section("Summary", text, tables=[("indexes per test (the lab's analysis)", table)]
                + ([("size-effect lines (the lab's fits)", trends)] if not trends.empty else []),
                figures=[p for p in figs if Path(p).suffix == ".svg"])], note="rockfill triaxial study"))
    return TriaxialStudyResult(runs, table, trends, results, tuple(Path(f) for f in files))
