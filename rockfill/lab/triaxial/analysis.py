"""Indexes of one drained triaxial test: failure (ASTM D7181), moduli, dilatancy (Ch. III §5.3–5.5).

Room: lab, drained triaxial tests (see :mod:`.triaxial`; numpy/pandas only, never dem).
Holds :class:`TriaxialIndexes`, :func:`triaxial_indexes`, their table in the thesis's
units (:func:`tabulate_triaxial_indexes`) and :func:`plot_triaxial_curves` (matplotlib
imported inside). May touch :mod:`.stress`, :mod:`rockfill.records`, :mod:`rockfill.errors`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from rockfill.errors import InputError
from rockfill.lab.triaxial.stress import friction_angle, stress_ratio
from rockfill.records import TriaxialRecord

__all__ = ["FAILURE_STRAIN_LIMIT", "MODULUS_STRAIN", "TriaxialIndexes", "triaxial_indexes",
           "tabulate_triaxial_indexes", "plot_triaxial_curves"]

#: Axial strain [-] at which ASTM D7181 takes failure when no peak comes first.
FAILURE_STRAIN_LIMIT = 0.15
#: Axial strain [-] of the secant modulus E_1 and of the bulk modulus K_1 (thesis §5.4).
MODULUS_STRAIN = 0.01


# indexes of one test

@dataclass(frozen=True)
class TriaxialIndexes:
    """Strength, deformation and characteristic-state indexes of one drained triaxial test.

    Attributes
    ----------
    test_id : str
    confining_stress : float
        σ3 [Pa].
    max_size : float
        d_M [m] (NaN when the record does not give it).
    failure_criterion : str
        ``"peak"`` (maximum deviator before 15 % axial strain), ``"15% axial strain"``
        (no peak before 15 %) or ``"end of record"`` (the test stopped before 15 % while the
        deviator was still rising; the last reading is taken and flagged).
    failure_axial_strain : float
        ε_a at failure [-].
    failure_deviator : float
        (σ1 − σ3)_f [Pa].
    friction_angle : float
        φ_f [rad].
    failure_mean_stress : float
        p_f = σ3 + q_f/3 [Pa].
    failure_stress_ratio : float
        M_f = q_f/p_f [-].
    secant_modulus : float
        E_1 = (σ1 − σ3)/ε_a at ε_a = 1 % [Pa].
    bulk_modulus : float
        K_1 = (σ1 − σ3)/(3 ε_v) at ε_a = 1 % [Pa]; NaN if ε_v ≤ 0 there (already dilating).
    dilatancy_axial_strain : float or None
        ε_a at the phase-transformation point [-]; None if the sample never dilates.
    dilatancy_stress_ratio : float or None
        M_d = q/p at the phase-transformation point [-]; None if it never dilates.
    record : TriaxialRecord
        The analysed record (for :meth:`plot`).
    """

    test_id: str
    confining_stress: float
    max_size: float
    failure_criterion: str
    failure_axial_strain: float
    failure_deviator: float
    friction_angle: float
    failure_mean_stress: float
    failure_stress_ratio: float
    secant_modulus: float
    bulk_modulus: float
    dilatancy_axial_strain: float | None
    dilatancy_stress_ratio: float | None
    record: TriaxialRecord = field(repr=False, compare=False)

    @property
    def failure_deviator_ratio(self) -> float:
        """(σ1 − σ3)_f / σ3 [-] (thesis Fig. III.10a)."""
        return self.failure_deviator / self.confining_stress

    def plot(self, axes=None):
        """q–ε_a and ε_v–ε_a panels with the failure and phase-transformation points marked.

        Parameters
        ----------
        axes : pair of matplotlib Axes, optional
            Created (one figure, two panels stacked) if omitted.

        Returns
        -------
        pair of Axes
        """
        axes = plot_triaxial_curves([self.record], axes=axes)
        ax_q, ax_v = axes
        rec = self.record
        ax_q.plot(self.failure_axial_strain * 100, self.failure_deviator / 1e3, "kv",
                  label=f"failure ({self.failure_criterion})")
        if self.dilatancy_axial_strain is not None:
            e = self.dilatancy_axial_strain
            ax_v.plot(e * 100, np.interp(e, rec.axial_strain, rec.volumetric_strain) * 100, "ko",
                      label="phase transformation")
        for ax in axes:
            if ax.get_legend_handles_labels()[0]:  # the ε_v panel has none without a phase transformation
                ax.legend(fontsize="small")
        return axes


def _record_iv(record: TriaxialRecord):
    src = record.test_id or "<record>"
    eps, q, ev = record.axial_strain, record.deviatoric_stress, record.volumetric_strain
    if eps.size < 3:
        raise InputError("a triaxial record needs at least 3 readings", source=src,
                         field="axial_strain", value=int(eps.size), allowed=">= 3")
    for name, a in (("axial_strain", eps), ("deviatoric_stress", q), ("volumetric_strain", ev)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError("not a finite number", source=src, row=int(bad[0]) + 1, field=name,
                             value=float(a[bad[0]]), allowed="finite numbers")
    if not (np.isfinite(record.confining_stress) and record.confining_stress > 0):
        raise InputError("confining stress must be positive", source=src, field="confining_stress",
                         value=record.confining_stress, allowed="> 0 Pa")
    if eps[0] < 0:
        raise InputError("axial strain must be >= 0", source=src, row=1, field="axial_strain",
                         value=float(eps[0]), allowed=">= 0")
    step = np.flatnonzero(np.diff(eps) <= 0)
    if step.size:
        k = int(step[0]) + 1
        raise InputError("axial strain not increasing", source=src, row=k + 1, field="axial_strain",
                         value=float(eps[k]), allowed=f"> {eps[k - 1]:g} (previous reading)")
    if eps[-1] < MODULUS_STRAIN:
        raise InputError("record ends before 1 % axial strain, E_1 and K_1 undefined", source=src,
                         field="axial_strain", value=float(eps[-1]), allowed=f">= {MODULUS_STRAIN:g}")


def _failure_point(eps, q, limit):
    """Failure after ASTM D7181: the peak deviator or, if none comes first, q at ``limit``."""
    inside = eps <= limit
    e_w, q_w = eps[inside], q[inside]
    reaches = eps[-1] >= limit * (1.0 - 1e-9)
    if reaches and (e_w.size == 0 or e_w[-1] < limit):
        e_w = np.append(e_w, limit)
        q_w = np.append(q_w, np.interp(limit, eps, q))
    i = int(np.argmax(q_w))
    if i < q_w.size - 1:
        return "peak", float(e_w[i]), float(q_w[i])
    if reaches:
        return f"{limit * 100:g}% axial strain", float(e_w[i]), float(q_w[i])
    return "end of record", float(e_w[i]), float(q_w[i])


def _phase_transformation(eps, ev, tol):
    """ε_a where ε_v (contraction positive) is largest before dilation; None if no dilation."""
    i = int(np.argmax(ev))
    if i == ev.size - 1 or ev[i] - ev[i:].min() <= tol:
        return None
    if i == 0:
        return float(eps[0])
    # vertex of the parabola through the three readings around the maximum: sub-step accuracy
    x, y = eps[i - 1:i + 2], ev[i - 1:i + 2]
    c2, c1, _ = np.polyfit(x, y, 2)
    if c2 >= 0:
        return float(eps[i])
    return float(np.clip(-c1 / (2.0 * c2), x[0], x[-1]))


def triaxial_indexes(record: TriaxialRecord, *, failure_strain: float = FAILURE_STRAIN_LIMIT,
                     dilation_tolerance: float = 2e-4) -> TriaxialIndexes:
    """Strength, deformation and characteristic-state indexes of one drained triaxial test.

    Parameters
    ----------
    record : TriaxialRecord
        ε_a strictly increasing from ≥ 0 and reaching at least 1 %; q = σ1 − σ3 [Pa];
        ε_v contraction positive.
    failure_strain : float
        Axial strain [-] at which failure is taken when no peak comes first (D7181: 0.15).
    dilation_tolerance : float
        Volumetric strain [-] by which ε_v must fall after its maximum for the maximum to count
        as a phase transformation (guards against noise on a contracting plateau).

    Returns
    -------
    TriaxialIndexes

    Notes
    -----
    Failure: maximum deviator stress, or the deviator at 15 % axial strain, whichever comes
    first (ASTM D7181); the thesis stops shearing at 15 % (Ch. III §4.2).
    φ_f from sin φ = (σ1 − σ3)/(σ1 + σ3) (§5.3). p = (σ1 + 2σ3)/3, q = σ1 − σ3, M = q/p (§5.5).
    E_1 = q(1 %)/0.01, secant, interpolated linearly between readings (§5.4).
    K_1 = q/(3ε_v) (§5.4). The thesis does not say at which strain it takes K_1; the subscript and
    its pairing with E_1 suggest ε_a = 1 %, which is used here. In triaxial compression q/3 is the
    increase of mean stress, so K_1 = Δp/ε_v is a secant bulk modulus.
    Phase transformation: where dε_v/dε_a = 0, i.e. the maximum of ε_v, refined by a parabola
    through the three readings around it; q there is interpolated linearly.
    """
    _record_iv(record)
    if not 0 < failure_strain:
        raise InputError("failure strain must be positive", field="failure_strain",
                         value=failure_strain, allowed="> 0")
    eps, q, ev = record.axial_strain, record.deviatoric_stress, record.volumetric_strain
    s3 = record.confining_stress
    criterion, e_f, q_f = _failure_point(eps, q, failure_strain)
    q1 = float(np.interp(MODULUS_STRAIN, eps, q))
    ev1 = float(np.interp(MODULUS_STRAIN, eps, ev))
    e_d = _phase_transformation(eps, ev, dilation_tolerance)
    m_d = None if e_d is None else stress_ratio(float(np.interp(e_d, eps, q)), s3)
    return TriaxialIndexes(
        test_id=record.test_id, confining_stress=s3, max_size=record.max_size,
        failure_criterion=criterion, failure_axial_strain=e_f, failure_deviator=q_f,
        friction_angle=friction_angle(q_f, s3), failure_mean_stress=s3 + q_f / 3.0,
        failure_stress_ratio=stress_ratio(q_f, s3),
        secant_modulus=q1 / MODULUS_STRAIN,
        bulk_modulus=q1 / (3.0 * ev1) if ev1 > 0 else float("nan"),
        dilatancy_axial_strain=e_d, dilatancy_stress_ratio=m_d, record=record,
    )


# quantity -> (table column, factor from SI to the reported unit)
_TABLE = {
    "max_size": ("max_size [mm]", 1e3),
    "confining_stress": ("confining_stress [kPa]", 1e-3),
    "failure_criterion": ("failure_criterion", None),
    "failure_axial_strain": ("failure_axial_strain [%]", 1e2),
    "failure_deviator": ("failure_deviator [kPa]", 1e-3),
    "failure_deviator_ratio": ("failure_deviator_ratio [-]", 1.0),
    "friction_angle": ("friction_angle [deg]", 180.0 / np.pi),
    "failure_mean_stress": ("failure_mean_stress [kPa]", 1e-3),
    "failure_stress_ratio": ("failure_stress_ratio [-]", 1.0),
    "secant_modulus": ("secant_modulus [MPa]", 1e-6),
    "bulk_modulus": ("bulk_modulus [MPa]", 1e-6),
    "dilatancy_axial_strain": ("dilatancy_axial_strain [%]", 1e2),
    "dilatancy_stress_ratio": ("dilatancy_stress_ratio [-]", 1.0),
}


def tabulate_triaxial_indexes(items) -> pd.DataFrame:
    """Table of indexes, one row per test, in the units the thesis reports them.

    Parameters
    ----------
    items : iterable of TriaxialRecord or TriaxialIndexes

    Returns
    -------
    DataFrame
        Column ``test_id`` then the quantities of :class:`TriaxialIndexes` with the unit in
        brackets (``failure_deviator [kPa]``, ``friction_angle [deg]``, ``secant_modulus [MPa]``,
        ...), as the lab readers expect headers; a missing phase transformation is NaN.
    """
    rows = []
    for it in items:
        ix = it if isinstance(it, TriaxialIndexes) else triaxial_indexes(it)
        row = {"test_id": ix.test_id}
        for name, (col, f) in _TABLE.items():
            v = getattr(ix, name)
            row[col] = v if f is None else (np.nan if v is None else v * f)
        rows.append(row)
    return pd.DataFrame(rows, columns=["test_id"] + [c for c, _ in _TABLE.values()])


def plot_triaxial_curves(records, axes=None):
    """Deviator–axial strain and volumetric–axial strain curves (thesis Fig. III.8).

    Parameters
    ----------
    records : iterable of TriaxialRecord
    axes : pair of matplotlib Axes, optional
        (q panel, ε_v panel); created if omitted.

    Returns
    -------
    pair of Axes
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(5.5, 7))
    ax_q, ax_v = axes
    for rec in records:
        label = rec.test_id
        if np.isfinite(rec.max_size):
            label += f" (d_M = {rec.max_size * 1e3:g} mm, σ3 = {rec.confining_stress / 1e3:g} kPa)"
        line, = ax_q.plot(rec.axial_strain * 100, rec.deviatoric_stress / 1e3, label=label)
        ax_v.plot(rec.axial_strain * 100, rec.volumetric_strain * 100, color=line.get_color())
    ax_q.set_ylabel("deviatoric stress σ1 − σ3 [kPa]")
    ax_v.set_ylabel("volumetric strain ε_v [%] (contraction +)")
    ax_v.set_xlabel("axial strain ε_a [%]")
    ax_v.axhline(0.0, color="0.6", lw=0.5)
    ax_q.legend(fontsize="small")
    return axes
