"""The scene: spheres, walls, materials, a contact law, and the step loop.

Order of one step (fixed, as HOOMD's ``Simulation.run``; YADE's usual engine list):

1. rebuild the candidate lists if flagged (displacement criterion, or spheres changed);
2. sphere–sphere and sphere–wall forces (law kernels), then extra force kernels (bonds);
3. per-sphere sums of forces and torques; wall forces; servo wall velocities;
4. leapfrog integration with local damping; walls move by ``v dt``;
5. instability checks; recorders whose period divides the step number.

The Python loop only calls kernels; no loop over spheres or contacts runs in Python.
"""

from __future__ import annotations

import math
import time
import warnings

import numba
import numpy as np

from rockfill.errors import InputError, SimulationError
from rockfill.dem.detection.grid import GridDetector, carry_history, remap_contacts
from rockfill.dem.kernels import detect as KD
from rockfill.dem.kernels import forces as KF
from rockfill.dem.kernels.integrate import (LEAP_SCRATCH, chunked_kinetic, leap_stage, leapfrog, leapfrog_serial,
                                            move_walls, p_wave_step)
from rockfill.dem.kernels.step import (BURST_NONFINITE, BURST_REBUILD, joining_rows, serial_bursts, drive_walls,
                                       move_wall_radii, slab_bursts, slab_steps)
from rockfill.dem.kernels.sync import aborted, new_sync
from rockfill.dem.portable import cube
from rockfill.dem.laws.linear import LinearLaw
from rockfill.dem.materials import Material, pack_materials
from rockfill.dem.recorders import Recorder
from rockfill.dem.state import ContactList, ContactView, Particles
from rockfill.dem.timestep import p_wave_timestep
from rockfill.dem.walls import (DRIVE_COLUMNS, DRIVE_DAMP, DRIVE_RADIUS_REF, DRIVE_SPEED, DRIVE_STIFF, DRIVE_VIB,
                                Wall, WallArrays)


def _spread3(x):
    """Bits of ``x`` (21 bits, uint64) moved to every third position."""
    x = x & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def morton_order(pos: np.ndarray) -> np.ndarray:
    """Row order of points along a Morton (Z-order) curve of their bounding cube, ``(n,)`` int64."""
    lo = pos.min(axis=0)
    span = float((pos.max(axis=0) - lo).max())
    q = np.floor((pos - lo) * ((2 ** 21 - 1) / span if span > 0 else 0.0)).astype(np.uint64)
    key = _spread3(q[:, 0]) | (_spread3(q[:, 1]) << np.uint64(1)) | (_spread3(q[:, 2]) << np.uint64(2))
    return np.argsort(key, kind="stable").astype(np.int64)


def layer_order(pos: np.ndarray, cell: float) -> np.ndarray:
    """Row order of points by cells of size ``cell``, lexicographic, the longest axis slowest, ``(n,)`` int64.

    Points within ``cell`` of each other get rows at most about two layers of cells apart
    (a layer: the cells at one position along the longest axis), so a loop over contacts in
    row order reads the spheres' rows in a window of bounded size that stays in cache. A
    space-filling curve (:func:`morton_order`) puts most neighbours closer but a tenth of
    them tens of thousands of rows away: steps of the 100k FCC pack 24 against 28-29 ms
    (one thread), as fast or faster on the 10k random pack. Points in one cell keep their
    order. The slowest axis is the one :func:`~rockfill.dem.kernels.forces.slab_labels` cuts,
    so each thread's spheres are one range of rows but for the layer a cut crosses.
    """
    pos = np.asarray(pos, dtype=float)
    if pos.shape[0] == 0:
        return np.zeros(0, np.int64)
    lo = pos.min(axis=0)
    span = pos.max(axis=0) - lo
    h = max(float(cell), float(span.max()) / 2.0 ** 20, 1e-300)  # the key fits in 63 bits
    q = np.floor((pos - lo) / h).astype(np.int64)
    ext = q.max(axis=0) + 1
    ax = np.argsort(-span, kind="stable")
    key = (q[:, ax[0]] * ext[ax[1]] + q[:, ax[1]]) * ext[ax[2]] + q[:, ax[2]]
    return np.argsort(key, kind="stable").astype(np.int64)


#: the drive kernel's arrays for a scene without driven walls (never written, so shared)
_NO_SERVO = (np.zeros(0, np.uint8), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, DRIVE_COLUMNS)))


def _num(v, src, name, *, positive=False, nonneg=False):
    if not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
        raise InputError("must be a finite number", source=src, field=name, value=v)
    if positive and not v > 0:
        raise InputError("must be > 0", source=src, field=name, value=v)
    if nonneg and v < 0:
        raise InputError("must be >= 0", source=src, field=name, value=v)
    return float(v)


class Scene:
    """A DEM scene.

    Parameters
    ----------
    materials : sequence of Material
        Materials referenced by index from spheres and walls.
    law : NamedTuple
        Contact law parameters (:class:`~rockfill.dem.laws.LinearLaw`,
        :class:`~rockfill.dem.laws.HertzMindlinLaw`, or any registered law).
    gravity : 3 floats
        Gravity acceleration [m/s²]; zeros = off.
    damping : float
        Cundall local damping coefficient λ of YADE's NewtonIntegrator [-], 0 <= λ < 1.
    dt : float, optional
        Fixed time step [s]. Default: ``dt_safety`` × P-wave time step, recomputed when
        spheres are added or removed.
    dt_safety : float
        Safety factor on the P-wave time step when ``dt`` is not given.
    skin : float, optional
        Verlet skin [m]; default ``skin_factor`` × smallest radius at the first step.
    check_timestep : bool
        Refuse a ``dt`` above the P-wave critical step (``InputError``).
    track_orientation : bool
        Integrate the orientation quaternions (``particles.orient``); off by default, as
        spheres' forces do not depend on it.
    threads : int, optional
        Numba threads for the run; default 1 below ``SERIAL_BELOW`` spheres (thread
        start-up costs more than it saves there), else numba's current setting.
        Results do not depend on it (for a given ``slabs``).
    slabs : int, optional
        Number of slabs the spheres are cut into for the parallel force sum (one thread
        per slab; the contacts joining two slabs are summed first, on one thread). It sets
        the order in which contact forces are added, hence the round-off: runs with the
        same ``slabs`` are bit-identical on any thread count. Default
        ``numba.config.NUMBA_NUM_THREADS`` (the machine's cores unless that variable is set),
        so a run is only repeatable on another machine with ``slabs`` given
        (:attr:`PORTABLE_SLABS`, as the virtual tests do).
    runaway_factor : float
        Stop (``SimulationError``) when the kinetic energy exceeds this factor times the
        energy scale of the previous check (every ``check_every`` steps).

    Attributes
    ----------
    max_burst : int
        Most steps :meth:`run` hands to one kernel call (default 1000; 1: one call a step).
        A burst ends anyway at the next step after which something runs: a recorder, a
        checkpoint, the energy check, a rebuild of the contact list, an erased bond, and
        lasts about :attr:`BURST_SECONDS` at most (Ctrl-C is seen between two calls). The
        results do not depend on it.
    """

    #: below this many spheres one thread is faster than several. A run of one step per call
    #: wakes the workers every step (~60-120 µs on the KVM guests measured); in bursts
    #: (:attr:`max_burst`) once a burst. Random linear packs, two cores, passive wait, µs a step
    #: on one thread / two threads in bursts / two threads one step per call: 1000 spheres
    #: 93-127 / 69-80 / 154-163, 2000 spheres 216-221 / 140-174 / 224-237, 4000 spheres
    #: 471-491 / 246-274 / 384. From 2000 on, two threads are not slower either way.
    SERIAL_BELOW = 2000
    #: a burst of steps lasts about this long at most [s], from the time a step took in the
    #: last one: an interrupt (Ctrl-C) waits for the kernel call to return
    BURST_SECONDS = 0.25
    #: ``slabs`` for runs whose results must not depend on the machine: the default follows
    #: its core count, and the slab count sets the order of the force sums (round-off)
    PORTABLE_SLABS = 2

    def __init__(self, materials, law=None, *, gravity=(0.0, 0.0, 0.0), damping=0.0, dt=None, dt_safety=0.3,
                 skin=None, skin_factor=0.3, check_timestep=True, runaway_factor=1e4, check_every=100,
                 threads=None, track_orientation=False, slabs=None):
        mats = list(materials) if not isinstance(materials, Material) else [materials]
        if not mats or not all(isinstance(m, Material) for m in mats):
            raise InputError("need at least one Material", source="Scene", field="materials", value=materials)
        self.materials = mats
        self._mats = pack_materials(mats)
        self.law = LinearLaw() if law is None else law
        g = np.asarray(gravity, float).reshape(-1)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise InputError("must be 3 finite numbers", source="Scene", field="gravity", value=gravity)
        self.gravity = g
        self.damping = _num(damping, "Scene", "damping", nonneg=True)
        if self.damping >= 1.0:
            raise InputError("out of range", source="Scene", field="damping", value=damping, allowed="0 <= λ < 1")
        self.dt_safety = _num(dt_safety, "Scene", "dt_safety", positive=True)
        self.check_timestep = bool(check_timestep)
        if self.check_timestep and self.dt_safety > 1.0:
            raise InputError("above the critical step", source="Scene", field="dt_safety", value=dt_safety,
                             allowed="0 < dt_safety <= 1")
        self._dt_fixed = None if dt is None else _num(dt, "Scene", "dt", positive=True)
        self._dt = self._dt_fixed
        self.skin_factor = _num(skin_factor, "Scene", "skin_factor", positive=True)
        self._skin = None if skin is None else _num(skin, "Scene", "skin", positive=True)
        self.runaway_factor = _num(runaway_factor, "Scene", "runaway_factor", positive=True)
        self.check_every = int(check_every)
        self.threads = threads
        nsl = numba.config.NUMBA_NUM_THREADS if slabs is None else slabs
        if not (isinstance(nsl, (int, np.integer)) and not isinstance(nsl, bool) and nsl >= 1):
            raise InputError("must be an integer >= 1", source="Scene", field="slabs", value=slabs)
        self.slabs = int(nsl)
        self.track_orientation = bool(track_orientation)
        self.particles = Particles.empty()
        self.walls: list[Wall] = []
        self.wall_arrays = WallArrays.of([])
        self.pairs = ContactList.empty()
        self.wall_pairs = ContactList.empty()
        self.detector: GridDetector | None = None
        self.recorders: list[Recorder] = []
        self.force_kernels: list = []
        # callables (scene, i, j) -> mask of candidate pairs to keep (bonded pairs are not contacts)
        self.pair_filters: list = []
        self.bonds = None  # rockfill.dem.bonds.Bonds once attach_bonds() ran
        self.step_count = 0
        self.time = 0.0
        self._next_id = 0
        self._ref_pos = np.zeros((0, 3))
        self._need_rebuild = True
        self._sum_order = None
        self._slab_label = None
        self._wall_order = None  # each slab's wall contacts and spheres (set with _sum_order)
        self._members = None
        self._join_rows = None  # 1 for the spheres of the contacts that join two slabs
        self._integ = np.zeros(3)
        self._stage = leap_stage(1)  # leapfrog's staging rows, one per thread (set by run)
        # the one-launch step's per-sphere kinetic energies, staging rows and per-slab parts
        self._ke = np.zeros(0)
        self._slab_stage = np.empty((0, LEAP_SCRATCH))
        self._slab_parts = np.zeros((0, 2))
        self._energy_scale = -1.0
        self._wall_k = np.zeros(0)
        self._serial = None  # one numba thread: fused scatter path (set per run)
        #: most steps one kernel call runs (:meth:`run`); 1: one call per step
        self.max_burst = 1000
        self._burst_ok = True  # False once a burst found its threads not running at once
        self._step_seconds = 0.0  # wall time a step took in the last burst

    # ------------------------------------------------------------------ bodies
    def add_spheres(self, pos, radius, material=0, *, vel=None, angvel=None, mass=None, fixed=0,
                    strength=np.nan) -> np.ndarray:
        """Add spheres; returns their stable ids.

        ``pos`` (n, 3) [m], ``radius`` (n,) [m], ``material`` index or (n,) indices, ``mass``
        [kg] (default from the material density), ``fixed`` bit mask(s) (``FIX_*``).
        Inertia is that of a solid sphere, ``2/5 m R²``.
        """
        src = "add_spheres"
        pos = np.atleast_2d(np.asarray(pos, float))
        n = pos.shape[0]
        if pos.shape != (n, 3):
            raise InputError("must have shape (n, 3)", source=src, field="pos", value=pos.shape)
        bad = ~np.isfinite(pos).all(axis=1)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError("not finite", source=src, row=k + 1, field="pos", value=pos[k].tolist())
        radius = np.broadcast_to(np.asarray(radius, float), (n,)).copy()
        bad = ~(np.isfinite(radius) & (radius > 0))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError("must be > 0", source=src, row=k + 1, field="radius", value=float(radius[k]))
        mat = np.broadcast_to(np.asarray(material, np.int64), (n,)).copy()
        bad = (mat < 0) | (mat >= len(self.materials))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InputError("no such material", source=src, row=k + 1, field="material", value=int(mat[k]),
                             allowed=f"0..{len(self.materials) - 1}")
        rho = self._mats[mat, 2]
        if mass is None:
            m = rho * 4.0 / 3.0 * math.pi * cube(radius)
        else:
            m = np.broadcast_to(np.asarray(mass, float), (n,)).copy()
            bad = ~(np.isfinite(m) & (m > 0))
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise InputError("must be > 0", source=src, row=k + 1, field="mass", value=float(m[k]))

        def vec(v, name):
            if v is None:
                return np.zeros((n, 3))
            a = np.broadcast_to(np.asarray(v, float), (n, 3)).copy()
            if not np.isfinite(a).all():
                raise InputError("not finite", source=src, field=name)
            return a

        orient = np.zeros((n, 4))
        orient[:, 0] = 1.0
        ids = np.arange(self._next_id, self._next_id + n, dtype=np.int64)
        self._next_id += n
        new = Particles(pos.copy(), vec(vel, "vel"), vec(angvel, "angvel"), orient, radius, m,
                        0.4 * m * radius ** 2, mat,
                        np.broadcast_to(np.asarray(fixed, np.int64), (n,)).copy(),
                        np.broadcast_to(np.asarray(strength, float), (n,)).copy(), ids,
                        np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
        self.particles.append(new)
        self._ref_pos = np.concatenate([self._ref_pos, pos])
        self._bodies_changed()
        return ids

    def remove_spheres(self, rows) -> None:
        """Remove spheres by row index (or boolean mask); surviving contacts keep their history."""
        n = self.particles.n
        rows = np.asarray(rows)
        drop = np.zeros(n, bool)
        drop[rows] = True
        keep = np.flatnonzero(~drop)
        old_to_new = np.full(n, -1, np.int64)
        old_to_new[keep] = np.arange(keep.shape[0])
        if self.bonds is not None:
            # first: it refuses (spheres added after bonding) before anything has changed
            self.bonds.remove_balls(old_to_new)
        self.particles.take(keep)
        self._ref_pos = np.ascontiguousarray(self._ref_pos[keep])
        self.pairs = remap_contacts(self.pairs, old_to_new, True)
        self.wall_pairs = remap_contacts(self.wall_pairs, old_to_new, False)
        self._bodies_changed()

    def sort_spatially(self, order: str = "layers") -> np.ndarray:
        """Reorder the spheres' rows so that spheres close in space get close rows.

        ``order="layers"`` (default): by cells one median diameter wide, lexicographic with
        the longest axis slowest (:func:`layer_order`); ``"morton"``: along a Morton (Z-order)
        curve (:func:`morton_order`). The force loops, the bond loop and the integrator then
        walk memory in order instead of jumping (LAMMPS's ``atom_modify sort``).
        Contact histories and bonds follow their spheres (:func:`remap_contacts`,
        :meth:`Bonds.permute`); ``particles.ids`` keep their values. Results of a run
        differ from the unsorted scene's by round-off only (sums run in another order).

        Returns
        -------
        ndarray (n,) int64
            ``perm``: new row ``k`` is old row ``perm[k]``. Anything outside the scene
            that holds sphere rows (a breakage processor, recorders, agglomerate
            membership) must be remapped by the caller, so call this while building a
            scene, before such objects are made.

        Notes
        -----
        Explicit, not done by the engine at its rebuilds: the breakage processor, the
        agglomerate builders, the recorders and the measurements address spheres by row.
        Measured (1 thread, CPU time, shared machine): the pair kernel of the 10k random pack
        (rows in random order) 1370 -> 1161 µs a step with the Morton order, the whole step
        +6-8 %; no gain where rows are already in lattice order (the 10k FCC pack, the Table
        IV.3 agglomerate). At 100k spheres the Morton order's far neighbours cost 13-17 % of a
        step against the layers (FCC pack, which are its lattice order).
        """
        if order not in ("layers", "morton"):
            raise InputError("unknown row order", source="Scene.sort_spatially", field="order", value=order,
                             allowed="layers, morton")
        p = self.particles
        n = p.n
        if n == 0:
            return np.zeros(0, np.int64)
        perm = (layer_order(p.pos, 2.0 * float(np.median(p.radius))) if order == "layers"
                else morton_order(p.pos))
        old_to_new = np.empty(n, np.int64)
        old_to_new[perm] = np.arange(n)
        p.take(perm)
        self._ref_pos = np.ascontiguousarray(self._ref_pos[perm])
        self.pairs = remap_contacts(self.pairs, old_to_new, True)
        self.wall_pairs = remap_contacts(self.wall_pairs, old_to_new, False)
        if self.bonds is not None:
            self.bonds.permute(old_to_new)
        self._need_rebuild = True
        self._sum_order = None
        self._slab_label = None
        return perm

    def _bodies_changed(self):
        self._need_rebuild = True
        if self._dt_fixed is None:
            self._dt = None  # recomputed from the new smallest sphere

    def add_wall(self, wall: Wall) -> int:
        """Add a wall; returns its index (used in ``wall_forces`` and wall contacts ``j``)."""
        if not isinstance(wall, Wall):
            raise InputError("not a Wall (use plane/disc/cylinder)", source="add_wall", value=type(wall).__name__)
        if not 0 <= wall.material < len(self.materials):
            raise InputError("no such material", source=f"wall {wall.name!r}", field="material", value=wall.material)
        if wall.servo is not None:
            wall.area()
        self.walls.append(wall)
        old = self.wall_arrays
        self.wall_arrays = WallArrays.of(self.walls)
        k = old.kind.shape[0]
        for name in ("point", "velocity", "ref_point", "force", "drive", "radius"):
            getattr(self.wall_arrays, name)[:k] = getattr(old, name)
        self._need_rebuild = True
        if wall.load is not None:
            self.set_wall_load(k, wall.load)
        if wall.vibration is not None:
            self.set_wall_vibration(k, wall.vibration)
        return len(self.walls) - 1

    def set_wall_velocity(self, index: int, velocity) -> None:
        """Set a wall's velocity [m/s]; of a dead-load wall, its body's speed (the part along its normal).

        A vibrating wall keeps its vibration on top of the new velocity.
        """
        v = np.asarray(velocity, float).reshape(3)
        if not np.isfinite(v).all():
            raise InputError("not finite", source=f"wall {index}", field="velocity", value=v.tolist())
        wall, w = self.walls[index], self.wall_arrays
        if wall.load is not None:
            # the body's speed is state of the drive; the wall's own velocity stays 0 (see Wall)
            w.drive[index, DRIVE_SPEED] = float(v @ w.axis[index])
            v = w.drive[index, DRIVE_SPEED] * w.axis[index]
        wall.velocity = np.zeros(3) if wall.load is not None else v
        if wall.vibration is None:
            w.velocity[index] = v  # as before the drives: a servo wall's next step takes it as given
        else:
            w.velocity[index] = v + w.drive[index, DRIVE_VIB] * w.axis[index]

    def set_wall_radius(self, index: int, radius: float) -> None:
        """Set a disc's or a cylinder's radius [m] (a servo cylinder's radius of the moment); the
        contact lists are rebuilt before the next step, so a cylinder moved clear of the spheres
        loses its contacts at once."""
        from rockfill.dem.walls import CYLINDER, DISC

        wall, w = self.walls[index], self.wall_arrays
        if int(w.kind[index]) not in (CYLINDER, DISC):
            raise InputError("only a disc or a cylinder has a radius", source=f"wall {wall.name!r}", field="radius",
                             value=radius, allowed="a disc or cylinder wall")
        r = float(radius)
        if not (math.isfinite(r) and r > 0):
            raise InputError("must be > 0", source=f"wall {wall.name!r}", field="radius", value=radius)
        wall.radius = r
        w.radius[index] = r
        self._need_rebuild = True

    def set_wall_load(self, index: int, load) -> None:
        """Make wall ``index`` a loaded body (:class:`~rockfill.dem.walls.DeadLoad`), at rest; ``None``: it stops.

        Without a load the wall keeps still (velocity 0, its vibration if any goes on). A load
        without its own damping takes the scene's :attr:`damping` of now.
        """
        from rockfill.dem.walls import DeadLoad

        wall, w = self.walls[index], self.wall_arrays
        if load is not None and not isinstance(load, DeadLoad):
            raise InputError("not a DeadLoad", source=f"wall {wall.name!r}", field="load", value=type(load).__name__)
        if load is not None and wall.servo is not None:
            raise InputError("a wall moves by a servo or by a dead load, not both", source=f"wall {wall.name!r}",
                             field="load", value=f"servo and {load}", allowed="servo=None or load=None")
        wall.load = load
        w.set_drive(index, wall, self.damping)
        w.drive[index, DRIVE_SPEED] = 0.0
        wall.velocity = np.zeros(3)
        w.velocity[index] = w.drive[index, DRIVE_VIB] * w.axis[index]

    def set_wall_vibration(self, index: int, vibration) -> None:
        """Start (or, with ``None``, stop) a :class:`~rockfill.dem.walls.Vibration` of wall ``index``.

        A vibration without ``start`` starts now (``start = scene.time``): the next step
        moves the wall by its first stroke. Stopping leaves the wall where the stroke has
        taken it, moving by its other motion only.
        """
        from dataclasses import replace

        from rockfill.dem.walls import Vibration

        wall, w = self.walls[index], self.wall_arrays
        if vibration is not None and not isinstance(vibration, Vibration):
            raise InputError("not a Vibration", source=f"wall {wall.name!r}", field="vibration",
                             value=type(vibration).__name__)
        if vibration is not None and vibration.start is None:
            vibration = replace(vibration, start=float(self.time))
        if vibration is not None and vibration.start < self.time:
            # the wall would not stand at u(now): its stroke so far never happened
            raise InputError("a vibration cannot start in the past", source=f"wall {wall.name!r}",
                             field="vibration.start", value=vibration.start, allowed=f">= scene time {self.time:g} s")
        wall.vibration = vibration
        w.set_drive(index, wall, float(w.drive[index, DRIVE_DAMP]))
        old = w.drive[index, DRIVE_VIB]
        new = 0.0
        if vibration is not None:
            # the speed the next step's contacts see: that of the last stroke, as the kernel sets it
            dt = self.dt
            new = (vibration.displacement(self.time) - vibration.displacement(self.time - dt)) / dt
        w.drive[index, DRIVE_VIB] = new
        w.velocity[index] += (new - old) * w.axis[index]

    def wall_displacement_of_vibration(self, index: int) -> float:
        """The stroke ``u`` [m] of wall ``index``'s vibration now (0 without one)."""
        v = self.walls[index].vibration
        return 0.0 if v is None else v.displacement(self.time)

    def add_recorder(self, fn, every: int = 1) -> Recorder:
        if int(every) < 1:
            raise InputError("must be >= 1", source="add_recorder", field="every", value=every)
        r = Recorder(fn, int(every))
        self.recorders.append(r)
        return r

    def add_force_kernel(self, k) -> None:
        """Register an extra interaction family (e.g. bonds).

        ``k(scene)`` is called every step after the contact forces have been summed into
        ``scene.particles.force``/``torque`` and may add its own forces there (typically
        a per-bond kernel that adds each bond's force to its balls, as
        :class:`~rockfill.dem.bonds.Bonds` does on the scene's slabs).
        """
        self.force_kernels.append(k)

    # ------------------------------------------------------------------ time step
    def critical_timestep(self) -> float:
        """P-wave critical time step of the current spheres [s]."""
        p = self.particles
        return p_wave_timestep(p.radius, p.mass, self._mats[p.material, 0])

    @property
    def dt(self) -> float:
        if self._dt is None:
            crit = self.critical_timestep()
            if not math.isfinite(crit):
                raise InputError("no spheres: cannot choose a time step", source="Scene", field="dt")
            self._dt = self.dt_safety * crit
        return self._dt

    @dt.setter
    def dt(self, value):
        v = _num(value, "Scene", "dt", positive=True)
        self._dt_fixed = v
        self._dt = v
        self._validate_dt()

    def _validate_dt(self):
        if self.check_timestep and self._dt_fixed is not None and self.particles.n:
            p = self.particles
            # a one-pass kernel screens (every run call); near the limit the exact formula decides
            if self._dt_fixed > (1.0 - 1e-9) * p_wave_step(p.radius, p.mass, p.material, self._mats):
                crit = self.critical_timestep()
                if self._dt_fixed > crit:
                    raise InputError("time step above the critical P-wave step", source="Scene", field="dt",
                                     value=self._dt_fixed, allowed=f"dt <= {crit:.4g} s")

    @property
    def skin(self) -> float:
        if self._skin is None:
            self._skin = self.skin_factor * float(self.particles.radius.min())
        return self._skin

    # ------------------------------------------------------------------ stepping
    def _rebuild(self):
        p = self.particles
        if self.detector is None:
            self.detector = GridDetector(self.skin)
        n = p.n
        # only the history of the old lists is needed from here on: free the rest first,
        # so that the detection temporaries and the new list fit (1 M spheres in 2 GB)
        self.pairs.drop_derived()
        self.wall_pairs.drop_derived()
        self._sum_order = None
        self._slab_label = None
        i, j = self.detector.pairs(p.pos, p.radius)
        for f in self.pair_filters:
            keep = f(self, i, j)
            i, j = np.ascontiguousarray(i[keep]), np.ascontiguousarray(j[keep])
        new = ContactList.allocate(i, j)
        carry_history(self.pairs, max(n, 1), new, max(n, 1))
        self.pairs = new
        w = self.wall_arrays
        wi, wj = KD.find_wall_pairs(p.pos, p.radius, self.skin, w.kind, w.point, w.axis, w.radius, w.length)
        neww = ContactList.allocate(wi, wj)
        nw = max(1, w.kind.shape[0])
        carry_history(self.wall_pairs, nw, neww, nw)
        self.wall_pairs = neww
        self._ref_pos = p.pos.copy()
        self._make_sum_order()
        w.ref_point[:] = w.point
        w.drive[:, DRIVE_RADIUS_REF] = w.radius
        self._need_rebuild = False

    def _make_sum_order(self):
        # slabs from the positions of the last rebuild (kept in checkpoints), so that a
        # resumed run sums in the same order
        label = KF.slab_labels(self._ref_pos, self.slabs)
        self._slab_label = label
        self._sum_order = KF.slab_order(label, self.pairs.i, self.pairs.j, self.slabs)
        # each slab's wall contacts and spheres, for the one-launch step (slab_steps)
        wi = self.wall_pairs.i
        self._wall_order = KF.slab_order(label, wi, wi, self.slabs)
        rows = np.arange(self.particles.n, dtype=np.int64)
        self._members = KF.slab_order(label, rows, rows, self.slabs)
        order, starts = self._sum_order
        self._join_rows = joining_rows(order, starts[1], self.pairs.i, self.pairs.j, self.particles.n)

    def _forces(self, dt, keep=True):
        p, c, wc, w = self.particles, self.pairs, self.wall_pairs, self.wall_arrays
        if self._serial is None:
            self._serial = numba.get_num_threads() == 1
        order, starts = self._sum_order
        args = (self.law, p.pos, p.vel, p.angvel, p.radius, p.mass, p.material, self._mats, c.i, c.j, c.real,
                c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, dt, keep, order)
        if self._serial:
            KF.pair_forces_scatter(*args, p.force, p.torque)
        else:
            # joining contacts on this thread, then one launch for the slabs: the same sums
            # in the same order as the serial kernel
            KF.pair_forces_scatter(*args[:-1], order[:starts[1]], p.force, p.torque)
            KF.pair_forces_slabs(*args, starts, p.force, p.torque)
        if wc.m:
            # few (boundary spheres): serial on any thread count
            KF.wall_forces_scatter(self.law, p.pos, p.vel, p.angvel, p.radius, p.mass, p.material, self._mats,
                                   w.kind, w.point, w.axis, w.radius, w.length, w.velocity, w.material, wc.i,
                                   wc.j, wc.real, wc.params, wc.delta, wc.normal, wc.cpoint, wc.fn, wc.fs_el,
                                   wc.force, dt, self._wall_order[0], p.force, p.torque)
        for k in self.force_kernels:
            k(self)
        self._sum_wall_forces()

    def _sum_wall_forces(self):
        w, wc = self.wall_arrays, self.wall_pairs
        nw = w.kind.shape[0]
        if nw:
            KF.sum_wall_forces(wc.j, wc.real, wc.force, wc.fn, wc.delta, nw, w.force, self._wall_stiffness())

    def _wall_stiffness(self):
        """The walls' summed contact stiffness [N/m] (``sum_wall_forces`` fills it), sized to the walls."""
        nw = self.wall_arrays.kind.shape[0]
        if self._wall_k.shape[0] != nw:
            self._wall_k = np.zeros(nw)
        return self._wall_k

    def _slab_scratch(self, ns):
        """The slab kernels' per-sphere kinetic energies, staging rows and per-slab parts, sized."""
        if self._ke.shape[0] != self.particles.n:
            self._ke = np.zeros(self.particles.n)
        if self._slab_stage.shape[0] != ns:
            self._slab_stage = np.empty((ns, LEAP_SCRATCH))
            self._slab_parts = np.zeros((ns, 2))

    def _wall_tuples(self):
        """``(walls, wall_pairs)`` as the step kernels take them."""
        w, wc = self.wall_arrays, self.wall_pairs
        return ((w.kind, w.point, w.axis, w.radius, w.length, w.velocity, w.material),
                (wc.i, wc.j, wc.real, wc.params, wc.delta, wc.normal, wc.cpoint, wc.fn, wc.fs_el, wc.force))

    def _slab_step(self, dt, keep=True):
        """Forces and leapfrog in one parallel launch (:func:`~rockfill.dem.kernels.step.slab_steps`).

        For several threads, no force kernels but the bonds, no orientation: bit-identical
        to :meth:`_forces` followed by the leapfrog, one wake-up of the workers instead of
        two (three with bonds).
        """
        p, c = self.particles, self.pairs
        order, starts = self._sum_order
        KF.pair_forces_scatter(self.law, p.pos, p.vel, p.angvel, p.radius, p.mass, p.material, self._mats, c.i, c.j,
                               c.real, c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, dt, keep,
                               order[:starts[1]], p.force, p.torque)
        self._slab_scratch(starts.shape[0] - 2)
        walls, wall_pairs = self._wall_tuples()
        worder, wstarts = self._wall_order
        members, mstarts = self._members
        # only bonds can be in force_kernels here (see _one_step)
        bond_law, bonds, clock, gone = (self.bonds.slab_step_start(self) if self.force_kernels
                                        else (None, None, None, 0))
        slab_steps(self.law, p.pos, p.vel, p.angvel, p.radius, p.mass, p.material, self._mats, c.i, c.j, c.real,
                   c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, keep, order, starts, walls,
                   wall_pairs, worder, wstarts, members, mstarts, p.force, p.torque, p.ext_force, p.inertia, p.fixed,
                   self.gravity, self.damping, dt, self._ref_pos, self._slab_stage, self._ke, self._slab_parts,
                   bond_law, bonds, clock)
        if bonds is not None:
            self.bonds.slab_step_end(self, bonds, gone)
        chunked_kinetic(self._ke, self._slab_parts, self._integ)
        self._sum_wall_forces()

    def _servo_arrays(self):
        """``(flags, target force, max speed, gain, drive)`` per wall for the drive kernel; empty without any."""
        if not any(wall.drive_flags() for wall in self.walls):
            return _NO_SERVO
        on = np.array([wall.drive_flags() for wall in self.walls], np.uint8)
        radius = self.wall_arrays.radius
        target = np.array([wall.servo.target_stress * wall.area(float(radius[k])) if wall.servo else 0.0
                           for k, wall in enumerate(self.walls)])
        vmax = np.array([wall.servo.max_speed if wall.servo else 0.0 for wall in self.walls])
        gain = np.array([wall.servo.gain if wall.servo else 0.0 for wall in self.walls])
        return (on, target, vmax, gain, self.wall_arrays.drive)

    def _burst(self, nsteps, keep_last):
        """Up to ``nsteps`` steps in one kernel call; returns the steps done (fewer where a rebuild is due).

        Bit-identical to as many :meth:`_one_step` calls with ``keep`` on the last one only
        if ``keep_last``. On several threads :func:`~rockfill.dem.kernels.step.slab_bursts`
        keeps the threads in one parallel launch for the whole burst; on one thread
        :func:`~rockfill.dem.kernels.step.serial_bursts` saves the Python between steps.
        Returns 0 (and turns bursts off for this scene) if the parallel kernel found its
        iterations not running at once.
        """
        if self._need_rebuild:
            self._rebuild()
        dt = self.dt
        p, c, w = self.particles, self.pairs, self.wall_arrays
        order, starts = self._sum_order
        walls, wall_pairs = self._wall_tuples()
        worder, wstarts = self._wall_order
        sums, servo = (w.force, self._wall_stiffness()), self._servo_arrays()
        # only bonds can be in force_kernels here (see run)
        bond_law, bonds = self.bonds.burst_args(self) if self.force_kernels else (None, None)
        clock = (int(self.step_count), float(self.time))
        result, end_time = np.zeros(3, np.int64), np.zeros(1)
        t0 = time.perf_counter()
        if self._serial:
            burst = (np.int64(nsteps), bool(keep_last), float(self.skin), np.int64(1))
            serial_bursts(self.law, p.pos, p.vel, p.angvel, p.orient, p.radius, p.mass, p.material, self._mats, c.i,
                          c.j, c.real, c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, order, walls,
                          wall_pairs, worder, p.force, p.torque, p.ext_force, p.inertia, p.fixed, self.gravity,
                          self.damping, dt, self._ref_pos, self.track_orientation, self._stage, self._integ, sums,
                          servo, w.ref_point, bond_law, bonds, clock, burst, result, end_time)
        else:
            ns = starts.shape[0] - 2
            self._slab_scratch(ns)
            members, mstarts = self._members
            nthr = max(1, min(numba.get_num_threads(), ns))
            burst = (np.int64(nsteps), bool(keep_last), float(self.skin), np.int64(nthr))
            sync = new_sync(nthr)
            slab_bursts(self.law, p.pos, p.vel, p.angvel, p.radius, p.mass, p.material, self._mats, c.i, c.j, c.real,
                        c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, order, starts,
                        self._join_rows, walls, wall_pairs, worder, wstarts, members, mstarts, p.force, p.torque,
                        p.ext_force, p.inertia, p.fixed, self.gravity, self.damping, dt, self._ref_pos,
                        self._slab_stage, self._ke, self._slab_parts, sums, servo, w.ref_point, bond_law, bonds,
                        clock, burst, sync, result, end_time)
            if aborted(sync):
                warnings.warn("rockfill: the threads of a burst did not run at once; one launch per step from "
                              "here on", RuntimeWarning, stacklevel=3)
                self._burst_ok = False
                return 0
            chunked_kinetic(self._ke, self._slab_parts, self._integ)
        self._sum_wall_forces()
        done = int(result[0])
        self._step_seconds = (time.perf_counter() - t0) / max(done, 1)
        self.step_count += done
        if done:
            self.time = float(end_time[0])  # dt added step by step in the kernel, as single steps add it
        if result[2]:
            self.bonds.erased(self, int(result[2]))
        if result[1] == BURST_NONFINITE:
            raise SimulationError(f"non-finite sphere position at step {self.step_count}")
        if result[1] == BURST_REBUILD:
            self._need_rebuild = True
        return done

    def _burst_span(self, left, checkpoint_every):
        """Steps the next kernel call may run: up to the next step where anything runs between steps."""
        b = min(self.max_burst, left)
        if self._step_seconds > 0.0:
            b = min(b, max(1, int(self.BURST_SECONDS / self._step_seconds)))
        s = self.step_count
        for every in [r.every for r in self.recorders] + [self.check_every] + [checkpoint_every] * (
                checkpoint_every is not None):
            b = min(b, every - s % every)
        return b

    def _servo(self, dt):
        """The driven walls' speeds for the next step; returns the drive flags (empty without any)."""
        on, target, vmax, gain, drive = self._servo_arrays()
        if on.shape[0]:
            w = self.wall_arrays
            # the time at the start of the next step, as the bursts pass it
            wc = self.wall_pairs
            drive_walls(w.axis, w.velocity, w.force, self._wall_stiffness(), on, target, vmax, gain, drive, dt,
                        self.time + dt, wc.j, wc.real, wc.fn)
        return on

    def _one_step(self, keep=True):
        """One step; ``keep=False`` leaves the contacts' ``fn``, ``cpoint``, ``force`` unwritten (see :meth:`run`)."""
        if self._need_rebuild:
            self._rebuild()
        dt = self.dt
        p, w = self.particles, self.wall_arrays
        integ = self._integ
        # one parallel launch for forces and leapfrog, unless a force kernel other than the
        # bonds must see all contact forces first, or orientations are integrated
        if not (self._serial or self.track_orientation or any(k is not self.bonds for k in self.force_kernels)):
            self._slab_step(dt, keep)
        else:
            self._forces(dt, keep)
            # one thread: a serial kernel (a parallel launch costs ~20 µs even on one thread)
            step = leapfrog_serial if self._serial else leapfrog
            step(p.pos, p.vel, p.angvel, p.orient, p.force, p.torque, p.ext_force, p.mass, p.inertia, p.fixed,
                 self.gravity, self.damping, dt, self._ref_pos, self.track_orientation, integ, self._stage)
        # the wall speeds for the next step, from this step's wall forces (the leapfrog reads neither)
        on = self._servo(dt)
        # one kernel instead of five small NumPy temporaries (a few µs a step on small scenes)
        dw = move_walls(w.point, w.velocity, w.ref_point, dt) if w.kind.shape[0] else 0.0
        if on.shape[0]:
            # moves only the servo cylinders' radii (none: returns 0)
            dw = max(dw, move_wall_radii(on, w.radius, w.drive, dt))
        self.step_count += 1
        self.time += dt
        if integ[2] > 0:
            raise SimulationError(f"non-finite sphere position at step {self.step_count}")
        dp = math.sqrt(integ[1])
        skin = self.skin
        if 2.0 * dp > skin or dp + dw > skin:
            self._need_rebuild = True

    def _check_loads(self):
        """A dead-load wall too light for the step (explicit integration of the body on its contacts) stops the run.

        The critical step of a mass ``M`` on a spring ``k`` is ``2 sqrt(M/k)``; half of it is
        the limit, ``dt² k_w ≤ M``, with ``k_w`` the largest summed stiffness of the wall's
        contacts the drive kernel met.
        """
        d = self.wall_arrays.drive
        for k, wall in enumerate(self.walls):
            if wall.load is not None and d[k, DRIVE_STIFF] > 1.0:
                need = d[k, DRIVE_STIFF] * wall.load.mass
                raise SimulationError(
                    f"dead load of wall {wall.name!r} too light for the time step (by step {self.step_count}): "
                    f"mass {wall.load.mass:.3g} kg, its contacts need >= {need:.3g} kg at dt = {self.dt:.3g} s")

    def _check_energy(self):
        self._check_loads()
        ke = float(self._integ[0])
        if not math.isfinite(ke):
            raise SimulationError(f"non-finite kinetic energy at step {self.step_count}")
        if self._energy_scale > 0 and ke > self.runaway_factor * self._energy_scale:
            raise SimulationError(
                f"kinetic-energy runaway at step {self.step_count}: {ke:.3g} J > "
                f"{self.runaway_factor:g} x {self._energy_scale:.3g} J")
        e = self.energy()
        p = self.particles
        # energy the loads can feed in: gravity over the height of the pack plus a sphere
        # size (a resting sphere sinks by far less), external forces over a sphere size
        rmax = float(p.radius.max()) if p.n else 0.0
        grav = 0.0
        if p.n and np.any(self.gravity):
            g = float(np.linalg.norm(self.gravity))
            h = -(p.pos @ self.gravity) / g
            grav = float((p.mass * g * (h - h.min() + 2.0 * rmax)).sum())
        grav += 2.0 * rmax * float(np.abs(p.ext_force).sum())
        # a dead load feeds its force over the travel, as an external force does
        grav += 2.0 * rmax * sum(s.load.force for s in self.walls if s.load is not None)
        vw = max((self._wall_speed_scale(k) for k in range(len(self.walls))), default=0.0)
        wall_ke = 0.5 * float(p.mass.sum()) * vw * vw
        self._energy_scale = max(ke, e["elastic"], grav, wall_ke, 1e-300)

    def _wall_speed_scale(self, k) -> float:
        """The speed [m/s] wall ``k`` may reach: servo cap, or set/body speed plus the vibration's ``A ω``."""
        wall = self.walls[k]
        if wall.servo is not None:
            v = wall.servo.max_speed
        elif wall.load is not None:
            v = abs(float(self.wall_arrays.drive[k, DRIVE_SPEED]))
        else:
            v = float(np.linalg.norm(wall.velocity))
        if wall.vibration is not None:
            v += wall.vibration.amplitude * wall.vibration.angular_frequency
        return v

    def run(self, steps: int | None = None, *, until=None, max_steps: int | None = None, checkpoint=None,
            checkpoint_every: int | None = None) -> int:
        """Run ``steps`` steps, or until ``until(scene)`` is true (checked every step).

        With ``checkpoint`` (a path) and ``checkpoint_every``, a checkpoint is written
        atomically every that many steps; when the run becomes unstable the
        :class:`~rockfill.errors.SimulationError` names the step and the last good
        checkpoint, which is kept. Returns the number of steps done.

        The contacts' normal force, contact point and total force (``contacts``) are stored
        on the steps after which they can be read: the last one of the call, a recorder's
        or a checkpoint's step, every step of an ``until`` run or of a scene with force
        kernels other than its bonds. Whatever reads them sees the step just done.

        Between those steps the scene runs bursts of steps in one kernel call
        (:attr:`max_burst`; not with ``until``, other force kernels or orientations), on
        several threads in one parallel launch whose threads wait for each other at spin
        barriers instead of sleeping between steps: bit-identical to one call per step.
        """
        if steps is None and until is None:
            raise InputError("give steps or until", source="Scene.run", field="steps")
        if steps is not None and int(steps) < 0:
            raise InputError("must be >= 0", source="Scene.run", field="steps", value=steps)
        if self.particles.n == 0:
            raise InputError("no spheres in the scene", source="Scene.run")
        self._validate_dt()
        limit = int(steps) if steps is not None else (int(max_steps) if max_steps is not None else None)
        if checkpoint is not None and checkpoint_every is None:
            raise InputError("checkpoint needs checkpoint_every", source="Scene.run", field="checkpoint_every")
        last_ckpt = None
        done = 0
        old_threads = numba.get_num_threads()
        nthr = self.threads or (1 if self.particles.n < self.SERIAL_BELOW else old_threads)
        numba.set_num_threads(min(int(nthr), numba.config.NUMBA_NUM_THREADS))
        self._serial = numba.get_num_threads() == 1
        self._stage = leap_stage(numba.get_num_threads(), reuse=self._stage)
        if self._energy_scale < 0:
            self._need_rebuild = self._need_rebuild or self._sum_order is None
        # The contacts' normal force, contact point and total force are outputs only (the
        # dynamics read the overlap, normal and shear history): a step writes them only when
        # something can look at them afterwards, i.e. the last step of the call, a recorder's
        # or a checkpoint's step, every step of an `until` run or of a scene with force
        # kernels other than the bonds. Seven fewer scattered stores per contact on the other
        # steps (8-14 % of a one-thread step of the 10k random pack); what anyone reads is
        # bit-identical, as the values stored are the same whichever steps store them.
        always = until is not None or any(k is not self.bonds for k in self.force_kernels)
        # Several steps per kernel call (a burst) up to the next step after which anything
        # runs: a recorder, a checkpoint, the energy check, the end of the call. Not with
        # `until` (tested every step), force kernels other than the bonds, or orientations.
        bursts = not (always or self.track_orientation)
        try:
            while limit is None or done < limit:
                if until is not None and until(self):
                    break
                b = 1
                if bursts and self._burst_ok and self._energy_scale >= 0 and self.max_burst > 1:
                    b = self._burst_span(limit - done, checkpoint_every if checkpoint is not None else None)
                nxt = self.step_count + b
                due = [r for r in self.recorders if nxt % r.every == 0]
                ckpt_due = checkpoint is not None and nxt % checkpoint_every == 0
                keep = always or done + b == limit or bool(due) or ckpt_due
                if b > 1:
                    d = self._burst(b, keep)
                    done += d
                    if d < b:
                        continue  # a rebuild is due before step nxt (or the burst fell back)
                else:
                    self._one_step(keep)
                    done += 1
                if self.step_count % self.check_every == 0 or self._energy_scale < 0:
                    self._check_energy()
                for r in due:
                    r(self)
                if ckpt_due:
                    self._check_energy()
                    from rockfill.dem.io.checkpoint import save_checkpoint

                    save_checkpoint(self, checkpoint)
                    last_ckpt = (self.step_count, checkpoint)
        except SimulationError as exc:
            where = (f"; last good checkpoint: {last_ckpt[1]} (step {last_ckpt[0]})" if last_ckpt
                     else "; no checkpoint was written")
            raise SimulationError(str(exc) + where) from None
        finally:
            numba.set_num_threads(old_threads)
            self._serial = None
        return done

    # ------------------------------------------------------------------ results
    @property
    def contacts(self) -> ContactView:
        """Touching sphere–sphere contacts (rows of ``particles``)."""
        return ContactView.of(self.pairs)

    @property
    def wall_contacts(self) -> ContactView:
        """Touching sphere–wall contacts (``j`` = wall index)."""
        return ContactView.of(self.wall_pairs)

    @property
    def wall_forces(self) -> np.ndarray:
        """Force of the spheres on each wall after the last step, ``(n_walls, 3)`` [N]."""
        return self.wall_arrays.force.copy()

    def energy(self) -> dict:
        """Energies [J] at the time of the last force evaluation.

        ``kinetic`` (translation + rotation, mid-step velocities), ``elastic`` (all contacts),
        ``gravity`` (``-Σ m g·x``), ``total``.
        """
        el = float(KF.contact_energy(self.law, self.pairs.real, self.pairs.params, self.pairs.delta,
                                     self.pairs.fs_el))
        if self.wall_pairs.m:
            el += float(KF.contact_energy(self.law, self.wall_pairs.real, self.wall_pairs.params,
                                          self.wall_pairs.delta, self.wall_pairs.fs_el))
        p = self.particles
        x_t = p.pos - (self._dt or 0.0) * p.vel if self.step_count else p.pos
        grav = -float((p.mass * (x_t @ self.gravity)).sum())
        ke = float(self._integ[0])
        return dict(kinetic=ke, elastic=el, gravity=grav, total=ke + el + grav)

    def kinetic_energy_now(self) -> float:
        """Kinetic energy of the stored (half-step) velocities [J]."""
        p = self.particles
        return float(0.5 * (p.mass * (p.vel ** 2).sum(1)).sum() + 0.5 * (p.inertia * (p.angvel ** 2).sum(1)).sum())
