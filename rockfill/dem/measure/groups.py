"""The loads on a group of spheres taken as one body (a clump, a bonded agglomerate).

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure` for the contact
convention). Holds :class:`GroupLoads` and :func:`compute_group_loads` (arrays) and
:func:`compute_scene_group_loads` (a scene). May touch :mod:`.stress`, :mod:`.interactions`.

Only the interactions that cross the group's boundary count: a contact or bond between a member
and a sphere outside, and a member's wall contacts. The several contacts one outside body makes
with different members are one contact of the body with the group (a large sphere touching three
surface balls of an agglomerate is one neighbour): its force is their sum, its point their
force-weighted mean, and its normal force the component of that sum along the branch vector from
the group's centre, compression positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.dem.measure._validate import _contacts_iv, _float_array
from rockfill.dem.measure.stress import StressInvariants, compute_particle_stress
from rockfill.errors import InputError

__all__ = ["GroupLoads", "compute_group_loads", "compute_scene_group_loads"]


@dataclass(frozen=True)
class GroupLoads:
    """External loads on one group of spheres, and its average stress (Eq. V.1).

    Attributes
    ----------
    center : ndarray (3,)
        Centre of mass of the members [m] (origin of the branch vectors).
    tensor : ndarray (3, 3)
        ``σ_ab = (1/V) Σ_c (x_c − x_g)_a F_b`` over the boundary contacts [Pa], tension positive.
    invariants : StressInvariants
        ``p``, ``q``, ``q_oct``, principal stresses of ``tensor``, compression positive (length 1).
    neighbours : ndarray (K,) int
        Outside bodies in contact: sphere rows ``>= 0``, walls ``−1 − k`` (the ``j`` code).
    neighbour_force : ndarray (K, 3)
        Total force of each neighbour on the group [N].
    neighbour_point : ndarray (K, 3)
        Force-weighted mean contact point of each neighbour [m].
    neighbour_normal_force : ndarray (K,)
        Component of ``neighbour_force`` pushing towards ``center`` [N] (compression positive).
    """

    center: np.ndarray
    tensor: np.ndarray
    invariants: StressInvariants
    neighbours: np.ndarray
    neighbour_force: np.ndarray
    neighbour_point: np.ndarray
    neighbour_normal_force: np.ndarray

    @property
    def p(self) -> float:
        """Mean stress [Pa] (Eq. V.3), compression positive."""
        return float(self.invariants.p[0])

    @property
    def q(self) -> float:
        """Deviatoric stress [Pa] (Eq. V.4)."""
        return float(self.invariants.q[0])

    @property
    def q_oct(self) -> float:
        """Octahedral shear stress [Pa] (Eq. V.5)."""
        return float(self.invariants.q_oct[0])

    @property
    def principal(self) -> np.ndarray:
        """``σ_1 ≥ σ_2 ≥ σ_3`` [Pa], compression positive."""
        return self.invariants.principal[0]

    def coordination_number(self, force_tol: float = 0.0) -> int:
        """Neighbours that push on the group (``F_n > force_tol``): the group's CN."""
        return int((self.neighbour_normal_force > force_tol).sum())

    def wall_contacts(self, force_tol: float = 0.0) -> int:
        """How many of those neighbours are walls."""
        return int(((self.neighbour_normal_force > force_tol) & (self.neighbours < 0)).sum())

    def max_normal_force(self) -> float:
        """``F_max``: the largest neighbour normal force [N] (0 without neighbours)."""
        f = self.neighbour_normal_force
        return float(f.max()) if f.size else 0.0

    def strong_contacts(self, threshold: float) -> int:
        """``NSF``: neighbours with a normal force above ``threshold`` [N], e.g. the pack's mean."""
        return int((self.neighbour_normal_force > threshold).sum())


def compute_group_loads(positions, masses, members, i, j, contact_points, forces, *, volume: float,
                        force_tol: float = 0.0) -> GroupLoads:
    """Loads on the group ``members`` from the contacts that cross its boundary.

    Parameters
    ----------
    positions : array_like (N, 3)
        Sphere centres [m].
    masses : array_like (N,)
        Sphere masses [kg] (the centre of the group is their mass centre).
    members : array_like of int or bool
        Rows of the group, or a mask of length ``N``.
    i, j, contact_points, forces
        Contact list (package docstring): force on ``i``; ``j < 0`` a wall.
    volume : float
        Volume of the body the group stands for [m³], the ``V`` of Eq. V.1 (for an
        agglomerate carved from a sphere of diameter d: ``π d³/6``).
    force_tol : float
        Contacts with ``|F| <= force_tol`` [N] are left out (touching, unloaded).

    Returns
    -------
    GroupLoads

    Examples
    --------
    Two members squeezed along z by two outside spheres with 1 N each:

    >>> import numpy as np
    >>> x = [[0, 0, -0.5], [0, 0, 0.5], [0, 0, -1.5], [0, 0, 1.5]]
    >>> g = compute_group_loads(x, [1, 1, 1, 1], [0, 1], [0, 1], [2, 3],
    ...                         [[0, 0, -1], [0, 0, 1]], [[0, 0, 1.0], [0, 0, -1.0]], volume=1.0)
    >>> g.coordination_number(), float(g.tensor[2, 2]), round(g.q, 6)
    (2, -2.0, 2.0)
    """
    positions = _float_array(positions, "positions", (3,), "compute_group_loads")
    n = positions.shape[0]
    m = np.asarray(masses, float).reshape(-1)
    if m.shape != (n,) or not np.all(np.isfinite(m) & (m > 0)):
        raise InputError("masses must be > 0, one per sphere", source="compute_group_loads", field="masses",
                         value=m.shape[0], allowed=str(n))
    mem = np.asarray(members)
    mask = np.zeros(n, bool)
    if mem.dtype == bool:
        if mem.shape != (n,):
            raise InputError("member mask needs one entry per sphere", source="compute_group_loads",
                             field="members", value=mem.shape[0], allowed=str(n))
        mask = mem.copy()
    else:
        mem = mem.astype(np.int64).reshape(-1)
        if mem.size and (mem.min() < 0 or mem.max() >= n):
            raise InputError("member row out of range", source="compute_group_loads", field="members",
                             value=int(mem[(mem < 0) | (mem >= n)][0]), allowed=f"0..{n - 1}")
        mask[mem] = True
    if not mask.any():
        raise InputError("empty group", source="compute_group_loads", field="members")
    if not (np.isfinite(volume) and volume > 0):
        raise InputError("must be > 0 [m³]", source="compute_group_loads", field="volume", value=volume)
    i, j, cp, f = _contacts_iv(n, i, j, contact_points, forces, "compute_group_loads")
    center = (m[mask, None] * positions[mask]).sum(0) / m[mask].sum()

    jin = np.zeros(j.shape, bool)
    jin[j >= 0] = mask[j[j >= 0]]
    iin = mask[i]
    out_i = iin & ~jin          # member i, outside j (sphere or wall): force on the member is f
    out_j = ~iin & jin          # outside i, member j: force on the member is −f
    loaded = np.einsum("ij,ij->i", f, f) > force_tol * force_tol
    out_i &= loaded
    out_j &= loaded
    cpts = np.concatenate([cp[out_i], cp[out_j]])
    fm = np.concatenate([f[out_i], -f[out_j]])
    who = np.concatenate([j[out_i], i[out_j]])

    st = compute_particle_stress(center[None], [1.0], np.zeros(who.size, np.int64), np.full(who.size, -1),
                                 cpts, fm, volumes=[float(volume)])
    nb, inv = np.unique(who, return_inverse=True)
    k = nb.size
    fsum = np.zeros((k, 3))
    np.add.at(fsum, inv, fm)
    w = np.sqrt(np.einsum("ij,ij->i", fm, fm))
    wsum = np.zeros(k)
    np.add.at(wsum, inv, w)
    psum = np.zeros((k, 3))
    np.add.at(psum, inv, w[:, None] * cpts)
    point = psum / np.where(wsum > 0, wsum, 1.0)[:, None]
    branch = point - center
    blen = np.sqrt(np.einsum("ij,ij->i", branch, branch))
    u = branch / np.where(blen > 0, blen, 1.0)[:, None]
    fn = -np.einsum("ij,ij->i", fsum, u)
    for a in (center, nb, fsum, point, fn):
        a.setflags(write=False)
    return GroupLoads(center=center, tensor=st.tensor[0], invariants=st.invariants, neighbours=nb,
                      neighbour_force=fsum, neighbour_point=point, neighbour_normal_force=fn)


def compute_scene_group_loads(scene, members, *, volume: float, force_tol: float = 0.0) -> GroupLoads:
    """:func:`compute_group_loads` on a scene's contacts, bonds and wall contacts.

    Bonds between two members are inside the group and drop out; a bond to an outside sphere
    counts as a boundary contact.
    """
    from rockfill.dem.measure.interactions import gather_interactions

    p = scene.particles
    act = gather_interactions(scene, include_bonds=True, include_walls=True)
    return compute_group_loads(p.pos, p.mass, members, *act.arrays(), volume=volume, force_tol=force_tol)
