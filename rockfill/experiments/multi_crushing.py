"""Virtual multi-particle crushing test (SPEC C4, thesis Ch. V §2, Table V.1).

A pack of rigid balls (75 of 7.76 mm) is poured under gravity, frictionless, into a 40 × 80 mm
cylinder; friction is restored, one ball is replaced by a bonded agglomerate of the same
diameter (487 balls of 0.8 mm, JCFPM bonds), and the top wall compresses the pack at 0.1 m/s
until 5 % of the agglomerate's bonds have broken (Cil & Alshibli 2014b, the thesis's failure
rule). At that moment the loads that the neighbours put on the agglomerate give its
coordination number CN, the contacts in strong force chains NSF and the stress indexes the
thesis compares (Fig. V.4): ``σ_Fm = F_max/d²`` (Eq. V.2) and, from the average stress of
Eq. V.1 over the particle's volume ``π d³/6``, ``p``, ``q``, ``q_oct`` and ``σ_1`` (Eqs.
V.3–V.5). Repeated over packs and replaced balls (the thesis: 314 agglomerates) they give
the CN histogram, the mean index per CN and the ``p``–``q`` failure states of Fig. V.5
(:mod:`.multi_crushing_study`).

Choices where the thesis is silent (each a config field or stated here):

* the agglomerate is the one YADE builds for the carving sphere of the replaced ball's
  diameter at the origin (487 balls, 1586 bonds with the default ``builder = "yade"``), then
  moved to the ball's centre, so that every configuration crushes the same particle;
* a neighbour is an outside body (rigid ball or wall); the contacts it makes with several
  surface balls are one contact of force their sum (:mod:`rockfill.dem.measure.groups`);
* strong force chains: a neighbour is in one when its normal force exceeds the mean normal
  force of the pack's contacts (Radjai et al. 1998), the agglomerate's neighbours counted
  once each;
* gravity stays on during the compression (the thesis switches it off only in Ch. V §4);
* the deposition ends when the pack is at rest (kinetic energy below a fraction of Σ m g R).

Usage::

    res = MultiParticleCrushingTest(MultiCrushingConfig()).run(progress=True)
    res.summary["cn"], res.summary["q"], res.history

Modules (the experiments room, multi-particle crushing):

- :mod:`.multi_crushing_config`: :class:`MultiCrushingConfig` and its sections;
- this module: :class:`DepositedPack`, :func:`deposit_pack`, :class:`MultiParticleCrushingTest`
  and :class:`MultiCrushingResult`;
- :mod:`.multi_crushing_study`: ensembles over packs and balls, Figs. V.4–V.5.

May touch :mod:`rockfill.dem`, :mod:`rockfill.breakage` (the agglomerate builders),
:mod:`rockfill.config`, :mod:`.packing` and the config module.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.atomic import atomic_savez
from rockfill.config import coerce_config, json_digest
from rockfill.errors import InputError
from rockfill.experiments.multi_crushing_config import MultiCrushingConfig
from rockfill.experiments.packing import place_in_cylinder

__all__ = ["DepositedPack", "MultiCrushingResult", "MultiParticleCrushingTest", "deposit_pack",
           "agglomerate_failure_state"]

#: bump when the deposition changes (invalidates cached packs)
_PACK_VERSION = 1

#: fraction of the failure rule's broken bonds from which the failure step is searched step by step
_REFINE_FROM = 0.5

_HISTORY = ("step", "time", "travel", "top_force", "vertical_stress", "tensile", "shear", "cn", "nsf",
            "fmax", "p", "q")


@dataclass(frozen=True)
class DepositedPack:
    """Rigid balls at rest in the container after the deposition, ordered by height.

    Attributes
    ----------
    positions : ndarray (n, 3)
        Centres [m], lowest first (``agglomerate.replaced`` counts in this order).
    radii : ndarray (n,)
        Radii [m].
    container_radius : float
        Cylinder radius [m]; its axis is the z axis, its base at ``z = 0``.
    deposit_time : float
        Simulated time of the deposition [s].
    steps : int
        Time steps of the deposition.
    """

    positions: np.ndarray
    radii: np.ndarray
    container_radius: float
    deposit_time: float
    steps: int

    @property
    def height(self) -> float:
        """Top of the highest ball [m]."""
        return float((self.positions[:, 2] + self.radii).max())

    def save(self, path) -> None:
        """Write atomically to ``path`` (.npz)."""
        atomic_savez(Path(path), positions=self.positions, radii=self.radii,
                     meta=np.array([self.container_radius, self.deposit_time, self.steps, _PACK_VERSION], float))

    @classmethod
    def load(cls, path) -> "DepositedPack":
        with np.load(Path(path), allow_pickle=False) as z:
            rc, t, steps, version = (float(x) for x in z["meta"])
            if int(version) != _PACK_VERSION:
                raise InputError("pack written by another version of the deposition", source=str(path),
                                 value=int(version), allowed=str(_PACK_VERSION))
            return cls(np.array(z["positions"]), np.array(z["radii"]), rc, t, int(steps))


def _pack_key(config: MultiCrushingConfig) -> str:
    c = json.loads(config.model_dump_json())
    data = dict(version=_PACK_VERSION, pack=c["pack"],
                rigid={k: c["rigid"][k] for k in ("density", "young", "poisson")},
                damping=c["run"]["damping"], dt_safety=c["run"]["dt_safety"])
    return json_digest(data, 16)


def deposit_pack(config: MultiCrushingConfig, *, cache=None) -> DepositedPack:
    """Pour ``pack.n_balls`` rigid balls into the container under gravity, frictionless (Ch. V §2.1).

    ``cache``: a folder; a pack deposited before with the same pack settings is read from it
    (``pack_<hash>.npz``) instead of being poured again, and a new one is saved there.
    """
    from rockfill.dem import LinearLaw, Material, Scene, cylinder, disc

    path = None
    if cache is not None:
        path = Path(cache) / f"pack_{_pack_key(config)}.npz"
        if path.exists():
            return DepositedPack.load(path)
    pk, m, r = config.pack, config.rigid, config.run
    rng = np.random.default_rng(pk.seed)
    rc = 0.5 * pk.container_diameter
    radius = 0.5 * pk.ball_diameter
    radii = np.full(pk.n_balls, radius)
    pos = place_in_cylinder(radii, rc, pk.container_height, rng, grow=pk.ball_diameter)
    # frictionless balls and walls while pouring, for a dense pack (the thesis's procedure)
    ball = Material(m.young, m.poisson, m.density, 0.0, name="rigid ball (deposition)")
    wall = Material(m.young, m.poisson, m.density, 0.0, name="wall (deposition)")
    s = Scene([ball, wall], LinearLaw(yade_wall=True), gravity=(0.0, 0.0, -pk.gravity), damping=r.damping,
              dt_safety=r.dt_safety, threads=1, slabs=Scene.PORTABLE_SLABS)
    s.add_spheres(pos, radii, 0)
    s.add_wall(disc((0, 0, 0), (0, 0, 1), rc, material=1, name="bottom"))
    s.add_wall(cylinder((0, 0, 0), (0, 0, 1), rc, max(pk.container_height, float(pos[:, 2].max()) + 2 * radius),
                        material=1, name="cylinder"))
    s.dt = r.dt_safety * s.critical_timestep()
    e_ref = float((s.particles.mass * max(pk.gravity, 1e-12) * radii).sum())
    while s.time < pk.deposit_max_time:
        s.run(500)
        n_c = s.contacts.fn.size + s.wall_contacts.fn.size
        if n_c >= s.particles.n and s.kinetic_energy_now() < pk.deposit_energy_ratio * e_ref:
            break
    p = s.particles
    order = np.lexsort((p.pos[:, 1], p.pos[:, 0], p.pos[:, 2]))
    pack = DepositedPack(np.array(p.pos[order]), np.array(p.radius[order]), rc, float(s.time), int(s.step_count))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        pack.save(path)
    return pack


def agglomerate_failure_state(scene, members, diameter: float) -> dict:
    """CN, NSF and the stress indexes of the agglomerate ``members`` now (Ch. V §2.2).

    Parameters
    ----------
    scene : Scene
    members : ndarray of bool (N,)
        The agglomerate's balls.
    diameter : float
        Particle diameter d [m]: ``V = π d³/6`` in Eq. V.1 and ``σ_Fm = F_max/d²`` (Eq. V.2).

    Returns
    -------
    dict
        ``cn``, ``cn_walls``, ``nsf``, ``fmax`` [N], ``sigma_fm``, ``p``, ``q``, ``q_oct``,
        ``sigma1``, ``sigma2``, ``sigma3`` [Pa] (compression positive), ``mean_normal_force``
        of the pack [N], and ``loads`` (the :class:`~rockfill.dem.measure.GroupLoads`).
    """
    from rockfill.dem.measure import compute_scene_group_loads

    g = compute_scene_group_loads(scene, members, volume=math.pi / 6.0 * diameter ** 3)
    c, w = scene.contacts, scene.wall_contacts
    outside = (~members[c.i]) & (~members[c.j])
    fn = np.concatenate([c.fn[outside], w.fn[~members[w.i]], g.neighbour_normal_force])
    fn = fn[fn > 0]
    mean_fn = float(fn.mean()) if fn.size else 0.0
    s1, s2, s3 = (float(x) for x in g.principal)
    fmax = g.max_normal_force()
    return dict(cn=g.coordination_number(), cn_walls=g.wall_contacts(), nsf=g.strong_contacts(mean_fn), fmax=fmax,
                sigma_fm=fmax / diameter ** 2, p=g.p, q=g.q, q_oct=g.q_oct, sigma1=s1, sigma2=s2, sigma3=s3,
                mean_normal_force=mean_fn, loads=g)


@dataclass
class MultiCrushingResult:
    """One multi-particle crushing test.

    Attributes
    ----------
    config : MultiCrushingConfig
    summary : dict
        Scalars of the test: the state at failure (``cn``, ``nsf``, ``sigma_fm``, ``p``, ``q``,
        ``q_oct``, ``sigma1`` … [Pa]) at the step at which the rule was reached, ``failed``
        (5 % of the bonds broke before ``max_travel``), the replaced ball and its height, bond counts, steps, wall time.
    history : DataFrame
        Every ``record_every`` steps and at the failure step: travel [m], top wall force [N],
        vertical stress [Pa], broken bonds by mode, the agglomerate's CN, NSF, F_max [N], p and
        q [Pa].
    neighbours : DataFrame
        The agglomerate's neighbours at failure: ``body`` (``ball`` or ``wall``), ``index`` (the
        ball's row in the pack, counted by height as ``agglomerate.replaced``; walls 0 bottom,
        1 cylinder, 2 top), force and point, normal force [N], ``strong``.
    breaks : DataFrame
        Every broken bond (step, time, mode, position).
    """

    config: MultiCrushingConfig
    summary: dict
    history: pd.DataFrame
    neighbours: pd.DataFrame
    breaks: pd.DataFrame = field(default_factory=pd.DataFrame)

    def write(self, out) -> list[Path]:
        """Tables (CSV), summary (JSON), the history figure and the page ``multi.html`` into folder ``out``."""
        import matplotlib.pyplot as plt

        from rockfill.report.output import save_figure, write_csv, write_json

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        files = [write_csv(out / "multi_history.csv", self.history),
                 write_csv(out / "multi_neighbours.csv", self.neighbours),
                 write_csv(out / "multi_breaks.csv", self.breaks),
                 write_json(out / "multi_summary.json", {"summary": self.summary,
                                                         "config": json.loads(self.config.model_dump_json())})]
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        self.plot(ax)
        files += save_figure(fig, out / "multi_history")
        plt.close(fig)
        from rockfill.report.html import write_run_page

        files.append(write_run_page(out / "multi.html", "Multi-particle crushing test", self.summary, files,
                                    note="rockfill multicrush run (thesis Ch. V §2, Table V.1)"))
        return [Path(f) for f in files]

    def plot(self, ax):
        """Vertical stress and the agglomerate's q against travel; broken bonds (two axes)."""
        h = self.history
        u = h["travel"] * 1e3
        ax[0].plot(u, h["vertical_stress"] / 1e6, label="σ_v of the top wall")
        ax[0].plot(u, h["q"] / 1e6, label="q of the agglomerate (Eq. V.4)")
        ax[0].plot(u, h["p"] / 1e6, label="p of the agglomerate (Eq. V.3)")
        ax[0].set_xlabel("top wall travel [mm]")
        ax[0].set_ylabel("stress [MPa]")
        ax[0].legend(fontsize=8)
        nb = self.summary["n_bonds"]
        ax[1].plot(u, 100 * (h["tensile"] + h["shear"]) / nb, label="broken bonds")
        ax[1].axhline(100 * self.config.run.failure_fraction, color="k", ls="--", lw=0.8, label="failure")
        ax[1].set_xlabel("top wall travel [mm]")
        ax[1].set_ylabel("broken bonds [% of initial]")
        ax[1].legend(fontsize=8)
        ax[0].set_title(f"CN = {self.summary['cn']}, NSF = {self.summary['nsf']}")


class MultiParticleCrushingTest:
    """One multi-particle crushing test described by a :class:`MultiCrushingConfig`.

    Parameters
    ----------
    config : MultiCrushingConfig or dict, optional
        Validated config, or a mapping validated here. Default: Table V.1.
    pack : DepositedPack, optional
        The deposited pack to use (default: deposited from ``config.pack``, or read from
        ``pack_cache``).
    pack_cache : path, optional
        Folder of deposited packs (:func:`deposit_pack`).
    """

    def __init__(self, config: MultiCrushingConfig | dict | None = None, *, pack: DepositedPack | None = None,
                 pack_cache=None):
        self.config = coerce_config(MultiCrushingConfig, config, "MultiParticleCrushingTest")
        self._pack = pack
        self._cache = pack_cache

    # -- building
    def pack(self) -> DepositedPack:
        if self._pack is None:
            self._pack = deposit_pack(self.config, cache=self._cache)
        return self._pack

    def replaced_ball(self) -> int:
        """Row (by height) of the ball that becomes the agglomerate."""
        a = self.config.agglomerate
        n = self.pack().positions.shape[0]
        if a.replaced is not None:
            if a.replaced >= n:
                raise InputError("no such ball in the pack", source="agglomerate", field="replaced",
                                 value=a.replaced, allowed=f"0..{n - 1}")
            return int(a.replaced)
        return int(np.random.default_rng(a.choice_seed).integers(n))

    def agglomerate(self):
        """The agglomerate, built at the origin for the rigid ball's diameter."""
        from rockfill.breakage.agglomerates import build_agglomerate, build_agglomerate_yade

        a, d = self.config.agglomerate, self.config.pack.ball_diameter
        if a.builder == "yade":
            agg = build_agglomerate_yade(d, a.ball_diameter, orientation=a.orientation, gamma_int=a.gamma_int)
        else:
            agg = build_agglomerate(d, a.ball_diameter, orientation=a.orientation, gamma_int=a.gamma_int)
        if agg.n_bonds == 0:
            raise InputError("agglomerate has no bonds", source="agglomerate", field="ball_diameter",
                             value=a.ball_diameter)
        return agg

    def build_scene(self):
        """Scene at the start of the compression: ``(scene, members, top, replaced)``."""
        from rockfill.dem import LinearLaw, Material, Scene, attach_bonds, cylinder, disc
        from rockfill.dem.laws.jcfpm import JCFPMLaw

        c = self.config
        m, g, r, pk = c.bonded, c.rigid, c.run, c.pack
        pack = self.pack()
        k = self.replaced_ball()
        agg = self.agglomerate()
        phi_c = m.friction_angle if m.residual_friction_angle is None else m.residual_friction_angle
        rigid = Material(g.young, g.poisson, g.density, g.friction_angle, name="rigid ball")
        bonded = Material(m.young, m.poisson, m.density, phi_c, name="bonded ball")
        wall = Material(g.young, g.poisson, g.density, g.friction_angle, name="wall")
        scene = Scene([rigid, bonded, wall], LinearLaw(yade_wall=True), gravity=(0.0, 0.0, -pk.gravity),
                      damping=r.damping, dt_safety=r.dt_safety, threads=r.threads,
                      slabs=max(Scene.PORTABLE_SLABS, r.threads or 1))
        keep = np.flatnonzero(np.arange(pack.positions.shape[0]) != k)
        scene.add_spheres(pack.positions[keep], pack.radii[keep], 0)
        offset = pack.positions[k] - np.asarray(agg.center, float)
        scene.add_spheres(np.asarray(agg.positions) + offset, np.asarray(agg.radii), 1)
        n_rigid = keep.size
        law = JCFPMLaw(m.tensile_strength, m.cohesion, m.friction_angle, phi_c,
                       yade_tension_cutoff=(m.tension_cutoff == "yade"),
                       sheared_keeps_peak=(m.sheared_bond_friction == "peak"))
        attach_bonds(scene, law, pairs=np.asarray(agg.bonds, np.int64) + n_rigid)
        rc = pack.container_radius
        ztop = float((scene.particles.pos[:, 2] + scene.particles.radius).max())
        scene.add_wall(disc((0, 0, 0), (0, 0, 1), rc, material=2, name="bottom"))
        scene.add_wall(cylinder((0, 0, 0), (0, 0, 1), rc, max(pk.container_height, 1.5 * ztop), material=2,
                                name="cylinder"))
        top = scene.add_wall(disc((0, 0, ztop), (0, 0, -1), rc, material=2, velocity=(0.0, 0.0, -r.loading_rate),
                                  name="top"))
        scene.dt = r.dt_safety * scene.critical_timestep()
        members = np.zeros(scene.particles.n, bool)
        members[n_rigid:] = True
        return scene, members, top, k

    # -- running
    def run(self, progress: bool = False, vtk_dir=None, vtk_every: int | None = None) -> MultiCrushingResult:
        """Compress until the agglomerate fails (``failure_fraction`` of its bonds broken) or ``max_travel``.

        Parameters
        ----------
        progress : bool
            Show a progress bar (over the steps to ``max_travel``).
        vtk_dir : path, optional
            Folder of VTK frames (``agglomerate`` 0/1, ``broken_bonds`` per ball) and the walls.
        vtk_every : int, optional
            Steps between frames (default: 40 frames to ``max_travel``).
        """
        c = self.config
        r = c.run
        t_wall = _time.perf_counter()
        pack = self.pack()
        scene, members, top, k = self.build_scene()
        d = c.pack.ball_diameter
        area = math.pi * pack.container_radius ** 2
        z0 = float(scene.wall_arrays.point[top, 2])
        n_bonds = scene.bonds.list.k
        need = int(math.ceil(r.failure_fraction * n_bonds - 1e-9))
        total = int(math.ceil(r.max_travel * z0 / (r.loading_rate * scene.dt)))
        rows = []

        def measure(s):
            cnt = s.bonds.list.counts()
            st = agglomerate_failure_state(s, members, d)
            w = s.wall_arrays
            f_top = float(w.force[top, 2])  # the spheres push the top wall up
            travel = max(0.0, z0 - float(w.point[top, 2]) - r.loading_rate * s.dt)
            rows.append((s.step_count, s.time, travel, f_top, f_top / area, cnt["tensile"], cnt["shear"],
                         st["cn"], st["nsf"], st["fmax"], st["p"], st["q"]))
            return cnt["tensile"] + cnt["shear"], st

        writer = None
        if vtk_dir is not None:
            from rockfill.dem.io.vtk import VtkSeriesWriter

            every = int(vtk_every) if vtk_every else max(1, total // 40)
            if every < 1:
                raise InputError("must be >= 1", source="run", field="vtk_every", value=vtk_every)
            writer = VtkSeriesWriter(vtk_dir, prefix="multi")
            self._write_frame(writer, scene, members)
            scene.add_recorder(lambda s: self._write_frame(writer, s, members), every)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=total, unit="step", desc="multi-particle crushing", leave=False)
        broken, state = measure(scene)
        failed = False

        def reached(s):
            return int(np.count_nonzero(s.bonds.list.break_mode)) >= need

        try:
            while scene.step_count < total:
                n = min(r.record_every, total - scene.step_count)
                # bonds go in a cascade at the end: from half the rule on, every step is checked
                # so that the state is the one of the step that reached the rule, not of a
                # record up to `record_every` steps after it, when the contacts have relaxed
                n = scene.run(n, until=reached) if broken >= _REFINE_FROM * need else scene.run(n)
                if bar is not None:
                    bar.update(n)
                broken, state = measure(scene)
                if broken >= need:
                    failed = True
                    break
        finally:
            if bar is not None:
                bar.close()
        if writer is not None:
            self._write_frame(writer, scene, members)
        hist = pd.DataFrame(rows, columns=list(_HISTORY))
        g = state.pop("loads")
        strong = g.neighbour_normal_force > state["mean_normal_force"]
        nb = pd.DataFrame({
            "body": [("wall" if b < 0 else "ball") for b in g.neighbours],
            # a ball by its row in the pack (by height, as agglomerate.replaced), a wall by its index
            "index": [(-1 - int(b)) if b < 0 else int(b) + (int(b) >= k) for b in g.neighbours],
            "fx": g.neighbour_force[:, 0], "fy": g.neighbour_force[:, 1], "fz": g.neighbour_force[:, 2],
            "x": g.neighbour_point[:, 0], "y": g.neighbour_point[:, 1], "z": g.neighbour_point[:, 2],
            "normal_force": g.neighbour_normal_force, "strong": strong,
        })
        cnt = scene.bonds.list.counts()
        before = hist.iloc[: len(hist) - (1 if failed else 0)]
        i_peak = int(before["q"].to_numpy().argmax()) if len(before) else 0
        summary = dict(
            pack_seed=c.pack.seed, replaced=k, replaced_height=float(pack.positions[k, 2] / pack.height),
            n_balls=int(members.sum()), n_bonds=int(n_bonds), failed=bool(failed),
            broken_tensile=cnt["tensile"], broken_shear=cnt["shear"], steps=int(scene.step_count),
            dt=float(scene.dt), time=float(scene.time), travel=float(hist["travel"].iloc[-1]),
            vertical_stress=float(hist["vertical_stress"].iloc[-1]), pack_height=z0,
            q_peak=float(before["q"].iloc[i_peak]) if len(before) else 0.0,
            p_at_q_peak=float(before["p"].iloc[i_peak]) if len(before) else 0.0,
            deposit_time=pack.deposit_time, wall_time=_time.perf_counter() - t_wall,
            **{key: (int(v) if key in ("cn", "cn_walls", "nsf") else float(v)) for key, v in state.items()},
        )
        return MultiCrushingResult(c, summary, hist, nb, scene.bonds.breaks_table())

    def _write_frame(self, writer, scene, members):
        from rockfill.dem.io.vtk import cylinder_surface, disc_surface

        p, b = scene.particles, scene.bonds.list
        w = scene.wall_arrays
        # walls 0, 1, 2: bottom disc, cylinder (drawn up to the top wall), top disc
        walls = [disc_surface(w.point[k], w.axis[k], w.radius[k]) for k in (0, 2)]
        h = float(w.point[2, 2] - w.point[1, 2])
        walls.append(cylinder_surface(w.point[1] + 0.5 * h * w.axis[1], w.axis[1], w.radius[1], h))
        writer.write(scene.time, p.pos, p.radius, velocities=p.vel,
                     fields={"agglomerate": members.astype(np.int64), "broken_bonds": b.broken_per_ball(p.n)},
                     walls=walls)
