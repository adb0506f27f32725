"""Calibration of the oedometer's particle strength to a measured yield stress (Ch. V §4).

Room: experiments. Runs :class:`~rockfill.experiments.oedometer.OedometerTest` through
:func:`~rockfill.experiments.oedometer_studies.run_in_folder` and analyses each run as a measured
NCL (:func:`~rockfill.experiments.oedometer_report.ncl_fits`); may touch the lab's compression
reader and the report writers.

In this model the stresses scale together: a Hertz contact carries ``F ∝ E* √R δ^1.5``, so at
the same overlaps δ/R every particle stress is proportional to E, and a particle breaks when its
stress reaches q_s. Multiplying q_s (at every size) and the moduli of balls and walls by one
factor k multiplies every stress of a quasi-static run by k and leaves its strains as they were:
the yield stress σ_y of the NCL moves to k σ_y (sessions 23–28 found σ_0/E to be what tells
the thesis's three sizes apart). The deposit under gravity and the 30 kPa pre-compression are
not scaled, nor the 125 kPa load steps, so the similarity is not exact; a check run measures
it, and further check runs correct it (:func:`next_factor`: the secant of the last two runs
in log–log), as the crushing test's calibration does by Eq. IV.16 (:mod:`.calibration`).

The target is a yield stress [Pa] or a measured NCL (the table ``rockfill lab compression``
reads), whose yield is found as each run's is: at the bend of e against log σ_v, by default as
the intersection of two straight lines (:data:`DEFAULT_YIELD_METHOD`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.config import with_overrides
from rockfill.errors import InputError

__all__ = ["DEFAULT_YIELD_METHOD", "YieldCalibration", "calibrate_yield", "next_factor", "yield_of", "scale_strength_and_stiffness",
           "target_yield_from_records", "write_calibration"]


def scale_strength_and_stiffness(config, factor: float, *, scale_young: bool = True):
    """A copy of an oedometer (or triaxial) config with q_s and the moduli of balls and walls × ``factor``.

    ``q_s`` is scaled where it is given (``breakage.q_s`` at ``breakage.strength_diameter``, or
    at d_n), so q_0(d) is scaled at every size; Table V.2's q_s is taken where none is given.
    ``scale_young=False`` scales the strength only (no similarity; the check runs then do the
    matching).
    """
    if not (isinstance(factor, (int, float, np.floating)) and math.isfinite(factor) and factor > 0):
        raise InputError("scaling factor must be a positive number", field="factor", value=factor, allowed="> 0")
    law = config.strength_law()
    ov = {"breakage.q_s": float(law.q0_ref) * float(factor)}  # at law.d_ref: strength_diameter, or d_n
    if scale_young:
        ov.update({"material.young": config.material.young * factor,
                   "material.wall_young": config.material.wall_young * factor})
    return with_overrides(config, ov)


#: the yield the calibration matches by default: the intersection of two straight lines on e against
#: log σ_v. The maximum curvature of a smooth fit (the run analysis's ``smooth-bilinear``) jumps
#: between bends of the gradually curving NCLs of the 2.5 mm sample as q_s changes (2.1, 4.9, 7.7 MPa
#: at k = 1, 1.74, 1.45); the lines' intersection moves with k as the similarity says (2.4, 4.2, 3.9).
DEFAULT_YIELD_METHOD = "bilinear"


def yield_of(record, method: str = DEFAULT_YIELD_METHOD):
    """σ_y [Pa] of a compression record at the bend of e against log σ_v, or NaN where it has none."""
    from rockfill.lab.compression import find_yield_point

    try:
        return float(find_yield_point(record, axes="semilog", method=method).stress)
    except InputError as exc:
        if exc.field == "method":
            raise
        return math.nan


def target_yield_from_records(records, test_id: str | None = None,
                              method: str = DEFAULT_YIELD_METHOD) -> tuple[float, object]:
    """The yield stress [Pa] of a measured NCL and the record it came from.

    ``records``: :class:`~rockfill.records.CompressionRecord` s (one, or pick one by ``test_id``).
    The yield is the bend of e against log σ_v by ``method`` (:func:`yield_of`), as each run's.
    """
    recs = list(records)
    if test_id is not None:
        recs = [r for r in recs if r.test_id == test_id]
        if not recs:
            raise InputError("no such test", field="--test-id", value=test_id,
                             allowed=", ".join(str(r.test_id) for r in records))
    if len(recs) != 1:
        raise InputError("several tests: name the one to match", field="--test-id",
                         allowed=", ".join(str(r.test_id) for r in recs))
    rec = recs[0]
    y = yield_of(rec, method)
    if not y > 0:
        raise InputError("the measured NCL has no yield point (too few steps, or no bend of e against log σ_v)",
                         source=str((rec.meta or {}).get("source", rec.test_id)), field="void_ratio")
    return y, rec


@dataclass(frozen=True)
class YieldCalibration:
    """Outcome of :func:`calibrate_yield`.

    Attributes
    ----------
    target_yield, reference_yield, yield_stress : float
        σ_y aimed at, of the reference run and of the last check run [Pa].
    factor : float
        Final k [-]: q_s and the moduli are k times the reference's.
    relative_error : float
        ``yield_stress/target_yield − 1``.
    matched : bool
        ``|relative_error| ≤ tolerance``.
    tolerance : float
    config : OedometerConfig
        The calibrated config (the last check run's).
    runs : DataFrame
        One row per run: ``run, factor, q_s`` (at d_n) ``, young, wall_young, yield_stress,
        relative_error, particles, broken, sigma_v_end, how`` (ran, reused, resumed).
    results : dict
        ``{run: OedometerResult}``, reference first.
    """

    target_yield: float
    reference_yield: float
    factor: float
    yield_stress: float
    relative_error: float
    matched: bool
    tolerance: float
    config: object = field(repr=False)
    runs: pd.DataFrame = field(repr=False)
    results: dict = field(repr=False, default_factory=dict)
    yield_method: str = DEFAULT_YIELD_METHOD

    def summary(self) -> dict:
        """Scalars and the calibrated fields, JSON-ready."""
        from rockfill.experiments.oedometer_report import strength_at_nominal_size

        c = self.config
        return dict(target_yield=self.target_yield, reference_yield=self.reference_yield, factor=self.factor,
                    yield_stress=self.yield_stress, relative_error=self.relative_error, matched=self.matched,
                    tolerance=self.tolerance, yield_method=self.yield_method, q_s=strength_at_nominal_size(c),
                    overrides={"breakage.q_s": c.breakage.q_s, "breakage.strength_diameter": c.breakage.strength_diameter,
                               "material.young": c.material.young, "material.wall_young": c.material.wall_young})


def next_factor(factors, yields, target: float) -> float:
    """The next k: ``target/σ_ref`` after the reference run (σ_y ∝ k), then the secant of the last two
    runs in log–log, ``σ_y ∝ k^p`` (p measured, kept in [0.25, 4]).

    The similarity of the module notes gives p = 1; the unscaled deposit, pre-compression and load
    steps make the yield move faster than k on the thesis's 2.5 mm sample (p ≈ 1.5), and a
    fixed-point step ``k ← k σ_target/σ`` then overshoots back and forth.
    """
    k, s = float(factors[-1]), float(yields[-1])
    p = 1.0
    if len(factors) >= 2 and factors[-1] != factors[-2] and yields[-1] > 0 and yields[-2] > 0:
        q = math.log(yields[-1] / yields[-2]) / math.log(factors[-1] / factors[-2])
        if math.isfinite(q):
            p = min(max(q, 0.25), 4.0)
    return k * (target / s) ** (1.0 / p)


def calibrate_yield(config, target_yield: float, *, out_dir, tolerance: float = 0.10, max_checks: int = 2,
                    scale_young: bool = True, yield_method: str = DEFAULT_YIELD_METHOD, progress=None,
                    log=None) -> YieldCalibration:
    """Find the q_s (and moduli) that give an oedometer run the yield stress ``target_yield``.

    Parameters
    ----------
    config : OedometerConfig
        The reference run; its ``loading.final_stress`` must take the runs past the yield.
    target_yield : float
        σ_y to match [Pa] (:func:`target_yield_from_records` for a measured NCL).
    out_dir : path
        Each run in ``out_dir/<run>`` (``reference``, ``check1``, ...), with a shared deposit:
        run again, the finished runs are read back and an interrupted one carried on.
    tolerance : float
        Accepted relative error of a check run's σ_y [-] (default 10 %: one run's yield is known no
        better; on the 2.5 mm sample k = 1.446 and 1.447 gave 3.89 and 3.37 MPa).
    max_checks : int
        Check runs at most (≥ 1).
    scale_young : bool
        Scale the moduli with q_s (default; see the module notes).
    yield_method : str
        How each run's yield is found (:func:`yield_of`, :data:`DEFAULT_YIELD_METHOD`); the
        target's must be found the same way.
    progress, log : callable, optional
        Passed to each run (progress per load level) and told what each run does.

    Returns
    -------
    YieldCalibration
    """
    from rockfill.experiments.calibration import check_calibration_inputs
    from rockfill.experiments.oedometer_report import strength_at_nominal_size, write_run_report
    from rockfill.experiments.oedometer_studies import run_in_folder

    check_calibration_inputs(target_yield, tolerance, max_checks, field="target_yield",
                             what="target yield stress [Pa]")
    out = Path(out_dir)
    rows, results = [], {}

    def one(name, cfg, k):
        cfg = with_overrides(cfg, {"name": name, "output.directory": str(out / name)})
        res, how = run_in_folder(cfg, out / name, out / "deposit", progress=progress, log=log)
        write_run_report(res, out / name)
        sy = yield_of(res.record, yield_method)
        c = res.curve
        rows.append(dict(run=name, factor=k, q_s=strength_at_nominal_size(cfg), young=cfg.material.young,
                         wall_young=cfg.material.wall_young, yield_stress=sy, relative_error=sy / target_yield - 1.0,
                         particles=int(c["n_particles"].iloc[-1]), broken=int(c["broken_total"].iloc[-1]),
                         sigma_v_end=float(c["sigma_v"].iloc[-1]), how=how))
        results[name] = res
        if not sy > 0:
            raise InputError(f"run {name!r} has no yield point by σ_v = {c['sigma_v'].iloc[-1] / 1e6:.3g} MPa: raise "
                             "loading.final_stress", source=str(out / name), field="loading.final_stress",
                             value=float(cfg.loading.final_stress))
        return sy

    sigma_ref = one("reference", config, 1.0)
    ks, sigmas, cfg = [1.0], [sigma_ref], config
    for i in range(int(max_checks)):
        k = next_factor(ks, sigmas, target_yield)
        cfg = scale_strength_and_stiffness(config, k, scale_young=scale_young)
        ks.append(k)
        sigmas.append(one(f"check{i + 1}", cfg, k))
        if abs(sigmas[-1] / target_yield - 1.0) <= tolerance:
            break
    k, sigma = ks[-1], sigmas[-1]
    err = sigma / target_yield - 1.0
    cfg = with_overrides(cfg, {"name": config.name, "output.directory": config.output.directory})
    return YieldCalibration(float(target_yield), float(sigma_ref), float(k), float(sigma), float(err),
                            bool(abs(err) <= tolerance), float(tolerance), cfg, pd.DataFrame(rows), results,
                            yield_method)


def write_calibration(cal: YieldCalibration, out_dir, lab=None) -> list[Path]:
    """``calibration.csv`` (the runs), ``calibration.json`` (:meth:`YieldCalibration.summary`), the
    figure ``calibration`` (the runs' NCLs beside the measured one, each yield marked) and
    ``calibration.html``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.experiments.oedometer_report import plot_against_lab
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv, write_json

    out = Path(out_dir)
    files = [write_csv(out / "calibration.csv", cal.runs, float_format="%.6g"),
             write_json(out / "calibration.json", cal.summary())]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_against_lab(cal.results, list(lab or []), axes)
    for r in cal.results.values():
        sy = yield_of(r.record, cal.yield_method)
        if sy > 0:
            axes[0].plot(sy / 1e6, np.interp(np.log(sy), np.log(r.record.vertical_stress), r.record.void_ratio),
                         "s", ms=7, mfc="none", color="k")
    for ax in axes:
        ax.axvline(cal.target_yield / 1e6, color="k", ls=":", lw=1)
    axes[0].set_title(f"(a) e against log σ_v: target σ_y {cal.target_yield / 1e6:.3g} MPa (dotted), yields □")
    fig.tight_layout()
    figs = save_figure(fig, out / "calibration")
    files += figs
    text = (f"Target yield σ_y = {cal.target_yield / 1e6:.4g} MPa; the reference run yields at "
            f"{cal.reference_yield / 1e6:.4g} MPa. With q_s and the moduli × {cal.factor:.4g} the last check run "
            f"yields at {cal.yield_stress / 1e6:.4g} MPa ({cal.relative_error:+.1%}, "
            f"{'within' if cal.matched else 'outside'} ±{cal.tolerance:.0%}): q_s = "
            f"{cal.summary()['q_s'] / 1e6:.4g} MPa at d_n, E = {cal.config.material.young / 1e9:.4g} GPa.")
    files.append(write_html_report(out / "calibration.html", "Oedometer calibration to a yield stress",
                                   [Section("Result", text, tables=[("runs", cal.runs)],
                                            figures=[p for p in figs if p.suffix == ".svg"])],
                                   note="rockfill oedometer calibrate; each run's own page is in its folder."))
    return files
