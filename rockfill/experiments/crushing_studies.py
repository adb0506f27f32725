"""Parametric studies of the virtual single-particle crushing test (SPEC C3, thesis Ch. IV §3).

A study is a table of rows, each a set of dotted overrides of one base
:class:`~rockfill.experiments.single_crushing.CrushingConfig` (Table IV.3 by default), run by
:func:`rockfill.sweep.ensemble.run_ensemble` (local Dask cluster, a Dask scheduler, or serial),
resumable row by row. The studies of the thesis:

========================  =================================================  ==============
name                      varies                                             thesis figure
========================  =================================================  ==============
``loading_rate``          platen speed 0.001–0.32 m/s                        Fig. IV.9
``ball_size``             d_e 1.90 → 0.36 mm (24 → 6433 balls, REV)          Fig. IV.10
``rev``                   the same + 0.33 mm, 0° and 90°, bonded share       Fig. IV.10
``rev_offsets``           the same d_e + 0.33 mm, lattice builder, seeded    Fig. IV.10
                          lattice offsets as realisations (mean ± sd)
``orientation``           HCP tilt 0°, 30°, 60°, 90°                         Fig. IV.12
``agglomerate_size``      d and d_e together (π groups of Eq. IV.16 fixed)   Fig. IV.15
``size_flaws``            d at fixed d_e, intact and 10 % deleted balls      Fig. IV.16
``flaw_size``             1, 2, 3 balls per flaw × 4 flaw numbers            Fig. IV.17
``flaw_number``           flaw number at flaw sizes 1–8                      Fig. IV.18
``flaw_ratio``            flaw volume ratio at fixed flaw sizes              Fig. IV.19
``weibull``               30 seeded flawed agglomerates of ≈600 balls        (A2 on C2)
========================  =================================================  ==============

Flawed cases run ``realisations`` seeds (six by default, as the thesis) and are reported as
mean ± standard deviation. ``quick=True`` (or ``n_balls=``) runs every study on a coarser
reference agglomerate (≈230 balls instead of 6433: d_e = 1 mm) with two realisations, so a
study finishes in minutes on a laptop; flaw numbers are then scaled by the ball count so the
deleted fractions stay the thesis's. Each row's key carries a hash of its full config, so a
resumed study never reuses a result computed with other parameters.

Caveats measured with the default ``builder = "yade"`` (the thesis's calibration belongs to
YADE's rounding-made bond network, see :mod:`rockfill.breakage.agglomerates`): which touching
pairs bond depends on the absolute lengths, so (i) the Buckingham study scales by powers of two,
which keep every float comparison, and σ_f is then the same to the last bit, while a ×1.5
scaling changes the network (775 → 675 bonds at 230 balls) and σ_f by tens of per cent;
(ii) the coarse quick agglomerates bond 55–72 % of their touching pairs against 44 % for the
thesis's 6433 balls, so they are stronger and often do not split by 3 % strain
(``runs_without_failure`` in the findings counts runs whose σ_f is the end force). The
``rev`` study uses the config's builder and reports the bonded share (bonds / touching pairs)
per d_e: run it with the default config for the thesis's network and with
``single_crushing_lattice.toml`` for the ``lattice`` network (the same at every d_e) at its
calibrated strength (at Table IV.3 strengths the lattice network mostly does not fail by 3 %).
One carving per d_e cannot show a REV: σ_f follows the facets the platens meet first
(:meth:`~rockfill.breakage.agglomerates.Agglomerate.pole_balls`, where the sphere cuts the
layers), e.g. 6.8 MPa against ≥ 22.2 MPa for 1516 and 1509 balls carved from lattices 0.2 d_e
apart. ``rev_offsets`` carves every d_e from ``realisations`` lattices shifted at random
against the sphere (``agglomerate.lattice_offset``) and reports the mean and spread.

Failures: every per-case table also gives σ_f over the runs that failed by crushing
(``n_crushed``, ``strength_mean_crushed``, ``strength_std_crushed``): a run that did not fail
by the end of its travel gives only a lower bound, and a peak with no bond broken is a particle
that moved between the frictionless platens. Small pole facets (a few balls) do both; the
``rev_offsets`` findings check settling with and without them.

Pieces: every run reports the main pieces (≥ 10 % of the volume) both as components of the
intact bonds (``main_pieces``) and as pieces separated by open cracks
(``crack_main_pieces``, :func:`rockfill.breakage.fragments.find_crack_pieces`).

Weibull set: the platens are seated by ``seating.min_contacts`` (see
:class:`~rockfill.experiments.single_crushing.SeatingSection`); the fit uses the tests a lab
would keep (:func:`valid_tests`: seated, loaded, at least one bond broken — a test whose load
vanished without a broken bond is a particle that slipped out between the frictionless
platens). The findings give ``n_runs``, ``n_valid``, ``n_no_bond_broken``.

:func:`run_study` writes ``<study>_runs.csv`` (one row per simulation), ``<study>_summary.csv``
(per case: mean, std, n), ``<study>.json`` (tables, curves, findings), thesis-style figures as
PNG + SVG and ``<study>.html``.

Modules (the experiments room, crushing studies; each imports only the ones above it, and
:mod:`rockfill.config`, :mod:`rockfill.errors`, lazily :mod:`.single_crushing`):

- :mod:`.crushing_registry`: :class:`StudyDefinition`, the case builders and :data:`STUDIES`;
- :mod:`.crushing_rows`: the reference config, :func:`study_rows` and the ensemble task
  :func:`run_crushing_case` (one test, summarised by :func:`summarise_crushing_result`);
- :mod:`.crushing_tables`: per-case tables (:func:`tabulate_study`);
- :mod:`.crushing_findings`: :func:`assess_study`, :func:`valid_tests`, :func:`weibull_records`;
- :mod:`.crushing_figures`: the thesis-style figures;
- this module: :func:`run_study`, :class:`StudyResult`, and every name above re-exported.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

# re-exported: every name below was defined here before the split
from rockfill.experiments.crushing_findings import _fit_power, assess_study, valid_tests, weibull_records
from rockfill.experiments.crushing_registry import (
    _EXACT_SCALES, REV_EXTRA_BALL_DIAMETER, REV_SECOND_ORIENTATION_FROM, STUDIES, THESIS_BALLS,
    THESIS_FLAW_NUMBERS, StudyDefinition, get_study)
from rockfill.experiments.crushing_rows import (
    CURVE_POINTS, DEFAULT_CONFIG, QUICK_BALL_DIAMETER, load_default_config, run_crushing_case, select_rows,
    study_rows, summarise_crushing_result)
from rockfill.experiments.crushing_tables import _split_curves, tabulate_study

__all__ = ["STUDIES", "StudyDefinition", "StudyResult", "DEFAULT_CONFIG", "QUICK_BALL_DIAMETER",
           "load_default_config", "get_study", "valid_tests", "weibull_records", "study_rows", "select_rows",
           "run_crushing_case", "summarise_crushing_result", "tabulate_study", "assess_study", "plot_study", "run_study"]


#: the ``weibull`` study's valid tests as a crushing table in the lab's layout (in its output folder)
WEIBULL_RECORDS = "weibull_crushing_records.csv"


def plot_study(name: str, runs: pd.DataFrame, summary: pd.DataFrame, curves: dict) -> dict:
    """Thesis-style figures of a study: ``{figure key: matplotlib Figure}`` (see :mod:`.crushing_figures`)."""
    from rockfill.experiments.crushing_figures import plot_study as _plot

    return _plot(name, runs, summary, curves)


@dataclass(frozen=True)
class StudyResult:
    """What one study computed and wrote.

    Attributes
    ----------
    name : str
    runs : DataFrame
        One row per simulation (varied values + results).
    summary : DataFrame
        One row per case: ``strength_mean``/``_std`` [Pa], ``peak_force_mean``/``_std`` [N], ...
    findings : dict
        Numbers and ``check_*`` booleans of :func:`assess_study`.
    files : tuple of Path
        Everything written.
    """

    name: str
    runs: pd.DataFrame = field(repr=False)
    summary: pd.DataFrame = field(repr=False)
    findings: dict = field(repr=False)
    curves: dict = field(repr=False, default_factory=dict)
    files: tuple = ()

    def plot(self, ax=None):
        """σ_f (mean ± std) against the study's varied quantity. Returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        st = STUDIES[self.name]
        if st.x in self.summary:
            from rockfill.experiments.crushing_figures import draw_errorbars

            draw_errorbars(ax, self.summary, st.x, st.group)
        else:  # one case (weibull): every realisation
            ax.plot(self.runs[st.x], self.runs["strength"] / 1e6, "o")
        ax.set(xlabel=st.x, ylabel="σ_f [MPa]", title=f"{st.title} ({st.figure})")
        return ax


def run_study(name: str, config=None, *, out_dir, quick: bool = False, ball_diameter: float | None = None,
              realisations: int | None = None, seed: int = 0, max_strain: float | None = None,
              where=None, scheduler: str | None = None, n_workers: int | None = None,
              progress: bool = True) -> StudyResult:
    """Run one study through :func:`run_ensemble` and write its tables, figures and report.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    config : CrushingConfig, optional
        Reference config (default: Table IV.3).
    out_dir : path
        Output folder; finished simulations are kept in ``<out_dir>/rows`` so a rerun resumes.
    quick, ball_diameter, realisations, seed, max_strain
        See :func:`study_rows`.
    where : str or list of str, optional
        Run only the cases that meet these conditions (:func:`select_rows`, e.g.
        ``"diameter>=0.00675"``); tables, findings and figures cover those cases.
    scheduler, n_workers
        See :func:`run_ensemble`: ``None`` = local Dask cluster, ``"serial"``, or an address.
    progress : bool
        Progress bar over the simulations.

    Returns
    -------
    StudyResult
    """
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv, write_json
    from rockfill.sweep.ensemble import run_ensemble

    out = Path(out_dir)
    rows = study_rows(name, config, quick=quick, ball_diameter=ball_diameter, realisations=realisations,
                      seed=seed, max_strain=max_strain)
    if where:
        rows = select_rows(rows, where)
    table = run_ensemble(run_crushing_case, rows, out_dir=out, scheduler=scheduler, n_workers=n_workers,
                         progress=progress, description=f"study {name}")
    runs, curves = _split_curves(table)
    summary = tabulate_study(name, runs)
    findings = assess_study(name, runs, summary, curves)
    st = STUDIES[name]
    files = [write_csv(out / f"{name}_runs.csv", runs), write_csv(out / f"{name}_summary.csv", summary)]
    figs = []
    for key, fig in plot_study(name, runs, summary, curves).items():
        figs += save_figure(fig, out / f"{name}_{key}")
    files += figs
    if name == "weibull":  # the set as the lab's crushing table: `rockfill lab crushing`, `--strength-from` read it
        from rockfill.lab.crushing import crushing_records_table

        records = weibull_records(runs[valid_tests(runs)], curves, size_class="simulated")
        files.append(write_csv(out / WEIBULL_RECORDS, crushing_records_table(records), float_format="%.17g"))
    meta = {"study": name, "title": st.title, "thesis_figure": st.figure, "quick": quick,
            "reference_ball_diameter": rows[0]["base"]["agglomerate"]["ball_diameter"],
            "n_simulations": len(rows), "scheduler": scheduler or "local"}
    files.append(write_json(out / f"{name}.json", {"meta": meta, "findings": findings, "summary": summary,
                                                   "runs": runs, "curves": curves}))
    show = [c for c in summary.columns if c not in ("case",)]
    text = (f"{st.text} {len(rows)} simulations; reference ball diameter "
            f"{meta['reference_ball_diameter'] * 1e3:g} mm{' (quick)' if quick else ''}.")
    fnd = pd.DataFrame({"finding": list(findings), "value": [json.dumps(v) if isinstance(v, (dict, list)) else v
                                                             for v in findings.values()]})
    files.append(write_html_report(out / f"{name}.html", f"{st.title} ({st.figure})", [
        Section("Summary", text, tables=[("per case", summary[show]), ("findings", fnd.astype(str))],
                figures=[p for p in figs if p.suffix == ".svg"]),
    ], note="rockfill crush study"))
    return StudyResult(name, runs, summary, findings, curves, tuple(files))
