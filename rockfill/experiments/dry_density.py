"""The virtual dry density test by surface vibration (SPEC C6, thesis Ch. III §5.1, Fig. III.7).

``DryDensityTest(config).run() → DryDensityResult``: spheres drawn from a gradation (every
particle finer than 5 mm a 5 mm ball, the thesis's replacement of the fines) are poured under
gravity into a rigid mould (303 × 418 mm for d_M = 60 mm, scaled by ``f = d_M/60 mm``); a
plate loaded with the vibrator's static pressure (14 kPa × f) is laid on the surface and, once
the sample rests under it, vibrated as ``Z(t) = A sin(ωt + φ₀)`` (A = 2 mm × f, ω = 100π,
φ₀ = π/2) for 1 min; then it rests again and the dry density is the solid mass over the
volume under the plate. Linear contacts (E = 60 MPa, ν = 0.45, 2680 kg/m³).

The plate is a dead load (:class:`rockfill.dem.DeadLoad`: a body of mass ``M`` pushed by
``p·A``, by default its own weight) carrying the vibration (:class:`rockfill.dem.Vibration`):
the stroke is imposed, as in the thesis, and the pressure is the mean push of the plate
over a cycle, as under a vibrating hammer; the plate can lift off the sample.

Records: the poured density (solid fraction of the poured sample below its top layer), the
density under the plate at rest before and after the vibration (the lab's ρ_dm and ρ_dM
correspond to the poured and the vibrated state), Thornton's Z_m (Eq. III.3), and the
compaction history (plate height and density every few cycles).

Room: experiments, the dry density test. May touch :mod:`rockfill.dem`, :mod:`rockfill.lab`
(gradations and densities, pure functions), :mod:`rockfill.config`, :mod:`.packing` and
:mod:`.dry_density_config`.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.config import coerce_config, json_digest
from rockfill.dem import DeadLoad, LinearLaw, Material, Scene, Vibration, cylinder, disc, load_checkpoint, \
    save_checkpoint
from rockfill.dem.measure import solid_volumes_in_cylinder
from rockfill.dem.measure.coordination import mechanical_coordination_number
from rockfill.dem.measure.interactions import count_scene_contacts
from rockfill.errors import InputError
from rockfill.experiments.dry_density_config import BUILTIN_GRADATIONS, DryDensityConfig
from rockfill.experiments.packing import place_in_cylinder
from rockfill.lab.density import RHO_W, void_ratio
from rockfill.lab.gradation import Gradation, curvature_coefficient, read_gradations, uniformity_coefficient

__all__ = ["DryDensityResult", "DryDensityTest", "gradation_from_spec", "sizes_from_gradation"]

#: bump when the pouring changes (invalidates cached samples)
_DEPOSIT_VERSION = 1


def _builtin_table() -> Path:
    return Path(str(resources.files("rockfill") / "data" / "examples" / "gradations_synthetic.csv"))


def gradation_from_spec(spec: str) -> Gradation:
    """A built-in H-gradation by name (``"H10"`` … ``"H100"``, synthetic) or ``"FILE.csv:COLUMN"``."""
    if ":" in spec and not spec.upper() in BUILTIN_GRADATIONS:
        path, _, column = spec.rpartition(":")
    else:
        path, column = str(_builtin_table()), spec
    if not Path(path).exists():
        raise InputError("no such gradation file", source=path, field="sample.gradation", value=spec,
                         allowed=f"{', '.join(BUILTIN_GRADATIONS)} or FILE.csv:COLUMN")
    grads = {g.name: g for g in read_gradations(path)}
    if column not in grads:
        raise InputError("no such gradation", source=Path(path).name, field="sample.gradation", value=column,
                         allowed=", ".join(grads))
    return grads[column]


def sizes_from_gradation(grad: Gradation, solid_volume: float, fines_size: float,
                         rng: np.random.Generator) -> np.ndarray:
    """Sphere diameters [m] whose volumes follow ``grad`` by mass, the fines replaced.

    Every sieve interval above ``fines_size`` receives its share of ``solid_volume`` as
    diameters drawn uniformly between its sieves, one after the other until the share is
    filled (the last one kept if it brings the class closer to its share); everything finer
    than ``fines_size`` becomes balls of ``fines_size`` of the same total volume (Ch. III §5.1).
    The classes are drawn from the largest down; the result is sorted from large to small.
    """
    if not solid_volume > 0:
        raise InputError("must be > 0", field="solid_volume", value=solid_volume)
    d_max = grad.d_max
    if fines_size >= d_max:
        raise InputError("fines_size must be below the gradation's d_max", field="sample.fines_size",
                         value=fines_size, allowed=f"< {d_max:g} m")
    p_f = float(grad.passing_at(fines_size))
    edges = np.concatenate([[fines_size], grad.sizes[(grad.sizes > fines_size) & (grad.sizes < d_max)], [d_max]])
    out = []
    for lo, hi in zip(edges[-2::-1], edges[:0:-1]):
        share = (float(grad.passing_at(hi)) - float(grad.passing_at(lo))) / 100.0 * solid_volume
        got = 0.0
        while share - got > 0:
            d = rng.uniform(lo, hi)
            v = math.pi / 6.0 * d ** 3
            if got + v - share > share - got:  # one more overshoots by more than it fills
                break
            out.append(d)
            got += v
    v_f = p_f / 100.0 * solid_volume
    n_f = int(round(v_f / (math.pi / 6.0 * fines_size ** 3)))
    out += [fines_size] * n_f
    d = np.sort(np.array(out))[::-1]
    return d


@dataclass
class DryDensityResult:
    """What a dry density test gives.

    Attributes
    ----------
    summary : dict
        ``rho_d_poured``, ``rho_d_static``, ``rho_d_vibrated`` [kg/m³], their void ratios,
        ``z_m`` (Eq. III.3, after the vibration), sample and mould sizes, counts, times.
    history : DataFrame
        One row per ``record_every`` cycles: ``cycle``, ``time`` [s], ``plate_height`` [m] (the
        loaded body's mean, without the stroke), ``rho_d`` [kg/m³] under that height, the plate's
        mean, least and largest push ``plate_force_mean``, ``plate_force_min``,
        ``plate_force_max`` [N], ``kinetic_energy`` [J] at the row's end.
    diameters : ndarray
        The spheres' diameters [m].
    config : DryDensityConfig
    """

    summary: dict
    history: pd.DataFrame
    diameters: np.ndarray
    config: DryDensityConfig

    def write(self, out) -> list[Path]:
        """``summary.json``, ``history.csv``, ``diameters.csv``, the compaction figure and ``density.html``."""
        from rockfill.report.output import save_figure, write_csv, write_json

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        files = [write_json(out / "summary.json", dict(self.summary, config=json.loads(self.config.model_dump_json()))),
                 write_csv(out / "history.csv", self.history),
                 write_csv(out / "diameters.csv", pd.DataFrame({"diameter [m]": self.diameters}))]
        fig = self.plot()
        files += save_figure(fig, out / "compaction")
        import matplotlib.pyplot as plt

        plt.close(fig)
        from rockfill.report.html import write_run_page

        files.append(write_run_page(out / "density.html", f"Dry density by vibration: {self.config.name}",
                                    self.summary, files, note="rockfill density run (thesis Ch. III §5.1)"))
        return files

    def plot(self):
        """Dry density against vibration time, the poured and static states marked."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        s = self.summary
        fig, ax = plt.subplots(figsize=(5.5, 4.0), constrained_layout=True)
        h = self.history
        ax.plot(h["time"], h["rho_d"] / 1e3, "-", label="under the vibrating plate")
        ax.axhline(s["rho_d_vibrated"] / 1e3, color="C1", ls="--", label="vibrated, at rest")
        ax.axhline(s["rho_d_static"] / 1e3, color="C2", ls=":", label="before the vibration")
        ax.axhline(s["rho_d_poured"] / 1e3, color="C3", ls="-.", label="poured")
        ax.set_xlabel("vibration time [s]")
        ax.set_ylabel("ρ_d [g/cm³]")
        ax.set_title(f"{s['gradation']}: d_M = {s['d_max'] * 1e3:g} mm, {s['n_particles']} spheres")
        ax.legend(fontsize=8)
        return fig


class DryDensityTest:
    """Virtual dry density test by surface vibration (SPEC C6). See the module docstring.

    Parameters
    ----------
    config : DryDensityConfig, mapping or None (the defaults)
    cache : str or Path, optional
        Folder of poured samples: a sample poured before with the same sample, material and
        run settings is loaded from it bit for bit instead of being poured again.
    """

    def __init__(self, config=None, *, cache=None):
        self.config: DryDensityConfig = coerce_config(DryDensityConfig, config, "DryDensityTest")
        self.cache = None if cache is None else Path(cache)
        self.gradation = gradation_from_spec(self.config.sample.gradation)
        self.d_max = float(self.gradation.d_max)
        f = self.config.scale(self.d_max)
        self.f = f
        self.rc = 0.5 * self.config.mould_diameter_for(self.d_max)
        self.mould_height = self.config.mould_height_for(self.d_max)
        if self.config.sample.fines_size >= self.rc:
            raise InputError("the fines do not fit the mould", field="sample.fines_size",
                             value=self.config.sample.fines_size, allowed=f"< {self.rc:g} m (mould radius)")
        self.scene: Scene | None = None
        self._plate: int | None = None

    # ------------------------------------------------------------------ sizes of the sample
    @property
    def area(self) -> float:
        return math.pi * self.rc * self.rc

    def diameters(self) -> np.ndarray:
        """The sample's sphere diameters [m] (seeded; the same as the poured ones)."""
        c = self.config.sample
        v_s = c.fill_solid_fraction * self.area * self.mould_height
        d = sizes_from_gradation(self.gradation, v_s, c.fines_size, np.random.default_rng(c.seed))
        if d.size > c.max_particles:
            raise InputError(f"the sample needs {d.size} spheres", field="sample.max_particles",
                             value=c.max_particles, allowed=f">= {d.size} (or a larger fines_size)")
        return d

    def _materials(self):
        m = self.config.material
        return [Material(m.young, m.poisson, m.density, m.friction_angle, name="particle"),
                Material(m.wall_young, m.poisson, m.density, m.wall_friction_angle, name="mould")]

    def pour_key(self) -> str:
        """Hash of what the poured sample depends on: the settings, the mould and the gradation's numbers."""
        c = json.loads(self.config.model_dump_json())
        g = self.gradation
        return json_digest(dict(version=_DEPOSIT_VERSION, sample=c["sample"], material=c["material"],
                                run={k: v for k, v in c["run"].items() if k != "threads"},
                                mould=[self.rc, self.mould_height, self.f],
                                gradation=[g.sizes.tolist(), g.passing.tolist()]), 16)

    # ------------------------------------------------------------------ phases
    def _energy_ref(self):
        p = self.scene.particles
        return float((p.mass * self.config.run.gravity * p.radius).sum())

    def _rest(self, max_time, plate=False):
        """Run until the kinetic energy is small (and the plate slow); returns (time taken, settled)."""
        s = self.scene
        e_ref = self._energy_ref()
        ratio = self.config.run.energy_ratio
        t0 = s.time
        d_min = float(2.0 * s.particles.radius.min())
        while s.time - t0 < max_time:
            s.run(500)
            n_c = s.contacts.fn.size + s.wall_contacts.fn.size
            slow = s.kinetic_energy_now() < ratio * e_ref and n_c >= s.particles.n
            if plate:
                # the plate within a thousandth of a small sphere per step-block of 500 steps
                v = abs(float(s.wall_arrays.velocity[self._plate, 2]))
                slow = slow and v * 500 * s.dt < 1e-3 * d_min
            if slow:
                return s.time - t0, True
        return s.time - t0, False

    def pour(self) -> Scene:
        """Pour the sample (or load it from the cache); returns the scene."""
        path = None if self.cache is None else self.cache / f"poured_{self.pour_key()}.npz"
        if path is not None and path.exists() and path.with_suffix(".json").exists():
            self.scene = load_checkpoint(path)
            self.scene.threads = self.config.run.threads
            meta = json.loads(path.with_suffix(".json").read_text())
            self.pour_time, self.pour_settled = float(meta["pour_time"]), bool(meta["settled"])
            return self.scene
        c = self.config
        d = self.diameters()
        r = 0.5 * d
        rng = np.random.default_rng(c.sample.seed + 1)
        v_s = float(np.sum(math.pi / 6.0 * d ** 3))
        h = v_s / (0.3 * self.area) + 2.0 * r.max()
        pos = place_in_cylinder(r, self.rc, h, rng, grow=2.0 * float(r.max()))
        s = Scene(self._materials(), LinearLaw(), gravity=(0, 0, -c.run.gravity),
                  damping=c.material.damping, dt_safety=c.material.dt_safety, threads=c.run.threads,
                  slabs=Scene.PORTABLE_SLABS)
        s.add_spheres(pos, r, 0)
        s.add_wall(disc((0, 0, 0), (0, 0, 1), self.rc, material=1, name="base"))
        s.add_wall(cylinder((0, 0, 0), (0, 0, 1), self.rc, material=1, name="mould"))
        s.dt = c.material.dt_safety * s.critical_timestep()
        self.scene = s
        self.pour_time, self.pour_settled = self._rest(c.run.deposit_max_time)
        if path is not None:
            from rockfill.atomic import atomic_write_text

            path.parent.mkdir(parents=True, exist_ok=True)
            save_checkpoint(s, path)
            atomic_write_text(path.with_suffix(".json"), json.dumps(dict(pour_time=self.pour_time,
                                                                         settled=self.pour_settled)))
        return s

    # ------------------------------------------------------------------ measures
    def solid_mass(self) -> float:
        p = self.scene.particles
        return float(self.config.material.density * np.sum(4.0 / 3.0 * math.pi * p.radius ** 3))

    def plate_height(self) -> float:
        """Height of the plate's loaded body above the base [m] (the stroke of the vibration taken off)."""
        s = self.scene
        # the plate's normal is -z: the stroke u moved it down by u
        return float(s.wall_arrays.point[self._plate, 2]) + s.wall_displacement_of_vibration(self._plate)

    def density_under(self, height: float) -> float:
        return self.solid_mass() / (self.area * height)

    def core_density(self, surface: float | None = None) -> float:
        """ρ_d of the sample below ``surface − d_M`` [kg/m³], from the solid volume inside that cylinder.

        ``surface``: the plate's height; ``None`` (the poured sample, no plate): the 99th
        percentile of the spheres' tops. The same measure for the poured, static and vibrated
        states, free of the loose top layer (the lab measures under the plate only).
        """
        p = self.scene.particles
        if surface is None:
            surface = float(np.percentile(p.pos[:, 2] + p.radius, 99.0))
        top = surface - self.d_max
        if top <= 2.0 * float(p.radius.max()):
            top = 0.5 * surface
        v = solid_volumes_in_cylinder(p.pos, p.radius, self.rc, 0.0, top).sum()
        return float(self.config.material.density * v / (self.area * top))

    def z_m(self) -> float:
        """Thornton's mechanical coordination number (Eq. III.3), sphere contacts only."""
        return mechanical_coordination_number(count_scene_contacts(self.scene, include_walls=False))

    def plate_force(self) -> float:
        s = self.scene
        return float(-s.wall_forces[self._plate] @ s.wall_arrays.axis[self._plate])

    # ------------------------------------------------------------------ run
    def _vibration(self) -> Vibration:
        v = self.config.vibration
        # Z(t) points up, the plate's normal down: the phase + π turns the one into the other
        return Vibration(v.amplitude * self.f, 2.0 * math.pi * v.frequency, v.phase + math.pi)

    def _load(self, damping=None) -> DeadLoad:
        c = self.config
        force = c.vibration.pressure * self.f * self.area
        mass = c.vibration.plate_mass if c.vibration.plate_mass is not None else force / c.run.gravity
        return DeadLoad(force, mass, damping)

    def _lay_plate(self):
        s = self.scene
        p = s.particles
        ztop = float((p.pos[:, 2] + p.radius).max())
        self._plate = s.add_wall(disc((0, 0, ztop + 0.01 * float(p.radius.min())), (0, 0, -1), self.rc, material=1,
                                      load=self._load(), name="plate"))

    def _sampler(self, every):
        """A recorder of the plate's push and height (stroke taken off) every ``every`` steps, summed per row."""
        acc = self._acc = dict(n=0, force=0.0, fmin=math.inf, fmax=-math.inf, height=0.0)

        def sample(scene):
            f = self.plate_force()
            acc["n"] += 1
            acc["force"] += f
            acc["fmin"] = min(acc["fmin"], f)
            acc["fmax"] = max(acc["fmax"], f)
            acc["height"] += self.plate_height()
        self.scene.add_recorder(sample, every=every)

    def _row(self, cycle, t):
        acc = self._acc
        n = acc["n"]
        h = acc["height"] / n if n else self.plate_height()
        row = dict(cycle=float(cycle), time=float(t), plate_height=h, rho_d=self.density_under(h),
                   plate_force_mean=acc["force"] / n if n else self.plate_force(),
                   plate_force_min=acc["fmin"] if n else self.plate_force(),
                   plate_force_max=acc["fmax"] if n else self.plate_force(),
                   kinetic_energy=float(self.scene.kinetic_energy_now()))
        acc.update(n=0, force=0.0, fmin=math.inf, fmax=-math.inf, height=0.0)
        return row

    def run(self, *, progress=None, checkpoint=None, resume: bool = False, vtk_dir=None,
            vtk_every: int | None = None) -> DryDensityResult:
        """Pour, lay the plate, vibrate, rest; returns the :class:`DryDensityResult`.

        Parameters
        ----------
        progress : callable, optional
            ``progress(row)`` after every history row.
        checkpoint : str or Path, optional
            Folder for ``scene.npz`` + ``state.json``, written once the plate rests and after
            every history row.
        resume : bool
            Go on from the checkpoint in ``checkpoint`` (same config).
        vtk_dir : str or Path, optional
            Folder of VTK frames for ParaView (spheres by size; mould and plate).
        vtk_every : int, optional
            A frame every that many history rows (default: every row).

        Notes
        -----
        The history's rows hold the means over their ``record_every`` cycles of the plate's
        push and of its body's height (sampled 24 times a cycle), and its least and largest
        push. While it vibrates the plate's body is undamped, so that its mean push over a
        cycle is its load (a damped body's is not: the damping takes ``λ|F − F_n|`` off one way
        going down and the other way going up); at rest before and after, it is damped as the
        spheres are.
        """
        c = self.config
        v = c.vibration
        ck = None if checkpoint is None else Path(checkpoint)
        t_wall = _time.perf_counter()
        period = 1.0 / v.frequency
        n_rows = int(math.ceil(v.duration / (v.record_every * period) - 1e-9))
        self._vtk = None
        self._vtk_resume = resume
        if resume:
            state = self._load_checkpoint(ck)
        else:
            self.pour()
            s = self.scene
            state = dict(summary=dict(rho_d_poured=self.core_density(), pour_time=self.pour_time,
                                      settled_poured=self.pour_settled), rows=[], row=0)
            self._lay_plate()
            rest, ok = self._rest(c.run.settle_max_time, plate=True)
            h = float(s.wall_arrays.point[self._plate, 2])
            state["summary"].update(rest_time_before=rest, settled_static=ok, rho_d_static=self.density_under(h),
                                    rho_d_core_static=self.core_density(h), height_static=h, z_m_static=self.z_m(),
                                    vibration_start=s.time)
            s.set_wall_load(self._plate, self._load(damping=0.0))
            s.set_wall_vibration(self._plate, self._vibration())
            self._acc = dict(n=0)
            state["rows"].append(self._row(0, 0.0))
            if ck is not None:
                self._save(ck, state)
        s = self.scene
        s.threads = c.run.threads
        self._sampler(max(1, int(round(period / s.dt / 24))))
        t_start = state["summary"]["vibration_start"]
        for k in range(state["row"], n_rows):
            t_end = t_start + min(v.duration, (k + 1) * v.record_every * period)
            n = int(round((t_end - s.time) / s.dt))
            if n > 0:
                s.run(n)
            cycle = min(v.duration / period, (k + 1) * v.record_every)
            state["rows"].append(self._row(cycle, s.time - t_start))
            state["row"] = k + 1
            if progress is not None:
                progress(state["rows"][-1])
            if vtk_dir is not None and (k + 1) % (vtk_every or 1) == 0:
                self._frame(vtk_dir)
            if ck is not None:
                self._save(ck, state)
        s.recorders.clear()
        s.set_wall_vibration(self._plate, None)
        s.set_wall_load(self._plate, self._load())
        rest, ok = self._rest(c.run.settle_max_time, plate=True)
        h = float(s.wall_arrays.point[self._plate, 2])
        sm = state["summary"]
        g_s = c.material.density / RHO_W
        d = 2.0 * s.particles.radius
        # a sieve just below the smallest sphere: the fines balls are one size, D10 inside them
        sieves = np.concatenate([[float(d.min()) * (1.0 - 1e-9)], np.unique(d)])
        sample = Gradation.from_particles(d, by="mass", sizes=sieves, name="sample")
        sm.update(rest_time_after=rest, settled_vibrated=ok, height_vibrated=h, rho_d_vibrated=self.density_under(h),
                  rho_d_core_vibrated=self.core_density(h), z_m=self.z_m(),
                  gradation=self.gradation.name, d_max=self.d_max, scale=self.f, mould_diameter=2.0 * self.rc,
                  mould_height=self.mould_height, n_particles=int(s.particles.n),
                  n_fines=int(np.count_nonzero(d <= c.sample.fines_size * (1 + 1e-12))),
                  solid_mass=self.solid_mass(), amplitude=v.amplitude * self.f, pressure=v.pressure * self.f,
                  plate_mass=float(s.walls[self._plate].load.mass), dt=float(s.dt), steps=int(s.step_count),
                  sim_time=float(s.time), wall_time=_time.perf_counter() - t_wall,
                  c_u=float(uniformity_coefficient(self.gradation)),
                  c_c=float(curvature_coefficient(self.gradation)),
                  c_u_sample=float(uniformity_coefficient(sample)), c_c_sample=float(curvature_coefficient(sample)))
        for name in ("poured", "static", "vibrated"):
            sm[f"e_{name}"] = float(void_ratio(sm[f"rho_d_{name}"], G_s=g_s))
        if not (sm["settled_poured"] and sm["settled_static"] and ok):
            import warnings

            warnings.warn(f"dry density test {c.name!r}: a rest ended at its time limit before the sample was at "
                          "rest (settled_* in the summary; run.deposit_max_time / run.settle_max_time)",
                          RuntimeWarning, stacklevel=2)
        if vtk_dir is not None:
            self._frame(vtk_dir)
        return DryDensityResult(sm, pd.DataFrame(state["rows"]), d, c)

    def _frame(self, vtk_dir):
        from rockfill.dem.io.vtk import VtkSeriesWriter, cylinder_surface, disc_surface

        if self._vtk is None:
            self._vtk = VtkSeriesWriter(Path(vtk_dir), "dry_density", resume=self._vtk_resume)
            if self._vtk_resume:
                self._vtk.truncate_after(self.scene.time)  # frames written after the checkpoint
        s = self.scene
        p = s.particles
        z = float(s.wall_arrays.point[self._plate, 2])
        self._vtk.write(s.time, p.pos, p.radius, velocities=p.vel, fields=dict(diameter=2.0 * p.radius),
                        walls=[cylinder_surface((0, 0, 0.5 * z), (0, 0, 1), self.rc, z),
                               disc_surface((0, 0, 0), (0, 0, 1), self.rc), disc_surface((0, 0, z), (0, 0, -1), self.rc)])

    def _save(self, ck: Path, state):
        from rockfill.atomic import atomic_write_text
        from rockfill.report.output import to_jsonable

        ck.mkdir(parents=True, exist_ok=True)
        save_checkpoint(self.scene, ck / "scene.npz")
        meta = dict(config=json.loads(self.config.model_dump_json()), plate=self._plate, state=state)
        atomic_write_text(ck / "state.json", json.dumps(to_jsonable(meta)))

    def _load_checkpoint(self, ck):
        from rockfill.config import config_changes

        if ck is None or not (ck / "state.json").exists():
            raise InputError("no checkpoint to resume from", source=str(ck / "state.json") if ck else None,
                             field="checkpoint", allowed="a folder a run wrote its checkpoint to")
        meta = json.loads((ck / "state.json").read_text())
        changed = config_changes(meta["config"], self.config, ignore=("run.threads",))
        if changed:
            raise InputError(f"checkpoint was written by another config (differs in {', '.join(changed)})",
                             source=str(ck / "state.json"), field=changed[0])
        self.scene = load_checkpoint(ck / "scene.npz")
        self._plate = int(meta["plate"])
        return meta["state"]
