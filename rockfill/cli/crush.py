"""``rockfill crush …``: the virtual single-particle crushing test, its studies and calibration.

* ``rockfill crush run CONFIG.toml [--out] [--resume] [--vtk-every N] [--set section.field=value]``
  — one test; ``--resume --set run.max_strain=0.05`` continues a finished 3 % run to 5 %;
* ``rockfill crush study NAME [--quick] [--workers N] [--scheduler ADDR] [--out]`` — a
  parametric study of thesis Ch. IV §3 (``rockfill crush studies`` lists them);
* ``rockfill crush calibrate (--target-strength MPa | --record CSV) CONFIG.toml`` — t, c, E by
  the scaling of Eq. IV.16, written as a calibrated TOML config.

Each command validates its config on load (one-line error naming the field, exit status 2)
and writes CSV/JSON results, PNG/SVG figures and an HTML report into ``--out``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, List, Optional

import typer

from rockfill.errors import InputError

app = typer.Typer(help="Virtual single-particle crushing (thesis Ch. IV §3): one test, studies, calibration.",
                  no_args_is_help=True)

ConfigArg = Annotated[Path, typer.Argument(help="TOML config of the test (see rockfill/data/configs/single_crushing.toml).")]


def _load(path: Path):
    from rockfill.config import load_config
    from rockfill.experiments.crushing_config import CrushingConfig

    return load_config(CrushingConfig, path)


def config_to_toml(cfg) -> str:
    """The config as TOML text (None values omitted: they are the defaults)."""
    lines = []
    for section, values in cfg.model_dump().items():
        lines.append(f"[{section}]")
        for k, v in values.items():
            if v is None:
                continue
            if isinstance(v, (tuple, list)):  # TOML arrays (a tuple's repr is not TOML)
                lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
                continue
            lines.append(f'{k} = "{v}"' if isinstance(v, str) else
                         f"{k} = {str(v).lower()}" if isinstance(v, bool) else f"{k} = {v!r}")
        lines.append("")
    return "\n".join(lines)


def write_crushing_outputs(res, cfg, out: Path, name: str = "crush") -> list[Path]:
    """Tables (history, record, breaks, fragments), JSON summary, figures and HTML of one test."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from rockfill.lab.crushing import crushing_records_table
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv, write_json

    files = []
    # the long-table layout that `rockfill lab crushing` reads, in full precision
    files.append(write_csv(out / f"{name}_record.csv", crushing_records_table([res.record]), float_format="%.17g"))
    files.append(write_csv(out / f"{name}_history.csv", res.history))
    files.append(write_csv(out / f"{name}_breaks.csv", res.breaks))
    fr = res.fragments
    for kind, f in (("fragments", fr), ("crack_pieces", res.crack_pieces)):
        if f is not None:
            files.append(write_csv(out / f"{name}_{kind}.csv", pd.DataFrame(
                {"fragment": range(f.n_fragments), "balls": f.ball_counts, "volume": f.volumes,
                 "diameter": f.diameters, "volume_fraction": f.volume_fractions})))
    if res.pieces_history is not None:
        files.append(write_csv(out / f"{name}_pieces_history.csv", res.pieces_history))
    summary = res.summary()
    files.append(write_json(out / f"{name}.json", {"summary": summary, "config": cfg.model_dump()}))
    figs = []
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    res.plot(ax=ax)
    figs += save_figure(fig, out / f"{name}_force_displacement")
    fig, ax = plt.subplots(figsize=(6, 4))
    h = res.history
    ax.plot(h["time"] * 1e3, h["tensile"], label="tensile")
    ax.plot(h["time"] * 1e3, h["shear"], label="shear")
    ax.set(xlabel="time [ms]", ylabel="broken bonds", title=f"{res.n_bonds} initial bonds")
    ax.legend()
    figs += save_figure(fig, out / f"{name}_broken_bonds")
    fig, ax = plt.subplots(figsize=(6, 4))
    fr.plot(ax=ax)
    figs += save_figure(fig, out / f"{name}_fragments")
    files += figs
    text = "; ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in summary.items())
    files.append(write_html_report(out / f"{name}.html", "Single-particle crushing test",
                                   [Section("Result", text, figures=[p for p in figs if p.suffix == ".svg"])],
                                   note="rockfill crush run"))
    return files


@app.command()
def run(config: ConfigArg,
        out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path("rockfill-out/crush"),
        resume: Annotated[bool, typer.Option(help="Resume from the checkpoint in --out.")] = False,
        vtk_every: Annotated[Optional[int], typer.Option(help="Write a VTK frame every N steps.")] = None,
        set_: Annotated[Optional[list[str]], typer.Option(
            "--set", help="Override a config field, section.field=value (repeatable); with --resume only "
                          "run.max_strain may differ from the checkpoint's (a continuation).")] = None,
        quiet: bool = False):
    """One crushing test: force–displacement, broken bonds, σ_f = F_f/d² (Eq. IV.4), fragments."""
    from rich.console import Console

    from rockfill.config import parse_overrides, with_overrides
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    if vtk_every is not None and vtk_every < 1:
        raise InputError("must be >= 1", field="--vtk-every", value=vtk_every)
    cfg = _load(config)
    if set_:
        cfg = with_overrides(cfg, parse_overrides(set_))
    out.mkdir(parents=True, exist_ok=True)
    ck = out / "checkpoint.npz"
    if not resume:
        for p in (ck, ck.with_name(ck.name + ".history.npz")):
            p.unlink(missing_ok=True)
    elif not ck.exists():
        raise InputError("nothing to resume: no checkpoint", source=str(ck), field="--resume")
    res = SingleParticleCrushingTest(cfg).run(progress=not quiet, checkpoint=ck,
                                              vtk_dir=out / "vtk" if vtk_every else None, vtk_every=vtk_every)
    files = write_crushing_outputs(res, cfg, out)
    con = Console()
    con.print(f"F_f = {res.peak_force:.4g} N, σ_f = {res.strength / 1e6:.4g} MPa at "
              f"{res.displacement_at_peak * 1e3:.4g} mm; {res.n_balls} balls, {res.n_bonds} bonds, "
              f"{len(res.breaks)} broken; main pieces (>= 10 %): {res.main_pieces[0]} by intact bonds, "
              f"{res.main_pieces[1]} by open cracks; "
              f"{res.steps} steps in {res.wall_time:.1f} s")
    con.print(f"[green]wrote[/green] {len(files)} files to {out}")


@app.command("studies")
def studies():
    """List the studies of ``rockfill crush study``."""
    from rich.console import Console

    from rockfill.experiments.crushing_studies import STUDIES

    for s in STUDIES.values():
        Console().print(f"[bold]{s.name}[/bold]  {s.title} ({s.figure}): {s.text}")


@app.command()
def study(name: Annotated[str, typer.Argument(help="Study name (rockfill crush studies).")],
          out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Output folder (default rockfill-out/<name>).")] = None,
          quick: Annotated[bool, typer.Option(help="Coarse agglomerates (d_e = 1 mm), fewer cases, 2 realisations.")] = False,
          config: Annotated[Optional[Path], typer.Option(help="Reference TOML config (default: Table IV.3).")] = None,
          workers: Annotated[Optional[int], typer.Option(help="Local worker processes (default: all cores).")] = None,
          scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://…, or 'serial'.")] = None,
          realisations: Annotated[Optional[int], typer.Option(help="Seeds per flawed case, lattice offsets per case of rev_offsets (default 6, quick 2).")] = None,
          ball_diameter: Annotated[Optional[float], typer.Option(help="Reference ball diameter d_e [mm].")] = None,
          where: Annotated[Optional[List[str]], typer.Option(help="Run only the cases with NAME OP VALUE, e.g. "
                                                             "'diameter>=0.00675' (SI units of the _runs.csv; "
                                                             "repeat for AND).")] = None,
          seed: int = 0, quiet: bool = False):
    """Run one parametric study (loading rate, REV, orientation, Buckingham, flaws, Weibull)."""
    from rich.console import Console

    from rockfill.experiments.crushing_studies import get_study, run_study
    from rockfill.report.output import print_table

    get_study(name)
    if workers is not None and workers < 1:
        raise InputError("must be >= 1", field="--workers", value=workers)
    if ball_diameter is not None and not ball_diameter > 0:
        raise InputError("must be > 0 [mm]", field="--ball-diameter", value=ball_diameter)
    cfg = _load(config) if config is not None else None
    out = out or Path("rockfill-out") / name
    res = run_study(name, cfg, out_dir=out, quick=quick, realisations=realisations, seed=seed,
                    ball_diameter=None if ball_diameter is None else ball_diameter * 1e-3, where=where,
                    scheduler=scheduler, n_workers=workers, progress=not quiet)
    con = Console()
    if not quiet:
        cols = [c for c in res.summary.columns if c not in ("case", "displacement_at_peak_mean", "displacement_at_peak_std")]
        print_table(res.summary[cols], title=f"study {name}", console=con)
        for k, v in res.findings.items():
            con.print(f"  {k}: {v}")
    con.print(f"[green]wrote[/green] {len(res.files)} files to {out}")


@app.command()
def calibrate(config: ConfigArg,
              target_strength: Annotated[Optional[float], typer.Option(help="Target σ_f [MPa].")] = None,
              record: Annotated[Optional[Path], typer.Option(help="Lab crushing CSV/Excel: target = its σ_f.")] = None,
              statistic: Annotated[str, typer.Option(help="With --record: mean, median or sigma0.")] = "mean",
              tolerance: Annotated[float, typer.Option(help="Accepted relative error of the check run.")] = 0.03,
              max_checks: Annotated[int, typer.Option(help="Check runs at most.")] = 2,
              scale_rate: Annotated[bool, typer.Option(help="Scale the loading rate by √k too.")] = False,
              keep_young: Annotated[bool, typer.Option(help="Scale only t and c, keep E (no similarity; for "
                                                             "networks that do not fail by max_strain).")] = False,
              out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path("rockfill-out/calibration"),
              quiet: bool = False):
    """Find t, c, E for a target σ_f by the scaling of Eq. IV.16 (one reference run + check runs)."""
    import matplotlib.pyplot as plt
    from rich.console import Console

    from rockfill.experiments.calibration import calibrate_strength, target_strength_from_records
    from rockfill.atomic import atomic_write_text
    from rockfill.report.output import print_table, save_figure, write_csv, write_json

    if (target_strength is None) == (record is None):
        raise InputError("give exactly one of --target-strength and --record", field="--target-strength")
    cfg = _load(config)
    if record is not None:
        from rockfill.lab.crushing import read_crushing_records

        target = target_strength_from_records(read_crushing_records(record), statistic)
    else:
        if not target_strength > 0:
            raise InputError("must be > 0 [MPa]", field="--target-strength", value=target_strength)
        target = target_strength * 1e6
    res = calibrate_strength(cfg, target, tolerance=tolerance, max_checks=max_checks, scale_rate=scale_rate,
                             scale_young=not keep_young, progress=not quiet)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "calibration_runs.csv", res.runs)
    write_json(out / "calibration.json", {"summary": res.summary(), "runs": res.runs})
    atomic_write_text(out / "calibrated.toml", "# calibrated by rockfill crush calibrate (Eq. IV.16 scaling)\n"
                      + config_to_toml(res.config))
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    res.plot(ax=ax)
    save_figure(fig, out / "calibration")
    con = Console()
    if not quiet:
        print_table(res.runs[["run", "factor", "tensile_strength", "cohesion", "young", "strength", "relative_error"]],
                    title="calibration runs", console=con)
    con.print(f"target σ_f = {target / 1e6:.4g} MPa → k = {res.factor:.5g}: t = {res.tensile_strength / 1e6:.4g} MPa, "
              f"c = {res.cohesion / 1e6:.4g} MPa, E = {res.young / 1e9:.4g} GPa; check σ_f = {res.strength / 1e6:.4g} "
              f"MPa ({res.relative_error:+.2%}, {'matched' if res.matched else 'NOT matched'})")
    con.print(f"[green]wrote[/green] {out / 'calibrated.toml'}")
