"""``rockfill example``: every laboratory analysis on the built-in synthetic data, with an HTML report.

``--simulations`` adds three small virtual tests (a Weibull set of crushed agglomerates, an
oedometer and a triaxial test with breakage), written as the lab's tables and put through the
same lab reports as the measured data: one analysis for lab and simulation.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Annotated

import typer


def example_data_dir() -> Path:
    """Folder of the shipped example files (SYNTHETIC data, see its README)."""
    return Path(str(resources.files("rockfill") / "data" / "examples"))


def run_lab_examples(out: Path, progress: bool = True):
    """Run the seven lab analyses on the example data; return the reports."""
    from tqdm.auto import tqdm

    from rockfill.report import lab_reports as L

    ex = example_data_dir()
    jobs = [
        ("crushing", lambda: L.crushing_report(ex / "crushing_synthetic.csv", out / "crushing")),
        ("gradation", lambda: L.gradation_report(ex / "gradations_synthetic.csv", out / "gradation")),
        ("breakage", lambda: L.breakage_report(ex / "gradations_synthetic.csv",
                                               ex / "gradations_after_synthetic.csv", out / "breakage")),
        ("scaling", lambda: L.scaling_report(ex / "prototype_gradation_synthetic.csv", out / "scaling",
                                             [0.010, 0.020, 0.040, 0.060, 0.080, 0.100])),
        ("density", lambda: L.density_report(ex / "density_table_III_1.csv", out / "density",
                                             prototype=(19.61, 1.35, 0.600))),
        ("triaxial", lambda: L.triaxial_report(ex / "triaxial_synthetic.csv", out / "triaxial")),
        ("compression", lambda: L.compression_report(ex / "compression_synthetic.csv", out / "compression")),
    ]
    reports = []
    for name, job in tqdm(jobs, desc="lab examples", disable=not progress):
        reports.append(job())
    return reports


def _check_particles(particles) -> None:
    from rockfill.errors import InputError

    if not (isinstance(particles, int) and particles >= 3):
        raise InputError("too few particles for a Weibull set", field="--particles", value=particles,
                         allowed="an integer >= 3")


def run_simulation_examples(out: Path, *, particles: int = 20, workers: int | None = 1, progress: bool = True):
    """Three small virtual tests, written as lab tables and analysed by the lab reports.

    Parameters
    ----------
    out : Path
        Output folder: the runs go to ``out/simulated/…``, the reports to
        ``out/<analysis>_simulated/``.
    particles : int
        Flawed agglomerates of the Weibull set (≥ 3; the quick crushing study's 207-ball
        particles, a few seconds each).
    workers : int or None
        Local processes for the crushing tests (``None``: all cores, through Dask).
    progress : bool

    Returns
    -------
    list of (str, LabReport)
        A heading and the lab report of the Weibull set (``crushing_report``), of the NCL of a
        quick d_n = 2.5 mm oedometer (``compression_report``) and of a quick triaxial test with
        breakage (``triaxial_report``), each read from the file the run wrote.
    """
    from tqdm.auto import tqdm

    from rockfill.config import load_config, with_overrides
    from rockfill.experiments.crushing_findings import valid_tests
    from rockfill.experiments.crushing_studies import WEIBULL_RECORDS, run_study
    from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
    from rockfill.experiments.oedometer_report import write_run_report
    from rockfill.experiments.oedometer_studies import QUICK as OEDOMETER_QUICK
    from rockfill.experiments.triaxial import TriaxialTest
    from rockfill.experiments.triaxial_config import TriaxialConfig
    from rockfill.experiments.triaxial_study import QUICK as TRIAXIAL_QUICK
    from rockfill.report import lab_reports as L

    _check_particles(particles)
    sim = out / "simulated"
    configs = Path(str(resources.files("rockfill") / "data" / "configs"))

    def crushing():
        study = run_study("weibull", quick=True, realisations=particles, out_dir=sim / "crushing_runs",
                          scheduler="serial" if workers == 1 else None, n_workers=workers, progress=False)
        runs = study.runs[valid_tests(study.runs)]
        rep = L.crushing_report(sim / "crushing_runs" / WEIBULL_RECORDS, out / "crushing_simulated")
        return (f"crushing (simulated: {len(runs)} flawed agglomerates of {int(runs['n_balls'].median())} "
                f"balls, d = {runs['diameter'].iloc[0] * 1e3:g} mm)", rep)

    def oedometer():
        cfg = with_overrides(load_config(OedometerConfig, configs / "oedometer_dn2.5.toml"),
                             {**OEDOMETER_QUICK, "output.directory": str(sim / "oedometer")})
        res = OedometerTest(cfg).run()
        res.write(sim / "oedometer")
        rep = L.compression_report(sim / "oedometer" / "compression_record.csv", out / "compression_simulated")
        # the run's own page (Figs. V.12-V.21); its NCL and gradation figures join the lab section
        page = write_run_report(res, sim / "oedometer")
        rep.figures += [p for p in page if p.name in ("fig_compression.svg", "fig_gradation.svg")]
        return (f"compression (simulated: {cfg.sample.n_balls} balls of d_n = 2.5 mm, q_CN breakage, "
                f"{int(res.curve['n_particles'].iloc[-1])} particles at the end; the run's own page: "
                f"simulated/oedometer/oedometer.html)", rep)

    def triaxial():
        cfg = with_overrides(TriaxialConfig(), {**TRIAXIAL_QUICK, "output.directory": str(sim / "triaxial")})
        res = TriaxialTest(cfg).run()
        res.write(sim / "triaxial")
        rep = L.triaxial_report(sim / "triaxial" / "triaxial_record.csv", out / "triaxial_simulated")
        return (f"triaxial (simulated: {cfg.sample.n_balls} balls of d_n = "
                f"{cfg.sample.nominal_diameter * 1e3:g} mm, breakage, to {cfg.loading.final_strain:.0%})", rep)

    reports = []
    for job in tqdm((crushing, oedometer, triaxial), desc="virtual tests", disable=not progress):
        reports.append(job())
    return reports


def _section(heading, rep):
    from rockfill.report.html import Section

    return Section(heading=heading, text="; ".join(f"{k} = {v}" for k, v in rep.summary.items()
                                                   if not isinstance(v, dict)),
                   tables=[(k, df) for k, df in rep.tables.items() if len(df) <= 60],
                   figures=[p for p in rep.figures if p.suffix == ".svg"])


def example(out: Annotated[Path, typer.Option("--out", "-o", help="Output folder.")] = Path("rockfill-out"),
            simulations: Annotated[bool, typer.Option(
                help="Also run three small virtual tests (a Weibull set of crushed agglomerates, an oedometer, "
                     "a triaxial test; a few minutes) and analyse them as the lab data.")] = False,
            particles: Annotated[int, typer.Option(help="Agglomerates of the simulated Weibull set.")] = 20,
            workers: Annotated[int, typer.Option(help="Local processes for the crushing tests.")] = 1,
            quiet: bool = False):
    """Run every laboratory analysis on the built-in SYNTHETIC example data and write an HTML report."""
    from rich.console import Console

    from rockfill.cli.lab import show
    from rockfill.errors import InputError
    from rockfill.report.html import write_html_report

    if workers < 1:
        raise InputError("must be at least 1", field="--workers", value=workers)
    if simulations:
        _check_particles(particles)  # before anything runs
    reports = run_lab_examples(out, progress=not quiet)
    for rep in reports:
        show(rep, quiet=True if quiet else rep.name not in ("crushing", "compression"))
    sections = [_section(rep.name, rep) for rep in reports]
    title = "rockfill example: laboratory analyses"
    note = ("Input data are SYNTHETIC (rockfill/data/examples, made by examples/make_example_data.py) "
            "except Table III.1's densities.")
    if simulations:
        simulated = run_simulation_examples(out, particles=particles, workers=workers, progress=not quiet)
        for _, rep in simulated:
            show(rep, quiet=True)
        sections += [_section(heading, rep) for heading, rep in simulated]
        title += ", and the same analyses of virtual tests"
        note += (" The simulated sections are rockfill's own virtual tests, written as lab tables "
                 "(out/simulated) and read back by the same reports.")
    page = write_html_report(out / "index.html", title, sections, note=note)
    Console().print(f"[bold green]report:[/bold green] {page}")
