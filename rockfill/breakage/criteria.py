"""Breakage criteria of the population balance model (SPEC C5, thesis Ch. V §2–3, §5).

Each criterion is a function ``(state, strength, params) → bool mask`` registered by name
and compares one stress index of a particle with the particle's strength ``q_s``
(Eq. V.16, :mod:`rockfill.breakage.strength`). :func:`detect_breakage` applies the rules
common to all: only particles with CN ≥ 2 may break (Ch. V §3.2) and none at the
comminution limit (Ch. V §4).

How each index meets the strength. The thesis gives the comparison only for ``q_CN``
(Eqs. V.6–V.9) and plain ``q`` (``M_t = 0``). For the others (§5) it says only which
index is used, so rockfill compares each index with its own value in the test that
defines ``q_s``: the single-particle crushing test, two opposite forces, CN = 2, where
Eq. V.1 gives ``σ_1 = q = (6/π)σ_f``, ``p = (2/π)σ_f = q/3`` and
``q_oct = (√2/3) q`` (Eqs. V.4, V.5, V.11):

=========  ================================================  ==========================
name       breaks when                                       source
=========  ================================================  ==========================
q_cn       q ≥ q_s (p ≤ p_s); q ≥ q_s + M_t (p − p_s)        Eqs. V.6, V.7, V.9
q          q ≥ q_s                                           Eq. V.7 with M_t = 0
q_oct      q_oct ≥ (√2/3) q_s                                Eq. V.5; McDowell & de Bono
sigma_fm   F_max/d² ≥ (π/6) q_s  (= σ_f)                     Eqs. V.2, V.10, V.11
sigma1     σ_1 ≥ q_s                                         §2.2 (de Bono & McDowell)
p          p ≥ p_s = q_s/M_s                                 Eqs. V.3, V.9 (Åström & Herrmann)
=========  ================================================  ==========================

Stresses are compression positive (``p > 0`` in compression).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from rockfill.breakage.replacement import FRAGMENT_RATIO
from rockfill.dem.measure import StressInvariants, compute_stress_invariants
from rockfill.errors import InputError


@dataclass(frozen=True)
class StressState:
    """Per-particle stress indices (compression positive), one entry per particle.

    Attributes
    ----------
    p : ndarray
        Mean stress [Pa] (Eq. V.3).
    q : ndarray
        Deviatoric (von Mises) stress [Pa] (Eq. V.4).
    q_oct : ndarray
        Octahedral shear stress [Pa] (Eq. V.5).
    sigma1 : ndarray
        Major principal stress [Pa].
    fmax_d2 : ndarray
        ``F_max/d²`` [Pa] (Eq. V.2).
    cn : ndarray of int
        Coordination number (contacts per particle).
    diameter : ndarray
        Particle diameter [m].
    """

    p: np.ndarray
    q: np.ndarray
    q_oct: np.ndarray
    sigma1: np.ndarray
    fmax_d2: np.ndarray
    cn: np.ndarray
    diameter: np.ndarray

    def __post_init__(self):
        n = None
        for f in fields(self):
            a = np.array(getattr(self, f.name), dtype=np.int64 if f.name == "cn" else float,
                         ndmin=1)
            if a.ndim != 1:
                raise InputError("stress indices must be 1-D arrays", field=f.name, value=a.shape)
            if n is None:
                n = a.size
            elif a.size != n:
                raise InputError("all stress indices need one value per particle",
                                 field=f.name, value=a.size, allowed=str(n))
            if f.name != "cn" and not np.all(np.isfinite(a)):
                raise InputError("stress index is not finite", field=f.name,
                                 value=float(a[~np.isfinite(a)][0]), allowed="finite")
            if f.name in ("q", "q_oct", "fmax_d2") and np.any(a < 0):
                raise InputError("must be >= 0", field=f.name, value=float(a[a < 0][0]),
                                 allowed=">= 0")
            if f.name == "cn" and np.any(a < 0):
                raise InputError("coordination number must be >= 0", field="cn",
                                 value=int(a[a < 0][0]), allowed=">= 0")
            if f.name == "diameter" and np.any(a <= 0):
                raise InputError("diameter must be > 0 [m]", field="diameter",
                                 value=float(a[a <= 0][0]), allowed="> 0")
            a.setflags(write=False)
            object.__setattr__(self, f.name, a)

    def __len__(self) -> int:
        return int(self.p.size)


def stress_state_from_tensors(stress, cn, diameter, fmax, *, tension_positive: bool = True
                              ) -> StressState:
    """Stress indices from per-particle average stress tensors.

    Parameters
    ----------
    stress : array_like, shape (N, 3, 3)
        Average stress tensors [Pa] (Eq. V.1). As written there, with ``F`` the force *on*
        the particle, compression comes out negative: ``tension_positive=True``.
    cn : array_like of int, shape (N,)
        Coordination numbers.
    diameter : array_like, shape (N,)
        Diameters [m].
    fmax : array_like, shape (N,)
        Largest normal contact force on each particle [N].
    tension_positive : bool
        Sign convention of ``stress``.

    Returns
    -------
    StressState

    Notes
    -----
    The symmetric part of the tensor is used (Eq. V.1 is not symmetric out of
    equilibrium). ``q = √(½[(σ1−σ2)² + (σ2−σ3)² + (σ1−σ3)²])`` (Eq. V.4),
    ``q_oct = (√2/3) q`` (Eq. V.5).
    """
    s = np.asarray(stress, dtype=float)
    if s.ndim != 3 or s.shape[1:] != (3, 3):
        raise InputError("stress must have shape (N, 3, 3)", field="stress", value=s.shape)
    if not np.all(np.isfinite(s)):
        raise InputError("stress tensor is not finite", field="stress", allowed="finite")
    return stress_state_from_invariants(compute_stress_invariants(s if tension_positive else -s), cn, diameter, fmax)


def stress_state_from_invariants(inv: StressInvariants, cn, diameter, fmax) -> StressState:
    """Stress indices from invariants already computed (:func:`rockfill.dem.measure.compute_stress_invariants`).

    Parameters as :func:`stress_state_from_tensors`; ``inv`` is compression positive.
    """
    d = np.asarray(diameter, dtype=float)
    return StressState(p=inv.p, q=inv.q, q_oct=inv.q_oct, sigma1=inv.sigma1,
                       fmax_d2=np.asarray(fmax, dtype=float) / d**2, cn=cn, diameter=d)


@dataclass(frozen=True)
class CriterionParams:
    """Parameters shared by the criteria.

    Attributes
    ----------
    m_s : float
        Initial stress ratio ``M_s = q_s/p_s`` (3, Table V.2; Eq. V.9).
    m_t : float
        Incremental stress ratio (0.3, Table V.2; Eq. V.8 from φ_rock).
    d_limit : float
        Comminution limit [m] (``0.015·d50``, Ch. V §4; see
        :func:`rockfill.breakage.replacement.comminution_limit`).
    min_cn : int
        Fewest contacts for a particle to break (2, Ch. V §3.2).
    limit_on : {"fragment", "parent"}
        ``"fragment"``: a particle breaks only if its fragments, ``2^(−1/3) d``, are not
        smaller than ``d_limit`` (no fragment is ever created below the limit);
        ``"parent"``: only particles with ``d < d_limit`` are protected.
    """

    m_s: float = 3.0
    m_t: float = 0.3
    d_limit: float = 0.0
    min_cn: int = 2
    limit_on: str = "fragment"

    def __post_init__(self):
        if not np.isfinite(self.m_s) or self.m_s <= 0:
            raise InputError("M_s must be > 0", field="m_s", value=self.m_s, allowed="> 0")
        if not np.isfinite(self.m_t) or self.m_t < 0:
            raise InputError("M_t must be >= 0", field="m_t", value=self.m_t, allowed=">= 0")
        if not np.isfinite(self.d_limit) or self.d_limit < 0:
            raise InputError("d_limit must be >= 0 [m]", field="d_limit", value=self.d_limit,
                             allowed=">= 0")
        if int(self.min_cn) != self.min_cn or self.min_cn < 0:
            raise InputError("min_cn must be a non-negative integer", field="min_cn",
                             value=self.min_cn, allowed=">= 0")
        if self.limit_on not in ("fragment", "parent"):
            raise InputError("unknown comminution-limit rule", field="limit_on",
                             value=self.limit_on, allowed="'fragment' or 'parent'")


Criterion = Callable[[StressState, np.ndarray, CriterionParams], np.ndarray]

#: registered criteria by name
CRITERIA: dict[str, Criterion] = {}


def register_criterion(name: str):
    """Decorator registering a criterion ``(state, strength, params) → mask`` by name."""

    def deco(fn: Criterion) -> Criterion:
        CRITERIA[name] = fn
        return fn

    return deco


def get_criterion(name: str) -> Criterion:
    """The registered criterion ``name``."""
    try:
        return CRITERIA[name]
    except KeyError:
        raise InputError("unknown breakage criterion", field="criterion", value=name,
                         allowed=", ".join(sorted(CRITERIA))) from None


def strength_q_cn(p, q_s, m_s: float = 3.0, m_t: float = 0.3):
    """Current strength ``q_CN`` of Eq. V.7 [Pa].

    ``q_CN = q_s`` for ``p ≤ p_s`` and ``q_s + M_t (p − p_s)`` above, ``p_s = q_s/M_s``.
    """
    p = np.asarray(p, dtype=float)
    q_s = np.asarray(q_s, dtype=float)
    p_s = q_s / m_s
    return np.where(p <= p_s, q_s, q_s + m_t * (p - p_s))


@register_criterion("q_cn")
def exceeds_q_cn(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``q ≥ q_CN`` (Eqs. V.6, V.7): the coordination-number criterion."""
    return state.q >= strength_q_cn(state.p, strength, params.m_s, params.m_t)


@register_criterion("q")
def exceeds_q(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``q ≥ q_s``: the deviatoric criterion of McDowell & de Bono (q_CN with M_t = 0)."""
    return state.q >= strength


@register_criterion("q_oct")
def exceeds_q_oct(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``q_oct ≥ (√2/3) q_s`` (Eq. V.5; q_oct of the single-particle test at failure)."""
    return state.q_oct >= np.sqrt(2.0) / 3.0 * strength


@register_criterion("sigma_fm")
def exceeds_sigma_fm(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``F_max/d² ≥ (π/6) q_s = σ_f`` (Eqs. V.2, V.11)."""
    return state.fmax_d2 >= np.pi / 6.0 * strength


@register_criterion("sigma1")
def exceeds_sigma1(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``σ_1 ≥ q_s`` (σ_1 = q in the single-particle test)."""
    return state.sigma1 >= strength


@register_criterion("p")
def exceeds_p(state: StressState, strength, params: CriterionParams) -> np.ndarray:
    """``p ≥ p_s = q_s/M_s`` (Eqs. V.3, V.9)."""
    return state.p >= strength / params.m_s


def breakable(state: StressState, params: CriterionParams) -> np.ndarray:
    """Particles allowed to break: CN ≥ ``min_cn`` and above the comminution limit."""
    ok = state.cn >= params.min_cn
    if params.d_limit > 0:
        size = state.diameter * FRAGMENT_RATIO if params.limit_on == "fragment" else state.diameter
        ok &= size >= params.d_limit
    return ok


def detect_breakage(criterion: str | Criterion, state: StressState, strength,
                    params: CriterionParams | None = None) -> np.ndarray:
    """Which particles break now.

    Parameters
    ----------
    criterion : str or callable
        A registered name (``"q_cn"``, ``"q"``, ``"q_oct"``, ``"sigma_fm"``, ``"sigma1"``,
        ``"p"``) or a function ``(state, strength, params) → mask``.
    state : StressState
        Stress indices per particle.
    strength : array_like
        Per-particle strength ``q_s`` [Pa] (Eq. V.16).
    params : CriterionParams, optional
        Defaults: ``M_s = 3``, ``M_t = 0.3``, no comminution limit, CN ≥ 2.

    Returns
    -------
    ndarray of bool
        True for the particles that break.

    Examples
    --------
    >>> st = StressState(p=[1e6, 1e6], q=[6e6, 6e6], q_oct=[0, 0], sigma1=[0, 0],
    ...                  fmax_d2=[0, 0], cn=[4, 1], diameter=[1e-3, 1e-3])
    >>> detect_breakage("q_cn", st, [5e6, 5e6]).tolist()
    [True, False]
    """
    params = CriterionParams() if params is None else params
    fn = get_criterion(criterion) if isinstance(criterion, str) else criterion
    s = np.asarray(strength, dtype=float)
    if s.shape != state.p.shape:
        raise InputError("strength needs one value per particle", field="strength",
                         value=s.shape, allowed=str(state.p.shape))
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise InputError("strength must be finite and >= 0 [Pa]", field="strength",
                         value=float(s[~(np.isfinite(s) & (s >= 0))][0]), allowed=">= 0")
    return np.asarray(fn(state, s, params), dtype=bool) & breakable(state, params)
