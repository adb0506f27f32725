"""``rockfill oedometer run CONFIG.toml``, ``rockfill oedometer study sizes|params|criteria``, ``… studies``,
``… report DIR``, ``… calibrate CONFIG --lab NCL.csv``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from rockfill.cli._strength import SIZE_HARDENING_HELP, STRENGTH_FIT_HELP, STRENGTH_FROM_HELP, with_lab_strength

app = typer.Typer(help="Virtual oedometer test with particle breakage (SPEC C5).", no_args_is_help=True)


def _progress():
    from rich.console import Console

    con = Console(stderr=True)

    def show(r):
        con.print(f"level {r['level']:4d}  σ_v = {r['sigma_v'] / 1e6:8.3f} MPa  e = {r['e']:.4f}  "
                  f"N = {r['n_particles']:6d}  broken = {r['broken']:5d}  steps = {r['steps']:8d}  "
                  f"{r['wall_time']:7.1f} s")
    return show


def _lab_records(path: Path | None):
    """The measured NCLs of ``--lab`` (read, and checked, before anything runs), or None."""
    if path is None:
        return None
    from rockfill.lab.compression import read_compression_records

    return read_compression_records(path)


@app.command("run")
def run(config: Annotated[Path, typer.Argument(help="TOML config (sections sample, material, loading, "
                                                     "breakage, output)")],
        out: Annotated[Path | None, typer.Option(help="output folder (default: output.directory)")] = None,
        resume: Annotated[bool, typer.Option(help="continue from the checkpoint in OUT/checkpoint")] = False,
        quick: Annotated[bool, typer.Option(help="shrink the run (fewer balls, 4 MPa)")] = False,
        deposit_cache: Annotated[Path | None, typer.Option(help="folder of cached pre-compressed samples "
                                                                "(reused by runs with the same sample)")] = None,
        set_: Annotated[list[str] | None, typer.Option(
            "--set", help="override a config field, section.field=value (repeatable); with --resume only "
                          "loading.final_stress, loading.max_particles and output.* may differ from the "
                          "checkpoint's (a run carried on)")] = None,
        vtk_every: Annotated[int | None, typer.Option(help="a VTK frame every N load levels "
                                                           "(output.vtk_every)")] = None,
        lab: Annotated[Path | None, typer.Option(
            help="measured NCLs (the table `rockfill lab compression` reads) to set beside the run "
                 "through the same fits")] = None,
        strength_from: Annotated[Path | None, typer.Option(help=STRENGTH_FROM_HELP)] = None,
        strength_fit: Annotated[str, typer.Option(help=STRENGTH_FIT_HELP)] = "lsq",
        size_hardening: Annotated[str, typer.Option(help=SIZE_HARDENING_HELP)] = "weibull",
        ) -> int:
    """Run one oedometer test: its tables (CSV, JSON), VTK frames, and the lab's analysis, figures and page of it.

    Tables: curve, gradation, cn, particle_stress, events, diameters, compression_record (CSV) and
    summary.json; analysis.csv (yield, post-yield slope, fractal D), the fig_* figures and oedometer.html.
    """
    from rockfill.config import load_config, with_overrides
    from rockfill.errors import InputError
    from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
    from rockfill.experiments.oedometer_studies import QUICK

    if vtk_every is not None and vtk_every < 1:
        raise InputError("must be >= 1", field="--vtk-every", value=vtk_every)
    records = _lab_records(lab)
    cfg = load_config(OedometerConfig, config)
    if quick:
        cfg = with_overrides(cfg, QUICK)
    cfg, law = with_lab_strength(cfg, set_, strength_from, fit=strength_fit, hardening=size_hardening)
    if out is not None:
        cfg = with_overrides(cfg, {"output.directory": str(out)})
    if vtk_every is not None:
        cfg = with_overrides(cfg, {"output.vtk_every": vtk_every})
    d = Path(cfg.output.directory)
    if law is not None:
        from rockfill.report.lab_strength import write_lab_strength

        write_lab_strength(law, d)
    res = OedometerTest(cfg).run(checkpoint=d / "checkpoint" if cfg.output.checkpoint else None, resume=resume,
                                 progress=_progress(), deposit_cache=deposit_cache)
    from rockfill.experiments.oedometer_report import write_run_report

    for p in res.write(d) + write_run_report(res, d, lab=records):
        typer.echo(str(p))
    return 0


@app.command("calibrate")
def calibrate(config: Annotated[Path, typer.Argument(help="TOML config of the reference run")],
              lab: Annotated[Path | None, typer.Option(
                  help="a measured NCL (the table `rockfill lab compression` reads): target = its yield")] = None,
              test_id: Annotated[str | None, typer.Option(help="with --lab: the test to match, if it holds several")]
              = None,
              target_yield: Annotated[float | None, typer.Option(help="target yield stress σ_y [MPa]")] = None,
              out: Annotated[Path, typer.Option(help="output folder (run again: finished runs are read back)")]
              = Path("oedometer_calibration"),
              tolerance: Annotated[float, typer.Option(
                  help="accepted relative error of a check run's σ_y (one run's yield scatters by ~10 %)")] = 0.10,
              max_checks: Annotated[int, typer.Option(help="check runs at most")] = 2,
              keep_young: Annotated[bool, typer.Option(help="scale q_s only, not the moduli (no similarity)")]
              = False,
              yield_method: Annotated[str, typer.Option(
                  help="the yield matched, target and runs alike: bilinear (two lines' intersection), "
                       "smooth-bilinear (the run analysis's maximum curvature) or spline")] = "bilinear",
              quick: Annotated[bool, typer.Option(help="shrink the runs (fewer balls, 4 MPa)")] = False,
              set_: Annotated[list[str] | None, typer.Option(
                  "--set", help="override a config field, section.field=value (repeatable)")] = None,
              ) -> int:
    """Find q_s (and E with it) that give the run a measured yield stress: one reference run plus check runs."""
    from rockfill.config import load_config, parse_overrides, with_overrides
    from rockfill.errors import InputError
    from rockfill.experiments.oedometer import OedometerConfig
    from rockfill.experiments.oedometer_calibration import calibrate_yield, target_yield_from_records, write_calibration
    from rockfill.experiments.oedometer_studies import QUICK

    if (lab is None) == (target_yield is None):
        raise InputError("give the target: --lab FILE or --target-yield MPa", field="--lab / --target-yield",
                         allowed="one of the two")
    if test_id is not None and lab is None:
        raise InputError("--test-id picks a test of --lab", field="--test-id", value=test_id)
    from rockfill.lab.compression import YIELD_METHODS

    if yield_method not in YIELD_METHODS:
        raise InputError("unknown yield method", field="--yield-method", value=yield_method,
                         allowed=", ".join(YIELD_METHODS))
    records = _lab_records(lab)
    target = (target_yield_from_records(records, test_id, yield_method)[0] if records
              else float(target_yield) * 1e6)
    cfg = load_config(OedometerConfig, config)
    if quick:
        cfg = with_overrides(cfg, QUICK)
    if set_:
        cfg = with_overrides(cfg, parse_overrides(set_))
    from rich.console import Console

    con = Console(stderr=True)
    cal = calibrate_yield(cfg, target, out_dir=out, tolerance=tolerance, max_checks=max_checks,
                          scale_young=not keep_young, yield_method=yield_method, progress=_progress(),
                          log=lambda text: con.print(f"[bold]{text}[/bold]"))
    chosen = [r for r in records if test_id is None or r.test_id == test_id] if records else None
    for p in write_calibration(cal, out, lab=chosen):
        typer.echo(str(p))
    s = cal.summary()
    typer.echo(f"target σ_y {cal.target_yield / 1e6:.4g} MPa, reference {cal.reference_yield / 1e6:.4g} MPa; "
               f"k = {cal.factor:.4g}: σ_y {cal.yield_stress / 1e6:.4g} MPa ({cal.relative_error:+.1%}, "
               f"{'matched' if cal.matched else 'not matched'}); q_s = {s['q_s'] / 1e6:.4g} MPa at d_n, "
               f"E = {cal.config.material.young / 1e9:.4g} GPa")
    return 0


#: the studies of ``rockfill oedometer study``: name -> function of rockfill.experiments.oedometer_studies
STUDIES = {"sizes": "size_study", "params": "parametric_study", "criteria": "criteria_study"}


@app.command("studies")
def studies() -> int:
    """List the studies of ``rockfill oedometer study``."""
    from rockfill.experiments import oedometer_studies as S

    for name, fn in STUDIES.items():
        typer.echo(f"{name:9s} {(getattr(S, fn).__doc__ or '').strip().splitlines()[0]}")
    return 0


@app.command("study")
def study(which: Annotated[str, typer.Argument(help="sizes | params | criteria (rockfill oedometer studies)")],
          out: Annotated[Path, typer.Option(help="output folder; a study run again on it reads back the "
                                                 "finished runs and carries on the interrupted ones")]
          = Path("oedometer_study"),
          config: Annotated[Path | None, typer.Option(help="base TOML config")] = None,
          quick: Annotated[bool, typer.Option(help="quick variants (fewer balls, lower final stress)")] = False,
          workers: Annotated[int, typer.Option(help="runs side by side, one per local process (one thread "
                                                    "each; the same runs as in series)")] = 1,
          lab: Annotated[Path | None, typer.Option(
              help="measured NCLs (the table `rockfill lab compression` reads) to set beside the runs "
                   "through the same fits")] = None,
          scheduler: Annotated[str | None, typer.Option(
              help="Dask scheduler address tcp://… (its workers run the variants and write into --out, "
                   "which they must share), or 'serial'")] = None,
          set_: Annotated[list[str] | None, typer.Option(
              "--set", help="override a field of the base config, section.field=value (repeatable)")] = None,
          strength_from: Annotated[Path | None, typer.Option(
              help=STRENGTH_FROM_HELP + "; anchored at the base's d_n")] = None,
          strength_fit: Annotated[str, typer.Option(help=STRENGTH_FIT_HELP)] = "lsq",
          size_hardening: Annotated[str, typer.Option(help=SIZE_HARDENING_HELP)] = "weibull",
          ) -> int:
    """Run a study: sizes (Fig. V.16), params (Table V.4), criteria (Figs. V.17–V.21)."""
    from rockfill.config import load_config
    from rockfill.errors import InputError
    from rockfill.experiments import oedometer_studies as S
    from rockfill.experiments.oedometer import OedometerConfig

    if which not in STUDIES:
        raise InputError("unknown study", field="which", value=which, allowed=", ".join(STUDIES))
    if workers < 1:
        raise InputError("must be at least 1", field="--workers", value=workers)
    records = _lab_records(lab)
    base = load_config(OedometerConfig, config) if config else OedometerConfig()
    base, law = with_lab_strength(base, set_, strength_from, fit=strength_fit, hardening=size_hardening)
    if law is not None:
        from rockfill.report.lab_strength import write_lab_strength

        write_lab_strength(law, out)
    from rich.console import Console

    con = Console(stderr=True)
    getattr(S, STUDIES[which])(base, out_dir=out, quick=quick, progress=_progress(), workers=workers,
                               log=lambda text: con.print(f"[bold]{text}[/bold]"), scheduler=scheduler,
                               lab=records)
    typer.echo(str(out / "curves.csv"))
    typer.echo(str(out / "summary.csv"))
    typer.echo(str(out / "oedometer_study.html"))
    return 0


@app.command("report")
def report(folder: Annotated[Path, typer.Argument(help="a finished run's folder (with summary.json), or a "
                                                        "study's (its runs in subfolders)")],
           lab: Annotated[Path | None, typer.Option(
               help="measured NCLs (the table `rockfill lab compression` reads) to set beside the run or "
                    "the study's runs through the same fits")] = None) -> int:
    """Write (again) the analysis, figures and page of a finished run or study from its tables.

    For runs made before the pages existed, or carried on with ``--resume``: nothing is run.
    """
    from rockfill.errors import InputError
    from rockfill.experiments.oedometer import read_result
    from rockfill.experiments.oedometer_report import (plot_parameter_groups, plot_study, write_run_report,
                                                       write_study_report)

    if not folder.is_dir():
        raise InputError("no such folder", source=str(folder))
    records = _lab_records(lab)
    if (folder / "summary.json").exists():
        for p in write_run_report(read_result(folder), folder, lab=records):
            typer.echo(str(p))
        return 0
    meta = folder / "study.json"
    study = json.loads(meta.read_text()) if meta.exists() else {}
    # a study's own runs in its order; else every finished run below the folder
    runs = ([folder / k for k in study["variants"] if (folder / k / "summary.json").exists()] if "variants" in study
            else sorted(p.parent for p in folder.glob("*/summary.json")))
    if not runs:
        raise InputError("not a finished oedometer run or study", source=str(folder), field="summary.json",
                         value="missing", allowed="FOLDER/summary.json or FOLDER/<run>/summary.json")
    results = {p.name: read_result(p) for p in runs}
    files = []
    for name, r in results.items():
        files += write_run_report(r, folder / name)
    figs = plot_study(results, folder) + plot_parameter_groups(results, folder)  # the latter: Table V.4's
    files += figs + write_study_report(results, folder, figures=figs, lab=records,
                                       title=study.get("title", "Virtual oedometer study"))
    for p in files:
        typer.echo(str(p))
    return 0
