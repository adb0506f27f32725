"""Particle strength of the population balance model (SPEC C5, thesis Ch. V §3.1).

Every particle carries its own deviatoric strength ``q_s``, drawn from a Weibull law whose
characteristic value hardens with decreasing size:

* ``q_0(d) = q_0,ref (d/d_ref)^(−3/m)`` (Eq. V.12),
* ``q_s = q_0(d) [ln(1/(1 − U))]^(1/m)``, ``U ~ U(0, 1)`` (Eq. V.16),

anchored at the sample's nominal size with Table V.2, whose ``q_s`` column is
``(6/π)·σ_f`` of the characteristic tensile stress (Eq. V.11) and ``p_s = q_s/M_s``
(Eq. V.9). ``M_t`` may come from the rock's friction angle (Eq. V.8).

A law may instead harden with a measured exponent ``b`` (Eq. IV.5, ``q_0 ∝ d^b``) in place of
Eq. V.12's ``−3/m``: :mod:`rockfill.breakage.lab_strength` anchors the law on crushing tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockfill.dem.portable import exp, log1p, power
from rockfill.errors import InputError

#: Weibull modulus of the thesis's rockfill (Table V.3)
WEIBULL_MODULUS = 3.24


@dataclass(frozen=True)
class TableV2Row:
    """One row of thesis Table V.2 (DEM parameters for three sample sizes), SI units.

    ``q_s_printed`` is the value as printed; use :attr:`q_s` (computed by Eq. V.11).
    """

    nominal_diameter: float
    container_height: float
    container_diameter: float
    characteristic_stress: float
    grading: tuple[float, float]
    initial_void_ratio: float
    q_s_printed: float
    m_s: float
    m_t: float

    @property
    def q_s(self) -> float:
        """``(6/π)·σ_f`` [Pa] (Eq. V.11)."""
        return q_from_tensile(self.characteristic_stress)

    @property
    def p_s(self) -> float:
        """``q_s/M_s`` [Pa] (Eq. V.9)."""
        return self.q_s / self.m_s


#: Table V.2 keyed by nominal diameter in mm. The 10 mm row prints q_s = 4.35 MPa where
#: (6/π)·2.25 MPa = 4.297 MPa (the other two rows agree to the printed 0.01 MPa).
TABLE_V2 = {
    2.5: TableV2Row(2.5e-3, 25e-3, 25e-3, 8.05e6, (2.2e-3, 2.8e-3), 0.83, 15.37e6, 3.0, 0.3),
    5.0: TableV2Row(5.0e-3, 50e-3, 50e-3, 4.61e6, (4.7e-3, 5.3e-3), 0.88, 8.80e6, 3.0, 0.3),
    10.0: TableV2Row(10.0e-3, 100e-3, 100e-3, 2.25e6, (9.7e-3, 10.3e-3), 0.86, 4.35e6, 3.0, 0.3),
}


def _positive(name, v):
    a = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        bad = a[~(np.isfinite(a) & (a > 0))].ravel()
        raise InputError(f"{name} must be positive and finite", field=name,
                         value=float(bad[0]) if bad.size else v, allowed="> 0")
    return a


def q_from_tensile(sigma_f):
    """Deviatoric strength from the single-particle tensile strength, ``q_s = (6/π) σ_f``.

    Parameters
    ----------
    sigma_f : float or array_like
        Tensile strength ``F/d²`` [Pa] (Eq. V.10).

    Returns
    -------
    float or ndarray
        ``q_s`` [Pa].

    Notes
    -----
    Eq. V.11. Two opposite forces F on a sphere give the average stress (Eq. V.1)
    ``σ_zz = F d / V = (6/π) F/d²`` and zero otherwise, so ``q = σ_1 = (6/π)σ_f`` and
    ``p = (2/π)σ_f``: ``M_s = 3`` for a particle with CN = 2.
    """
    return 6.0 / np.pi * _positive("sigma_f", sigma_f)[()]


def p_from_q(q_s, m_s: float = 3.0):
    """Mean stress at the initial strength, ``p_s = q_s/M_s`` [Pa] (Eq. V.9)."""
    _positive("m_s", m_s)
    return _positive("q_s", q_s)[()] / m_s


def m_t_from_friction(phi_rock):
    """Incremental stress ratio from the parent rock's friction angle (Eq. V.8).

    Parameters
    ----------
    phi_rock : float or array_like
        Friction angle [rad], in (0, π/2).

    Returns
    -------
    float or ndarray
        ``M_t = 6 sin φ / (3 − sin φ)``.

    Notes
    -----
    Eq. V.8 is the Cam-clay ``M`` in triaxial compression. Table V.2's ``M_t = 0.3``
    corresponds to φ_rock = asin(0.9/6.3) ≈ 8.2°, not to a rock's friction angle.
    """
    phi = np.asarray(phi_rock, dtype=float)
    if not np.all(np.isfinite(phi)) or np.any(phi <= 0) or np.any(phi >= np.pi / 2):
        raise InputError("friction angle must be in (0, pi/2) [rad]", field="phi_rock",
                         value=phi_rock, allowed="0 < phi < pi/2")
    s = np.vectorize(math.sin, otypes=[float])(phi)  # the C library's sin: the same on every CPU
    return (6.0 * s / (3.0 - s))[()]


def characteristic_strength(diameter, q0_ref: float, d_ref: float, m: float = WEIBULL_MODULUS,
                            exponent: float | None = None):
    """Size-hardened characteristic strength ``q_0(d) = q_0,ref (d/d_ref)^(−3/m)``.

    Parameters
    ----------
    diameter : float or array_like
        Particle diameter [m].
    q0_ref : float
        Characteristic strength at ``d_ref`` [Pa].
    d_ref : float
        Reference diameter [m].
    m : float
        Weibull modulus.
    exponent : float, optional
        Size-effect exponent ``b`` of ``q_0 ∝ d^b`` (Eq. IV.5), ≤ 0; default ``−3/m``.

    Returns
    -------
    float or ndarray
        ``q_0`` [Pa].

    Notes
    -----
    Eq. V.12 (McDowell & Amon 2000, ``b = 3/m``).
    """
    d = _positive("diameter", diameter)
    _positive("q0_ref", q0_ref)
    _positive("d_ref", d_ref)
    _positive("m", m)
    return (q0_ref * power(d / d_ref, hardening_exponent(m, exponent)))[()]


def hardening_exponent(m: float, exponent: float | None = None) -> float:
    """The exponent ``b`` of ``q_0 ∝ d^b``: ``exponent`` if given (≤ 0, finite), else ``−3/m`` (Eq. V.12)."""
    if exponent is None:
        return -3.0 / m
    b = float(exponent)
    if not (math.isfinite(b) and b <= 0):
        raise InputError("size-hardening exponent must be finite and <= 0 (smaller particles stronger)",
                         field="size_exponent", value=exponent, allowed="<= 0")
    return b


@dataclass(frozen=True)
class WeibullStrength:
    """Weibull strength law with size hardening (Eqs. V.12, V.16).

    Attributes
    ----------
    q0_ref : float
        Characteristic strength ``q_0`` at ``d_ref`` [Pa] (37 % survive it, Eq. V.13).
    d_ref : float
        Reference (nominal) diameter [m].
    m : float
        Weibull modulus (3.24, Table V.3).
    size_exponent : float, optional
        ``b`` of ``q_0 ∝ d^b`` (Eq. IV.5), ≤ 0; None: ``−3/m`` (Eq. V.12).
    """

    q0_ref: float
    d_ref: float
    m: float = WEIBULL_MODULUS
    size_exponent: float | None = None

    def __post_init__(self):
        for name in ("q0_ref", "d_ref", "m"):
            _positive(name, getattr(self, name))
        hardening_exponent(self.m, self.size_exponent)

    @property
    def exponent(self) -> float:
        """``b`` of ``q_0 ∝ d^b``: ``size_exponent``, or ``−3/m`` (Eq. V.12)."""
        return hardening_exponent(self.m, self.size_exponent)

    @classmethod
    def from_table_v2(cls, nominal_diameter: float, *, m: float = WEIBULL_MODULUS,
                      printed: bool = False) -> WeibullStrength:
        """Law anchored at a Table V.2 sample.

        Parameters
        ----------
        nominal_diameter : float
            ``d_n`` [m]: 2.5e-3, 5e-3 or 10e-3.
        m : float
            Weibull modulus.
        printed : bool
            Use the printed ``q_s`` (4.35 MPa for 10 mm) instead of ``(6/π)σ_f``.
        """
        key = round(nominal_diameter * 1e3, 6)
        if key not in TABLE_V2:
            raise InputError("no Table V.2 row for this nominal diameter",
                             field="nominal_diameter", value=nominal_diameter,
                             allowed="2.5e-3, 5e-3, 10e-3 [m]")
        row = TABLE_V2[key]
        return cls(q0_ref=row.q_s_printed if printed else row.q_s, d_ref=row.nominal_diameter, m=m)

    def characteristic(self, diameter):
        """``q_0(d)`` [Pa] (Eq. V.12, or Eq. IV.5 with ``size_exponent``)."""
        return characteristic_strength(diameter, self.q0_ref, self.d_ref, self.m, self.size_exponent)

    def mean(self, diameter):
        """Mean strength ``q_0(d) Γ(1 + 1/m)`` [Pa] (Eq. V.20)."""
        from scipy.special import gamma

        return self.characteristic(diameter) * gamma(1.0 + 1.0 / self.m)

    def draw(self, diameter, *, seed=None):
        """One strength per particle, ``q_s = q_0(d) [ln(1/(1−U))]^(1/m)`` (Eq. V.16).

        Parameters
        ----------
        diameter : array_like
            Particle diameters [m].
        seed : int or numpy.random.Generator, optional
            Random source; pass the simulation's generator so fragments draw from the
            same stream.

        Returns
        -------
        ndarray
            ``q_s`` [Pa], same shape as ``diameter``.

        Examples
        --------
        >>> law = WeibullStrength.from_table_v2(2.5e-3)
        >>> q = law.draw([2.5e-3] * 3, seed=0)
        >>> q.shape
        (3,)
        """
        d = np.atleast_1d(_positive("diameter", diameter))
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        u = rng.random(d.shape)
        # -log1p(-u) = ln(1/(1-U)) without the loss of digits for small U
        return self.characteristic(d) * power(-log1p(-u), 1.0 / self.m)

    def survival(self, q, diameter):
        """Survival probability ``exp[−(q/q_0(d))^m]`` (Eq. V.13)."""
        return exp(-power(np.asarray(q, dtype=float) / self.characteristic(diameter), self.m))

    def plot(self, ax=None, *, diameters=None):
        """Characteristic and mean strength against diameter on log–log axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        if diameters is None:
            d = np.geomspace(self.d_ref / 20, self.d_ref * 2, 50)
        else:
            d = np.asarray(diameters, dtype=float)
        ax.loglog(d * 1e3, self.characteristic(d) / 1e6, label="$q_0$ (Eq. V.12)")
        ax.loglog(d * 1e3, self.mean(d) / 1e6, "--", label="$q_m$ (Eq. V.20)")
        ax.set_xlabel("d [mm]")
        ax.set_ylabel("strength [MPa]")
        ax.legend()
        return ax


def draw_strengths(diameter, q0_ref: float, d_ref: float, m: float = WEIBULL_MODULUS, *,
                   seed=None) -> np.ndarray:
    """Per-particle strengths by Eq. V.16 with the size hardening of Eq. V.12 [Pa].

    See :meth:`WeibullStrength.draw`.
    """
    return WeibullStrength(q0_ref, d_ref, m).draw(diameter, seed=seed)
