"""``rockfill density …``: the virtual dry density test by surface vibration (SPEC C6, thesis Ch. III §5.1).

* ``rockfill density run [CONFIG.toml] [--out] [--resume] [--vtk-every N] [--set section.field=value]`` —
  one sample poured into its mould, a loaded plate laid on it and vibrated; the poured, static and
  vibrated dry densities, Z_m and the compaction history;
* ``rockfill density study [--gradations H10,H20] [--seeds N] [--quick] [--workers N] [--out]`` — the
  test per gradation and seed, the density table passed through the lab's density analysis, and
  Fig. III.6 beside the measured Table III.1.

A bad config or ``--set`` ends in one line naming the field (exit status 2). ``run`` writes
``summary.json``, ``history.csv``, ``diameters.csv`` and the compaction figure; ``study`` the
tables, the lab analysis of them, Fig. III.6 and ``density_study.html``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from rockfill.errors import InputError

app = typer.Typer(help="Virtual dry density test by vibration (thesis Ch. III §5.1): one sample, or a study.",
                  no_args_is_help=True)


def _load(path: Path | None, set_):
    from rockfill.config import config_from_command_line
    from rockfill.experiments.dry_density_config import DryDensityConfig

    return config_from_command_line(DryDensityConfig, path, set_)


def _progress(quiet):
    if quiet:
        return None
    from rich.console import Console

    con = Console(stderr=True)

    def show(r):
        con.print(f"cycle {r['cycle']:7.1f}  t = {r['time']:7.3f} s  plate at {r['plate_height'] * 1e3:8.3f} mm  "
                  f"ρ_d = {r['rho_d'] / 1e3:.4f} g/cm³")
    return show


@app.command()
def run(config: Annotated[Optional[Path], typer.Argument(
            help="TOML config (see rockfill/data/configs/dry_density.toml); default: the thesis's H10 sample.")]
        = None,
        out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path("rockfill-out/density"),
        resume: Annotated[bool, typer.Option(help="Go on from the checkpoint in OUT/checkpoint.")] = False,
        vtk_every: Annotated[Optional[int], typer.Option(help="A VTK frame every N history rows.")] = None,
        pour_cache: Annotated[Optional[Path], typer.Option(help="Folder of poured samples (reused by runs of "
                                                                "the same sample).")] = None,
        set_: Annotated[Optional[list[str]], typer.Option(
            "--set", help="Override a config field, section.field=value (repeatable).")] = None,
        quiet: bool = False):
    """One test: the dry density before and after the vibration, Z_m and the compaction history."""
    from rich.console import Console

    from rockfill.experiments.dry_density import DryDensityTest

    if vtk_every is not None and vtk_every < 1:
        raise InputError("must be >= 1", field="--vtk-every", value=vtk_every)
    cfg = _load(config, set_)
    out.mkdir(parents=True, exist_ok=True)
    test = DryDensityTest(cfg, cache=pour_cache)
    res = test.run(progress=_progress(quiet), checkpoint=out / "checkpoint", resume=resume,
                   vtk_dir=out / "vtk" if vtk_every else None, vtk_every=vtk_every)
    files = res.write(out)
    s = res.summary
    Console().print(
        f"{s['gradation']} (d_M = {s['d_max'] * 1e3:g} mm), {s['n_particles']} spheres ({s['n_fines']} fines balls) in "
        f"a {s['mould_diameter'] * 1e3:.1f} × {s['mould_height'] * 1e3:.1f} mm mould: ρ_d poured "
        f"{s['rho_d_poured'] / 1e3:.4f}, under the plate {s['rho_d_static'] / 1e3:.4f}, vibrated "
        f"{s['rho_d_vibrated'] / 1e3:.4f} g/cm³ (e = {s['e_vibrated']:.3f}), Z_m = {s['z_m']:.2f}; "
        f"{s['steps']} steps in {s['wall_time']:.1f} s\n[green]wrote[/green] {len(files)} files to {out}")


@app.command()
def study(out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (a rerun goes on where it stopped).")]
          = Path("rockfill-out/density-study"),
          config: Annotated[Optional[Path], typer.Option(help="TOML config (default: the thesis's settings).")]
          = None,
          gradations: Annotated[str, typer.Option(help="Comma-separated gradations (built-in H10 ... H100, or "
                                                       "FILE.csv:COLUMN).")] = "H10,H20",
          seeds: Annotated[int, typer.Option(help="Samples per gradation (seeds 0, 1, ...).")] = 1,
          quick: Annotated[bool, typer.Option(help="1 s of vibration instead of the thesis's minute.")] = False,
          workers: Annotated[Optional[int], typer.Option(help="Local worker processes (default: all cores).")] = None,
          scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://…, or 'serial'.")] = None,
          set_: Annotated[Optional[list[str]], typer.Option(
              "--set", help="Override a config field, section.field=value (repeatable).")] = None,
          quiet: bool = False):
    """The dry density against d_M (Fig. III.6) through the lab's density analysis."""
    from rich.console import Console

    from rockfill.experiments.dry_density_study import run_density_study
    from rockfill.report.output import print_table

    if seeds < 1:
        raise InputError("must be >= 1", field="--seeds", value=seeds)
    if workers is not None and workers < 1:
        raise InputError("must be >= 1", field="--workers", value=workers)
    names = [g.strip() for g in gradations.split(",") if g.strip()]
    if not names:
        raise InputError("no gradation given", field="--gradations", value=gradations)
    cfg = _load(config, set_)
    res = run_density_study(cfg, out_dir=out, gradations=names, seeds=range(seeds), quick=quick,
                            scheduler=scheduler, n_workers=workers, progress=not quiet)
    con = Console()
    print_table(res.table, title="dry density per gradation (Fig. III.6)", console=con)
    con.print(f"[green]wrote[/green] {len(res.files)} files to {out}")
