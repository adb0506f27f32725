"""The population balance model's strength law anchored on crushing tests (Ch. IV §2 → Ch. V §3.1).

Table V.2 gives each oedometer sample the characteristic tensile stress σ_0 of its nominal
size; Eq. V.11 turns it into ``q_s = (6/π) σ_0``, and the Weibull modulus m sets the scatter
(Eq. V.16) and the size hardening of the fragments, ``q_0 ∝ d^(−3/m)`` (Eq. V.12). For one's
own material these numbers come from single-particle crushing tests: the lab's Weibull fit
of each size class (Eq. IV.3, or ASTM C1239's MLE) and its size-hardening line
``σ_0 = k σ_ref (d/d_ref)^b`` (Eq. IV.5). :func:`strength_from_crushing_tests` takes a
crushing table (the one ``rockfill lab crushing`` reads: measured tests, or a simulated
Weibull set written as that table) through those same lab functions and returns the law and
the config fields that give it to a virtual test (``breakage.q_s``, ``strength_diameter``,
``weibull_modulus``, ``size_exponent``); :mod:`rockfill.report.lab_strength` writes it beside
a run.

Two ways to harden (``hardening``):

* ``"weibull"`` (the thesis's Eq. V.12): the law is anchored at the sample's nominal size
  d_n, at σ_0(d_n) of the lab's fitted line (with one class: that class's σ_0 carried to d_n
  by ``−3/m``), and hardens by ``−3/m`` from there, m the mean modulus of the classes. A
  size study's other samples follow the same law from that anchor.
* ``"lab"``: the lab's fitted line itself for every size, ``q_0(d) = (6/π) σ_0,fit(d)``
  (needs two classes or more and ``b < 0``). The slope prediction of Eq. V.17 is then
  ``1/(2|b|)``.

The thesis's own lab classes (Fig. IV.3: σ_0 12.27 → 9.55 MPa from d_av = 7.81 to 24.93 mm)
harden far more weakly (b ≈ −0.2) than their m predicts by Eq. V.12 (−3/m ≈ −0.9), which is
why both are offered and both are reported.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.breakage.strength import WeibullStrength, q_from_tensile
from rockfill.errors import InputError

__all__ = ["HARDENING", "METHODS", "STRENGTH_FIELDS", "LabStrength", "strength_from_crushing_tests"]

#: the ways the law hardens with size (module docstring)
HARDENING = ("weibull", "lab")
#: the Weibull fits of the lab (Eq. IV.3 regression, ASTM C1239 maximum likelihood)
METHODS = ("lsq", "mle")
#: the breakage fields of a virtual test's config that the law sets
STRENGTH_FIELDS = ("breakage.q_s", "breakage.strength_diameter", "breakage.weibull_modulus",
                   "breakage.size_exponent")


@dataclass(frozen=True)
class LabStrength:
    """A strength law from crushing tests, with what it was made from.

    Attributes
    ----------
    law : WeibullStrength
        The law (Eqs. V.12/IV.5, V.16), ``q`` in [Pa].
    nominal_diameter : float
        The sample's d_n [m] it was made for.
    sigma0_nominal, q0_nominal : float
        The characteristic tensile stress σ_0 [Pa] and ``q_0 = (6/π) σ_0`` [Pa] of the law at d_n.
    m : float
        Mean Weibull modulus of the classes (with ``mle``: of the unbiased moduli).
    size_fit : SizeHardeningFit or None
        The lab's Eq. IV.5 line (None with one class).
    classes : DataFrame
        Per class: ``size_class, n, d_av`` [m], ``m``, ``sigma0`` [Pa].
    extrapolated : bool
        d_n lies outside the classes' mean sizes.
    source, method, hardening : str
    """

    law: WeibullStrength
    nominal_diameter: float
    sigma0_nominal: float
    q0_nominal: float
    m: float
    size_fit: object
    classes: pd.DataFrame = field(repr=False)
    extrapolated: bool
    source: str
    method: str
    hardening: str

    def overrides(self) -> dict:
        """The config fields that give a virtual test this law (for :func:`rockfill.config.with_overrides`)."""
        return {"breakage.q_s": float(self.law.q0_ref), "breakage.strength_diameter": float(self.law.d_ref),
                "breakage.weibull_modulus": float(self.m), "breakage.size_exponent": self.law.size_exponent}

    def summary(self) -> dict:
        """What the law is and where it came from, JSON-able (SI units)."""
        fit = self.size_fit
        return {"source": self.source, "method": self.method, "hardening": self.hardening,
                "nominal_diameter": self.nominal_diameter, "sigma0_nominal": self.sigma0_nominal,
                "q0_nominal": self.q0_nominal, "m": self.m, "exponent": self.law.exponent,
                "minus_3_over_m": -3.0 / self.m, "lab_exponent": None if fit is None else fit.b,
                "lab_r2": None if fit is None else fit.r2, "extrapolated": self.extrapolated,
                "class_sizes": [float(self.classes["d_av"].min()), float(self.classes["d_av"].max())],
                "overrides": self.overrides(),
                "classes": self.classes.to_dict(orient="records")}

    def plot(self, ax=None, *, unit: str = "MPa"):
        """σ_0 of each class, the lab's Eq. IV.5 line, and the law's ``(π/6) q_0(d)`` (Eq. V.11
        turned round) from a tenth of d_n up; d_n marked. Returns the Axes."""
        import matplotlib.pyplot as plt

        from rockfill.lab.size_effect import plain_log_ticks
        from rockfill.units import factor

        if ax is None:
            _, ax = plt.subplots(figsize=(5.5, 4.2))
        f = factor("stress", unit)
        c = self.classes
        ax.loglog(c["d_av"] * 1e3, c["sigma0"] / f, "o", label=f"σ_0 of each class ({self.method.upper()})")
        lo = min(self.nominal_diameter / 10, float(c["d_av"].min()))
        hi = max(self.nominal_diameter, float(c["d_av"].max())) * 1.2
        dd = np.geomspace(lo, hi, 80)
        if self.size_fit is not None:
            ax.loglog(dd * 1e3, self.size_fit.predict(dd) / f, ":", color="0.4",
                      label=f"lab, Eq. IV.5: b = {self.size_fit.b:.2f}")
        ax.loglog(dd * 1e3, math.pi / 6 * self.law.characteristic(dd) / f, "-",
                  label=f"the law's (π/6) q_0: b = {self.law.exponent:.2f}, m = {self.m:.2f}")
        ax.loglog([self.nominal_diameter * 1e3], [self.sigma0_nominal / f], "s", ms=8, mfc="none",
                  label=f"d_n = {self.nominal_diameter * 1e3:g} mm: σ_0 = {self.sigma0_nominal / f:.3g} {unit}")
        ax.set(xlabel="particle size d [mm]", ylabel=f"characteristic strength σ_0 [{unit}]",
               title=f"Strength law from crushing tests ({self.hardening} hardening)")
        plain_log_ticks(ax)
        ax.legend(fontsize=8)
        return ax


def strength_from_crushing_tests(source, nominal_diameter: float, *, method: str = "lsq",
                                 hardening: str = "weibull", size: str = "initial") -> LabStrength:
    """The PBM strength law of a sample of nominal size ``d_n`` from single-particle crushing tests.

    Parameters
    ----------
    source : str, Path or sequence of CrushingRecord
        A crushing table or folder (:func:`rockfill.lab.crushing.read_crushing_records`), or
        records already read.
    nominal_diameter : float
        The sample's d_n [m], > 0.
    method : {"lsq", "mle"}
        Weibull fit of each class: the thesis's regression (Eq. IV.3) or ASTM C1239's MLE
        (its moduli unbiased before they are averaged).
    hardening : {"weibull", "lab"}
        ``−3/m`` from an anchor at d_n (Eq. V.12), or the lab's fitted line (Eq. IV.5).
    size : {"initial", "gap"}
        The ``d`` of ``σ_f = F_f/d²`` (:func:`rockfill.lab.crushing.crushing_strength`).

    Returns
    -------
    LabStrength

    Notes
    -----
    σ_0(d_n) comes from the lab's Eq. IV.5 line wherever there are two classes or more, and
    ``q_0 = (6/π)σ_0`` (Eq. V.11). A d_n outside the classes' mean sizes is extrapolated along
    that line, with a RuntimeWarning.
    """
    from rockfill.lab import crushing
    from rockfill.lab.size_effect import fit_size_hardening_from_fits
    from rockfill.lab.weibull import mean_weibull_modulus

    if method not in METHODS:
        raise InputError("unknown Weibull fit", field="method", value=method, allowed=", ".join(METHODS))
    if hardening not in HARDENING:
        raise InputError("unknown size hardening", field="hardening", value=hardening, allowed=", ".join(HARDENING))
    d_n = float(nominal_diameter)
    if not (math.isfinite(d_n) and d_n > 0):
        raise InputError("nominal diameter must be positive", field="nominal_diameter", value=nominal_diameter,
                         allowed="> 0 [m]")
    if isinstance(source, (str, Path)):
        name = str(source)
        records = crushing.read_crushing_records(source)
    else:
        records = list(source)
        name = ", ".join(sorted({str((r.meta or {}).get("source", "")) for r in records} - {""})) or "records"
    table = crushing.crushing_strength(records, size=size)
    fits = crushing.fit_weibull_by_class(table, method)
    per = crushing.summarise_classes(table)
    classes = pd.DataFrame({"size_class": list(fits), "n": [int(per.loc[k, "n"]) for k in fits],
                            "d_av": [float(per.loc[k, "d_av"]) for k in fits],
                            "m": [float(f.m_unbiased if method == "mle" else f.m) for f in fits.values()],
                            "sigma0": [float(f.sigma0) for f in fits.values()]})
    m = mean_weibull_modulus(fits.values(), unbiased=method == "mle")
    size_fit = (fit_size_hardening_from_fits(fits, dict(zip(fits, classes["d_av"])))
                if len(fits) >= 2 and classes["d_av"].nunique() >= 2 else None)
    lo, hi = float(classes["d_av"].min()), float(classes["d_av"].max())
    extrapolated = not (lo * (1 - 1e-12) <= d_n <= hi * (1 + 1e-12))
    if size_fit is None:
        d1, s1 = float(classes["d_av"].iloc[0]), float(classes["sigma0"].iloc[0])
        sigma0 = s1 * (d_n / d1) ** (-3.0 / m)
    else:
        sigma0 = float(size_fit.predict(d_n))
    if hardening == "weibull":
        law = WeibullStrength(float(q_from_tensile(sigma0)), d_n, m)
    else:
        if size_fit is None:
            raise InputError("the lab's size hardening needs crushing tests of two sizes or more",
                             source=name, field="hardening", value=hardening,
                             allowed="weibull (−3/m) with one size class")
        if not size_fit.b < 0:
            raise InputError(f"the crushing tests show no size hardening (b = {size_fit.b:+.3f}): "
                             "use hardening 'weibull' (−3/m)", source=name, field="hardening", value=hardening,
                             allowed="weibull")
        d_ref = float(size_fit.d_ref)
        law = WeibullStrength(float(q_from_tensile(size_fit.predict(d_ref))), d_ref, m, float(size_fit.b))
        sigma0 = float(math.pi / 6 * law.characteristic(d_n))
    if extrapolated:
        warnings.warn(f"{name}: d_n = {d_n * 1e3:g} mm lies outside the crushing tests' sizes "
                      f"{lo * 1e3:.3g}–{hi * 1e3:.3g} mm; its σ_0 = {sigma0 / 1e6:.3g} MPa is extrapolated",
                      RuntimeWarning, stacklevel=2)
    return LabStrength(law=law, nominal_diameter=d_n, sigma0_nominal=float(sigma0),
                       q0_nominal=float(law.characteristic(d_n)), m=float(m), size_fit=size_fit, classes=classes,
                       extrapolated=extrapolated, source=name, method=method, hardening=hardening)
