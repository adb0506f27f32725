"""``rockfill multicrush …``: the virtual multi-particle crushing test (SPEC C4, thesis Ch. V §2).

* ``rockfill multicrush run CONFIG.toml [--out] [--vtk-every N] [--set section.field=value]`` —
  one agglomerate in a pack of rigid balls, compressed until 5 % of its bonds broke;
* ``rockfill multicrush study [--packs P] [--per-pack K] [--quick] [--workers N] [--out]`` — many
  such tests (the thesis's 314) and the single-particle test of the same agglomerate: the CN
  histogram, the stress indexes per CN and the p–q failure states (Figs. V.4–V.5).

Each command validates its config on load (one-line error naming the field, exit status 2) and
writes CSV/JSON results, PNG/SVG figures (and for a study an HTML report) into ``--out``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from rockfill.errors import InputError

app = typer.Typer(help="Virtual multi-particle crushing (thesis Ch. V §2): one test, or a study of many.",
                  no_args_is_help=True)


def _load(path: Path | None, set_):
    from rockfill.config import config_from_command_line
    from rockfill.experiments.multi_crushing_config import MultiCrushingConfig

    return config_from_command_line(MultiCrushingConfig, path, set_)


@app.command()
def run(config: Annotated[Path, typer.Argument(help="TOML config (see rockfill/data/configs/multi_crushing.toml).")],
        out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path("rockfill-out/multicrush"),
        vtk_every: Annotated[Optional[int], typer.Option(help="Write a VTK frame every N steps.")] = None,
        pack_cache: Annotated[Optional[Path], typer.Option(help="Folder of deposited packs (reused by tests of "
                                                                "the same pack).")] = None,
        set_: Annotated[Optional[list[str]], typer.Option(
            "--set", help="Override a config field, section.field=value (repeatable).")] = None,
        quiet: bool = False):
    """One test: the agglomerate's CN, NSF and stress indexes when 5 % of its bonds have broken."""
    from rich.console import Console

    from rockfill.experiments.multi_crushing import MultiParticleCrushingTest

    if vtk_every is not None and vtk_every < 1:
        raise InputError("must be >= 1", field="--vtk-every", value=vtk_every)
    cfg = _load(config, set_)
    out.mkdir(parents=True, exist_ok=True)
    res = MultiParticleCrushingTest(cfg, pack_cache=pack_cache).run(
        progress=not quiet, vtk_dir=out / "vtk" if vtk_every else None, vtk_every=vtk_every)
    files = res.write(out)
    s = res.summary
    con = Console()
    state = "failed" if s["failed"] else f"did NOT fail by {cfg.run.max_travel:.0%} of travel"
    con.print(f"ball {s['replaced']} of pack {s['pack_seed']} → {s['n_balls']} balls, {s['n_bonds']} bonds: {state} "
              f"({s['broken_tensile']} tensile, {s['broken_shear']} shear) at σ_v = {s['vertical_stress'] / 1e6:.3g} MPa; "
              f"CN = {s['cn']} ({s['cn_walls']} walls), NSF = {s['nsf']}, σ_Fm = {s['sigma_fm'] / 1e6:.3g} MPa, "
              f"p = {s['p'] / 1e6:.3g} MPa, q = {s['q'] / 1e6:.3g} MPa, q_oct = {s['q_oct'] / 1e6:.3g} MPa, "
              f"σ_1 = {s['sigma1'] / 1e6:.3g} MPa; {s['steps']} steps in {s['wall_time']:.1f} s")
    con.print(f"[green]wrote[/green] {len(files)} files to {out}")


@app.command()
def study(out: Annotated[Path, typer.Option("--out", "-o", help="Output folder (a rerun goes on where it stopped).")]
          = Path("rockfill-out/multicrush-study"),
          config: Annotated[Optional[Path], typer.Option(help="TOML config (default: Table V.1).")] = None,
          packs: Annotated[int, typer.Option(help="Packs deposited (seeds seed, seed+1, ...).")] = 8,
          per_pack: Annotated[int, typer.Option(help="Balls of each pack replaced in turn.")] = 5,
          seed: int = 0,
          quick: Annotated[bool, typer.Option(help="24 balls in a 25 mm cylinder, a 167-ball agglomerate: "
                                                   "seconds a test.")] = False,
          p_s_from: Annotated[str, typer.Option(help="p_s = (2/π)σ_f of the single-particle test at its 'peak' "
                                                      "(Eq. V.10) or when the failure 'rule' fraction of its bonds "
                                                      "broke.")] = "peak",
          workers: Annotated[Optional[int], typer.Option(help="Local worker processes (default: all cores).")] = None,
          scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://…, or 'serial'.")] = None,
          set_: Annotated[Optional[list[str]], typer.Option(
              "--set", help="Override a config field, section.field=value (repeatable).")] = None,
          quiet: bool = False):
    """Many tests and the single-particle test of the agglomerate: Figs. V.4a, V.4b and V.5."""
    from rich.console import Console

    from rockfill.experiments.multi_crushing_study import run_multi_study
    from rockfill.report.output import print_table

    if workers is not None and workers < 1:
        raise InputError("must be >= 1", field="--workers", value=workers)
    cfg = _load(config, set_)
    res = run_multi_study(cfg, out_dir=out, packs=packs, per_pack=per_pack, seed=seed, quick=quick,
                          p_s_from=p_s_from, scheduler=scheduler, n_workers=workers, progress=not quiet)
    con = Console()
    r = res.reference
    failed = int(res.runs["failed"].astype(bool).sum())
    if not quiet and failed:
        print_table(res.by_cn, title="stress indexes at failure per CN [Pa] (Fig. V.4b)", console=con)
    con.print(f"{len(res.runs)} tests, {failed} failed; single-particle σ_f = {r['strength'] / 1e6:.3g} MPa at the "
              f"peak, {r['strength_at_rule'] / 1e6:.3g} MPa by the failure rule; from the {r['p_s_from']}: "
              f"q_s = {r['q_s'] / 1e6:.3g} MPa, p_s = {r['p_s'] / 1e6:.3g} MPa")
    if res.line is not None:
        ln = res.line
        con.print(f"failure line over p > p_s (Fig. V.5): q = {ln.intercept / 1e6:.3g} MPa + {ln.slope:.3g} p, "
                  f"r² = {ln.r2:.2f} ({ln.n} tests, {ln.n_below} failed below p_s)")
    con.print(f"[green]wrote[/green] {len(res.files)} files to {out}")
