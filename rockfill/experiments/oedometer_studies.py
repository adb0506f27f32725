"""Studies of the virtual oedometer (thesis Ch. V §4–5): sizes, parameters, criteria.

Each study is a list of named config variants (dotted overrides of a base
:class:`~rockfill.experiments.oedometer.OedometerConfig`), run one after the other; the
results are written as CSV tables and thesis-style figures:

* :func:`size_study` — d_n = 2.5, 5, 10 mm with and without breakage (Fig. V.16);
* :func:`parametric_study` — q_s, M_s, M_t of Table V.4 (Figs. V.9–V.11);
* :func:`criteria_study` — q_CN, q_oct, σ_Fm, σ_1, p (Figs. V.17–V.21);
* :func:`compare_runs` — two runs of one sample (density scaling on and off);
* :func:`average_runs` — the seed average of runs of one setup (for :func:`compare_runs`).

What each run and the study give a reader (the lab's analysis of every run, the figures, an
HTML page) is :mod:`.oedometer_report`.

``run_study(..., workers=k)`` runs the variants side by side in ``k`` local processes.

``quick=True`` shrinks every run (:data:`QUICK`): fewer balls, lower final stress, faster
platen and deposition; meant for smoke runs, not for the thesis's numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.oedometer import OedometerConfig, OedometerResult, OedometerTest
from rockfill.experiments.oedometer_report import (plot_parameter_groups, plot_study, write_run_report,
                                                   write_study_report)

#: overrides of the quick variants
QUICK = {"sample.n_balls": 80, "loading.final_stress": 4e6, "loading.increment": 0.5e6,
         "loading.deposit_gravity": 1000.0, "loading.max_wall_speed": 0.05, "breakage.density_scaling": True,
         "breakage.quiet_time": 2e-4}

#: Table V.4 (cases 2–4, 5–8, 9–12; the thesis prints only the ranges 5–30 MPa, 0.5–6, 0–1.5);
#: its q_s is the strength at d_n, also where a base law is anchored elsewhere (``--strength-from``)
TABLE_V4 = {
    "case01_reference": {},
    "case02_qs5": {"breakage.q_s": 5.0e6, "breakage.strength_diameter": None},
    "case03_qs10": {"breakage.q_s": 10.0e6, "breakage.strength_diameter": None},
    "case04_qs30": {"breakage.q_s": 30.0e6, "breakage.strength_diameter": None},
    "case05_Ms0.5": {"breakage.m_s": 0.5}, "case06_Ms1.5": {"breakage.m_s": 1.5},
    "case07_Ms4.5": {"breakage.m_s": 4.5}, "case08_Ms6": {"breakage.m_s": 6.0},
    "case09_Mt0": {"breakage.m_t": 0.0}, "case10_Mt0.6": {"breakage.m_t": 0.6},
    "case11_Mt1.0": {"breakage.m_t": 1.0}, "case12_Mt1.5": {"breakage.m_t": 1.5},
}


def _variant(base: OedometerConfig, name: str, over: dict, quick: bool, out: Path) -> OedometerConfig:
    o = dict(QUICK) if quick else {}
    o.update(over)
    o["name"] = name
    o["output.directory"] = str(out / name)
    return with_overrides(base, o)


def run_variant(config: dict, folder: str, deposit: str) -> dict:
    """Run one oedometer config (a dumped :class:`OedometerConfig`) and write its tables to ``folder``.

    The task of a parallel :func:`run_study` (top level and JSON-able, for Dask workers);
    the checkpoint goes to ``folder/checkpoint``, the deposited sample to the shared
    ``deposit`` cache. A finished or interrupted run in ``folder`` is reused or carried on
    (:func:`run_in_folder`).
    """
    cfg = OedometerConfig.model_validate(config)
    res, how = run_in_folder(cfg, Path(folder), Path(deposit))
    return {"folder": str(folder), "n_particles": int(res.curve["n_particles"].iloc[-1]), "how": how}


#: what :func:`run_in_folder` tells ``log`` for each of its outcomes
_SAID = {"reused": "finished run read back", "resumed": "carried on from its checkpoint", "ran": "ran"}


def run_in_folder(cfg: OedometerConfig, folder: Path, deposit: Path | None = None,
                  progress=None, log=None) -> tuple[OedometerResult, str]:
    """Run ``cfg`` in ``folder`` (tables, ``checkpoint/``), or reuse what a study left there.

    Returns ``(result, how)``, ``how`` one of ``"reused"`` (the folder holds the finished run
    of this config, read back), ``"resumed"`` (a checkpoint: carried on from there by
    :meth:`OedometerTest.run`, which accepts one of this config or of it with another final
    stress or particle cap and refuses any other, naming the field) or ``"ran"``. A finished
    run of another config without a checkpoint is refused too: results are never overwritten
    silently. ``log(text)``, if given, is told which of the three it does.
    """
    import json

    from rockfill.experiments.oedometer import read_result
    from rockfill.experiments.run_folder import run_folder_state

    folder = Path(folder)
    ck = folder / "checkpoint"
    how = run_folder_state(folder, cfg)
    if how == "reused":
        if log:
            log(f"{folder}: {_SAID['reused']}")
        return read_result(folder), "reused"
    resume = how == "resumed"
    if log and resume:
        last = len(json.loads((ck / "state.json").read_text())["rows"]["curve"]) - 1
        log(f"{folder}: {_SAID['resumed']} after level {last}")
    elif log:
        log(f"{folder}: running")
    res = OedometerTest(cfg).run(checkpoint=ck, resume=resume, progress=progress, deposit_cache=deposit)
    res.write(folder)
    return res, "resumed" if resume else "ran"


def run_study(variants: dict, base: OedometerConfig | None = None, *, out_dir="oedometer_study", quick=False,
              progress=None, workers: int = 1, log=None, reports: bool = True,
              title: str = "Virtual oedometer study", scheduler: str | None = None,
              lab=None, more_figures=None) -> dict[str, OedometerResult]:
    """Run named variants ``{name: overrides}`` of ``base``; write each run's tables and a joint curve table.

    Each variant runs in ``out_dir/<name>`` through :func:`run_in_folder`: a study run again
    on the same folder reads back the variants that finished, carries on the ones that were
    interrupted from their last checkpoint (written after every load level) and runs the
    rest, so a killed study loses at most one level per run. ``workers`` > 1 runs the
    variants side by side, one per local process (one thread each,
    :func:`rockfill.sweep.ensemble.run_ensemble`), and reads them back from their folders
    (the per-breakage event log is then not kept: :func:`read_result`); ``progress`` is only
    called by serial runs, ``log(text)`` too (what :func:`run_in_folder` does with each
    variant). Each run's results do not depend on ``workers``. ``scheduler``: the address of a
    Dask scheduler (``tcp://host:8786``) runs the variants on its workers instead (however many
    ``workers``); they write into ``out_dir``, which must then be on a file system they share.

    Written into ``out_dir``: ``study.json`` (the title and variants), ``curves.csv`` (every
    run's curve), ``study.png/svg`` (Figs. V.9, V.16, V.18: σ_v–ε_v, NCL, final gradations)
    and, with ``reports``, ``summary.csv`` (the
    lab's analysis of each run: yield, post-yield slope, fractal D, mass left in the initial
    sizes; :func:`~rockfill.experiments.oedometer_report.run_summary`), ``study_cn.png/svg``
    and ``oedometer_study.html`` titled ``title``, and each run's own figures and page
    (``<name>/oedometer.html``); ``lab``, measured compression records, are set beside the runs
    through the same fits (:func:`~rockfill.experiments.oedometer_report.write_study_report`).
    ``more_figures(results, out_dir)``: a study's own figures (files), drawn after ``study`` and
    shown on its page.
    """
    base = OedometerConfig() if base is None else base
    remote = scheduler not in (None, "serial")
    # absolute: the workers of a remote scheduler may start in another folder
    out = Path(out_dir).resolve() if remote else Path(out_dir)
    results = {}
    if remote or (workers > 1 and len(variants) > 1 and scheduler != "serial"):
        from rockfill.experiments.oedometer import read_result
        from rockfill.sweep.ensemble import run_ensemble

        rows = [dict(key=name, config=_variant(base, name, over, quick, out).model_dump(mode="json"),
                     folder=str(out / name), deposit=str(out / "deposit")) for name, over in variants.items()]
        done = run_ensemble(run_variant, rows, scheduler=scheduler if remote else None,
                            n_workers=min(workers, len(rows)), description=f"oedometer runs ({out})")
        if log:
            for key, how in zip(done["key"], done["how"]):
                log(f"{out / key}: {_SAID[how]}")
        results = {name: read_result(out / name) for name in variants}
    for name, over in variants.items():
        if name in results:
            continue
        cfg = _variant(base, name, over, quick, out)
        # variants that differ only in breakage or load steps share one deposited sample
        results[name], _ = run_in_folder(cfg, out / name, out / "deposit", progress=progress, log=log)
    curves = pd.concat([r.curve.assign(run=k) for k, r in results.items()], ignore_index=True)
    from rockfill.report.output import write_csv, write_json

    write_csv(out / "curves.csv", curves)
    # what `rockfill oedometer report` needs to write this study's page again
    write_json(out / "study.json", dict(title=title, variants=variants, quick=quick))
    figs = plot_study(results, out)
    if more_figures is not None:
        figs += more_figures(results, out)
    if reports:
        for name, r in results.items():
            write_run_report(r, out / name)
        write_study_report(results, out, title=title, figures=figs, lab=lab)
    return results


def size_study(base=None, **kw):
    """d_n = 2.5, 5, 10 mm, with and without breakage (Fig. V.16)."""
    v = {}
    for dn in (2.5e-3, 5e-3, 10e-3):
        tag = f"dn{dn * 1e3:g}mm"
        v[tag] = {"sample.nominal_diameter": dn}
        v[tag + "_nobreak"] = {"sample.nominal_diameter": dn, "breakage.enabled": False}
    kw.setdefault("title", "Oedometer tests of three sizes (Fig. V.16)")
    return run_study(v, base, **kw)


def parametric_study(base=None, **kw):
    """q_s, M_s, M_t of Table V.4 for d_n = 2.5 mm (Figs. V.9–V.11)."""
    kw.setdefault("title", "Parametric study of q_s, M_s and M_t (Table V.4, Figs. V.9–V.11)")
    kw.setdefault("more_figures", plot_parameter_groups)
    return run_study(TABLE_V4, base, **kw)


def criteria_study(base=None, **kw):
    """q_CN against q_oct, σ_Fm, σ_1 and p for d_n = 2.5 mm (Figs. V.17–V.21)."""
    kw.setdefault("title", "Breakage criteria compared (Figs. V.17–V.21)")
    return run_study({c: {"breakage.criterion": c} for c in ("q_cn", "q_oct", "sigma_fm", "sigma1", "p")},
                     base, **kw)


def passing_at(result: OedometerResult, level: int, sizes) -> np.ndarray:
    """Passing by mass [%] of the gradation recorded at ``level`` at ``sizes`` [m] (interpolated in log d)."""
    g = result.gradation[result.gradation["level"] == level]
    if g.empty:
        raise InputError("no gradation recorded at this level", field="level", value=level)
    return np.interp(np.log(np.asarray(sizes, float)), np.log(g["size"].to_numpy()), g["passing_mass"].to_numpy())


@dataclass(frozen=True)
class RunComparison:
    """Differences between two oedometer runs of the same sample (see :func:`compare_runs`).

    Attributes
    ----------
    levels : int
        Load levels compared (those both runs reached, the pre-compression included).
    e_rel : ndarray
        ``|e_a − e_b| / e_b`` at each level [-].
    sigma : ndarray
        Stress level of run ``b`` [Pa].
    sizes : ndarray
        Sizes of the gradation comparison [m].
    passing_a, passing_b : ndarray
        Final passing by mass [%] at ``sizes``.
    min_passing : float
        Passing [%] of run ``b`` below which a size is left out of ``passing_max_rel``.
    """

    levels: int
    e_rel: np.ndarray
    sigma: np.ndarray
    sizes: np.ndarray
    passing_a: np.ndarray
    passing_b: np.ndarray
    min_passing: float

    @property
    def e_max_rel(self) -> float:
        return float(self.e_rel.max())

    @property
    def passing_max_rel(self) -> float:
        ok = self.passing_b >= self.min_passing
        if not ok.any():
            return float("nan")
        return float((np.abs(self.passing_a - self.passing_b)[ok] / self.passing_b[ok]).max())

    @property
    def passing_max_abs(self) -> float:
        """Largest difference of passing [percentage points]."""
        return float(np.abs(self.passing_a - self.passing_b).max())

    def plot(self, ax=None):
        """Relative difference of e against σ_v [%]."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ax.semilogx(self.sigma / 1e6, 100 * self.e_rel, "o-", ms=3)
        ax.set_xlabel(r"$\sigma_v$ [MPa]")
        ax.set_ylabel(r"$|e_a - e_b| / e_b$ [%]")
        return ax


def compare_runs(a: OedometerResult, b: OedometerResult, *, sizes, min_passing: float = 10.0) -> RunComparison:
    """Compare run ``a`` with the reference ``b``: e(σ_v) level by level and the final gradation.

    Parameters
    ----------
    a, b : OedometerResult
        Runs of the same sample and load levels (e.g. with and without density scaling).
    sizes : array_like
        Sizes [m] at which the final passing by mass is compared.
    min_passing : float
        Sizes where ``b`` passes less than this [%] are left out of the relative
        difference (one fragment more is a large relative change there).
    """
    ca, cb = a.curve, b.curve
    n = min(len(ca), len(cb))
    if n < 1:
        raise InputError("no levels to compare", field="curve", value=n)
    if not np.allclose(ca["target"].to_numpy()[:n], cb["target"].to_numpy()[:n]):
        raise InputError("runs were loaded to different stress levels", field="target")
    ea, eb = ca["e"].to_numpy()[:n], cb["e"].to_numpy()[:n]
    last_a, last_b = int(ca["level"].iloc[n - 1]), int(cb["level"].iloc[n - 1])
    sizes = np.asarray(sizes, float)
    return RunComparison(n, np.abs(ea - eb) / eb, cb["sigma_v"].to_numpy()[:n], sizes, passing_at(a, last_a, sizes),
                         passing_at(b, last_b, sizes), float(min_passing))


@dataclass(frozen=True)
class AveragedRun:
    """Seed average of oedometer runs of one setup (see :func:`average_runs`).

    Attributes
    ----------
    curve : DataFrame
        ``level, target, sigma_v, e`` (means over the runs) and ``e_std`` (their standard
        deviation, ddof = 1) at every level all runs reached.
    gradation : DataFrame
        ``level, size, passing_mass, passing_mass_std`` [%] on the sieves of the first run.
    n_runs : int
    """

    curve: pd.DataFrame
    gradation: pd.DataFrame
    n_runs: int


def average_runs(results) -> AveragedRun:
    """Level-by-level mean of e(σ_v) and of the gradation by mass over runs (seeds).

    Runs of different seeds have their own sieves (set by their own d50 and d_max), so
    every run's passing is interpolated in log d onto the sieves of the first run. The
    result is a run for :func:`compare_runs` (it reads ``curve`` and ``gradation`` only).
    """
    results = list(results)
    if len(results) < 1:
        raise InputError("no runs to average", field="results", value=0)
    n = min(len(r.curve) for r in results)
    c0 = results[0].curve.iloc[:n]
    for r in results[1:]:
        if not np.allclose(r.curve["target"].to_numpy()[:n], c0["target"].to_numpy()):
            raise InputError("runs were loaded to different stress levels", field="target")
    e = np.array([r.curve["e"].to_numpy()[:n] for r in results])
    sig = np.array([r.curve["sigma_v"].to_numpy()[:n] for r in results])
    ddof = 1 if len(results) > 1 else 0
    curve = pd.DataFrame(dict(level=c0["level"].to_numpy(), target=c0["target"].to_numpy(), sigma_v=sig.mean(0),
                              e=e.mean(0), e_std=e.std(0, ddof=ddof)))
    g0 = results[0].gradation
    rows = []
    for k, lv in enumerate(c0["level"].to_numpy()):
        sizes = g0.loc[g0["level"] == lv, "size"].to_numpy()
        # a run's k-th record is its k-th level: levels are the same targets in every run
        pas = np.array([passing_at(r, int(r.curve["level"].iloc[k]), sizes) for r in results])
        rows.append(pd.DataFrame(dict(level=lv, size=sizes, passing_mass=pas.mean(0),
                                      passing_mass_std=pas.std(0, ddof=ddof))))
    return AveragedRun(curve, pd.concat(rows, ignore_index=True), len(results))
