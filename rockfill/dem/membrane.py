"""A flexible membrane round an upright sample: a confining pressure as forces on its outermost spheres.

Room: engine (boundary conditions). Knows spheres, their external forces and two plane walls
(the platens); nothing of rockfill.

A rigid wall keeps the sample's side straight; a lab specimen's rubber membrane lets it bulge
and lets a shear band run out through it. :class:`FlexibleMembrane` stands in for the membrane
as stress-controlled flexible boundaries do in DEM (cf. Cheung & O'Sullivan, Particuology,
2008). The side of the sample between the bottom and the top platen is cut into ``n_z``
horizontal slices of height ``Δz`` (about ``cell``). A sphere counts in every slice its height
``z ± R`` reaches into, as a disc of its full radius: the membrane, stretched up and down the
sample, spans from one ball's equator to the next one's above or below and does not follow
the waists between them. In each slice the membrane is the convex hull of those discs, as a
rubber sleeve under tension rests on the outermost balls: along the outer common tangent from
one disc to the next and round each disc along its arc. A uniform pressure ``σ`` on the hull
pushes each disc on it through its centre (the membrane has no friction) with ``σ Δz`` times
the chord of its stretch of membrane, from the middle of the span before it to the middle of
the span after it, turned inwards: the pressure on its arc and, through the tension, half of
each span's. So the forces of a slice sum to zero, and the sample's mean horizontal stress
over the enclosed volume is σ (Green's theorem on the closed hull). The membrane's area is
``Δz Σ perimeters`` and the volume it encloses ``Δz Σ areas``: the sample's volume, bulge and
mean cross-section in a triaxial test.

The hulls are found from their support function: along ``directions`` equally spaced
directions, the disc that reaches farthest (the discs from the outside in, up to the first
that cannot reach past the hull so far, so that a slice costs about its outer ring of balls
times ``directions``). A disc that holds the hull over less than the angle between two
directions is missed there, and is then put in where it pokes out of the tangent between
its neighbours: the hull of discs is exact (to rounding) from 8 directions on; more
directions only find it sooner. Discs on one tangent to within rounding (rows of a lattice)
go to the one the hull meets first along it, so the sweep never runs back along an edge; which
discs in the middle of such a row carry the span then depends on rounding, the hull does not.

Measured stress: the pressure the forces acting now stand for on the membrane of now,
``σ_m = F·G / G·G`` with ``G`` the membrane's forces at unit pressure (the least-squares
pressure); it equals ``σ`` right after an update and drifts as the spheres move until the
next one.

The forces are set by :meth:`FlexibleMembrane.apply` (a scene recorder: run it every few tens
of steps) into ``scene.particles.ext_force``, which the integrator adds every step; the
membrane owns that array (it overwrites it), and the platens' positions bound the slices.
Between two updates the forces stand still; a fragment born in between carries none until the
next. Everything is recomputed from the spheres at each update, so a run resumed from a
checkpoint (which keeps ``ext_force``) goes on bit for bit, and the kernel does plain IEEE
arithmetic (no ``fastmath``): the same bits on every CPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockfill.dem.kernels.membrane import membrane_hull, membrane_outline
from rockfill.errors import InputError

__all__ = ["FlexibleMembrane", "MembraneCells"]


@dataclass(frozen=True)
class MembraneCells:
    """Where the membrane lies at one moment (:meth:`FlexibleMembrane.cells`).

    Attributes
    ----------
    rows : ndarray (k,) int64
        Rows of the spheres on a slice's hull (that carry the membrane), ascending.
    force : ndarray (k, 3)
        The force [N] on each of them at the membrane's pressure (horizontal).
    dz : float
        The slices' height [m].
    slice_area, slice_perimeter : ndarray (n_z,)
        Each slice's hull of discs: area [m²] and perimeter [m], bottom to top (0 where a slice
        holds no sphere).
    """

    rows: np.ndarray
    force: np.ndarray
    dz: float
    slice_area: np.ndarray
    slice_perimeter: np.ndarray

    @property
    def area(self) -> float:
        """The membrane's area [m²]."""
        return self.dz * float(self.slice_perimeter.sum())

    @property
    def volume(self) -> float:
        """The volume [m³] it encloses between the platens."""
        return self.dz * float(self.slice_area.sum())

    @property
    def mean_radius(self) -> float:
        """The radius [m] of the upright cylinder of the same height and volume."""
        return math.sqrt(self.volume / (math.pi * self.dz * self.slice_area.size))

    @property
    def slice_radius(self) -> np.ndarray:
        """Each slice's radius [m]: of the circle of its hull's area (the sample's profile)."""
        return np.sqrt(self.slice_area / math.pi)


@dataclass
class FlexibleMembrane:
    """Confining pressure ``stress`` [Pa] on the side of a sample between two horizontal platens.

    Parameters
    ----------
    stress : float
        The membrane's pressure σ [Pa], > 0 (set :attr:`stress` to change it).
    bottom, top : int
        Wall rows of the platens: planes with normals +z and −z; the slices span the gap.
    cell : float
        Target height of a slice [m]. A sphere counts in every slice it reaches into, so thin
        slices lose none; they let a sphere's share of the membrane grow and shrink in steps of
        ``cell`` as it moves up or down (a quarter of a ball's diameter is a good choice) and cost
        about ``2R/cell`` hulls a sphere.
    directions : int
        Directions of the support function that finds each hull (≥ 8; the hull is the same for
        any, only the time to find it differs).
    """

    stress: float
    bottom: int
    top: int
    cell: float
    directions: int = 32

    def __post_init__(self):
        src = "FlexibleMembrane"
        if not (math.isfinite(self.stress) and self.stress > 0):
            raise InputError("must be > 0", source=src, field="stress", value=self.stress, allowed="σ > 0 [Pa]")
        if not (math.isfinite(self.cell) and self.cell > 0):
            raise InputError("must be > 0", source=src, field="cell", value=self.cell, allowed="a height > 0 [m]")
        if not (isinstance(self.directions, (int, np.integer)) and self.directions >= 8):
            raise InputError("too few directions", source=src, field="directions", value=self.directions,
                             allowed="an integer ≥ 8")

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

    def _slices(self, scene) -> tuple[float, float, int]:
        """The bottom platen's height, the slices' height and their number."""
        z0, z1 = self._span(scene)
        n_z = max(1, int(round((z1 - z0) / self.cell)))
        return z0, (z1 - z0) / n_z, n_z

    def _unit_forces(self, scene):
        """The membrane of now at unit pressure: forces [N/Pa], on-hull flags, slice height, areas, perimeters."""
        p = scene.particles
        z0, dz, n_z = self._slices(scene)
        n = p.n
        unit = np.empty((n, 3))
        on_hull = np.empty(n, np.bool_)
        area = np.empty(n_z)
        perimeter = np.empty(n_z)
        membrane_hull(p.pos, p.radius, z0, dz, n_z, int(self.directions), unit, on_hull, area, perimeter)
        return unit, on_hull, dz, area, perimeter

    def outline(self, scene, points: int = 64) -> tuple[np.ndarray, np.ndarray]:
        """The membrane's shape now, for pictures: each slice's hull of discs as a polygon.

        Parameters
        ----------
        scene : Scene
        points : int
            Points per slice (≥ 8): where the hull's support lines at ``points`` equally spaced
            outward normals touch it, counter-clockwise from +x. The polygon is inscribed in the
            hull (its corners lie on the hull's boundary) and closes on it as ``points`` grows.

        Returns
        -------
        z_edges : ndarray (n_z + 1,)
            The slices' bounds [m], bottom platen to top platen.
        rings : ndarray (n_z, points, 2)
            The polygon of each slice [m] (x, y); NaN where a slice holds no sphere.
        """
        if not (isinstance(points, (int, np.integer)) and points >= 8):
            raise InputError("too few points", source="FlexibleMembrane.outline", field="points", value=points,
                             allowed="an integer ≥ 8")
        p = scene.particles
        z0, dz, n_z = self._slices(scene)
        rings = np.empty((n_z, int(points), 2))
        membrane_outline(p.pos, p.radius, z0, dz, n_z, rings)
        return z0 + dz * np.arange(n_z + 1), rings

    def cells(self, scene) -> MembraneCells:
        """The membrane's hulls, the spheres on them and their forces now (nothing is applied)."""
        unit, on_hull, dz, area, perimeter = self._unit_forces(scene)
        rows = np.flatnonzero(on_hull)
        return MembraneCells(rows, float(self.stress) * unit[rows], dz, area, perimeter)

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
        stand for on the membrane of now: ``F·G / G·G``, ``G`` its forces at unit pressure."""
        unit = self._unit_forces(scene)[0]
        f = scene.particles.ext_force
        gg = float((unit * unit).sum())
        # NaN where no slice holds two discs: a lone disc is wrapped all round and pushed nowhere
        return float((f * unit).sum()) / gg if gg > 0.0 else float("nan")
