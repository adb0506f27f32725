"""``rockfill oedometer run CONFIG.toml`` and ``rockfill oedometer study sizes|params|criteria``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(help="Virtual oedometer test with particle breakage (SPEC C5).", no_args_is_help=True)


def _progress():
    from rich.console import Console

    con = Console(stderr=True)

    def show(r):
        con.print(f"level {r['level']:4d}  σ_v = {r['sigma_v'] / 1e6:8.3f} MPa  e = {r['e']:.4f}  "
                  f"N = {r['n_particles']:6d}  broken = {r['broken']:5d}  steps = {r['steps']:8d}  "
                  f"{r['wall_time']:7.1f} s")
    return show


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
        ) -> int:
    """Run one oedometer test; writes curve/gradation/cn/particle_stress/events/diameters CSV, summary.json, VTK."""
    from rockfill.config import load_config, parse_overrides, with_overrides
    from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
    from rockfill.experiments.oedometer_studies import QUICK

    cfg = load_config(OedometerConfig, config)
    if quick:
        cfg = with_overrides(cfg, QUICK)
    if set_:
        cfg = with_overrides(cfg, parse_overrides(set_))
    if out is not None:
        cfg = with_overrides(cfg, {"output.directory": str(out)})
    d = Path(cfg.output.directory)
    res = OedometerTest(cfg).run(checkpoint=d / "checkpoint" if cfg.output.checkpoint else None, resume=resume,
                                 progress=_progress(), deposit_cache=deposit_cache)
    for p in res.write(d):
        typer.echo(str(p))
    return 0


@app.command("study")
def study(which: Annotated[str, typer.Argument(help="sizes | params | criteria")],
          out: Annotated[Path, typer.Option(help="output folder")] = Path("oedometer_study"),
          config: Annotated[Path | None, typer.Option(help="base TOML config")] = None,
          quick: Annotated[bool, typer.Option(help="quick variants (fewer balls, lower final stress)")] = False
          ) -> int:
    """Run a study: sizes (Fig. V.16), params (Table V.4), criteria (Figs. V.17–V.21)."""
    from rockfill.config import load_config
    from rockfill.errors import InputError
    from rockfill.experiments import oedometer_studies as S
    from rockfill.experiments.oedometer import OedometerConfig

    fns = {"sizes": S.size_study, "params": S.parametric_study, "criteria": S.criteria_study}
    if which not in fns:
        raise InputError("unknown study", field="which", value=which, allowed="sizes, params, criteria")
    base = load_config(OedometerConfig, config) if config else None
    fns[which](base, out_dir=out, quick=quick, progress=_progress())
    typer.echo(str(out / "curves.csv"))
    return 0
