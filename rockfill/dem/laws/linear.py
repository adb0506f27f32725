"""Linear spring + Mohr–Coulomb slider, YADE FrictPhys / Law2_ScGeom_FrictPhys_CundallStrack.

Per-contact parameters ``(k_n, k_s, tan φ, m_eff)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from rockfill.dem.kernels._jit import inline
from rockfill.dem.laws._coulomb import cap_shear
from rockfill.dem.laws.base import register_law


class LinearLaw(NamedTuple):
    """Linear contact law with optional viscous damping.

    Parameters
    ----------
    beta_n : float
        Normal critical-damping ratio ``β_n`` [-] (Eq. II.9); 0 = elastic (YADE default).
    beta_s : float
        Shear critical-damping ratio ``β_s`` [-] (Eq. II.14).
    no_tension : bool
        Clip the total (elastic + viscous) normal force at zero; off by default so that a
        spring–dashpot pair has the textbook restitution ``e = exp(-β π / sqrt(1-β²))``.
    yade_wall : bool
        Mix sphere–wall contacts as YADE does (the sphere's radius used for the wall too,
        ``k_n = 2 E_A R E_W R/(E_A R + E_W R)``) instead of a wall of infinite radius.

    Notes
    -----
    Mixing (Eqs. IV.8, IV.9, IV.13; YADE Ip2_FrictMat_FrictMat_FrictPhys):
    ``k_n = 2 E_A R_A E_B R_B / (E_A R_A + E_B R_B)`` (``= 2E R_A R_B/(R_A+R_B)`` for one
    material), ``k_s = 2 (E_A R_A ν_A)(E_B R_B ν_B)/(E_A R_A ν_A + E_B R_B ν_B)``
    (``= ν k_n``), ``μ = tan min(φ_A, φ_B)`` (Eq. IV.10). A wall is a body of infinite
    radius: ``k_n = 2 E_A R_A`` (YADE instead uses the sphere radius twice, which gives
    ``E R`` for equal moduli). ``k_n``, ``k_s`` are fixed at creation.
    Torques as YADE's CundallStrack for spherical bodies: ``(R_k - δ/2) n × (-f)`` on
    both spheres (see :mod:`rockfill.dem.laws.base`).
    """

    beta_n: float = 0.0
    beta_s: float = 0.0
    no_tension: bool = False
    yade_wall: bool = False


@inline
def _harmonic2(a, b):
    # 2ab/(a+b) written so that an infinite partner gives 2a
    if a <= 0.0 or b <= 0.0:
        return 0.0
    return 2.0 / (1.0 / a + 1.0 / b)


@inline
def mix_linear(law, e_a, nu_a, tan_a, r_a, e_b, nu_b, tan_b, r_b, m_eff):
    if math.isinf(r_b) and law.yade_wall:
        r_b = r_a
    if math.isinf(r_b):
        # E_W·∞ is infinite, and so is E_W·∞·ν_W unless ν_W = 0 (then k_s = 0, as YADE)
        kn = 2.0 * e_a * r_a
        ks = 2.0 * e_a * r_a * nu_a if nu_b > 0.0 and nu_a > 0.0 else 0.0
    else:
        kn = _harmonic2(e_a * r_a, e_b * r_b)
        ks = _harmonic2(e_a * r_a * nu_a, e_b * r_b * nu_b)
    return kn, ks, min(tan_a, tan_b), m_eff


@inline
def force_linear(law, kn, ks, tanphi, m_eff, delta, vn, vtx, vty, vtz, dux, duy, duz, fsx, fsy, fsz):
    # the square roots are skipped when undamped (the common quasi-static set-up)
    cn = 2.0 * law.beta_n * math.sqrt(m_eff * kn) if law.beta_n != 0.0 else 0.0
    cs = 2.0 * law.beta_s * math.sqrt(m_eff * ks) if law.beta_s != 0.0 else 0.0
    fn = kn * delta - cn * vn
    if law.no_tension and fn < 0.0:
        fn = 0.0
    return (fn,) + cap_shear(fn, tanphi, fsx - ks * dux, fsy - ks * duy, fsz - ks * duz, cs, vtx, vty, vtz)


@inline
def energy_linear(law, kn, ks, tanphi, m_eff, delta, fsx, fsy, fsz):
    e = 0.5 * kn * delta * delta
    if ks > 0.0:
        e += 0.5 * (fsx * fsx + fsy * fsy + fsz * fsz) / ks
    return e


# torques as CundallStrack with sphericalBodies (YADE's default): (R_k - δ/2) n × (-f) on both
register_law(LinearLaw, mix=mix_linear, force=force_linear, energy=energy_linear, lever_torque=True)
