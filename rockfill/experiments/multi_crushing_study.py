"""Ensembles of multi-particle crushing tests: the 314 agglomerates of thesis Ch. V §2 (Figs. V.4–V.5).

Room: experiments, multi-particle crushing (see :mod:`.multi_crushing`). Builds the rows of an
ensemble (``packs`` deposited packs × ``per_pack`` balls replaced in turn, each a separate test),
runs them on Dask through :func:`rockfill.sweep.ensemble.run_ensemble` (finished rows are kept,
so a killed study goes on where it stopped), runs the single-particle crushing test of the same
agglomerate for ``p_s`` (Eqs. V.9–V.11), and writes the tables, the figures of Figs. V.4a, V.4b
and V.5 and an HTML report. May touch :mod:`.multi_crushing`, :mod:`.multi_crushing_analysis`,
:mod:`.single_crushing`, :mod:`rockfill.sweep`, :mod:`rockfill.report`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.config import json_digest, with_overrides
from rockfill.errors import InputError
from rockfill.experiments.multi_crushing_config import MultiCrushingConfig

__all__ = ["QUICK", "MultiStudyResult", "study_rows", "run_multi_configuration", "reference_crushing_config",
           "strength_at_broken_fraction", "run_multi_study"]

#: a small scene that crushes in seconds: 24 balls in a 25 mm cylinder, a 167-ball agglomerate (d_e = 1.1 mm)
QUICK = {"pack.n_balls": 24, "pack.container_diameter": 25e-3, "pack.container_height": 50e-3,
         "agglomerate.ball_diameter": 1.1e-3, "run.loading_rate": 0.2, "run.max_travel": 0.4}

_KEEP = ("pack_seed", "replaced", "replaced_height", "n_balls", "n_bonds", "failed", "broken_tensile",
         "broken_shear", "steps", "travel", "vertical_stress", "cn", "cn_walls", "nsf", "fmax", "sigma_fm", "p",
         "q", "q_oct", "sigma1", "sigma2", "sigma3", "mean_normal_force", "q_peak", "p_at_q_peak", "wall_time")


def _digest(base: dict) -> str:
    # the config in every row key: a study run again with another config computes its own rows
    # instead of reading back those of the first (rows are read back by key)
    return json_digest(base, 10, "sha1")


def study_rows(config: MultiCrushingConfig, *, packs: int, per_pack: int, seed: int = 0) -> list[dict]:
    """The tests of a study: ``per_pack`` different balls of each of ``packs`` packs.

    Pack ``s`` is deposited with ``pack.seed = seed + s``; its balls are drawn without
    replacement with ``numpy.random.default_rng(seed + s)``, the same on every machine. The
    rows go round the packs (first ball of every pack, then the second, ...), so that workers
    starting together pour different packs; keys hold a digest of the config.
    """
    if packs < 1 or per_pack < 1:
        raise InputError("must be >= 1", field="packs" if packs < 1 else "per_pack",
                         value=packs if packs < 1 else per_pack)
    n = config.pack.n_balls
    if per_pack > n:
        raise InputError("more balls per pack than the pack holds", field="per_pack", value=per_pack,
                         allowed=f"<= {n}")
    base = json.loads(config.model_dump_json())
    digest = _digest(base)
    balls = [sorted(int(b) for b in np.random.default_rng(seed + s).choice(n, size=per_pack, replace=False))
             for s in range(packs)]
    return [dict(key=f"pack{seed + s}_ball{balls[s][j]:03d}_{digest}", base=base, pack_seed=seed + s,
                 replaced=balls[s][j]) for j in range(per_pack) for s in range(packs)]


def run_multi_configuration(base: dict, pack_seed: int, replaced: int, pack_cache: str | None = None) -> dict:
    """One test of a study (the ensemble's task): the scalars of its summary."""
    from rockfill.experiments.multi_crushing import MultiParticleCrushingTest

    cfg = with_overrides(MultiCrushingConfig.model_validate(base),
                         {"pack.seed": int(pack_seed), "agglomerate.replaced": int(replaced)})
    res = MultiParticleCrushingTest(cfg, pack_cache=pack_cache).run()
    return {k: res.summary[k] for k in _KEEP}


def reference_crushing_config(config: MultiCrushingConfig, *, loading_rate: float = 0.02, max_strain: float = 0.08):
    """The single-particle crushing test (Ch. IV §3.2) of the study's agglomerate.

    The agglomerate and its bonds are those of ``config`` (particle size = the replaced ball's
    diameter), and so are the damping and the time-step safety factor; the platens are Table
    IV.3's (60 GPa, frictionless) at ``loading_rate`` (the single-particle tests' 0.02 m/s). Its
    ``σ_f = F_f/d²`` gives ``q_s = (6/π) σ_f`` and ``p_s = q_s/3`` (Eq. V.11), the lower end of
    the fitted zone of Fig. V.5.
    """
    from rockfill.experiments.crushing_config import CrushingConfig

    a, d = config.agglomerate, config.pack.ball_diameter
    return CrushingConfig.model_validate({
        "agglomerate": dict(diameter=d, carve_diameter=d, ball_diameter=a.ball_diameter, orientation=a.orientation,
                            builder=a.builder, gamma_int=a.gamma_int),
        "material": config.bonded.model_dump(),
        "run": dict(loading_rate=loading_rate, max_strain=max_strain, damping=config.run.damping,
                    dt_safety=config.run.dt_safety, threads=config.run.threads),
    })


def strength_at_broken_fraction(history: pd.DataFrame, n_bonds: int, fraction: float, diameter: float) -> float:
    """``F/d²`` [Pa] of a single-particle test when ``fraction`` of its bonds have broken.

    The largest platen force up to the first record with ``tensile + shear >= fraction·n_bonds``
    (NaN if that many never broke): the failure rule of the multi-particle test applied to the
    single-particle one, so that the two failure states compare like with like.
    """
    broken = (history["tensile"] + history["shear"]).to_numpy()
    hit = np.flatnonzero(broken >= math.ceil(fraction * n_bonds - 1e-9))
    if hit.size == 0:
        return float("nan")
    return float(history["force"].to_numpy()[: hit[0] + 1].max()) / diameter ** 2


def _run_reference(base: dict) -> dict:
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    cfg = MultiCrushingConfig.model_validate(base)
    res = SingleParticleCrushingTest(reference_crushing_config(cfg)).run()
    at_rule = strength_at_broken_fraction(res.history, res.n_bonds, cfg.run.failure_fraction, cfg.pack.ball_diameter)
    return dict(strength=res.strength, strength_at_rule=at_rule, peak_force=res.peak_force,
                displacement_at_peak=res.displacement_at_peak, n_balls=res.n_balls, n_bonds=res.n_bonds,
                broken=len(res.breaks))


@dataclass(frozen=True)
class MultiStudyResult:
    """What a multi-particle crushing study computed and wrote.

    Attributes
    ----------
    runs : DataFrame
        One row per test (the pack, the replaced ball, the state at failure).
    cn : DataFrame
        CN frequency at failure (Fig. V.4a).
    by_cn : DataFrame
        Mean ± sd of each stress index per CN (Fig. V.4b).
    reference : dict
        The single-particle test of the agglomerate: ``strength`` σ_f [Pa], ``q_s``, ``p_s``.
    line : FailureLine or None
        The regression of Fig. V.5 (None with fewer than two failures above ``p_s``).
    files : tuple of Path
    """

    runs: pd.DataFrame = field(repr=False)
    cn: pd.DataFrame = field(repr=False)
    by_cn: pd.DataFrame = field(repr=False)
    reference: dict = field(default_factory=dict)
    line: object = None
    files: tuple = ()


def run_multi_study(config: MultiCrushingConfig | None = None, *, out_dir, packs: int = 8, per_pack: int = 5,
                    seed: int = 0, quick: bool = False, p_s_from: str = "peak", scheduler: str | None = None,
                    n_workers: int | None = None, progress: bool = True) -> MultiStudyResult:
    """Run ``packs × per_pack`` multi-particle crushing tests and the reference test; write the figures.

    Parameters
    ----------
    config : MultiCrushingConfig, optional
        Default: Table V.1. With ``quick``, :data:`QUICK` is applied on top.
    out_dir : path
        Output folder; finished tests are kept in ``<out_dir>/rows`` (a rerun resumes) and the
        deposited packs in ``<out_dir>/packs``.
    packs, per_pack, seed
        See :func:`study_rows`. The thesis ran 314 tests.
    p_s_from : {"peak", "rule"}
        ``σ_f`` of the single-particle test that sets ``p_s = (2/π) σ_f`` (Eq. V.11): its peak
        (the thesis's Eq. V.10), or its ``F/d²`` when ``run.failure_fraction`` of its bonds
        have broken (:func:`strength_at_broken_fraction`, the multi-particle test's rule).
    scheduler, n_workers, progress
        See :func:`rockfill.sweep.ensemble.run_ensemble`.
    """
    import matplotlib.pyplot as plt

    from rockfill.experiments.multi_crushing_analysis import (
        cn_frequency, fit_failure_line, mean_index_by_cn, plot_cn_frequency, plot_failure_states, plot_index_by_cn)
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv, write_json
    from rockfill.sweep.ensemble import run_ensemble

    if p_s_from not in ("peak", "rule"):
        raise InputError("unknown source of p_s", field="p_s_from", value=p_s_from, allowed="'peak' or 'rule'")
    config = config or MultiCrushingConfig()
    if quick:
        config = with_overrides(config, QUICK)
    out = Path(out_dir)
    cache = str(out / "packs")
    rows = [dict(r, pack_cache=cache) for r in study_rows(config, packs=packs, per_pack=per_pack, seed=seed)]
    base = json.loads(config.model_dump_json())
    ref_key = f"reference_single_particle_{_digest(base)}"
    rows.append(dict(key=ref_key, base=base))
    table = run_ensemble(_task, rows, out_dir=out, scheduler=scheduler, n_workers=n_workers, progress=progress,
                         description="multi-particle crushing")
    is_ref = table["key"] == ref_key
    ref_row = table[is_ref].iloc[0]
    sigma_f = float(ref_row["strength"])
    at_rule = float(ref_row["strength_at_rule"])
    q_s = 6.0 / math.pi * (at_rule if p_s_from == "rule" else sigma_f)
    if not np.isfinite(q_s):
        raise InputError("the single-particle test never broke that fraction of its bonds", field="p_s_from",
                         value=p_s_from, allowed="'peak'")
    reference = dict(strength=sigma_f, strength_at_rule=at_rule, p_s_from=p_s_from, q_s=q_s, p_s=q_s / 3.0,
                     peak_force=float(ref_row["peak_force"]), n_balls=int(ref_row["n_balls"]),
                     n_bonds=int(ref_row["n_bonds"]))
    runs = table[~is_ref].drop(columns=[c for c in ("base", "pack_cache", "strength", "strength_at_rule",
                                                    "peak_force", "displacement_at_peak", "broken")
                                        if c in table.columns])
    # the reference row's empty cells made floats of the integer columns
    ints = [c for c in ("pack_seed", "replaced", "n_balls", "n_bonds", "broken_tensile", "broken_shear", "steps",
                        "cn", "cn_walls", "nsf") if c in runs.columns]
    runs = runs.astype({**{c: int for c in ints}, "failed": bool}).sort_values(["pack_seed", "replaced"])
    runs = runs.reset_index(drop=True)
    n_failed = int(runs["failed"].astype(bool).sum())
    files = [write_csv(out / "multi_runs.csv", runs)]
    cn = cn_frequency(runs) if n_failed else pd.DataFrame(columns=["cn", "count", "frequency"])
    by_cn = mean_index_by_cn(runs) if n_failed else pd.DataFrame(columns=["cn", "count"])
    files += [write_csv(out / "multi_cn.csv", cn), write_csv(out / "multi_by_cn.csv", by_cn)]
    try:
        line = fit_failure_line(runs, reference["p_s"])
    except InputError:
        line = None
    figs = []
    if n_failed:
        for name, draw in (("fig_V4a_cn", lambda ax: plot_cn_frequency(runs, ax=ax)),
                           ("fig_V4b_indexes", lambda ax: plot_index_by_cn(runs, ax=ax)),
                           ("fig_V5_pq", lambda ax: plot_failure_states(runs, p_s=reference["p_s"], line=line,
                                                                        ax=ax))):
            fig, ax = plt.subplots(figsize=(5.8, 4.2))
            draw(ax)
            fig.tight_layout()
            figs += save_figure(fig, out / f"multi_{name}")
            plt.close(fig)
    files += figs
    fit = None if line is None else dict(slope=line.slope, intercept=line.intercept, p_s=line.p_s, r2=line.r2,
                                         n=line.n, n_below=line.n_below)
    meta = dict(tests=len(runs), failed=n_failed, packs=packs, per_pack=per_pack, seed=seed, quick=quick)
    files.append(write_json(out / "multi_study.json", {"meta": meta, "reference": reference, "failure_line": fit,
                                                       "cn": cn, "by_cn": by_cn, "runs": runs}))
    text = (f"{len(runs)} tests ({packs} packs × {per_pack} balls), {n_failed} failed "
            f"({config.run.failure_fraction:.0%} of the bonds broken) before {config.run.max_travel:.0%} of travel. "
            f"Single-particle test of the agglomerate: σ_f = {sigma_f / 1e6:.3g} MPa at the peak, "
            f"{at_rule / 1e6:.3g} MPa when {config.run.failure_fraction:.0%} of its bonds had broken; "
            f"from the {p_s_from} q_s = {q_s / 1e6:.3g} MPa, p_s = {q_s / 3e6:.3g} MPa (Eq. V.11).")
    if line is not None:
        text += (f" Failure line over p > p_s: q = {line.intercept / 1e6:.3g} MPa + {line.slope:.3g} p "
                 f"(r² = {line.r2:.2f}, {line.n} tests; {line.n_below} failed below p_s).")
    files.append(write_html_report(out / "multi_study.html", "Multi-particle crushing (Figs. V.4–V.5)", [
        Section("Summary", text, tables=[("CN at failure", cn), ("stress indexes per CN [Pa]", by_cn)],
                figures=[p for p in figs if Path(p).suffix == ".svg"]),
    ], note="rockfill multicrush study"))
    return MultiStudyResult(runs, cn, by_cn, reference, line, tuple(Path(f) for f in files))


def _task(base: dict, pack_seed: int | None = None, replaced: int | None = None, pack_cache: str | None = None):
    # one picklable task for both kinds of rows: the reference single-particle test has no ball
    if replaced is None:
        return _run_reference(base)
    return run_multi_configuration(base, pack_seed, replaced, pack_cache)
