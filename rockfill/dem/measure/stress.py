"""Per-particle stress (Eq. V.1) and its invariants p, q, σ_1 ≥ σ_2 ≥ σ_3 (compression positive).

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds :class:`StressInvariants`, :class:`ParticleStress`, :func:`compute_stress_invariants` and
:func:`compute_particle_stress`. May touch :mod:`rockfill.dem.kernels.measure` (the loop over
contacts), :mod:`._validate`, :mod:`rockfill.errors`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.dem.kernels import measure as _k
from rockfill.dem.measure._validate import _bodies_iv, _contacts_iv, _float_array
from rockfill.dem.portable import cube, eigh_sym3
from rockfill.errors import InputError

__all__ = ["StressInvariants", "ParticleStress", "compute_stress_invariants", "compute_particle_stress"]


@dataclass(frozen=True)
class StressInvariants:
    """Invariants of a batch of stress tensors, **compression positive**.

    Attributes
    ----------
    principal : ndarray (N, 3)
        Principal stresses ``σ_1 ≥ σ_2 ≥ σ_3`` [Pa].
    directions : ndarray (N, 3, 3)
        Unit principal directions; ``directions[p, :, k]`` belongs to ``principal[p, k]``.
    p : ndarray (N,)
        Mean stress (Eq. V.3) [Pa].
    q : ndarray (N,)
        Deviatoric (von Mises) stress ``√(3 J_2)`` (Eq. V.4) [Pa].
    q_oct : ndarray (N,)
        Octahedral shear stress (Eq. V.5) [Pa]; ``q_oct = (√2/3) q``.
    """

    principal: np.ndarray
    directions: np.ndarray
    p: np.ndarray
    q: np.ndarray
    q_oct: np.ndarray

    @property
    def sigma1(self) -> np.ndarray:
        """Major principal stress ``σ_1`` [Pa] (compression positive)."""
        return self.principal[:, 0]

    @property
    def sigma3(self) -> np.ndarray:
        """Minor principal stress ``σ_3`` [Pa] (compression positive)."""
        return self.principal[:, 2]

    @property
    def minor_axis(self) -> np.ndarray:
        """Unit direction of ``σ_3`` (N, 3); sign arbitrary (axis, not vector)."""
        return self.directions[:, :, 2]

    @property
    def major_axis(self) -> np.ndarray:
        """Unit direction of ``σ_1`` (N, 3); sign arbitrary."""
        return self.directions[:, :, 0]

    def plot(self, ax=None, which="q"):
        """Histogram of one invariant (``"p"``, ``"q"``, ``"q_oct"``, ``"sigma1"``) in [MPa]."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        values = getattr(self, which)
        ax.hist(np.asarray(values) / 1e6, bins="auto")
        ax.set_xlabel(f"{which} [MPa]")
        ax.set_ylabel("particles")
        return ax


@dataclass(frozen=True)
class ParticleStress:
    """Average stress tensor of each particle and its invariants.

    Attributes
    ----------
    tensor : ndarray (N, 3, 3)
        Eq. V.1 as written, ``tensor[p, a, b] = (1/V) Σ (x_c − x_p)_a F_b`` [Pa],
        **tension positive**, not symmetrised (the antisymmetric part measures the torque
        imbalance of the particle; it vanishes in static equilibrium).
    invariants : StressInvariants
        Of the symmetric part, compression positive.
    """

    tensor: np.ndarray
    invariants: StressInvariants

    @property
    def p(self):
        """Mean stress [Pa], compression positive (Eq. V.3)."""
        return self.invariants.p

    @property
    def q(self):
        """Von Mises / deviatoric stress [Pa] (Eq. V.4)."""
        return self.invariants.q

    @property
    def q_oct(self):
        """Octahedral shear stress [Pa] (Eq. V.5)."""
        return self.invariants.q_oct

    @property
    def sigma1(self):
        """Major principal stress [Pa], compression positive."""
        return self.invariants.sigma1

    @property
    def sigma3(self):
        """Minor principal stress [Pa], compression positive."""
        return self.invariants.sigma3

    @property
    def minor_axis(self):
        """Direction of ``σ_3`` (N, 3), the split direction for fragment spawning."""
        return self.invariants.minor_axis

    def plot(self, ax=None, which="q"):
        """Histogram of one invariant; see :meth:`StressInvariants.plot`."""
        return self.invariants.plot(ax=ax, which=which)


def compute_stress_invariants(tensor) -> StressInvariants:
    """Principal stresses, directions, ``p``, ``q``, ``q_oct`` of tension-positive tensors.

    Parameters
    ----------
    tensor : array_like (N, 3, 3) or (3, 3)
        Stress tensors [Pa], **tension positive** (as from Eq. V.1). Only the symmetric part
        is used.

    Returns
    -------
    StressInvariants
        Compression positive; a single (3, 3) input gives arrays of length 1.

    Notes
    -----
    ``p = (σ_1 + σ_2 + σ_3)/3`` (Eq. V.3),
    ``q = √(½[(σ_1−σ_2)² + (σ_2−σ_3)² + (σ_1−σ_3)²])`` (Eq. V.4),
    ``q_oct = ⅓ √[(σ_1−σ_2)² + (σ_2−σ_3)² + (σ_1−σ_3)²] = (√2/3) q`` (Eq. V.5).
    The thesis (Ch. V §2.2) writes ``q_oct = √2/3 q ≈ 0.236 q``; √2/3 is 0.471, and 0.471
    is what Eqs. V.4–V.5 give. The numeric 0.236 (= √2/6) is a slip in the text.
    """
    t = np.asarray(tensor, dtype=float)
    if t.shape == (3, 3):
        t = t[None]
    if t.ndim != 3 or t.shape[1:] != (3, 3):
        raise InputError("stress tensor must have shape (n, 3, 3)", field="tensor", value=t.shape)
    if not np.isfinite(t).all():
        raise InputError("stress tensor must be finite", field="tensor")
    sym = 0.5 * (t + np.swapaxes(t, 1, 2))
    # eigenvalues of −σ in ascending order; reversed → σ_1 ≥ σ_2 ≥ σ_3 compression positive
    values, vectors = eigh_sym3(-sym)  # not LAPACK: its rounding depends on the CPU
    principal = values[:, ::-1].copy()
    directions = vectors[:, :, ::-1].copy()
    s1, s2, s3 = principal[:, 0], principal[:, 1], principal[:, 2]
    ssq = (s1 - s2) ** 2 + (s2 - s3) ** 2 + (s1 - s3) ** 2
    p = principal.sum(axis=1) / 3.0
    q = np.sqrt(0.5 * ssq)
    q_oct = np.sqrt(ssq) / 3.0
    for a in (principal, directions, p, q, q_oct):
        a.setflags(write=False)
    return StressInvariants(principal=principal, directions=directions, p=p, q=q, q_oct=q_oct)


def compute_particle_stress(positions, radii, i, j, contact_points, forces, *,
                            volumes=None) -> ParticleStress:
    """Average stress tensor of every particle from its contact forces (Eq. V.1).

    Parameters
    ----------
    positions : array_like (N, 3)
        Particle centres ``x_p`` [m].
    radii : array_like (N,)
        Particle radii [m]; give the volume ``V = 4/3 π R³`` unless ``volumes`` is set.
    i, j, contact_points, forces
        Contact list, see the module docstring (wall contacts ``j < 0`` load ``i`` only).
    volumes : array_like (N,), optional
        Particle volumes [m³] to divide by instead of the sphere volume.

    Returns
    -------
    ParticleStress
        ``tensor`` tension positive (as Eq. V.1 and YADE), invariants compression positive.

    Notes
    -----
    ``σ_ab = (1/V) Σ_{c∈N_c} (x_c − x_p)_a F_b`` (Eq. V.1), first index along the branch
    vector. YADE's ``bodyStressTensors`` stores the transpose (``F ⊗ (x_c − x_p)``); the two
    agree when the particle is in moment equilibrium. A sphere squeezed by ``F`` along z
    gives ``σ_zz = −F d / V``.

    Examples
    --------
    >>> import numpy as np
    >>> R, F = 0.5, 10.0
    >>> s = compute_particle_stress([[0, 0, 0]], [R], [0, 0], [-1, -1],
    ...                             [[0, 0, R], [0, 0, -R]], [[0, 0, -F], [0, 0, F]])
    >>> bool(np.isclose(s.tensor[0, 2, 2], -F * 2 * R / (4 / 3 * np.pi * R**3)))
    True
    """
    positions, radii = _bodies_iv(positions, radii, "compute_particle_stress")
    n = positions.shape[0]
    i, j, cp, f = _contacts_iv(n, i, j, contact_points, forces, "compute_particle_stress")
    if volumes is None:
        vol = 4.0 / 3.0 * np.pi * cube(radii)
    else:
        vol = _float_array(volumes, "volumes", (), "compute_particle_stress")
        if vol.shape[0] != n or (vol <= 0).any():
            raise InputError("volumes must be > 0, one per particle", field="volumes",
                             value=vol.shape[0], allowed=str(n))
    tensor = _k.stress_tensors_kernel(positions, vol, i, j, cp, f)
    tensor.setflags(write=False)
    return ParticleStress(tensor=tensor, invariants=compute_stress_invariants(tensor))
