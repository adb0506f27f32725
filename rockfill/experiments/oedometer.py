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

Modules (the experiments room, the virtual oedometer):

- :mod:`.oedometer_config`: :class:`OedometerConfig`, its sections and the Table V.2 lookup;
- :mod:`.oedometer_result`: :class:`OedometerResult`, its per-step row builders and
  :func:`read_result`;
- this module: :class:`OedometerTest` (deposition, pre-compression, loading steps with the
  breakage processor, checkpoints, deposit cache, VTK), :func:`run_oedometer`, and the names
  above re-exported. May touch :mod:`rockfill.dem`, :mod:`rockfill.breakage`,
  :mod:`rockfill.config`, :mod:`rockfill.records` and the two modules above.
"""

from __future__ import annotations

import json
import math
import time as _time
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.breakage.processor import BreakageProcessor, BreakageSettings, compute_sphere_stresses, \
    unbalanced_force_ratio
from rockfill.breakage.replacement import comminution_limit
from rockfill.config import config_changes, json_digest
from rockfill.dem import HertzMindlinLaw, Material, Scene, Servo, cylinder, disc, load_checkpoint, save_checkpoint
from rockfill.dem.measure import void_ratio_cylinder
from rockfill.dem.portable import cube, dot3
from rockfill.dem.resize import set_material
from rockfill.errors import InputError
# re-exported: the config, the result and its row builders were defined here before the split
from rockfill.experiments.oedometer_config import (
    BreakageConfig, LoadingConfig, MaterialConfig, OedometerConfig, OutputConfig, SampleConfig, processor_settings)
from rockfill.experiments.packing import place_in_cylinder
from rockfill.experiments.oedometer_result import (
    OedometerResult, cn_rows, gradation_rows, read_result, stress_rows)
from rockfill.records import CompressionRecord

#: per-level step counts and wall times [s] by phase (curve columns): loading, then Fig. V.8's states
_PHASES = ("steps_load", "wall_load", "steps_expansion", "wall_expansion", "steps_dynamic", "wall_dynamic",
           "steps_critical", "wall_critical", "detections")

#: bump when the deposition procedure changes (invalidates cached samples)
_DEPOSIT_VERSION = 1


# --------------------------------------------------------------------------- sieves of the gradation table
def _sieves(d_lo, d_hi, n=40):
    return np.geomspace(d_lo, d_hi, n)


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
        vol = 4.0 / 3.0 * math.pi * cube(r).sum()
        h = vol / (self.config.loading.deposit_packing * math.pi * rc * rc) + 2 * hi
        return place_in_cylinder(r, rc, h, rng, grow=2 * hi), r, rc

    def deposit_key(self) -> str:
        """Hash of what the deposition and pre-compression depend on (the cache file name)."""
        c = json.loads(self.config.model_dump_json())
        for k in ("increment", "final_stress"):
            c["loading"].pop(k)
        c = dict(version=_DEPOSIT_VERSION, sample=c["sample"], material=c["material"], loading=c["loading"])
        return json_digest(c, 16)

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
                  dt_safety=m.dt_safety, slabs=Scene.PORTABLE_SLABS)  # not the machine's core count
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
        return -dot3(w.force[self._top], w.axis[self._top]) / self._area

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
        st = processor_settings(b, d50)
        dt_target = b.target_dt if b.density_scaling else None
        return BreakageProcessor(self.scene, self.config.strength_law(), st, rng=self.config.sample.seed + 7919,
                                 dt_target=dt_target)

    def _measure(self, k, target, rows, extra):
        s = self.scene
        p = s.particles
        c = self.config
        d = 2.0 * p.radius
        true_mass = c.material.density * 4.0 / 3.0 * math.pi * cube(p.radius)
        sigma = self.sigma_top()
        h = self.height()
        e = self.void_ratio()
        ss = compute_sphere_stresses(s)
        rows["curve"].append(dict(level=k, target=target, sigma_v=sigma, eps_v=(self._h0 - h) / self._h0, e=e,
                                  height=h, n_particles=p.n, mass=float(true_mass.sum()),
                                  solid_volume=float(4.0 / 3.0 * math.pi * cube(p.radius).sum()),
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
        c = s.contacts
        # the force network of Fig. V.15: "strong" the contacts above the mean normal force
        strong = c.fn > c.fn.mean() if c.fn.size else np.zeros(0, bool)
        self._vtk_writer.write(s.time, p.pos, p.radius, velocities=p.vel,
                               fields=dict(generation=gen, strength=p.strength),
                               walls=[cylinder_surface((0, 0, 0.5 * h), (0, 0, 1), self._rc, h),
                                      disc_surface((0, 0, 0), (0, 0, 1), self._rc),
                                      disc_surface((0, 0, h), (0, 0, -1), self._rc)],
                               contacts=(c.i, c.j), contact_fields=dict(normal_force=c.fn, strong=strong))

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


def run_oedometer(config: OedometerConfig, **kwargs) -> OedometerResult:
    """``OedometerTest(config).run(**kwargs)``."""
    return OedometerTest(config).run(**kwargs)


__all__ = ["BreakageConfig", "LoadingConfig", "MaterialConfig", "OedometerConfig", "OedometerResult", "OedometerTest",
           "OutputConfig", "SampleConfig", "cn_rows", "gradation_rows", "read_result", "run_oedometer", "stress_rows"]
