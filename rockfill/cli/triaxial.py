"""``rockfill triaxial …``: the virtual drained triaxial test with particle breakage (SPEC C7).

* ``rockfill triaxial run [CONFIG.toml] [--out] [--resume] [--quick] [--deposit-cache] [--vtk-every N]
  [--set section.field=value]`` — one sample consolidated to σ_3 and sheared; the record, its lab
  indexes, the gradations (VTK frames every N increments: balls by generation, strength and q6, the
  walls, and a flexible membrane);
* ``rockfill triaxial study [--sizes 2.5,5,10] [--confining 300,600,1000,1500] [--no-crushable] [--no-rigid]
  [--seeds N] [--config CONFIG.toml] [--set section.field=value] [--quick] [--workers N] [--scheduler ADDR] [--out]``
  — the tests per size and σ_3, with and without breakage, ``N`` realisations each, through the
  lab's triaxial analysis and its size-effect fits.

A bad config or option ends in one line naming the field (exit status 2). ``run`` writes
``curve.csv``, ``gradation.csv``, ``diameters.csv``, ``initial_diameters.csv``, ``events.csv``,
``summary.json`` and the figure; ``study`` one folder per test, the indexes table, the seed means, the
breakage effect per pair of tests on one deposit, the size trends, the figures and ``triaxial_study.html``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from rockfill.cli._strength import SIZE_HARDENING_HELP, STRENGTH_FIT_HELP, STRENGTH_FROM_HELP, with_lab_strength
from rockfill.errors import InputError

app = typer.Typer(help="Virtual drained triaxial test with particle breakage (SPEC C7): one test, or a study.",
                  no_args_is_help=True)


def _load(path: Path | None, set_, quick: bool, strength_from: Path | None = None, strength_fit: str = "lsq",
          size_hardening: str = "weibull"):
    """The config of ``path`` (default: the shipped defaults), ``--quick`` on it, then ``--set`` (which wins)
    with the strength law of ``--strength-from``; and that law (or None)."""
    from rockfill.config import config_from_command_line, with_overrides
    from rockfill.experiments.triaxial_config import TriaxialConfig
    from rockfill.experiments.triaxial_study import QUICK

    cfg = config_from_command_line(TriaxialConfig, path, None)
    if quick:
        cfg = with_overrides(cfg, QUICK)
    return with_lab_strength(cfg, set_, strength_from, fit=strength_fit, hardening=size_hardening)


def _numbers(text: str, option: str, scale: float) -> list[float]:
    out = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        try:
            v = float(part)
        except ValueError:
            raise InputError("not a number", field=option, value=part, allowed="comma-separated numbers") from None
        if not v > 0:
            raise InputError("must be > 0", field=option, value=part)
        out.append(v * scale)
    if not out:
        raise InputError("no value given", field=option, value=text)
    return out


def _progress(quiet):
    if quiet:
        return None
    from rich.console import Console

    con = Console(stderr=True)

    def show(r):
        con.print(f"reading {r['reading']:3d}  ε_a = {r['eps_a'] * 100:6.2f} %  q = {r['q'] / 1e3:9.1f} kPa  "
                  f"ε_v = {r['eps_v'] * 100:+6.2f} %  e = {r['e']:.4f}  N = {r['n_particles']:6d}  "
                  f"broken = {r['broken']:4d}  {r['wall_time']:6.1f} s")
    return show


@app.command()
def run(config: Annotated[Optional[Path], typer.Argument(
            help="TOML config (see rockfill/data/configs/triaxial.toml); default: d_n = 10 mm, σ_3 = 300 kPa.")]
        = None,
        out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Output folder (default: "
                                                                        "output.directory).")] = None,
        resume: Annotated[bool, typer.Option(help="Go on from the checkpoint in OUT/checkpoint.")] = False,
        quick: Annotated[bool, typer.Option(help="250 balls to 4 % axial strain (a smoke run).")] = False,
        deposit_cache: Annotated[Optional[Path], typer.Option(help="Folder of deposited samples (reused by "
                                                                   "tests of the same sample).")] = None,
        set_: Annotated[Optional[list[str]], typer.Option(
            "--set", help="Override a config field, section.field=value (repeatable).")] = None,
        vtk_every: Annotated[Optional[int], typer.Option(help="A VTK frame every N strain increments "
                                                              "(output.vtk_every).")] = None,
        strength_from: Annotated[Optional[Path], typer.Option(help=STRENGTH_FROM_HELP)] = None,
        strength_fit: Annotated[str, typer.Option(help=STRENGTH_FIT_HELP)] = "lsq",
        size_hardening: Annotated[str, typer.Option(help=SIZE_HARDENING_HELP)] = "weibull",
        quiet: bool = False):
    """One test: consolidation to σ_3, shear to the final strain; the lab's indexes of its record."""
    from rich.console import Console

    from rockfill.config import with_overrides
    from rockfill.experiments.triaxial import TriaxialTest

    if vtk_every is not None and vtk_every < 1:
        raise InputError("must be >= 1", field="--vtk-every", value=vtk_every)
    cfg, law = _load(config, set_, quick, strength_from, strength_fit, size_hardening)
    if out is not None:
        cfg = with_overrides(cfg, {"output.directory": str(out)})
    if vtk_every is not None:
        cfg = with_overrides(cfg, {"output.vtk_every": vtk_every})
    d = Path(cfg.output.directory)
    if law is not None:
        from rockfill.report.lab_strength import write_lab_strength

        write_lab_strength(law, d)
    res = TriaxialTest(cfg).run(checkpoint=d / "checkpoint" if cfg.output.checkpoint else None, resume=resume,
                                progress=_progress(quiet), deposit_cache=deposit_cache)
    files = res.write(d)
    s = res.summary()
    Console().print(
        f"d_n = {s['nominal_diameter'] * 1e3:g} mm, σ_3 = {s['confining_stress'] / 1e3:g} kPa, "
        f"{s['n_initial']} → {s['n_final']} spheres ({s['broken_total']} broken, B_r = {s['relative_breakage']:.3f}): "
        f"failure ({s['failure_criterion']}) at ε_a = {s['failure_axial_strain'] * 100:.2f} %, "
        f"q_f = {s['failure_deviator'] / 1e3:.1f} kPa, φ_f = {s['friction_angle_deg']:.1f}°, "
        f"E_1 = {s['secant_modulus'] / 1e6:.1f} MPa; consolidated to e = {s['e_start']:.3f}, bulk q6 = "
        f"{s['q6_start']:.2f}; {s['steps']} steps in {s['wall_time']:.1f} s\n"
        f"[green]wrote[/green] {len(files)} files to {d}")


@app.command()
def study(out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (a rerun goes on where it stopped).")]
          = Path("rockfill-out/triaxial-study"),
          config: Annotated[Optional[Path], typer.Option(help="Base TOML config.")] = None,
          sizes: Annotated[str, typer.Option(help="Nominal sizes d_n [mm] (Table V.2 rows: 2.5, 5, 10).")]
          = "2.5,5,10",
          confining: Annotated[str, typer.Option(help="Confining stresses σ_3 [kPa].")] = "300,600,1000,1500",
          crushable: Annotated[bool, typer.Option(help="Run each test with breakage.")] = True,
          rigid: Annotated[bool, typer.Option(help="Run each test without breakage too.")] = True,
          seeds: Annotated[int, typer.Option(help="Realisations per case: seeds sample.seed, sample.seed+1, ... "
                                                  "(means and std in the tables).")] = 1,
          quick: Annotated[bool, typer.Option(help="250 balls to 4 % axial strain (a smoke run).")] = False,
          workers: Annotated[Optional[int], typer.Option(help="Local worker processes (default: all cores).")] = None,
          scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://…, or 'serial'.")]
          = None,
          set_: Annotated[Optional[list[str]], typer.Option(
              "--set", help="Override a field of the base config, section.field=value (repeatable).")] = None,
          strength_from: Annotated[Optional[Path], typer.Option(
              help=STRENGTH_FROM_HELP + "; anchored at the base's d_n")] = None,
          strength_fit: Annotated[str, typer.Option(help=STRENGTH_FIT_HELP)] = "lsq",
          size_hardening: Annotated[str, typer.Option(help=SIZE_HARDENING_HELP)] = "weibull",
          quiet: bool = False):
    """The size effect: tests per d_n and σ_3 through the lab's triaxial analysis and size-effect fits."""
    from rich.console import Console

    from rockfill.experiments.triaxial_study import run_triaxial_study
    from rockfill.report.output import print_table

    if seeds < 1:
        raise InputError("must be >= 1", field="--seeds", value=seeds)
    if workers is not None and workers < 1:
        raise InputError("must be >= 1", field="--workers", value=workers)
    flags = tuple(f for f, on in ((True, crushable), (False, rigid)) if on)
    if not flags:
        raise InputError("nothing to run", field="--no-crushable --no-rigid", allowed="at least one of the two")
    # --quick, then --set on it (as `run`): a --set value is never undone by --quick
    cfg, law = _load(config, set_, quick, strength_from, strength_fit, size_hardening)
    if law is not None:
        from rockfill.report.lab_strength import write_lab_strength

        write_lab_strength(law, out)
    res = run_triaxial_study(cfg, out_dir=out, sizes=_numbers(sizes, "--sizes", 1e-3),
                             confining=_numbers(confining, "--confining", 1e3),
                             breakage=flags, seeds=range(cfg.sample.seed, cfg.sample.seed + seeds),
                             quick=False, scheduler=scheduler,
                             n_workers=workers, progress=not quiet)
    con = Console()
    print_table(res.indexes, title="virtual triaxial tests: the lab's indexes", console=con)
    con.print(f"[green]wrote[/green] {len(res.files)} files to {out}")
