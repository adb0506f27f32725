"""The dry density against d_M (thesis Fig. III.6): one vibration test per gradation and seed.

Room: experiments, the dry density test (see :mod:`.dry_density`). Builds the rows (gradation ×
seed), runs them on Dask through :func:`rockfill.sweep.ensemble.run_ensemble` (finished rows are
kept: a killed study goes on where it stopped), writes the table of densities in the format of
the lab's density table (``test_id, d_max [mm], rho_dmin [g/cm3], rho_dmax [g/cm3], Cu, Cc``) and
passes it through the lab's own analysis (:func:`rockfill.report.lab_reports.density_report`:
void ratios, λ of Eq. III.1, the fit of Eq. III.2), then the figure of Fig. III.6 beside the
measured Table III.1 and an HTML report. May touch :mod:`.dry_density`, :mod:`rockfill.lab`,
:mod:`rockfill.sweep`, :mod:`rockfill.report`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.config import json_digest, with_overrides
from rockfill.errors import InputError
from rockfill.experiments.dry_density_config import DryDensityConfig

__all__ = ["QUICK", "DensityStudyResult", "density_rows", "run_density_configuration", "run_density_study"]

#: seconds of vibration instead of the thesis's minute (the compaction history shows how far it is)
QUICK = {"vibration.duration": 1.0}

_KEEP = ("gradation", "seed", "d_max", "n_particles", "n_fines", "c_u", "c_c", "c_u_sample", "c_c_sample",
         "rho_d_poured", "rho_d_static", "rho_d_vibrated", "rho_d_core_static", "rho_d_core_vibrated", "e_poured",
         "e_static", "e_vibrated", "z_m_static", "z_m", "settled_poured", "settled_static", "settled_vibrated",
         "mould_diameter", "mould_height", "amplitude", "pressure", "steps", "sim_time", "wall_time")


def density_rows(config: DryDensityConfig, gradations, seeds) -> list[dict]:
    """One row per gradation and seed; keys hold a digest of the config and of the gradation's curve.

    A study run again with another config, or a gradation file edited, computes its rows anew;
    one with more gradations or seeds reads back those it has already.
    """
    gradations, seeds = list(gradations), list(seeds)
    if not gradations or not seeds:
        raise InputError("needs at least one gradation and one seed", field="gradations" if not gradations else "seeds")
    from rockfill.experiments.dry_density import gradation_from_spec

    base = json.loads(config.model_dump_json())
    settings = dict(base, run={k: v for k, v in base["run"].items() if k != "threads"})

    def digest(g):
        # what a row's result depends on: not the threads, nor the other gradations of the study;
        # its gradation's numbers, not only its name
        c = gradation_from_spec(g)
        return json_digest(dict(settings, curve=[c.sizes.tolist(), c.passing.tolist()]), 10, "sha1")

    def name(g):
        # a file's gradation: its column, and a digest of the whole 'FILE:COLUMN' (two files, one column name)
        if ":" not in g:
            return g
        return re.sub(r"[^A-Za-z0-9_.=-]", "_", g.rpartition(":")[2]) + "-" + json_digest(g, 6, "sha1")

    keys = {g: f"{name(g)}_seed{{}}_{digest(g)}" for g in gradations}
    return [dict(key=keys[g].format(s), base=base, gradation=g, seed=int(s)) for g in gradations for s in seeds]


def run_density_configuration(base: dict, gradation: str, seed: int, cache: str | None = None,
                              checkpoint: str | None = None) -> dict:
    """One test (a picklable ensemble task); returns the summary's scalars.

    ``checkpoint``: the test's own folder; a test killed in a study goes on from it.
    """
    from rockfill.experiments.dry_density import DryDensityTest

    cfg = with_overrides(DryDensityConfig.from_dict(base), {"sample.gradation": gradation, "sample.seed": seed})
    resume = checkpoint is not None and (Path(checkpoint) / "state.json").exists()
    res = DryDensityTest(cfg, cache=cache).run(checkpoint=checkpoint, resume=resume)
    return {k: res.summary[k] for k in _KEEP if k in res.summary}


def _task(base, gradation, seed, cache=None, checkpoint=None):
    return run_density_configuration(base, gradation, seed, cache, checkpoint)


@dataclass
class DensityStudyResult:
    runs: pd.DataFrame
    table: pd.DataFrame
    lab: object
    files: tuple


def _lab_table() -> pd.DataFrame:
    path = Path(str(resources.files("rockfill") / "data" / "examples" / "density_table_III_1.csv"))
    return pd.read_csv(path, comment="#")


def density_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Seed means per gradation, in the lab table's columns and units.

    ``rho_dmax``: the vibrated sample under the plate at rest (the lab's ρ_dM); ``rho_dmin``:
    the poured sample under the plate at rest before the vibration, measured the same way (the
    lab's ρ_dm is the poured sample's height without a plate). ``Cu``, ``Cc``: of the gradation,
    as the lab's λ takes them; ``Cu_sample``, ``Cc_sample``: of the spheres simulated (fines
    replaced). ``rho_dmax_std``: over the seeds (empty for one seed).
    """
    g = runs.groupby("gradation", sort=False)
    t = pd.DataFrame({"test_id": list(g.groups),
                      "d_max [mm]": g["d_max"].first().to_numpy() * 1e3,
                      "rho_dmin [g/cm3]": g["rho_d_static"].mean().to_numpy() / 1e3,
                      "rho_dmax [g/cm3]": g["rho_d_vibrated"].mean().to_numpy() / 1e3,
                      "Cu": g["c_u"].first().to_numpy(), "Cc": g["c_c"].first().to_numpy(),
                      "rho_dmax_std [g/cm3]": g["rho_d_vibrated"].std(ddof=1).to_numpy() / 1e3,
                      "rho_poured_core [g/cm3]": g["rho_d_poured"].mean().to_numpy() / 1e3,
                      "rho_vibrated_core [g/cm3]": g["rho_d_core_vibrated"].mean().to_numpy() / 1e3,
                      "Cu_sample": g["c_u_sample"].first().to_numpy(), "Cc_sample": g["c_c_sample"].first().to_numpy(),
                      "z_m": g["z_m"].mean().to_numpy(), "seeds": g["seed"].count().to_numpy(),
                      "n_particles": g["n_particles"].mean().to_numpy()})
    return t.sort_values("d_max [mm]").reset_index(drop=True)


def plot_density_against_size(table: pd.DataFrame, lab: pd.DataFrame | None = None, ax=None):
    """Fig. III.6: ρ_d against d_M (simulated, and measured where given) with Z_m on a second axis."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.8, 4.2))
    d = table["d_max [mm]"]
    ax.errorbar(d, table["rho_dmax [g/cm3]"], yerr=table["rho_dmax_std [g/cm3]"].fillna(0.0), fmt="o-", color="C0",
                label="DEM, vibrated (ρ_dM)")
    ax.plot(d, table["rho_dmin [g/cm3]"], "s--", color="C0", mfc="none", label="DEM, before the vibration")
    if lab is not None:
        ax.plot(lab["d_max [mm]"], lab["rho_dmax [g/cm3]"], "o-", color="C1", label="lab ρ_dM (Table III.1)")
        ax.plot(lab["d_max [mm]"], lab["rho_dmin [g/cm3]"], "s--", color="C1", mfc="none",
                label="lab ρ_dm (Table III.1)")
    ax.set_xlabel("d_M [mm]")
    ax.set_ylabel("ρ_d [g/cm³]")
    ax2 = ax.twinx()
    ax2.plot(d, table["z_m"], "^:", color="C2", label="DEM Z_m (Eq. III.3)")
    ax2.set_ylabel("Z_m [-]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="best")
    return ax


def run_density_study(config: DryDensityConfig | None = None, *, out_dir, gradations=("H10", "H20"), seeds=(0,),
                      quick: bool = False, scheduler: str | None = None, n_workers: int | None = None,
                      progress: bool = True) -> DensityStudyResult:
    """Run the dry density test for every gradation and seed; write the table, Fig. III.6 and a report.

    Parameters
    ----------
    config : DryDensityConfig, optional
        Default: the thesis's settings. With ``quick``, :data:`QUICK` on top (1 s of vibration).
    out_dir : path
        Output folder; finished tests are kept in ``<out_dir>/rows`` (a rerun resumes), poured
        samples in ``<out_dir>/poured``.
    gradations, seeds
        The samples (:func:`density_rows`). The thesis: H10 ... H100 and the prototype.
    scheduler, n_workers, progress
        See :func:`rockfill.sweep.ensemble.run_ensemble`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.report.html import Section, write_html_report
    from rockfill.report.lab_reports import density_report
    from rockfill.report.output import save_figure, write_csv
    from rockfill.sweep.ensemble import run_ensemble

    config = config or DryDensityConfig()
    if quick:
        config = with_overrides(config, QUICK)
    out = Path(out_dir)
    rows = [dict(r, cache=str(out / "poured"), checkpoint=str(out / "checkpoints" / r["key"]))
            for r in density_rows(config, gradations, seeds)]
    runs = run_ensemble(_task, rows, out_dir=out, scheduler=scheduler, n_workers=n_workers, progress=progress,
                        description="dry density")
    runs = runs.drop(columns=[c for c in ("base", "cache", "checkpoint") if c in runs.columns])
    table = density_table(runs)
    files = [write_csv(out / "density_runs.csv", runs), write_csv(out / "density_table.csv", table)]
    fig, ax = plt.subplots(figsize=(5.8, 4.2))
    plot_density_against_size(table, _lab_table(), ax=ax)
    ax.set_title(f"Dry density against d_M (Fig. III.6), {config.vibration.duration:g} s of vibration")
    fig.tight_layout()
    figs = save_figure(fig, out / "fig_III6_density")
    plt.close(fig)
    files += figs
    # the lab's analysis of the simulated table (λ needs two sizes for its fit)
    rep = None
    if table["test_id"].size >= 2 and np.unique(table["d_max [mm]"]).size >= 2:
        lab_input = table[["test_id", "d_max [mm]", "rho_dmin [g/cm3]", "rho_dmax [g/cm3]", "Cu", "Cc"]]
        lab_path = write_csv(out / "density_table_lab_format.csv", lab_input)
        files.append(lab_path)
        rep = density_report(lab_path, out / "lab_analysis")
    text = (f"{len(runs)} tests ({', '.join(table['test_id'])}; {len(list(seeds))} seed(s)), "
            f"{config.vibration.duration:g} s of vibration at {config.vibration.frequency:g} Hz. ")
    text += " ".join(f"{r['test_id']}: ρ_dM = {r['rho_dmax [g/cm3]']:.3f} g/cm³, before the vibration "
                     f"{r['rho_dmin [g/cm3]']:.3f}, "
                     f"Z_m = {r['z_m']:.2f}, {r['n_particles']:.0f} spheres." for _, r in table.iterrows())
    if rep is not None and "rho_dmax_fit" in rep.summary:
        f = rep.summary["rho_dmax_fit"]
        text += (f" Eq. III.2 on the simulated ρ_dM: a = {f['a']:.3f}, b = {f['b']:.3f} (the thesis's fit of the "
                 "measured ρ_dM: a = 0.10, b = 1.80).")
    files.append(write_html_report(out / "density_study.html", "Dry density by vibration (Fig. III.6)", [
        Section("Summary", text, tables=[("densities per gradation", table)],
                figures=[p for p in figs if Path(p).suffix == ".svg"])], note="rockfill density study"))
    return DensityStudyResult(runs, table, rep, tuple(Path(f) for f in files))
