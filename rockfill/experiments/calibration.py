"""Calibration of the JCFPM bond parameters to a target strength (SPEC C3, thesis Eq. IV.16).

By the Buckingham π analysis of the thesis (Ch. IV §3.2.3),

    σ_f = t · Φ(E/t, c/t, μ, ν, R/L, γ_int)        (Eq. IV.16)

so multiplying the bond tensile strength ``t``, the cohesion ``c`` and the ball modulus ``E``
by one factor ``k`` keeps every group of Φ and multiplies ``σ_f`` by ``k``. One reference run
gives ``σ_ref``; ``k = σ_target/σ_ref`` is the calibration (the platens' E is scaled with the
balls', keeping the thesis's ratio of ten); a check run with the scaled
parameters measures how well it holds. The loading-rate group ``V/√(E/ρ)`` that the thesis
drops as quasi-static is changed by the scaling unless ``scale_rate=True`` (then ``V·√k``,
and the scaled run is the reference run in rescaled time: exact for k a power of two, and
otherwise only float rounding differs, which the chaotic bond breakage can amplify to ~0.2 %).
With the rate kept (the lab's 0.02 m/s), a residual rate effect is corrected by further check
runs, each one more scaling step (a fixed-point iteration on ``k``), up to ``max_checks``.

The target is a strength [Pa], or laboratory records: their σ_f by
:func:`rockfill.lab.crushing.crushing_strength` (mean, median or Weibull σ0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd

from rockfill.config import with_overrides
from rockfill.errors import InputError

__all__ = ["CalibrationResult", "scale_bond_parameters", "target_strength_from_records", "calibrate_strength"]

_SCALED = ("material.tensile_strength", "material.cohesion", "material.young")


def scale_bond_parameters(config, factor: float, *, scale_rate: bool = False, scale_young: bool = True):
    """A copy of ``config`` with ``t``, ``c``, ``E`` (and the platens' E) multiplied by ``factor``.

    Parameters
    ----------
    config : CrushingConfig
    factor : float
        Multiplier ``k`` > 0 [-].
    scale_rate : bool
        Also multiply the loading rate by ``√k`` (keeps ``V/√(E/ρ)``).
    scale_young : bool
        Scale the moduli too (default, the similarity of Eq. IV.16). ``False`` scales only
        ``t`` and ``c``: the stiffness and the failure strain change, so it is no similarity,
        but it is how a network that does not fail by ``max_strain`` (``E/t`` too high) is
        brought to fail; the fixed-point check runs then do the matching.

    Notes
    -----
    Keeps E/t and c/t of Eq. IV.16, hence σ_f → k·σ_f. The platens' modulus is scaled too:
    the thesis makes them rigid as "ten times" the balls' E, a ratio Eq. IV.16 leaves out
    but the ball–platen contact stiffness depends on (without it the scaled run misses by
    ~0.2 % on a 100-ball agglomerate).
    """
    if not (isinstance(factor, (int, float, np.floating)) and math.isfinite(factor) and factor > 0):
        raise InputError("scaling factor must be a positive number", field="factor", value=factor, allowed="> 0")
    m = config.material
    ov = {"material.tensile_strength": m.tensile_strength * factor, "material.cohesion": m.cohesion * factor}
    if scale_young:
        ov.update({"material.young": m.young * factor, "platen.young": config.platen.young * factor})
    if scale_rate and scale_young:
        ov["run.loading_rate"] = config.run.loading_rate * math.sqrt(factor)
    return with_overrides(config, ov)


def target_strength_from_records(records, statistic: str = "mean", size: str = "initial") -> float:
    """Target σ_f [Pa] from laboratory crushing records (Eq. IV.4 via :mod:`rockfill.lab`).

    Parameters
    ----------
    records : CrushingRecord or iterable of them
    statistic : {"mean", "median", "sigma0"}
        Mean or median of the particles' σ_f, or the Weibull σ0 of the MLE fit (≥ 3 records).
    size : {"initial", "gap"}
        ``d`` of σ_f = F_f/d².
    """
    from rockfill.lab.crushing import crushing_strength
    from rockfill.records import CrushingRecord

    recs = [records] if isinstance(records, CrushingRecord) else list(records)
    table = crushing_strength(recs, size=size)
    s = table["strength"].to_numpy()
    if statistic == "mean":
        return float(s.mean())
    if statistic == "median":
        return float(np.median(s))
    if statistic == "sigma0":
        from rockfill.lab.weibull import fit_weibull_mle

        return float(fit_weibull_mle(s, label="calibration target").sigma0)
    raise InputError("unknown statistic", field="statistic", value=statistic, allowed="mean, median, sigma0")


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate_strength`.

    Attributes
    ----------
    target_strength : float
        σ_f aimed at [Pa].
    reference_strength : float
        σ_f of the reference config [Pa].
    factor : float
        Final multiplier k of t, c and E [-].
    strength : float
        σ_f of the last check run [Pa].
    relative_error : float
        ``strength/target − 1`` [-].
    matched : bool
        ``|relative_error| ≤ tolerance``.
    tolerance : float
    config : CrushingConfig
        The calibrated config (last check run's).
    runs : DataFrame
        One row per run: ``run, factor, tensile_strength, cohesion, young, loading_rate,
        peak_force, strength, relative_error, rule, n_balls, steps, wall_time``.
    records : tuple of CrushingRecord
        Force–displacement of every run, reference first.
    """

    target_strength: float
    reference_strength: float
    factor: float
    strength: float
    relative_error: float
    matched: bool
    tolerance: float
    config: object = field(repr=False)
    runs: pd.DataFrame = field(repr=False)
    records: tuple = field(repr=False, default=())

    @property
    def tensile_strength(self) -> float:
        """Calibrated t [Pa]."""
        return self.config.material.tensile_strength

    @property
    def cohesion(self) -> float:
        """Calibrated c [Pa]."""
        return self.config.material.cohesion

    @property
    def young(self) -> float:
        """Calibrated E [Pa]."""
        return self.config.material.young

    def summary(self) -> dict:
        """Scalars, JSON-ready."""
        return dict(target_strength=self.target_strength, reference_strength=self.reference_strength,
                    factor=self.factor, strength=self.strength, relative_error=self.relative_error,
                    matched=self.matched, tolerance=self.tolerance, tensile_strength=self.tensile_strength,
                    cohesion=self.cohesion, young=self.young, loading_rate=self.config.run.loading_rate)

    def plot(self, ax=None):
        """Nominal stress F/d² against strain of every run, with the target line. Returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for rec, row in zip(self.records, self.runs.itertuples()):
            ax.plot(rec.displacement / rec.diameter * 100, rec.force / rec.diameter**2 / 1e6,
                    label=f"{row.run}: k = {row.factor:.4g}, σ_f = {row.strength / 1e6:.3g} MPa")
        ax.axhline(self.target_strength / 1e6, color="k", ls="--", lw=1, label="target σ_f")
        ax.set_xlabel("strain [%]")
        ax.set_ylabel("F/d² [MPa]")
        ax.set_title(f"calibration: error {self.relative_error:+.2%} ({'matched' if self.matched else 'not matched'})")
        ax.legend(fontsize=8)
        return ax


def check_calibration_inputs(target: float, tolerance: float, max_checks: int, *, field: str, what: str) -> None:
    """The target (a positive number), the tolerance (in (0, 1)) and ``max_checks`` (an integer ≥ 1)
    of a calibration by one reference run and check runs; an InputError naming the first bad one."""
    if not (isinstance(target, (int, float, np.floating)) and math.isfinite(target) and target > 0):
        raise InputError(f"{what} must be a positive number", field=field, value=target, allowed="> 0")
    if not (0 < tolerance < 1):
        raise InputError("tolerance must be in (0, 1)", field="tolerance", value=tolerance)
    if int(max_checks) != max_checks or max_checks < 1:
        raise InputError("must be an integer >= 1", field="max_checks", value=max_checks)


def _run_test(cfg, progress):
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    return SingleParticleCrushingTest(cfg).run(progress=progress)


def calibrate_strength(config, target_strength: float, *, tolerance: float = 0.03, max_checks: int = 2,
                       scale_rate: bool = False, scale_young: bool = True, progress: bool = False,
                       run: Callable | None = None) -> CalibrationResult:
    """Find t, c, E that give ``target_strength`` by the scaling of Eq. IV.16.

    Parameters
    ----------
    config : CrushingConfig
        Reference config (its t, c, E are the starting point).
    target_strength : float
        σ_f to match [Pa] (:func:`target_strength_from_records` for lab records).
    tolerance : float
        Accepted relative error of the check run [-] (default 3 %).
    max_checks : int
        Check runs at most (≥ 1): after a miss, ``k ← k·σ_target/σ_check`` and run again.
    scale_rate : bool
        Scale the loading rate by ``√k`` too (exact similarity, see the module notes).
    scale_young : bool
        Scale E with t and c (default); ``False`` keeps E (see :func:`scale_bond_parameters`).
    progress : bool
        Progress bar of each run.
    run : callable, optional
        ``run(config) -> CrushingTestResult``; default runs :class:`SingleParticleCrushingTest`.

    Returns
    -------
    CalibrationResult

    Notes
    -----
    Eq. IV.16: σ_f = t Φ(E/t, c/t, μ, ν, R/L, γ_int). One reference run plus
    ``1..max_checks`` check runs.
    """
    check_calibration_inputs(target_strength, tolerance, max_checks, field="target_strength",
                             what="target strength [Pa]")
    runner = run or (lambda cfg: _run_test(cfg, progress))
    rows, records = [], []

    def one(name, cfg, k):
        res = runner(cfg)
        rows.append(dict(run=name, factor=k, tensile_strength=cfg.material.tensile_strength,
                         cohesion=cfg.material.cohesion, young=cfg.material.young,
                         loading_rate=cfg.run.loading_rate, peak_force=res.peak_force, strength=res.strength,
                         relative_error=res.strength / target_strength - 1.0, rule=res.rule,
                         n_balls=res.n_balls, steps=res.steps, wall_time=res.wall_time))
        records.append(res.record)
        return res.strength

    sigma_ref = one("reference", config, 1.0)
    if not sigma_ref > 0:
        raise InputError("reference run carries no load", field="config", value=sigma_ref)
    k, cfg, sigma = 1.0, config, sigma_ref
    for i in range(int(max_checks)):
        k *= target_strength / sigma
        cfg = scale_bond_parameters(config, k, scale_rate=scale_rate, scale_young=scale_young)
        sigma = one(f"check {i + 1}", cfg, k)
        if abs(sigma / target_strength - 1.0) <= tolerance:
            break
    err = sigma / target_strength - 1.0
    return CalibrationResult(float(target_strength), float(sigma_ref), float(k), float(sigma), float(err),
                             bool(abs(err) <= tolerance), float(tolerance), cfg, pd.DataFrame(rows), tuple(records))
