"""A flexible membrane round an upright sample: a confining pressure as forces on its outermost spheres.

Room: engine (boundary conditions). Knows spheres, their external forces and two plane walls
(the platens); nothing of rockfill.

A rigid wall keeps the sample's side straight; a lab specimen's rubber membrane lets it bulge
and lets a shear band run out through it. :class:`FlexibleMembrane` stands in for the membrane
as stress-controlled flexible boundaries do in DEM (cf. Cheung & O'Sullivan, Particuology,
2008): the side of the sample between the bottom and the top platen is cut into ``n_z`` rings
of height ``Δz`` (about ``cell``, a ball's diameter). In each ring every sphere has an outer
point, ``R`` out from its centre away from the ring's centroid, and the membrane is the
convex hull of those points: it rests on the outermost spheres and spans the dips between
them, as a rubber sleeve under tension does (it cannot follow a ball down into a gap of the
surface). Each hull edge of length ``L`` and outward normal ``n`` carries the pressure ``σ``
over ``L Δz``: the force ``−σ L Δz n``, half on each of the two spheres at its ends, through
their centres (no torque). The forces of a ring sum to zero (a closed polygon), the
membrane's area is ``Δz Σ L`` and the volume it encloses ``Δz Σ A_hull``.

Measured stress: the pressure the forces stand for, ``σ_m = −Σ F·q / (2 V)`` over the
carrying spheres (``q`` their outer points from their ring's centroid, ``V`` the enclosed
volume: the divergence theorem, ``∮ q·n dl = 2 A``). It equals ``σ`` right after an update
and drifts as the spheres move until the next one.

The forces are set by :meth:`FlexibleMembrane.apply` (a scene recorder: run it every few tens
of steps) into ``scene.particles.ext_force``, which the integrator adds every step; the
membrane owns that array (it overwrites it), and the platens' positions bound the rings.
Between two updates the forces stand still; a fragment born in between carries none until the
next. Everything is recomputed from the spheres at each update, so a run resumed from a
checkpoint (which keeps ``ext_force``) goes on bit for bit, and the kernel does plain IEEE
arithmetic (no ``fastmath``): the same bits on every CPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockfill.dem.kernels.membrane import membrane_hull
from rockfill.errors import InputError

__all__ = ["FlexibleMembrane", "MembraneCells"]


@dataclass(frozen=True)
class MembraneCells:
    """Where the membrane lies at one moment (:meth:`FlexibleMembrane.cells`).

    Attributes
    ----------
    rows : ndarray (k,) int64
        Rows of the spheres on a ring's hull (that carry the membrane), ascending.
    force : ndarray (k, 3)
        The force [N] on each of them at the membrane's pressure.
    outer : ndarray (k, 2)
        Their outer points from their ring's centroid [m].
    dz : float
        The rings' height [m].
    ring_area, ring_perimeter : ndarray (n_z,)
        Each ring's hull: area [m²] and perimeter [m] (0 where it holds under three spheres).
    """

    rows: np.ndarray
    force: np.ndarray
    outer: np.ndarray
    dz: float
    ring_area: np.ndarray
    ring_perimeter: np.ndarray

    @property
    def area(self) -> float:
        """The membrane's area [m²]."""
        return self.dz * float(self.ring_perimeter.sum())

    @property
    def volume(self) -> float:
        """The volume [m³] it encloses between the platens."""
        return self.dz * float(self.ring_area.sum())

    @property
    def mean_radius(self) -> float:
        """The radius [m] of the upright cylinder of the same height and volume."""
        return math.sqrt(self.volume / (math.pi * self.dz * self.ring_area.size))

    @property
    def ring_radius(self) -> np.ndarray:
        """Each ring's radius [m]: of the circle of its hull's area (its profile up the sample)."""
        return np.sqrt(self.ring_area / math.pi)


@dataclass
class FlexibleMembrane:
    """Confining pressure ``stress`` [Pa] on the side of a sample between two horizontal platens.

    Parameters
    ----------
    stress : float
        The membrane's pressure σ [Pa], > 0 (set :attr:`stress` to change it).
    bottom, top : int
        Wall rows of the platens: planes with normals +z and −z; the rings span the gap.
    cell : float
        Target height of a ring [m], about a ball's diameter: taller rings hull spheres that lie
        above one another as if side by side, thinner ones hold few spheres each.
    """

    stress: float
    bottom: int
    top: int
    cell: float

    def __post_init__(self):
        src = "FlexibleMembrane"
        if not (math.isfinite(self.stress) and self.stress > 0):
            raise InputError("must be > 0", source=src, field="stress", value=self.stress, allowed="σ > 0 [Pa]")
        if not (math.isfinite(self.cell) and self.cell > 0):
            raise InputError("must be > 0", source=src, field="cell", value=self.cell, allowed="a height > 0 [m]")

    def _span(self, scene) -> tuple[float, float]:
        w = scene.wall_arrays
        for k, sign in ((self.bottom, 1.0), (self.top, -1.0)):
            if not (0 <= k < w.point.shape[0]) or abs(float(w.axis[k, 2]) - sign) > 1e-12:
                raise InputError("not a horizontal platen facing the sample", source="FlexibleMembrane",
                                 field="bottom" if sign > 0 else "top", value=k,
                                 allowed=f"a plane wall with normal (0, 0, {sign:+g})")
        z0, z1 = float(w.point[self.bottom, 2]), float(w.point[self.top, 2])
        if not z1 > z0:
            raise InputError("the top platen is not above the bottom one", source="FlexibleMembrane",
                             field="top", value=z1, allowed=f"> {z0:g} m")
        return z0, z1

    def _hull(self, scene):
        p = scene.particles
        z0, z1 = self._span(scene)
        n_z = max(1, int(round((z1 - z0) / self.cell)))
        dz = (z1 - z0) / n_z
        n = p.n
        force = np.empty((n, 3))
        outer = np.empty((n, 2))
        carrier = np.empty(n, np.bool_)
        ring_area = np.empty(n_z)
        ring_perimeter = np.empty(n_z)
        membrane_hull(p.pos, p.radius, z0, dz, n_z, float(self.stress), force, outer, carrier, ring_area,
                      ring_perimeter)
        return force, outer, carrier, dz, ring_area, ring_perimeter

    def cells(self, scene) -> MembraneCells:
        """The membrane's hulls, the spheres on them and their forces now (nothing is applied)."""
        force, outer, carrier, dz, ring_area, ring_perimeter = self._hull(scene)
        rows = np.flatnonzero(carrier)
        return MembraneCells(rows, force[rows], outer[rows], dz, ring_area, ring_perimeter)

    def apply(self, scene) -> MembraneCells:
        """Set ``scene.particles.ext_force`` to the membrane's forces of now; returns the cells.

        The signature of a scene recorder (``scene.add_recorder(membrane.apply, every)``).
        """
        cells = self.cells(scene)
        ext = scene.particles.ext_force
        ext[:] = 0.0
        ext[cells.rows] = cells.force
        return cells

    def measured_stress(self, scene) -> float:
        """The pressure [Pa] the forces acting now (those of the last update, on whichever spheres)
        stand for on the membrane of now: ``−Σ F·q / (2 V)`` over all spheres."""
        _, outer, _, dz, ring_area, _ = self._hull(scene)
        f = scene.particles.ext_force
        work = float((f[:, 0] * outer[:, 0] + f[:, 1] * outer[:, 1]).sum())
        return -work / (2.0 * dz * float(ring_area.sum()))
