"""Measurements of a scene: its contacts, bonds and walls in the measurement convention.

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention). The one module of the package that reads the engine's scene: it turns
``scene.contacts``, ``scene.bonds.view()`` and ``scene.wall_contacts`` (force on body ``j``,
wall ``j`` = wall index) into the array convention of the other modules (force on body ``i``,
wall ``j = −1 − k``) and calls their functions. Holds :func:`all_interactions`,
:class:`Interactions`, :func:`gather_interactions` and the scene entry points
:func:`compute_scene_stress`, :func:`count_scene_contacts`, :func:`count_scene_strong_contacts`,
:func:`compute_scene_max_force_stress`. May touch :mod:`rockfill.dem.state` (``ContactView``),
:mod:`.stress`, :mod:`.coordination`, :mod:`.force_chains`.

In a bonded agglomerate (JCFPM) almost all the load goes through the bonds, which are not
contacts of the scene (a bonded pair is kept out of contact detection); hence
``include_bonds=True`` by default. A scene without bonds gives the same arrays, bit for bit,
with either setting.

The positions are those of ``scene.particles`` now, after the last step's integration, while
contact points and forces are those of the last force evaluation, one step earlier: branch
vectors are off by the displacement of one step (``|v| dt``), as for any measurement taken
between two steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.dem.measure.coordination import count_contacts
from rockfill.dem.measure.force_chains import StrongContacts, compute_max_force_stress, count_strong_contacts
from rockfill.dem.measure.stress import ParticleStress, compute_particle_stress
from rockfill.dem.state import ContactView

__all__ = ["CONTACT", "BOND", "WALL", "Interactions", "all_interactions", "gather_interactions",
           "compute_scene_stress", "count_scene_contacts", "count_scene_strong_contacts",
           "compute_scene_max_force_stress"]

#: values of :attr:`Interactions.kind`
CONTACT, BOND, WALL = 0, 1, 2


def _concat_views(a: ContactView, b: ContactView) -> ContactView:
    return ContactView(*(np.concatenate([getattr(a, f), getattr(b, f)]) for f in
                         ("i", "j", "cpoint", "normal", "delta", "fn", "normal_force", "shear_force")))


def all_interactions(scene, *, include_bonds: bool = True) -> ContactView:
    """Sphere–sphere interactions that carry force: touching contacts, then live bonds.

    Parameters
    ----------
    scene : Scene
    include_bonds : bool
        Append ``scene.bonds.view()`` (bonds not ``GONE``, cohesive or frictional) when the
        scene has bonds. Default True.

    Returns
    -------
    ContactView
        Engine convention (:class:`~rockfill.dem.state.ContactView`: force on ``j``, normal
        ``i → j``, ``fn`` compression positive, negative for a bond in tension). Walls are not
        included (``scene.wall_contacts``). Without bonds it is ``scene.contacts`` itself.
    """
    c = scene.contacts
    bonds = getattr(scene, "bonds", None)
    if not include_bonds or bonds is None:
        return c
    return _concat_views(c, bonds.view())


@dataclass(frozen=True)
class Interactions:
    """Contacts, bonds and wall contacts of a scene in the measurement convention.

    Attributes
    ----------
    i, j : ndarray (M,) int64
        Sphere rows; ``j = −1 − k`` for wall ``k``.
    contact_points : ndarray (M, 3)
        Contact points [m].
    forces : ndarray (M, 3)
        Force **on body i** [N] (the engine stores the force on ``j``: the sign is flipped).
    kind : ndarray (M,) uint8
        :data:`CONTACT`, :data:`BOND` or :data:`WALL`; rows come in that order.
    """

    i: np.ndarray
    j: np.ndarray
    contact_points: np.ndarray
    forces: np.ndarray
    kind: np.ndarray

    @property
    def m(self) -> int:
        return int(self.i.shape[0])

    def arrays(self) -> tuple:
        """``(i, j, contact_points, forces)``, the argument list of the array functions."""
        return self.i, self.j, self.contact_points, self.forces


def gather_interactions(scene, *, include_bonds: bool = True, include_walls: bool = True) -> Interactions:
    """Interactions of ``scene`` as the arrays the measurement functions take.

    Parameters
    ----------
    scene : Scene
    include_bonds : bool
        Add the bonds that carry force (:meth:`~rockfill.dem.bonds.Bonds.view`). Default True.
    include_walls : bool
        Add the sphere–wall contacts (``j = −1 − k``). Default True.

    Returns
    -------
    Interactions
        Rows: touching contacts, bonds, wall contacts, each in the engine's order.
    """
    c = scene.contacts
    parts = [(c.i, c.j, c.cpoint, c.force, CONTACT)]
    bonds = getattr(scene, "bonds", None)
    if include_bonds and bonds is not None:
        b = bonds.view()
        parts.append((b.i, b.j, b.cpoint, b.force, BOND))
    if include_walls:
        w = scene.wall_contacts
        parts.append((w.i, -1 - w.j, w.cpoint, w.force, WALL))
    if len(parts) == 1:
        # contacts only: the arrays the callers built before bonds were counted, without a concatenation
        return Interactions(c.i, c.j, c.cpoint, -c.force, np.zeros(c.i.shape[0], np.uint8))
    i = np.concatenate([p[0] for p in parts]).astype(np.int64, copy=False)
    j = np.concatenate([p[1] for p in parts]).astype(np.int64, copy=False)
    cp = np.concatenate([p[2] for p in parts])
    f = -np.concatenate([p[3] for p in parts])
    kind = np.concatenate([np.full(p[0].shape[0], p[4], np.uint8) for p in parts])
    return Interactions(i, j, cp, f, kind)


def compute_scene_stress(scene, *, include_bonds: bool = True, include_walls: bool = True,
                         volumes=None) -> ParticleStress:
    """Average stress tensor of every sphere of ``scene`` (Eq. V.1), bonds included.

    Parameters
    ----------
    scene : Scene
    include_bonds : bool
        Count the forces of the bonds (JCFPM). Default True; without bonds in the scene the
        result is the same either way.
    include_walls : bool
        Count the sphere–wall (platen) contacts. Default True: a platen loads the sphere.
    volumes : array_like (N,), optional
        Sphere volumes [m³] instead of ``4/3 π R³``.

    Returns
    -------
    ParticleStress
        Tension positive tensors, invariants compression positive
        (:func:`~rockfill.dem.measure.stress.compute_particle_stress`).

    Notes
    -----
    ``σ_ab = (1/V) Σ_c (x_c − x_p)_a F_b`` over the contacts, bonds and walls of the
    sphere (Eq. V.1); a bond in tension pulls its balls together and gives positive
    (tensile) normal stress.
    """
    p = scene.particles
    act = gather_interactions(scene, include_bonds=include_bonds, include_walls=include_walls)
    return compute_particle_stress(p.pos, p.radius, *act.arrays(), volumes=volumes)


def count_scene_contacts(scene, *, include_bonds: bool = True, include_walls: bool = False,
                         force_tol: float = 0.0) -> np.ndarray:
    """Coordination number ``CN`` of every sphere of ``scene``, bonds counted.

    Parameters
    ----------
    scene : Scene
    include_bonds : bool
        Count the live bonds (cohesive or frictional) as contacts. Default True.
    include_walls : bool
        Count the sphere–wall contacts (for the sphere). Default False, as
        :func:`~rockfill.dem.measure.coordination.count_contacts`.
    force_tol : float
        An interaction counts when ``|F| > force_tol`` [N]; a bond at exactly its bonding
        distance (zero force) does not count with the default 0.

    Returns
    -------
    ndarray (N,) of int
        Input of :func:`~rockfill.dem.measure.coordination.mean_coordination_number` and
        :func:`~rockfill.dem.measure.coordination.mechanical_coordination_number`
        (Eqs. II.23–II.24).
    """
    act = gather_interactions(scene, include_bonds=include_bonds, include_walls=include_walls)
    return count_contacts(scene.particles.n, act.i, act.j, act.forces, include_walls=include_walls,
                          force_tol=force_tol)


def count_scene_strong_contacts(scene, *, include_bonds: bool = True, include_walls: bool = False,
                                force_tol: float = 0.0) -> StrongContacts:
    """Strong force-chain interactions (``F_n > <F_n>``) and ``NSF`` of every sphere of ``scene``.

    As :func:`~rockfill.dem.measure.force_chains.count_strong_contacts` on
    :func:`gather_interactions`; ``mask`` is over its rows. A bond in tension has
    ``F_n < 0`` and is never strong, but it lowers the mean ``<F_n>``.
    """
    p = scene.particles
    act = gather_interactions(scene, include_bonds=include_bonds, include_walls=include_walls)
    return count_strong_contacts(p.pos, *act.arrays(), include_walls=include_walls, force_tol=force_tol)


def compute_scene_max_force_stress(scene, *, include_bonds: bool = True,
                                   include_walls: bool = True) -> np.ndarray:
    """``σ_Fm = F_max / d²`` of every sphere of ``scene`` (Eq. V.2), bonds counted.

    As :func:`~rockfill.dem.measure.force_chains.compute_max_force_stress`; a bond counts
    by the magnitude of its normal force (tension or compression) [Pa].
    """
    p = scene.particles
    act = gather_interactions(scene, include_bonds=include_bonds, include_walls=include_walls)
    return compute_max_force_stress(p.pos, p.radius, *act.arrays(), include_walls=include_walls)
