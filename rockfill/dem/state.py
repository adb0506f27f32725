"""Engine state as plain arrays per field (structure of arrays).

Everything the kernels read or write lives here as NumPy arrays, so the measurement
module and the output writers can use them directly:

* :class:`Particles` — spheres; growable by :meth:`Particles.append` / :meth:`Particles.take`.
* :class:`ContactList` — candidate pairs from contact detection with their history; only
  rows with ``real == 1`` are touching. Sphere–sphere lists have ``j`` = sphere index,
  sphere–wall lists have ``j`` = wall index.

Sign conventions (YADE's ScGeom): ``normal`` points from body ``i`` to body ``j``,
``force`` is the total contact force on ``j`` (``-force`` acts on ``i``), ``fn`` is the
normal force magnitude (compression positive), ``fs`` the shear force vector on ``j``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: bits of :attr:`Particles.fixed`: translations x, y, z, rotations x, y, z
FIX_X, FIX_Y, FIX_Z, FIX_RX, FIX_RY, FIX_RZ = (1 << k for k in range(6))
FIX_ALL = 63
FIX_TRANSLATION = FIX_X | FIX_Y | FIX_Z


@dataclass
class Particles:
    """Spheres, one row per sphere.

    Attributes
    ----------
    pos, vel, angvel : ndarray (N, 3)
        Centre position [m], velocity [m/s] (half step, leapfrog), angular velocity [rad/s].
    orient : ndarray (N, 4)
        Orientation quaternion (w, x, y, z).
    radius, mass, inertia : ndarray (N,)
        Radius [m], mass [kg], moment of inertia [kg m²].
    material : ndarray (N,) int64
        Index into the scene's material list.
    fixed : ndarray (N,) int64
        Bit mask of blocked degrees of freedom (``FIX_*``); a blocked DOF keeps its velocity.
    strength : ndarray (N,)
        Free per-body strength slot [Pa] (used by breakage, not by the engine).
    ids : ndarray (N,) int64
        Stable identifiers that survive add/remove (array rows do not).
    force, torque : ndarray (N, 3)
        Resultant contact force [N] and torque [N m] of the last step.
    ext_force : ndarray (N, 3)
        Constant external force [N] added every step.
    """

    pos: np.ndarray
    vel: np.ndarray
    angvel: np.ndarray
    orient: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    material: np.ndarray
    fixed: np.ndarray
    strength: np.ndarray
    ids: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    ext_force: np.ndarray

    @property
    def n(self) -> int:
        return self.radius.shape[0]

    @classmethod
    def empty(cls) -> "Particles":
        z3 = np.zeros((0, 3))
        return cls(z3, z3.copy(), z3.copy(), np.zeros((0, 4)), np.zeros(0), np.zeros(0), np.zeros(0),
                   np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64),
                   z3.copy(), z3.copy(), z3.copy())

    def append(self, other: "Particles") -> None:
        for f in fields(self):
            setattr(self, f.name, np.ascontiguousarray(np.concatenate([getattr(self, f.name), getattr(other, f.name)])))

    def take(self, keep: np.ndarray) -> None:
        """Keep rows ``keep`` (index array, ascending) and drop the others."""
        for f in fields(self):
            setattr(self, f.name, np.ascontiguousarray(getattr(self, f.name)[keep]))

    def arrays(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class ContactList:
    """Candidate pairs with contact history (rows sorted by ``(i, j)``).

    Attributes
    ----------
    i, j : ndarray (M,) int64
        Body indices (``j`` is a wall index in a sphere–wall list).
    real : ndarray (M,) uint8
        1 where the pair touches (overlap > 0) and carries force.
    params : ndarray (M, 4)
        Contact parameters set once by the law's mixing rule when the contact is created.
    delta : ndarray (M,)
        Overlap [m].
    normal, cpoint : ndarray (M, 3)
        Unit normal from ``i`` to ``j`` and contact point [m].
    fn : ndarray (M,)
        Normal force (compression positive, viscous part included) [N].
    fs_el : ndarray (M, 3)
        Elastic shear force history rotated with the contact plane [N].
    force : ndarray (M, 3)
        Total force on ``j`` [N]: ``fn * normal`` + shear force (viscous part included).

    Rebuilds carry only the history (``real``, ``params``, ``normal``, ``fs_el``) to the new
    list; the other fields are recomputed by the force step that follows at once. ``fn``,
    ``cpoint`` and ``force`` are outputs that no step reads: :meth:`Scene.run
    <rockfill.dem.scene.Scene.run>` writes them on the steps after which they can be read
    (the last of each call, recorders, checkpoints, ``until``), so after a call, and in a
    recorder, they are those of the step just done; rows that do not touch hold zeros.
    """

    i: np.ndarray
    j: np.ndarray
    real: np.ndarray
    params: np.ndarray
    delta: np.ndarray
    normal: np.ndarray
    cpoint: np.ndarray
    fn: np.ndarray
    fs_el: np.ndarray
    force: np.ndarray

    @classmethod
    def allocate(cls, i: np.ndarray, j: np.ndarray) -> "ContactList":
        m = i.shape[0]
        return cls(np.ascontiguousarray(i, np.int64), np.ascontiguousarray(j, np.int64), np.zeros(m, np.uint8),
                   np.zeros((m, 4)), np.zeros(m), np.zeros((m, 3)), np.zeros((m, 3)), np.zeros(m),
                   np.zeros((m, 3)), np.zeros((m, 3)))

    @classmethod
    def empty(cls) -> "ContactList":
        return cls.allocate(np.zeros(0, np.int64), np.zeros(0, np.int64))

    @property
    def m(self) -> int:
        return self.i.shape[0]

    def arrays(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def history_fields(self):
        """Fields carried from an old list to a new one for surviving pairs."""
        return ("real", "params", "normal", "fs_el")

    def all_fields(self):
        return ("real", "params", "delta", "normal", "cpoint", "fn", "fs_el", "force")

    def drop_derived(self) -> None:
        """Free the fields that are not history (before a rebuild, to cap peak memory)."""
        for name in ("delta", "cpoint", "fn", "force"):
            setattr(self, name, None)


@dataclass(frozen=True)
class ContactView:
    """Touching contacts only, as plain arrays (input of :mod:`rockfill.dem.measure`).

    ``i``, ``j`` are row indices of the scene's particles (``j`` a wall index for
    ``wall_contacts``); ``normal_force = fn * normal`` and ``shear_force`` act on ``j``.
    """

    i: np.ndarray
    j: np.ndarray
    cpoint: np.ndarray
    normal: np.ndarray
    delta: np.ndarray
    fn: np.ndarray
    normal_force: np.ndarray
    shear_force: np.ndarray

    @property
    def force(self) -> np.ndarray:
        return self.normal_force + self.shear_force

    @classmethod
    def of(cls, c: ContactList) -> "ContactView":
        k = np.flatnonzero(c.real)
        fn_vec = c.fn[k, None] * c.normal[k]
        return cls(c.i[k], c.j[k], c.cpoint[k], c.normal[k], c.delta[k], c.fn[k], fn_vec, c.force[k] - fn_vec)
