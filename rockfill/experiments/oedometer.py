"""The virtual oedometer test with particle breakage (SPEC C5, thesis Ch. V §4, Tables V.2–V.3).

``OedometerTest(config).run() → OedometerResult``: about 600 balls of uniform size
(Table V.2) are deposited under gravity, frictionless, in a rigid cylinder scaled with the
nominal size ``d_n``; friction is restored, gravity switched off (the thesis neglects it in
the loading), a top platen pre-compresses to 30 kPa; then the platen's stress servo loads
in 125 kPa steps with its speed capped, each step held until the sample is balanced and
nothing breaks (breakage processor, Fig. V.8). Hertz–Mindlin with Table V.3.

Records after every step (``OedometerResult`` tables): σ_v, ε_v, e, particle count, mass,
breakages; gradation by mass and by number; CN distribution by number and by mass; average
particle stresses per size class (spheres with CN > 1, as Fig. V.21).
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from pydantic import Field, model_validator

from rockfill.breakage.processor import BreakageProcessor, BreakageSettings, compute_sphere_stresses, \
    unbalanced_force_ratio
from rockfill.breakage.replacement import comminution_limit
from rockfill.breakage.strength import TABLE_V2, WEIBULL_MODULUS, WeibullStrength, m_t_from_friction
from rockfill.config import ConfigModel, config_changes
from rockfill.dem import HertzMindlinLaw, Material, Scene, Servo, cylinder, disc, load_checkpoint, save_checkpoint
from rockfill.dem.measure import void_ratio_cylinder
from rockfill.dem.resize import set_material
from rockfill.errors import InputError, SimulationError
from rockfill.records import CompressionRecord

#: per-level step counts and wall times [s] by phase (curve columns): loading, then Fig. V.8's states
_PHASES = ("steps_load", "wall_load", "steps_expansion", "wall_expansion", "steps_dynamic", "wall_dynamic",
           "steps_critical", "wall_critical", "detections")

#: bump when the deposition procedure changes (invalidates cached samples)
_DEPOSIT_VERSION = 1

_ROWS = {round(k, 6): v for k, v in TABLE_V2.items()}


def _row(d_n: float):
    key = round(d_n * 1e3, 6)
    if key not in _ROWS:
        return None
    return _ROWS[key]


class SampleConfig(ConfigModel):
    """Sample (Table V.2). Sizes [m]; unset values come from the Table V.2 row of ``nominal_diameter``."""

    nominal_diameter: float = Field(2.5e-3, gt=0)
    n_balls: int = Field(600, ge=2, le=100000)
    d_min: float | None = Field(None, gt=0)
    d_max: float | None = Field(None, gt=0)
    container_diameter: float | None = Field(None, gt=0)
    container_height: float | None = Field(None, gt=0)
    seed: int = 1

    @model_validator(mode="after")
    def _sizes(self):
        row = _row(self.nominal_diameter)
        if row is None and None in (self.d_min, self.d_max, self.container_diameter):
            raise ValueError("no Table V.2 row for this nominal_diameter: give d_min, d_max, container_diameter")
        lo, hi = self.grading()
        if not lo <= hi:
            raise ValueError("d_min must be <= d_max")
        if self.diameter() < 3 * hi:
            raise ValueError("container_diameter must be at least 3 d_max")
        return self

    def grading(self):
        row = _row(self.nominal_diameter)
        return (self.d_min if self.d_min is not None else row.grading[0],
                self.d_max if self.d_max is not None else row.grading[1])

    def diameter(self):
        return self.container_diameter if self.container_diameter is not None else \
            _row(self.nominal_diameter).container_diameter


class MaterialConfig(ConfigModel):
    """Contact parameters (Table V.3)."""

    young: float = Field(1.1e9, gt=0)
    poisson: float = Field(0.25, gt=-1, lt=0.5)
    density: float = Field(2500.0, gt=0)
    friction_angle: float = Field(0.35, ge=0, lt=math.pi / 2)
    wall_young: float = Field(200e9, gt=0)
    wall_poisson: float = Field(0.30, gt=-1, lt=0.5)
    wall_friction_angle: float = Field(0.0, ge=0, lt=math.pi / 2)
    damping: float = Field(0.5, ge=0, lt=1)
    dt_safety: float = Field(0.3, gt=0, le=1)


class LoadingConfig(ConfigModel):
    """Deposition and stress-controlled loading [Pa, m/s, s]."""

    deposit_gravity: float = Field(9.81, gt=0)
    deposit_packing: float = Field(0.25, gt=0.01, lt=0.45)
    deposit_max_time: float = Field(0.5, gt=0)
    deposit_energy_ratio: float = Field(0.01, gt=0)
    precompression: float = Field(30e3, gt=0)
    increment: float = Field(125e3, gt=0)
    final_stress: float = Field(16e6, gt=0)
    # the thesis stops its criteria runs "when there is a large number of particles covering a
    # wide range of sizes" (Ch. V §5.1), at a different stress for each criterion
    max_particles: int | None = Field(None, ge=1)
    max_wall_speed: float | None = Field(None, gt=0)
    servo_gain: float = Field(0.05, gt=0, le=1)
    stress_tolerance: float = Field(0.01, gt=0, lt=0.5)
    unbalanced_tolerance: float = Field(0.02, gt=0, lt=1)
    check_every: int = Field(200, ge=1)
    max_level_time: float = Field(0.5, gt=0)
    precompression_speed_factor: float = Field(10.0, ge=1)

    @model_validator(mode="after")
    def _order(self):
        if self.final_stress < self.precompression:
            raise ValueError("final_stress must be >= precompression")
        return self


class BreakageConfig(ConfigModel):
    """Breakage (Ch. V §3). ``q_s`` [Pa] defaults to Table V.2 (``(6/π)σ_f``).

    ``density_scaling``: the inertial mass of a sphere whose own P-wave step
    (``dt_safety·R·sqrt(ρ/E)``) is below ``target_dt`` is raised until it reaches it
    (:func:`rockfill.dem.resize.density_scaled_masses`, YADE's ``densityScaling``), so the
    time step stays ``target_dt`` however small the fragments get; without it the smallest
    fragment sets the step (15× smaller at 16 MPa for d_n = 2.5 mm). ``target_dt`` [s]
    defaults to the step of the initial sample (``dt_safety`` × P-wave step of its smallest
    ball, 4.98e-7 s for d_n = 2.5 mm): the initial balls keep their true mass, only
    fragments smaller than the smallest initial ball are made heavier. Gravity is off
    during the loading, so only inertia changes.
    ``expansion_every``: reduced steps between radius updates of expanding fragments (10:
    ten growth increments over the 100 reduced steps; each update rebuilds the contact
    lists, which costs about 15 steps on 600 spheres). ``expansion_time`` [s]: grow
    fragments over this time instead of ``expansion_steps`` reduced steps, in the same
    ``expansion_steps / expansion_every`` radius updates whatever the step (unset: the
    thesis's step count, whose duration shrinks with the step of an unscaled run). The
    shipped configs set it by :meth:`OedometerConfig.reference_expansion_time`: the duration
    of ``expansion_steps`` reduced steps at the initial sample's step (4.97e-6 s for
    d_n = 2.5 mm, ∝ d_n).
    """

    enabled: bool = True
    criterion: str = "q_cn"
    q_s: float | None = Field(None, gt=0)
    m_s: float = Field(3.0, gt=0)
    m_t: float | None = Field(0.3, ge=0)
    phi_rock: float | None = Field(None, gt=0, lt=math.pi / 2)
    weibull_modulus: float = Field(WEIBULL_MODULUS, gt=0)
    d_limit_factor: float = Field(0.015, gt=0, lt=1)
    expansion_steps: int = Field(100, ge=1)
    initial_fraction: float = Field(0.5, gt=0, le=2 ** (-1 / 3))
    dynamic_dt_factor: float = Field(0.1, gt=0, le=1)
    critical_unbalanced: float = Field(0.05, gt=0)
    max_dynamic_time: float = Field(2e-3, gt=0)
    quiet_time: float = Field(1e-3, gt=0)
    detect_every: int = Field(100, ge=1)
    expansion_every: int = Field(10, ge=1)
    expansion_time: float | None = Field(None, gt=0)
    density_scaling: bool = False
    target_dt: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _crit(self):
        from rockfill.breakage.criteria import CRITERIA

        if self.criterion not in CRITERIA:
            raise ValueError(f"unknown criterion {self.criterion!r}; allowed: {', '.join(sorted(CRITERIA))}")
        if self.m_t is None and self.phi_rock is None:
            raise ValueError("give m_t or phi_rock")
        return self

    def resolved_m_t(self) -> float:
        return float(m_t_from_friction(self.phi_rock)) if self.phi_rock is not None else float(self.m_t)


class OutputConfig(ConfigModel):
    """Where and what to write. ``vtk_every``: a VTK frame every that many levels (0 = none)."""

    directory: str = "oedometer_out"
    vtk_every: int = Field(0, ge=0)
    checkpoint: bool = True


class OedometerConfig(ConfigModel):
    """A virtual oedometer test (SPEC C5); sections as the TOML tables of the same names."""

    name: str = "oedometer"
    sample: SampleConfig = SampleConfig()
    material: MaterialConfig = MaterialConfig()
    loading: LoadingConfig = LoadingConfig()
    breakage: BreakageConfig = BreakageConfig()
    output: OutputConfig = OutputConfig()

    def wall_speed(self) -> float:
        """Cap of the platen speed [m/s]: 0.005 m/s × d_n/2.5 mm (Ch. V §4) unless given."""
        if self.loading.max_wall_speed is not None:
            return self.loading.max_wall_speed
        return 0.005 * self.sample.nominal_diameter / 2.5e-3

    def reference_expansion_time(self) -> float:
        """Duration of ``expansion_steps`` reduced steps at the initial sample's step [s].

        ``expansion_steps · dynamic_dt_factor · dt_safety · (d_min/2) sqrt(ρ/E)``, ``d_min``
        the smallest size of the grading (Table V.2): the P-wave step of the smallest initial
        ball, so it scales with d_n (the rule of the shipped configs' ``expansion_time``).
        """
        b, m = self.breakage, self.material
        d_min = self.sample.grading()[0]
        return b.expansion_steps * b.dynamic_dt_factor * m.dt_safety * 0.5 * d_min * math.sqrt(m.density / m.young)

    def strength_law(self) -> WeibullStrength:
        if self.breakage.q_s is not None:
            q0 = self.breakage.q_s
        else:
            row = _row(self.sample.nominal_diameter)
            if row is None:
                raise InputError("no Table V.2 row: set breakage.q_s", field="breakage.q_s")
            q0 = row.q_s
        return WeibullStrength(q0, self.sample.nominal_diameter, self.breakage.weibull_modulus)

    def levels(self) -> np.ndarray:
        """Stress levels after the pre-compression [Pa]: k·increment up to ``final_stress``."""
        lo, inc, hi = self.loading.precompression, self.loading.increment, self.loading.final_stress
        k0 = int(math.floor(lo / inc)) + 1
        k1 = int(math.floor(hi / inc + 1e-9))
        lv = inc * np.arange(k0, k1 + 1)
        return lv if lv.size else np.array([hi])


@dataclass(frozen=True)
class OedometerResult:
    """Result of :meth:`OedometerTest.run`.

    Attributes
    ----------
    record : CompressionRecord
        σ_v [Pa], e [-], ε_v [-] after every step (origin ``"simulation"``).
    curve : DataFrame
        One row per step: ``sigma_v`` (measured on the platen), ``target``, ``eps_v``, ``e``,
        ``height`` [m], ``n_particles``, ``mass`` [kg], ``solid_volume`` [m³],
        ``broken`` (at that step), ``broken_total``, ``waves``, ``steps``, ``sim_time`` [s],
        ``wall_time`` [s], ``dt`` [s], ``d_min`` [m], ``unbalanced``, ``settled`` (False where the
        step ran out of ``loading.max_level_time`` before reaching its stress and balance).
    gradation : DataFrame
        ``level, sigma_v, size, passing_mass, passing_count`` [%].
    cn : DataFrame
        ``level, sigma_v, cn, fraction_number, fraction_mass``.
    particle_stress : DataFrame
        ``level, sigma_v, d_lo, d_hi, d_mid, n, p, q, q_oct, sigma1, sigma_fm, q_s, q_m``
        (means over spheres with CN > 1 in each size class [Pa]).
    diameters : ndarray
        Final sphere diameters [m].
    config : OedometerConfig
    """

    record: CompressionRecord
    curve: pd.DataFrame
    gradation: pd.DataFrame
    cn: pd.DataFrame
    particle_stress: pd.DataFrame
    diameters: np.ndarray
    config: OedometerConfig
    events: list = field(default_factory=list)

    def plot(self, ax=None, *, scale: str = "loglog"):
        """The NCL, log e against log σ_v (Fig. V.12b)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        c = self.curve
        ax.plot(c["sigma_v"] / 1e6, c["e"], "o-", ms=3, label=self.config.name)
        if scale == "loglog":
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_xlabel(r"$\sigma_v$ [MPa]")
        ax.set_ylabel("e [-]")
        ax.legend()
        return ax

    def write(self, directory) -> list[Path]:
        """CSV tables, the final diameters and a JSON summary into ``directory`` (see :func:`read_result`)."""
        from rockfill.atomic import atomic_write_text
        from rockfill.report.output import write_csv, write_json

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        out = [write_csv(d / f"{k}.csv", getattr(self, k)) for k in ("curve", "gradation", "cn", "particle_stress")]
        # full precision: the fractal fits and size counts of a finished run are redone from it
        out.append(atomic_write_text(d / "diameters.csv", pd.DataFrame(dict(diameter=self.diameters)).to_csv(
            index=False, float_format="%.17g")))
        if self.events:
            from rockfill.breakage.processor import events_table

            out.append(write_csv(d / "events.csv", events_table(self.events)))
        out.append(write_json(d / "summary.json", dict(config=self.config.model_dump(), curve=self.curve,
                                                       n_events=len(self.events))))
        return out


# --------------------------------------------------------------------------- per-step measures
def _sieves(d_lo, d_hi, n=40):
    return np.geomspace(d_lo, d_hi, n)


def gradation_rows(level, sigma, d, mass, sieves) -> list[dict]:
    from rockfill.lab.gradation import Gradation

    gm = Gradation.from_particles(d, mass, sizes=sieves, by="mass")
    gc = Gradation.from_particles(d, sizes=sieves, by="count")
    return [dict(level=level, sigma_v=sigma, size=float(s), passing_mass=float(a), passing_count=float(b))
            for s, a, b in zip(sieves, gm.passing, gc.passing)]


def cn_rows(level, sigma, cn, mass) -> list[dict]:
    out = []
    for k in range(int(cn.max()) + 1 if cn.size else 0):
        sel = cn == k
        out.append(dict(level=level, sigma_v=sigma, cn=k, fraction_number=float(sel.mean()),
                        fraction_mass=float(mass[sel].sum() / mass.sum())))
    return out


def stress_rows(level, sigma, st, q_s, law: WeibullStrength, edges) -> list[dict]:
    d = st.diameter
    ok = st.cn > 1
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = ok & (d >= lo) & (d < hi)
        if not sel.any():
            continue
        mid = math.sqrt(lo * hi)
        out.append(dict(level=level, sigma_v=sigma, d_lo=lo, d_hi=hi, d_mid=mid, n=int(sel.sum()),
                        p=float(st.p[sel].mean()), q=float(st.q[sel].mean()), q_oct=float(st.q_oct[sel].mean()),
                        sigma1=float(st.sigma1[sel].mean()), sigma_fm=float(st.fmax_d2[sel].mean()),
                        q_s=float(q_s[sel].mean()), q_m=float(law.mean(mid))))
    return out


# --------------------------------------------------------------------------- the test
class OedometerTest:
    """Virtual oedometer test (SPEC C5). See the module docstring.

    Parameters
    ----------
    config : OedometerConfig

    Examples
    --------
    >>> cfg = OedometerConfig(sample=SampleConfig(n_balls=40, container_diameter=12e-3))
    >>> OedometerTest(cfg).config.wall_speed()
    0.005
    """

    def __init__(self, config: OedometerConfig):
        if not isinstance(config, OedometerConfig):
            raise InputError("not an OedometerConfig", source="OedometerTest", value=type(config).__name__)
        self.config = config
        self.scene: Scene | None = None
        self.processor: BreakageProcessor | None = None

    # ------------------------------------------------------------------ building
    def _generate(self):
        sc = self.config.sample
        rng = np.random.default_rng(sc.seed)
        lo, hi = sc.grading()
        rc = 0.5 * sc.diameter()
        d = rng.uniform(lo, hi, sc.n_balls)
        r = np.sort(0.5 * d)[::-1]
        vol = 4.0 / 3.0 * math.pi * (r ** 3).sum()
        h = vol / (self.config.loading.deposit_packing * math.pi * rc * rc) + 2 * hi
        pos = np.zeros((r.size, 3))
        placed = 0
        for k, rk in enumerate(r):
            for _ in range(20000):
                rr = (rc - rk) * math.sqrt(rng.random())
                t = 2 * math.pi * rng.random()
                x = np.array([rr * math.cos(t), rr * math.sin(t), rng.uniform(rk, h - rk)])
                if placed == 0 or np.all(((pos[:placed] - x) ** 2).sum(1) >= (r[:placed] + rk) ** 2):
                    break
            else:
                h += 2 * hi  # too dense: grow the column and go on
                x = np.array([0.0, 0.0, h - rk])
            pos[k] = x
            placed += 1
        return pos, r, rc

    def deposit_key(self) -> str:
        """Hash of what the deposition and pre-compression depend on (the cache file name)."""
        import hashlib

        c = json.loads(self.config.model_dump_json())
        for k in ("increment", "final_stress"):
            c["loading"].pop(k)
        c = dict(version=_DEPOSIT_VERSION, sample=c["sample"], material=c["material"], loading=c["loading"])
        return hashlib.sha256(json.dumps(c, sort_keys=True).encode()).hexdigest()[:16]

    def build(self, *, cache=None) -> Scene:
        """Deposit the sample, restore friction, pre-compress it; returns the scene.

        ``cache``: a folder; a pre-compressed sample built before with the same sample,
        material and loading settings (:meth:`deposit_key`) is loaded from it, bit for bit,
        instead of being deposited again; a new one is saved there.
        """
        if cache is not None:
            path = Path(cache) / f"deposit_{self.deposit_key()}"
            if (path.with_suffix(".json")).exists() and path.with_suffix(".npz").exists():
                meta = json.loads(path.with_suffix(".json").read_text())
                self.scene = load_checkpoint(path.with_suffix(".npz"))
                self._rc, self._area, self._top, self.deposit_time = (meta["rc"], meta["area"], meta["top"],
                                                                      meta["deposit_time"])
                return self.scene
        self._deposit()
        if cache is not None:
            from rockfill.atomic import atomic_write_text

            Path(cache).mkdir(parents=True, exist_ok=True)
            save_checkpoint(self.scene, path.with_suffix(".npz"))
            atomic_write_text(path.with_suffix(".json"), json.dumps(dict(rc=self._rc, area=self._area, top=self._top,
                                                                         deposit_time=self.deposit_time)))
        return self.scene

    def _deposit(self):
        c = self.config
        m = c.material
        pos, r, rc = self._generate()
        self._rc = rc
        ball0 = Material(m.young, m.poisson, m.density, 0.0, name="ball (deposition)")
        wall = Material(m.wall_young, m.wall_poisson, m.density, m.wall_friction_angle, name="wall")
        s = Scene([ball0, wall], HertzMindlinLaw(), gravity=(0, 0, -c.loading.deposit_gravity), damping=m.damping,
                  dt_safety=m.dt_safety)
        s.add_spheres(pos, r, 0)
        s.add_wall(disc((0, 0, 0), (0, 0, 1), rc, material=1, name="bottom"))
        s.add_wall(cylinder((0, 0, 0), (0, 0, 1), rc, material=1, name="cylinder"))
        s.dt = m.dt_safety * s.critical_timestep()
        self.scene = s
        # deposition: until the kinetic energy is a small fraction of the potential drop
        g = c.loading.deposit_gravity
        e_ref = float((s.particles.mass * g * r).sum())
        t_end = c.loading.deposit_max_time
        while s.time < t_end:
            s.run(500)
            # settled enough once resting on each other (≥ 2 contacts per ball on average)
            # and slow; the pre-compression servo does the rest
            n_c = s.contacts.fn.size + s.wall_contacts.fn.size
            if n_c >= s.particles.n and s.kinetic_energy_now() < c.loading.deposit_energy_ratio * e_ref:
                break
        self.deposit_time = s.time
        set_material(s, 0, Material(m.young, m.poisson, m.density, m.friction_angle, name="ball"))
        s.gravity[:] = 0.0
        p = s.particles
        ztop = float((p.pos[:, 2] + p.radius).max())
        area = math.pi * rc * rc
        self._area = area
        self._top = s.add_wall(disc((0, 0, ztop + 0.05 * float(p.radius.min())), (0, 0, -1), rc, material=1,
                                    servo=Servo(c.loading.precompression, area, c.wall_speed(), c.loading.servo_gain),
                                    name="top"))
        # the thesis caps the speed of the loading steps only: pre-compress faster
        servo = s.walls[self._top].servo
        servo.max_speed = c.wall_speed() * c.loading.precompression_speed_factor
        self._settle(c.loading.precompression)
        servo.max_speed = c.wall_speed()

    # ------------------------------------------------------------------ measures
    def sigma_top(self) -> float:
        s = self.scene
        w = s.wall_arrays
        return float(-(w.force[self._top] @ w.axis[self._top])) / self._area

    def height(self) -> float:
        return float(self.scene.wall_arrays.point[self._top, 2])

    def void_ratio(self) -> float:
        p = self.scene.particles
        return void_ratio_cylinder(p.pos, p.radius, self._rc, 0.0, self.height())

    def _settle(self, target):
        """Run with the servo at ``target`` until the stress is reached and the pack balanced."""
        s = self.scene
        lc = self.config.loading
        s.walls[self._top].servo.target_stress = float(target)
        t0 = s.time
        while True:
            s.run(lc.check_every)
            err = abs(self.sigma_top() - target) / target
            if err < lc.stress_tolerance and unbalanced_force_ratio(s) < lc.unbalanced_tolerance:
                return True
            if s.time - t0 > lc.max_level_time:
                return False

    # ------------------------------------------------------------------ run
    def _new_processor(self, d50):
        b = self.config.breakage
        st = BreakageSettings(criterion=b.criterion, m_s=b.m_s, m_t=b.resolved_m_t(),
                              d_limit=comminution_limit(d50, b.d_limit_factor), expansion_steps=b.expansion_steps,
                              initial_fraction=b.initial_fraction, dynamic_dt_factor=b.dynamic_dt_factor,
                              critical_unbalanced=b.critical_unbalanced, max_dynamic_time=b.max_dynamic_time,
                              quiet_time=b.quiet_time,
                              detect_every=b.detect_every, expansion_every=b.expansion_every,
                              expansion_time=b.expansion_time,
                              density_scaling=b.density_scaling)
        dt_target = b.target_dt if b.density_scaling else None
        return BreakageProcessor(self.scene, self.config.strength_law(), st, rng=self.config.sample.seed + 7919,
                                 dt_target=dt_target)

    def _measure(self, k, target, rows, extra):
        s = self.scene
        p = s.particles
        c = self.config
        d = 2.0 * p.radius
        true_mass = c.material.density * 4.0 / 3.0 * math.pi * p.radius ** 3
        sigma = self.sigma_top()
        h = self.height()
        e = self.void_ratio()
        ss = compute_sphere_stresses(s)
        rows["curve"].append(dict(level=k, target=target, sigma_v=sigma, eps_v=(self._h0 - h) / self._h0, e=e,
                                  height=h, n_particles=p.n, mass=float(true_mass.sum()),
                                  solid_volume=float(4.0 / 3.0 * math.pi * (p.radius ** 3).sum()),
                                  d_min=float(d.min()), dt=float(s.dt), unbalanced=unbalanced_force_ratio(s),
                                  sim_time=s.time, **extra))
        rows["gradation"] += gradation_rows(k, sigma, d, true_mass, self._sieves)
        rows["cn"] += cn_rows(k, sigma, ss.state.cn, true_mass)
        rows["particle_stress"] += stress_rows(k, sigma, ss.state, p.strength, c.strength_law(), self._edges)

    def _vtk(self, k):
        from rockfill.dem.io.vtk import VtkSeriesWriter, cylinder_surface, disc_surface

        if self._vtk_writer is None:
            self._vtk_writer = VtkSeriesWriter(Path(self.config.output.directory) / "vtk", "oedometer",
                                               resume=True)
        s = self.scene
        p = s.particles
        gen = self.processor.generations() if self.processor else np.zeros(p.n, np.int64)
        h = self.height()
        self._vtk_writer.write(s.time, p.pos, p.radius, velocities=p.vel,
                               fields=dict(generation=gen, strength=p.strength),
                               walls=[cylinder_surface((0, 0, 0.5 * h), (0, 0, 1), self._rc, h),
                                      disc_surface((0, 0, 0), (0, 0, 1), self._rc),
                                      disc_surface((0, 0, h), (0, 0, -1), self._rc)])

    def run(self, *, checkpoint=None, resume: bool = False, progress=None, max_levels: int | None = None,
            deposit_cache=None) -> OedometerResult:
        """Run the test.

        Parameters
        ----------
        checkpoint : str or Path, optional
            Folder for ``scene.npz`` + ``state.json``, written after every level.
        resume : bool
            Continue from the checkpoint in ``checkpoint`` (same config).
        progress : callable, optional
            ``progress(row_dict)`` after every level.
        max_levels : int, optional
            Stop after that many load levels (for tests and interrupted runs).
        deposit_cache : str or Path, optional
            Folder of pre-compressed samples (:meth:`build`); runs that differ only in
            breakage, increments or final stress share one deposition.
        """
        c = self.config
        self._vtk_writer = None
        ck = None if checkpoint is None else Path(checkpoint)
        levels = c.levels()
        rows = dict(curve=[], gradation=[], cn=[], particle_stress=[])
        start = 0
        t_wall0 = _time.perf_counter()
        if resume:
            if ck is None or not (ck / "state.json").exists():
                raise InputError("no checkpoint to resume from", source=str(ck), field="checkpoint")
            meta = json.loads((ck / "state.json").read_text())
            # where and how often files are written is not part of the run, and the final
            # stress and particle cap only decide where it stops: levels are multiples of
            # the increment, so a run carried on to a higher stress or a larger cap is the
            # uninterrupted one
            changed = config_changes(meta["config"], c,
                                     ignore=("output", "loading.final_stress", "loading.max_particles"))
            if changed:
                raise InputError(f"checkpoint was written by another config (differs in {', '.join(changed)})",
                                 source=str(ck / "state.json"), field=changed[0])
            self.scene = load_checkpoint(ck / "scene.npz")
            self._rc, self._area, self._top, self._h0 = meta["rc"], meta["area"], meta["top"], meta["h0"]
            self._sieves, self._edges = np.array(meta["sieves"]), np.array(meta["edges"])
            rows = meta["rows"]
            start = meta["next_level"]
            self.processor = None
            if c.breakage.enabled:
                self.processor = self._new_processor(1.0)
                self.processor.load_state_dict(meta["processor"])
                self.processor.settings = BreakageSettings(**meta["settings"])
            self.scene.dt = meta["dt"]
        else:
            self.build(cache=deposit_cache)
            p = self.scene.particles
            d0 = 2.0 * p.radius
            d50 = float(np.median(d0))
            self._h0 = self.height()
            self.processor = self._new_processor(d50) if c.breakage.enabled else None
            dl = comminution_limit(d50, c.breakage.d_limit_factor)
            self._sieves = _sieves(dl * 0.9, d0.max() * 1.0001)
            self._edges = np.geomspace(dl * 0.9, d0.max() * 1.0001, 13)
            self._measure(0, c.loading.precompression, rows, dict(broken=0, broken_total=0, waves=0, settled=True,
                                                                  steps=0, wall_time=0.0,
                                                                  **dict.fromkeys(_PHASES, 0)))
        for k in range(start, levels.size):
            if max_levels is not None and k - start >= max_levels:
                break
            target = float(levels[k])
            n0 = self.scene.step_count
            tw = _time.perf_counter()
            broken = waves = 0
            ph = dict.fromkeys(_PHASES, 0)
            while True:
                w0, k0 = _time.perf_counter(), self.scene.step_count
                settled = self._settle(target)
                ph["steps_load"] += self.scene.step_count - k0
                ph["wall_load"] += _time.perf_counter() - w0
                if self.processor is None:
                    break
                rep = self.processor.process()
                broken += rep.broken
                waves += rep.waves
                for name in _PHASES[2:]:
                    ph[name] += getattr(rep, name)
                if rep.broken == 0:
                    break
            total = self.processor.total_broken if self.processor else 0
            self._measure(k + 1, target, rows, dict(broken=broken, broken_total=total, waves=waves, settled=settled,
                                                    steps=self.scene.step_count - n0,
                                                    wall_time=_time.perf_counter() - tw, **ph))
            if c.output.vtk_every and (k + 1) % c.output.vtk_every == 0:
                self._vtk(k + 1)
            if ck is not None:
                self._save(ck, k + 1, rows)
            if progress is not None:
                progress(rows["curve"][-1])
            if c.loading.max_particles is not None and self.scene.particles.n >= c.loading.max_particles:
                break
        return self._result(rows)

    def _save(self, ck: Path, next_level, rows):
        from rockfill.atomic import atomic_write_text
        from rockfill.report.output import to_jsonable

        ck.mkdir(parents=True, exist_ok=True)
        save_checkpoint(self.scene, ck / "scene.npz")
        meta = dict(config=json.loads(self.config.model_dump_json()), next_level=next_level, rc=self._rc,
                    area=self._area, top=self._top, h0=self._h0, sieves=self._sieves.tolist(),
                    edges=self._edges.tolist(), rows=rows, dt=self.scene.dt,
                    processor=None if self.processor is None else self.processor.state_dict(),
                    settings=None if self.processor is None else self.processor.settings.__dict__)
        atomic_write_text(ck / "state.json", json.dumps(to_jsonable(meta)))

    def _result(self, rows) -> OedometerResult:
        curve = pd.DataFrame(rows["curve"])
        rec = CompressionRecord(self.config.name, curve["sigma_v"].to_numpy(), curve["e"].to_numpy(),
                                curve["eps_v"].to_numpy(), origin="simulation",
                                meta=dict(nominal_diameter=self.config.sample.nominal_diameter,
                                          criterion=self.config.breakage.criterion if self.config.breakage.enabled
                                          else "none"))
        return OedometerResult(rec, curve, pd.DataFrame(rows["gradation"]), pd.DataFrame(rows["cn"]),
                               pd.DataFrame(rows["particle_stress"]), 2.0 * self.scene.particles.radius.copy(),
                               self.config, list(self.processor.events) if self.processor else [])


def read_result(directory) -> OedometerResult:
    """An :class:`OedometerResult` from the folder :meth:`OedometerResult.write` filled.

    The final diameters come from ``diameters.csv``, or for runs written before it existed
    from the checkpoint's ``scene.npz`` (``checkpoint/`` beside the tables, as the studies
    and the benchmark write it). The event log is not read back (``events`` is empty).
    """
    d = Path(directory)
    need = [d / f"{k}.csv" for k in ("curve", "gradation", "cn", "particle_stress")] + [d / "summary.json"]
    for f in need:
        if not f.exists():
            raise InputError("not a finished oedometer run", source=str(d), field=f.name, value="missing")
    cfg = OedometerConfig.model_validate(json.loads((d / "summary.json").read_text())["config"])
    tab = {f.stem: pd.read_csv(f, comment="#") for f in need[:4]}
    if (d / "diameters.csv").exists():
        diam = pd.read_csv(d / "diameters.csv")["diameter"].to_numpy()
    elif (d / "checkpoint" / "scene.npz").exists():
        with np.load(d / "checkpoint" / "scene.npz") as z:
            diam = 2.0 * z["p_radius"]
    else:
        raise InputError("no final diameters", source=str(d), field="diameters.csv", value="missing",
                         allowed="diameters.csv or checkpoint/scene.npz")
    c = tab["curve"]
    rec = CompressionRecord(cfg.name, c["sigma_v"].to_numpy(), c["e"].to_numpy(), c["eps_v"].to_numpy(),
                            origin="simulation", meta=dict(nominal_diameter=cfg.sample.nominal_diameter,
                                                           criterion=cfg.breakage.criterion if cfg.breakage.enabled
                                                           else "none"))
    return OedometerResult(rec, c, tab["gradation"], tab["cn"], tab["particle_stress"], np.asarray(diam, float), cfg)


def run_oedometer(config: OedometerConfig, **kwargs) -> OedometerResult:
    """``OedometerTest(config).run(**kwargs)``."""
    return OedometerTest(config).run(**kwargs)
