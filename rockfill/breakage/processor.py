"""The breakage processor of the population balance model (thesis Ch. V §3.2, Fig. V.8).

An updater over a running :class:`~rockfill.dem.Scene`: it computes each sphere's average
stress (Eq. V.1), asks a breakage criterion which spheres break (q_CN by default, CN ≥ 2,
none whose fragments would fall below ``d_limit``), replaces each by two equal fragments on
its minor principal axis that expand to full size, and steps the scene through the states
of Fig. V.8 until it is quasi-static again:

``quasi-static`` (loading runs; detection on demand) → breakage → ``dynamic`` (loading
paused, time step × ``dynamic_dt_factor`` = 1/10, fragments expand; left when the expansion
is over and the unbalanced force ratio is below ``critical_unbalanced``) → ``critical``
(normal time step, loading still paused; breakage detected every ``detect_every`` steps:
any breakage goes back to ``dynamic``) → after ``quiet_time`` = 0.001 s without breakage:
``quasi-static``, loading restarts.

Choices where the thesis gives no number (all in :class:`BreakageSettings`):

* fragments start at radius ``R/2`` at ``c ± R/2 n`` (touching each other and the parent's
  surface), ``n`` the minor principal direction, and grow linearly in radius to
  ``R·2^(−1/3)`` over ``expansion_steps`` = 100 reduced steps (10 normal steps of time),
  the radius updated every ``expansion_every`` steps (1 here; the oedometer uses 10), or
  over a physical ``expansion_time`` in the same number of radius updates whatever the
  step (the oedometer's default); they take the parent's velocity plus ``ω × offset``, and
  new strengths for their size;
* the unbalanced force ratio is YADE's ``unbalancedForce()``: mean resultant force on the
  spheres (contacts and external forces, e.g. a membrane's) over the mean contact force; the
  dynamic state ends below 0.05;
* walls (platens, cylinder) count in each sphere's stress and CN: a sphere pressed by a
  platen and one neighbour is in the CN = 2 state of the single-particle test; so does a
  flexible membrane's push on the spheres it holds (their external force);
* with ``density_scaling`` the normal step is ``dt_target`` (default: the scene's step when
  the processor is made) and every sphere whose own P-wave step is shorter gets a larger
  inertial mass (:func:`rockfill.dem.resize.density_scaled_masses`); without it the
  smallest fragment sets the step.

Cost (600-sphere oedometer, one core): the dynamic and critical states run blocks of
``detect_every`` steps per engine call; breakage and the unbalanced force are checked
between blocks; one eigen-decomposition per sphere per check serves the criteria and the
split axes. :class:`ProcessorReport` counts steps and wall time by state.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from rockfill.breakage.criteria import CRITERIA, CriterionParams, detect_breakage, stress_state_from_invariants
from rockfill.breakage.replacement import FRAGMENT_RATIO, expansion_radii, split_particles
from rockfill.breakage.strength import WeibullStrength
from rockfill.dem.measure import compute_particle_stress, count_contacts, normal_force_magnitudes
from rockfill.dem.portable import cube
from rockfill.dem.resize import density_scaled_masses, resize_spheres
from rockfill.errors import InputError, SimulationError

QUASI_STATIC, DYNAMIC, CRITICAL = "quasi-static", "dynamic", "critical"


@dataclass(frozen=True)
class BreakageSettings:
    """Parameters of the breakage processor.

    Attributes
    ----------
    criterion : str
        Registered criterion (``q_cn``, ``q``, ``q_oct``, ``sigma_fm``, ``sigma1``, ``p``).
    m_s, m_t : float
        Stress ratios of q_CN (Eqs. V.7, V.9).
    d_limit : float
        Comminution limit [m]; no fragment is made smaller.
    min_cn : int
        Fewest contacts (walls included) for a sphere to break (2).
    expansion_steps : int
        Reduced time steps over which fragments grow to full size.
    expansion_every : int
        Reduced steps between two radius updates of the growing fragments (1: every step).
        Each update re-mixes the contacts and rebuilds the engine's contact lists (about 15
        normal steps of cost on a 600-sphere scene), so 10 makes the expansion about ten
        times cheaper; the radii then follow the same linear schedule sampled every 10 steps.
    expansion_time : float, optional
        Duration of the expansion [s]; when given, the fragments grow over
        ``round(expansion_time / reduced step)`` steps instead of ``expansion_steps``, so they
        grow at the same rate whatever the time step (with a step set by the smallest
        fragment, 100 steps are a shorter and more violent expansion as fragments shrink).
        The number of radius updates stays ``ceil(expansion_steps / expansion_every)`` (10
        for 100 and 10): each update is then ``ceil(n / updates)`` of the ``n`` reduced steps
        apart, so the fragments grow by the same jumps at the same instants of physical time
        whatever the step; only the integration of the motion between jumps is finer.
    initial_fraction : float
        Fragment radius at insertion over the parent radius (0.5).
    expansion_law : {"radius", "volume"}
        What grows linearly with the step number.
    dynamic_dt_factor : float
        Time step of the dynamic state over the normal one (0.1, Ch. V §3.2).
    critical_unbalanced : float
        Unbalanced force ratio below which the dynamic state ends [-].
    max_dynamic_time : float
        Longest dynamic state [s] before going critical anyway.
    quiet_time : float
        Time without breakage in the critical state that makes it quasi-static [s] (0.001).
    detect_every : int
        Steps between breakage checks in the critical state.
    max_waves : int
        Breakage waves allowed in one call of :meth:`BreakageProcessor.process`.
    density_scaling : bool
        Raise the inertial mass of small spheres so the normal time step stays at the one of
        the initial sample (:func:`rockfill.dem.resize.density_scaled_masses`).
    """

    criterion: str = "q_cn"
    m_s: float = 3.0
    m_t: float = 0.3
    d_limit: float = 0.0
    min_cn: int = 2
    expansion_steps: int = 100
    expansion_every: int = 1
    expansion_time: float | None = None
    initial_fraction: float = 0.5
    expansion_law: str = "radius"
    dynamic_dt_factor: float = 0.1
    critical_unbalanced: float = 0.05
    max_dynamic_time: float = 2e-3
    quiet_time: float = 1e-3
    detect_every: int = 100
    max_waves: int = 10000
    density_scaling: bool = False

    def __post_init__(self):
        if self.criterion not in CRITERIA:
            raise InputError("unknown breakage criterion", field="criterion", value=self.criterion,
                             allowed=", ".join(sorted(CRITERIA)))
        for name in ("expansion_steps", "expansion_every", "detect_every", "max_waves"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise InputError("must be an integer >= 1", field=name, value=v)
        for name in ("critical_unbalanced", "max_dynamic_time", "quiet_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError("must be > 0", field=name, value=v)
        if self.expansion_time is not None and not (math.isfinite(self.expansion_time) and self.expansion_time > 0):
            raise InputError("must be > 0", field="expansion_time", value=self.expansion_time)
        if not (math.isfinite(self.dynamic_dt_factor) and 0 < self.dynamic_dt_factor <= 1):
            raise InputError("out of range", field="dynamic_dt_factor", value=self.dynamic_dt_factor,
                             allowed="0 < f <= 1")
        self.criterion_params()  # validates m_s, m_t, d_limit, min_cn
        if not 0 < self.initial_fraction <= FRAGMENT_RATIO:
            raise InputError("out of range", field="initial_fraction", value=self.initial_fraction,
                             allowed=f"0 < f <= {FRAGMENT_RATIO:.4f}")
        if self.expansion_law not in ("radius", "volume"):
            raise InputError("unknown expansion law", field="expansion_law", value=self.expansion_law,
                             allowed="radius, volume")

    def criterion_params(self) -> CriterionParams:
        return CriterionParams(m_s=self.m_s, m_t=self.m_t, d_limit=self.d_limit, min_cn=self.min_cn)


@dataclass(frozen=True)
class ParticleStressState:
    """Stress of every sphere of the scene now (rows of ``scene.particles``).

    ``tensor`` is Eq. V.1 tension positive [Pa]; ``state`` the compression-positive indices
    the criteria read (:class:`~rockfill.breakage.criteria.StressState`); ``minor_axis`` the
    unit minor principal directions.
    """

    tensor: np.ndarray
    state: object
    minor_axis: np.ndarray


@dataclass
class _Expansion:
    ids: np.ndarray          # fragment ids, (k,)
    radii: np.ndarray        # (n_steps, k) schedule, one row per reduced step
    every: int = 1           # reduced steps between two radius updates
    done: int = 0


@dataclass
class ProcessorReport:
    """What one :meth:`BreakageProcessor.process` call did."""

    broken: int = 0
    waves: int = 0
    steps: int = 0
    time: float = 0.0
    max_unbalanced: float = 0.0
    max_kinetic: float = 0.0
    states: list = field(default_factory=list)
    steps_expansion: int = 0
    steps_dynamic: int = 0
    steps_critical: int = 0
    detections: int = 0
    wall_expansion: float = 0.0
    wall_dynamic: float = 0.0
    wall_critical: float = 0.0


def unbalanced_force_ratio(scene) -> float:
    """YADE's ``unbalancedForce()``: mean |resultant| on spheres (contacts and external forces)
    over mean |contact force| [-].

    Returns 0 without contacts.
    """
    f = []
    for cv in (scene.contacts, scene.wall_contacts):
        if cv.fn.size:
            f.append(np.linalg.norm(cv.force, axis=1))
    if not f:
        return 0.0
    mean_c = float(np.concatenate(f).mean())
    if mean_c <= 0.0:
        return 0.0
    p = scene.particles
    # the resultant includes the external forces (YADE's force container holds applied forces too):
    # a sphere a membrane holds is balanced when its contacts carry the membrane's push
    return float(np.linalg.norm(p.force + p.ext_force, axis=1).mean()) / mean_c


def compute_sphere_stresses(scene, *, include_walls: bool = True) -> ParticleStressState:
    """Per-sphere stress tensors, invariants, CN, ``F_max/d²`` and minor axes of ``scene``.

    One eigen-decomposition per sphere serves the invariants and the minor axes (this runs
    every ``detect_every`` steps of the critical state).

    The engine stores each contact force as the force on body ``j``; the measurement module
    takes the force on ``i``, so the sign is flipped here, and walls become ``j = -1 - w``.
    With ``include_walls``, a sphere's external force (``particles.ext_force``: a flexible
    membrane's push, :class:`rockfill.dem.membrane.FlexibleMembrane`) counts as one more
    boundary contact, at the point of its surface the force pushes from, as a wall's contact
    does: the membrane loads the spheres it holds and is one of their contacts (CN).
    """
    p = scene.particles
    n = p.n
    c, w = scene.contacts, scene.wall_contacts
    if include_walls and w.fn.size:
        i = np.concatenate([c.i, w.i])
        j = np.concatenate([c.j, -1 - w.j])
        cp = np.concatenate([c.cpoint, w.cpoint])
        f = -np.concatenate([c.force, w.force])
    else:
        i, j, cp, f = c.i, c.j, c.cpoint, -c.force
    ext = np.flatnonzero(np.any(p.ext_force != 0.0, axis=1)) if include_walls else np.zeros(0, np.int64)
    if ext.size:
        fe = p.ext_force[ext]
        mag = np.sqrt((fe * fe).sum(axis=1))
        # the point the push comes from: the sphere's surface opposite the force's direction
        i = np.concatenate([i, ext])
        j = np.concatenate([j, np.full(ext.size, -1 - len(scene.walls), np.int64)])
        cp = np.concatenate([cp, p.pos[ext] - (p.radius[ext] / mag)[:, None] * fe])
        f = np.concatenate([f, fe])
    ps = compute_particle_stress(p.pos, p.radius, i, j, cp, f)
    cn = count_contacts(n, i, j, f, include_walls=True)
    fmax = np.zeros(n)
    if i.size:
        fn = np.abs(normal_force_magnitudes(p.pos, i, cp, f))
        np.maximum.at(fmax, i, fn)
        sph = j >= 0
        np.maximum.at(fmax, j[sph], fn[sph])
    inv = ps.invariants  # one eigen-decomposition for the criteria and the split axes
    st = stress_state_from_invariants(inv, cn, 2.0 * p.radius, fmax)
    return ParticleStressState(np.asarray(ps.tensor), st, np.asarray(inv.minor_axis))


class BreakageProcessor:
    """Breakage by replacement on a scene (Fig. V.8).

    Parameters
    ----------
    scene : Scene
        Spheres of material ``material`` are crushable; ``scene.particles.strength`` holds
        each sphere's ``q_s`` [Pa] (drawn here for spheres that have none).
    strength : WeibullStrength
        Strength law (Eqs. V.12, V.16).
    settings : BreakageSettings
    rng : numpy.random.Generator or int
        Source of fragment strengths.
    dt_target : float, optional
        Normal time step [s] with density scaling; default the scene's time step now.
    loading_walls : sequence of int, optional
        The walls that load the sample, stopped while the processor runs (Fig. V.8: loading
        paused); default every wall. Walls left out keep their servo or velocity: the
        confining walls of a triaxial test hold σ_3 through the breakage.

    Notes
    -----
    The solid volume is conserved exactly once fragments are expanded:
    ``2 (R 2^(−1/3))³ = R³``; during expansion it is smaller (fragments start at R/2).
    """

    def __init__(self, scene, strength: WeibullStrength, settings: BreakageSettings | None = None, *, rng=None,
                 dt_target: float | None = None, loading_walls=None):
        if not isinstance(strength, WeibullStrength):
            raise InputError("not a WeibullStrength", source="BreakageProcessor", field="strength",
                             value=type(strength).__name__)
        self.scene = scene
        self.strength = strength
        self.settings = BreakageSettings() if settings is None else settings
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.state = QUASI_STATIC
        self.generation = np.zeros(0, np.int64)  # by sphere id
        self.expansions: list[_Expansion] = []
        self.total_broken = 0
        self.events: list[dict] = []
        self._paused = None
        # each wall once: pausing one twice would save its paused state and lose its servo
        self.loading_walls = None if loading_walls is None else tuple(dict.fromkeys(int(k) for k in loading_walls))
        if self.loading_walls is not None:
            bad = [k for k in self.loading_walls if not 0 <= k < len(scene.walls)]
            if bad:
                raise InputError("no such wall", source="BreakageProcessor", field="loading_walls", value=bad[0],
                                 allowed=f"0 ... {len(scene.walls) - 1}")
        p = scene.particles
        if p.n == 0:
            raise InputError("no spheres in the scene", source="BreakageProcessor")
        self._grow_generation()
        missing = ~np.isfinite(p.strength)
        if missing.any():
            p.strength[missing] = self.strength.draw(2.0 * p.radius[missing], seed=self.rng)
        self.dt_normal = float(dt_target) if dt_target is not None else float(scene.dt)
        if self.settings.density_scaling:
            # a target above the step of the sample makes its spheres heavier too; the
            # smallest sphere at the default target differs from its mass by rounding only,
            # and touching it would make the run drift from an unscaled one before any breakage
            m = self._masses(p.radius, p.material)
            heavier = m > p.mass * (1.0 + 1e-9)
            if heavier.any():
                rows = np.flatnonzero(heavier)
                resize_spheres(scene, rows, p.radius[rows].copy(), mass=m[rows])
        scene.dt = self.dt_normal

    # ----------------------------------------------------------------- bookkeeping
    def _grow_generation(self):
        need = int(self.scene._next_id)
        if self.generation.size < need:
            self.generation = np.concatenate([self.generation, np.zeros(need - self.generation.size, np.int64)])

    def generations(self) -> np.ndarray:
        """Generation of every sphere (0 = initial, k = k splits), by row."""
        return self.generation[self.scene.particles.ids]

    def solid_volume(self) -> float:
        """Σ (4/3) π R³ of all spheres [m³] (expanding fragments at their final size)."""
        p = self.scene.particles
        r = p.radius.copy()
        for e in self.expansions:
            r[self._rows(e.ids)] = e.radii[-1]
        return float(4.0 / 3.0 * math.pi * cube(r).sum())

    def _rows(self, ids):
        rows = np.searchsorted(self.scene.particles.ids, ids)
        if not np.array_equal(self.scene.particles.ids[np.minimum(rows, self.scene.particles.n - 1)], ids):
            raise SimulationError("expanding fragments were removed from the scene")
        return rows

    def _masses(self, radius, material):
        rho = self.scene._mats[material, 2]
        if not self.settings.density_scaling:
            return 4.0 / 3.0 * math.pi * cube(radius) * rho
        return density_scaled_masses(radius, rho, self.scene._mats[material, 0], self.dt_normal,
                                     self.scene.dt_safety)

    # ----------------------------------------------------------------- detection
    def detect(self) -> tuple[np.ndarray, ParticleStressState]:
        """Rows of the spheres that break now, and the stress state they were judged on.

        Spheres still expanding are not judged (their stress is not yet meaningful).
        """
        ss = compute_sphere_stresses(self.scene)
        mask = detect_breakage(self.settings.criterion, ss.state, self.scene.particles.strength,
                               self.settings.criterion_params())
        for e in self.expansions:
            mask[self._rows(e.ids)] = False
        return np.flatnonzero(mask), ss

    def break_rows(self, rows, stress: ParticleStressState) -> int:
        """Replace spheres ``rows`` by two fragments each on their minor principal axes.

        Returns the number of broken spheres. Fragments are inserted at
        ``initial_fraction·R`` and registered for expansion.
        """
        rows = np.asarray(rows, np.int64)
        if rows.size == 0:
            return 0
        s = self.scene
        p = s.particles
        st = self.settings
        split = split_particles(p.pos[rows], p.radius[rows], stress.minor_axis[rows],
                                initial_fraction=st.initial_fraction)
        k = rows.size
        centers = split.centers.reshape(2 * k, 3)
        par = np.repeat(rows, 2)
        off = centers - p.pos[par]
        vel = p.vel[par] + np.cross(p.angvel[par], off)
        angvel = p.angvel[par].copy()
        mat = p.material[par].copy()
        r0 = np.repeat(split.initial_radii, 2)
        r1 = np.repeat(split.final_radii, 2)
        q_new = self.strength.draw(2.0 * r1, seed=self.rng)
        gen_new = self.generation[p.ids[par]] + 1
        self.events.append(dict(time=s.time, step=s.step_count, broken=int(k), parent_ids=p.ids[rows].tolist(),
                                parent_diameter=(2 * p.radius[rows]).tolist(),
                                p=stress.state.p[rows].tolist(), q=stress.state.q[rows].tolist(),
                                cn=stress.state.cn[rows].tolist()))
        s.remove_spheres(rows)
        ids = s.add_spheres(centers, r0, mat, vel=vel, angvel=angvel, mass=self._masses(r0, mat), strength=q_new)
        self._grow_generation()
        self.generation[ids] = gen_new
        n_steps, every = self.expansion_schedule()
        self.expansions.append(_Expansion(ids, expansion_radii(r0, r1, n_steps, st.expansion_law), every))
        self.total_broken += int(k)
        return int(k)

    def expansion_schedule(self) -> tuple[int, int]:
        """Reduced steps of a fragment expansion started now, and steps between radius updates.

        ``(expansion_steps, expansion_every)``; with ``expansion_time``, the steps that span
        that time at the reduced step (the normal step × ``dynamic_dt_factor``, the smallest
        sphere's without density scaling) and the spacing that keeps the update count.
        """
        st = self.settings
        if st.expansion_time is None:
            return int(st.expansion_steps), int(st.expansion_every)
        s = self.scene
        dt = self.dt_normal if st.density_scaling else s.dt_safety * s.critical_timestep()
        # round, not ceil: a duration given to 3 digits must not add a step to the reference schedule
        n_steps = max(1, int(round(st.expansion_time / (dt * st.dynamic_dt_factor))))
        updates = min(n_steps, math.ceil(st.expansion_steps / st.expansion_every))
        return n_steps, math.ceil(n_steps / updates)

    def _expand_one_step(self, every: int | None = None) -> int:
        """Grow the expanding fragments to their radius one update on; returns the steps to run.

        An update spans ``every`` reduced steps, or each expansion's own spacing
        (:meth:`expansion_schedule`) when ``every`` is None; the shortest one is run.
        """
        if not self.expansions:
            return 0
        step = min(every or e.every for e in self.expansions)
        done = []
        n_run = step
        for e in self.expansions:
            rows = self._rows(e.ids)
            k = min(e.done + step, e.radii.shape[0])
            r = e.radii[k - 1]
            resize_spheres(self.scene, rows, r, mass=self._masses(r, self.scene.particles.material[rows]))
            n_run = min(n_run, k - e.done)
            e.done = k
            if e.done >= e.radii.shape[0]:
                done.append(e)
        for e in done:
            self.expansions.remove(e)
        return n_run

    # ----------------------------------------------------------------- states
    def _pause_loading(self):
        if self._paused is not None:
            return
        s = self.scene
        self._paused = []
        for k in range(len(s.walls)) if self.loading_walls is None else self.loading_walls:
            w = s.walls[k]
            self._paused.append((k, w.servo, w.velocity.copy()))
            w.servo = None
            s.set_wall_velocity(k, np.zeros(3))

    def _resume_loading(self):
        if self._paused is None:
            return
        s = self.scene
        for k, servo, vel in self._paused:
            s.walls[k].servo = servo
            s.set_wall_velocity(k, vel)
        self._paused = None

    def _set_dt(self, factor):
        s = self.scene
        if not self.settings.density_scaling:
            # the smallest fragment sets the normal step (P-wave, as the scene's default)
            self.dt_normal = s.dt_safety * s.critical_timestep()
        s.dt = self.dt_normal * factor

    def process(self, *, on_wave=None) -> ProcessorReport:
        """Detect breakage; if any, run the scene through Fig. V.8 until quasi-static.

        Loading (the loading walls: every wall unless ``loading_walls`` was given) is paused from
        the first breakage until the scene is quasi-static again, then restored. ``on_wave(processor, n_broken)`` is called after
        every breakage wave (progress). Returns a :class:`ProcessorReport`.
        """
        s = self.scene
        st = self.settings
        rep = ProcessorReport()
        t0, n0 = s.time, s.step_count
        rows, ss = self.detect()
        if rows.size == 0:
            return rep
        self._pause_loading()
        try:
            while rows.size:
                if rep.waves >= st.max_waves:
                    raise SimulationError(f"more than {st.max_waves} breakage waves at one load level")
                rep.broken += self.break_rows(rows, ss)
                rep.waves += 1
                if on_wave is not None:
                    on_wave(self, int(rows.size))
                # dynamic state: reduced step while the fragments expand, then until balanced
                self.state = DYNAMIC
                rep.states.append(DYNAMIC)
                self._set_dt(st.dynamic_dt_factor)
                w0, k0 = _time.perf_counter(), s.step_count
                while self.expansions:
                    s.run(self._expand_one_step())
                self._set_dt(st.dynamic_dt_factor)
                w1, k1 = _time.perf_counter(), s.step_count
                rep.wall_expansion += w1 - w0
                rep.steps_expansion += k1 - k0
                t_dyn = s.time
                chunk = max(1, st.detect_every)
                while True:
                    ub = unbalanced_force_ratio(s)
                    rep.max_unbalanced = max(rep.max_unbalanced, ub)
                    rep.max_kinetic = max(rep.max_kinetic, s.kinetic_energy_now())
                    if ub < st.critical_unbalanced or s.time - t_dyn >= st.max_dynamic_time:
                        break
                    s.run(chunk)
                w2, k2 = _time.perf_counter(), s.step_count
                rep.wall_dynamic += w2 - w1
                rep.steps_dynamic += k2 - k1
                # critical state: normal step, loading paused, watch for new breakage
                self.state = CRITICAL
                rep.states.append(CRITICAL)
                self._set_dt(1.0)
                t_crit = s.time
                rows = np.zeros(0, np.int64)
                while s.time - t_crit < st.quiet_time:
                    s.run(chunk)
                    rep.max_kinetic = max(rep.max_kinetic, s.kinetic_energy_now())
                    rows, ss = self.detect()
                    rep.detections += 1
                    if rows.size:
                        break
                rep.wall_critical += _time.perf_counter() - w2
                rep.steps_critical += s.step_count - k2
        finally:
            self._resume_loading()
            self.state = QUASI_STATIC
        rep.states.append(QUASI_STATIC)
        rep.steps = s.step_count - n0
        rep.time = s.time - t0
        return rep

    # ----------------------------------------------------------------- persistence
    def state_dict(self) -> dict:
        """JSON-able processor state for a checkpoint (only between waves: no expansion running).

        The breakage event log (:attr:`events`) is part of it, so a resumed run reports
        every breakage since the start.
        """
        if self.expansions or self._paused is not None:
            raise SimulationError("cannot checkpoint the breakage processor while fragments expand")
        return dict(generation=self.generation.tolist(), total_broken=self.total_broken, dt_normal=self.dt_normal,
                    rng=self.rng.bit_generator.state, n_events=len(self.events), events=list(self.events))

    def load_state_dict(self, d: dict) -> None:
        """Restore what :meth:`state_dict` saved (the scene comes from its own checkpoint)."""
        self.generation = np.asarray(d["generation"], np.int64)
        self.total_broken = int(d["total_broken"])
        self.dt_normal = float(d["dt_normal"])
        self.rng.bit_generator.state = d["rng"]
        # checkpoints written before the log was stored have only its length
        self.events = [dict(e) for e in d.get("events", [])]
        self.scene.dt = self.dt_normal
        self._grow_generation()

    def events_table(self):
        """The event log as a DataFrame, one row per broken sphere.

        Columns ``wave`` (index of the breakage wave), ``time`` [s], ``step``, ``parent_id``,
        ``parent_diameter`` [m], ``p``, ``q`` [Pa] (compression positive) and ``cn`` at breakage.
        """
        return events_table(self.events)


def events_table(events):
    """One row per broken sphere of a :attr:`BreakageProcessor.events` log (see :meth:`~BreakageProcessor.events_table`)."""
    import pandas as pd

    cols = ("parent_ids", "parent_diameter", "p", "q", "cn")
    rows = dict(wave=[], time=[], step=[], parent_id=[], parent_diameter=[], p=[], q=[], cn=[])
    for w, e in enumerate(events):
        k = len(e["parent_ids"])
        rows["wave"] += [w] * k
        rows["time"] += [e["time"]] * k
        rows["step"] += [e["step"]] * k
        for c in cols:
            rows["parent_id" if c == "parent_ids" else c] += list(e[c])
    return pd.DataFrame(rows)
