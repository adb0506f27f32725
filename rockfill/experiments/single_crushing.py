"""Virtual single-particle crushing test (SPEC C2, thesis Ch. IV §3.2).

An agglomerate of JCFPM-bonded balls (C1, B5) between two rigid frictionless platens;
the top platen moves down at constant speed until the platen travel reaches
``max_strain × d``. The force on the top platen against its travel is a
:class:`~rockfill.records.CrushingRecord` (``origin="simulation"``), analysed by the same
:func:`rockfill.lab.crushing.find_failure` as the laboratory records, so
``σ_f = F_f/d²`` (Eq. IV.4) is computed one way for both.

Defaults are Table IV.3: ``d_e = 0.36 mm``, ``E = 6 GPa``, ``ν = 0.3``, ``ρ = 2680``,
``φ = 0.5 rad``, ``γ_int = 1``, ``t = 20.6 MPa``, ``c = 206 MPa``; platens ``E = 60 GPa``,
``ν = 0.45``, frictionless; local damping 0.8; 0.02 m/s; 3 % strain. The particle is
``d = 7.5 mm`` (σ_f and strain use it) carved with a sphere of 7.76 mm, the size that gives
the thesis's 6433 balls and 15,728 bonds with YADE's lattice (see
:mod:`rockfill.breakage.agglomerates`). ``dt = 0.5 ×`` the P-wave step, which gives the
thesis run's ``dt = 6.0e-8 s`` and 187,034 iterations.

Seating (``[seating]``, :class:`SeatingSection`, the same rule for both builders): the
platens start at the extreme ball surfaces along ``z``; balls touching fewer than three
others (``min_contacts = 3``) are removed before the test, because a surface ball on two
supports rolls off a frictionless platen at ~0.1 N (bonds carry no moment) and the platen
then never reaches the coarse body one layer spacing below (0.61 mm at d_e = 0.75 mm against
0.225 mm of travel). No intact carved HCP sphere has such a ball, so the thesis's and YADE's
scenes are unchanged. Optionally (``stress > 0``) the travel is counted from a seating load.

Continuation: a finished run's checkpoint resumes under a config that differs only by a
larger ``run.max_strain`` (``rockfill crush run … --resume --set run.max_strain=0.05``), so a
particle that has not separated by 3 % is carried on to 4–5 % without rerunning the first 3 %;
the result is the uninterrupted longer run, step for step.

Pieces: ``fragments`` (intact-bond components) and ``crack_pieces`` (open cracks, a single
bond being a pivot, :func:`~rockfill.breakage.fragments.find_crack_pieces`), and
``crack_plane``, the plane of the broken bonds with its angle to the loading axis.

Usage::

    res = SingleParticleCrushingTest(CrushingConfig()).run(progress=True)
    res.peak_force, res.strength, res.broken_at_peak, res.fragments.ball_counts[:3]

Modules (the experiments room, single-particle crushing):

- :mod:`.crushing_config`: :class:`CrushingConfig` and its sections;
- :mod:`.crushing_scene`: the agglomerate and the scene at the start of the test;
- :mod:`.crushing_result`: :class:`CrushingTestResult`;
- this module: :class:`SingleParticleCrushingTest` (run, checkpoints, VTK, result assembly),
  :func:`run_crushing`, and the names above re-exported.
"""

from __future__ import annotations

import math
import time as _time
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.atomic import atomic_savez
from rockfill.config import coerce_config, config_changes
from rockfill.errors import InputError
# re-exported: the config and result were defined here before the split
from rockfill.experiments.crushing_config import (
    AgglomerateSection, CrushingConfig, MaterialSection, PlatenSection, RunSection, SeatingSection)
from rockfill.experiments.crushing_result import CrushingTestResult
from rockfill.experiments.crushing_scene import build_crushing_agglomerate, build_crushing_scene
from rockfill.records import CrushingRecord

_HIST_COLS = ("step", "time", "displacement", "force", "force_bottom", "tensile", "shear")
_PIECE_COLS = ("step", "travel", "bond_pieces", "crack_pieces", "bond_largest", "crack_largest")


def _piece_counts(scene):
    """Main pieces (≥ 10 % of the volume) by intact bonds and by open cracks, and the largest fractions."""
    from rockfill.breakage.fragments import find_crack_pieces, find_fragments

    p, b = scene.particles, scene.bonds.list
    pairs = np.stack([b.i, b.j], 1)
    fb = find_fragments(p.radius, pairs, b.intact)
    fc = find_crack_pieces(p.pos, p.radius, pairs, b.intact)
    return (int(fb.main_pieces(0.1).size), int(fc.main_pieces(0.1).size), float(fb.volume_fractions[0]),
            float(fc.volume_fractions[0]))


def _check_continuation(stored_json: str, config, source) -> None:
    """A checkpoint resumes under the config that wrote it, or one that only runs further.

    ``run.max_strain`` may grow (a continuation of a test that did not separate by 3 %, e.g.
    to 4–5 %); every other field must be equal, so a resumed run is the uninterrupted one.
    """
    import json

    old = json.loads(stored_json)
    changed = config_changes(old, config, ignore=("run.max_strain",))
    if changed:
        raise InputError(f"checkpoint was written by a different config (differs in {', '.join(changed)})",
                         source=str(source), field=changed[0])
    s_old, s_new = old["run"]["max_strain"], config.run.max_strain
    if s_new < s_old:
        raise InputError("a resumed run cannot stop before the checkpointed one", source=str(source),
                         field="run.max_strain", value=s_new, allowed=f">= {s_old:g}")


class SingleParticleCrushingTest:
    """One crushing simulation described by a :class:`CrushingConfig`.

    Parameters
    ----------
    config : CrushingConfig or dict, optional
        Validated config, or a mapping validated here (bad values raise a one-line
        :class:`~rockfill.errors.InputError` naming the field). Default: Table IV.3.
    agglomerate : Agglomerate, optional
        Use these balls and bonds instead of building them from ``config.agglomerate``.
    """

    def __init__(self, config: CrushingConfig | dict | None = None, *, agglomerate=None):
        self.config = coerce_config(CrushingConfig, config, "SingleParticleCrushingTest")
        self._agg = agglomerate

    # -- building
    def build_agglomerate(self):
        """The agglomerate of the config (flaws included)."""
        if self._agg is not None:
            return self._agg
        self._agg = build_crushing_agglomerate(self.config)
        return self._agg

    def build_scene(self):
        """Scene with balls, bonds and platens at the start of the test; returns ``(scene, top, bottom)``."""
        return build_crushing_scene(self.config, self.build_agglomerate())

    def n_steps(self, dt: float, seat: float = 0.0) -> int:
        """Steps until the platen travel reaches ``seat + max_strain × d`` (``seat`` [m]: travel at seating)."""
        r = self.config.run
        travel = seat + r.max_strain * self.config.agglomerate.diameter
        return int(math.ceil(travel / (r.loading_rate * dt) - 1e-9))

    def seating_force(self) -> float:
        """Seating load ``F_s = seating.stress × d²`` [N] (0: travel counted from the start)."""
        return self.config.seating.stress * self.config.agglomerate.diameter ** 2

    def find_seat(self, rows) -> float | None:
        """Platen travel [m] at which the force first reaches the seating load, from history rows.

        Linear interpolation between the two records around the crossing; 0 without a
        seating load; None while not yet seated (``max_approach·d`` of travel without the
        load puts the seat there).
        """
        fs = self.seating_force()
        if fs <= 0.0:
            return 0.0
        t = np.asarray(rows, float).reshape(-1, len(_HIST_COLS))
        u, f = t[:, 2], t[:, 3]
        hit = np.flatnonzero(f >= fs)
        cap = self.config.seating.max_approach * self.config.agglomerate.diameter
        if hit.size == 0:
            return cap if u[-1] >= cap else None
        i = int(hit[0])
        if i == 0:
            return float(u[0])
        w = (fs - f[i - 1]) / (f[i] - f[i - 1])
        return float(min(cap, u[i - 1] + w * (u[i] - u[i - 1])))

    # -- running
    def run(self, progress: bool = False, checkpoint=None, vtk_dir=None, vtk_every=None, *,
            stop_at_step: int | None = None) -> CrushingTestResult | None:
        """Run the test to ``max_strain`` (or resume it from ``checkpoint``).

        Parameters
        ----------
        progress : bool
            Show a progress bar.
        checkpoint : path, optional
            Checkpoint file; if it exists the run resumes from it (same results as an
            uninterrupted run), and it is rewritten every ``run.checkpoint_every`` steps.
        vtk_dir : path, optional
            Folder for VTK frames (balls with ``broken_bonds``, ``fragment`` and ``crack_piece``
            fields, platens) and a ``crush.pvd`` collection.
        vtk_every : int, optional
            Steps between frames (default: 50 frames over the run).
        stop_at_step : int, optional
            Stop after this step (checkpoint written), returning None: a run in parts.

        Returns
        -------
        CrushingTestResult or None
        """
        from rockfill.dem import load_checkpoint, save_checkpoint

        cfg_json = self.config.model_dump_json()
        ck = None if checkpoint is None else Path(checkpoint)
        hist_path = None if ck is None else ck.with_name(ck.name + ".history.npz")
        rows: list = []
        pieces: list = []
        wall_prev = 0.0
        resumed = False
        if ck is not None and ck.exists():
            scene = load_checkpoint(ck)
            try:
                h = np.load(hist_path, allow_pickle=False)
                stored_cfg = bytes(h["config"]).decode()
                table = np.array(h["history"])
                top, bottom = (int(x) for x in h["walls"])
                wall_prev = float(h["wall_time"])
                z_top0 = float(h["z_top0"])
                pieces = [tuple(x) for x in np.array(h["pieces"]) if x[0] <= scene.step_count] if "pieces" in h else []
            except (OSError, KeyError, ValueError):
                raise InputError("checkpoint without its history file", source=str(ck),
                                 allowed=str(hist_path)) from None
            _check_continuation(stored_cfg, self.config, ck)
            rows = [tuple(x) for x in table if x[0] <= scene.step_count]
            self.build_agglomerate()
            resumed = True
        else:
            scene, top, bottom = self.build_scene()
            z_top0 = float(scene.wall_arrays.point[top, 2])
        dt = scene.dt
        seat = self.find_seat(rows) if rows else (0.0 if self.seating_force() <= 0 else None)
        # unseated: run at least to the approach limit, then the seat decides the end
        cap = self.config.seating.max_approach * self.config.agglomerate.diameter
        total = self.n_steps(dt, cap if seat is None else seat)
        bonds = scene.bonds
        r = self.config.run
        v = r.loading_rate

        def record(s):
            w = s.wall_arrays
            cnt = bonds.list.break_mode
            # travel at the force evaluation of this step (the platen moved after it)
            disp = max(0.0, z_top0 - float(w.point[top, 2]) - v * s.dt)
            rows.append((s.step_count, s.time, disp, float(w.force[top, 2]), float(-w.force[bottom, 2]),
                         int(np.count_nonzero(cnt == 1)), int(np.count_nonzero(cnt == 2))))

        if not rows:
            rows.append((0, 0.0, 0.0, 0.0, 0.0, 0, 0))
        scene.add_recorder(record, r.record_every)

        def count_pieces(s):
            pieces.append((s.step_count, max(0.0, z_top0 - float(s.wall_arrays.point[top, 2]) - v * s.dt),
                           *_piece_counts(s)))

        if not pieces:
            count_pieces(scene)
        scene.add_recorder(count_pieces, r.pieces_every)
        writer = None
        if vtk_dir is not None:
            from rockfill.dem.io.vtk import VtkSeriesWriter

            every = int(vtk_every) if vtk_every else max(1, total // 50)
            if every < 1:
                raise InputError("must be >= 1", source="run", field="vtk_every", value=vtk_every)
            writer = VtkSeriesWriter(vtk_dir, prefix="crush", resume=resumed)
            if resumed:
                writer.truncate_after(scene.time)
            else:
                self._write_frame(writer, scene, top, bottom)
            scene.add_recorder(lambda s: self._write_frame(writer, s, top, bottom), every)

        def save():
            atomic_savez(hist_path, history=np.array(rows, float).reshape(-1, len(_HIST_COLS)),
                          pieces=np.array(pieces, float).reshape(-1, len(_PIECE_COLS)),
                          config=np.frombuffer(cfg_json.encode(), np.uint8), walls=np.array([top, bottom]),
                          wall_time=np.array(wall_prev + (_time.perf_counter() - t0)), z_top0=np.array(z_top0))
            save_checkpoint(scene, ck)

        end = total if stop_at_step is None else min(total, int(stop_at_step))
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=total, initial=scene.step_count, unit="step", desc="crushing", leave=False)
        t0 = _time.perf_counter()
        try:
            while scene.step_count < end:
                nxt = min(end, scene.step_count + 1000)
                if ck is not None:
                    nxt = min(nxt, (scene.step_count // r.checkpoint_every + 1) * r.checkpoint_every)
                n = scene.run(nxt - scene.step_count)
                if bar is not None:
                    bar.update(n)
                if seat is None:
                    seat = self.find_seat(rows)
                    if seat is not None:
                        total = self.n_steps(dt, seat)
                        end = total if stop_at_step is None else min(total, int(stop_at_step))
                        if bar is not None:
                            bar.total = total
                            bar.refresh()
                if ck is not None and (scene.step_count % r.checkpoint_every == 0 or scene.step_count == end):
                    save()
        finally:
            if bar is not None:
                bar.close()
        wall = wall_prev + (_time.perf_counter() - t0)
        if scene.step_count < total:
            return None
        if rows[-1][0] != scene.step_count:
            record(scene)
        if pieces[-1][0] != scene.step_count:
            count_pieces(scene)
        return self._result(scene, rows, wall, self.find_seat(rows), pieces)

    def _write_frame(self, writer, scene, top, bottom):
        from rockfill.breakage.fragments import find_crack_pieces, find_fragments
        from rockfill.dem.io.vtk import disc_surface, plane_surface

        p, b = scene.particles, scene.bonds.list
        frag = find_fragments(p.radius, np.stack([b.i, b.j], 1), b.intact)
        cracks = find_crack_pieces(p.pos, p.radius, np.stack([b.i, b.j], 1), b.intact)
        w = scene.wall_arrays
        size = 1.5 * (self.config.agglomerate.carve_diameter or self.config.agglomerate.diameter)
        if self.config.platen.shape == "disc":
            walls = [disc_surface(w.point[k], w.axis[k], w.radius[k]) for k in (bottom, top)]
        else:
            walls = [plane_surface(w.point[k], w.axis[k], size) for k in (bottom, top)]
        writer.write(scene.time, p.pos, p.radius, velocities=p.vel,
                     fields={"broken_bonds": b.broken_per_ball(p.n), "fragment": frag.labels,
                             "crack_piece": cracks.labels}, walls=walls)

    def _result(self, scene, rows, wall, seat, pieces=()) -> CrushingTestResult:
        from rockfill.breakage.fragments import find_crack_pieces, find_fragments, fit_crack_planes
        from rockfill.lab.crushing import find_failure

        c = self.config
        hist = pd.DataFrame(np.array(rows, float), columns=list(_HIST_COLS))
        for k in ("step", "tensile", "shear"):
            hist[k] = hist[k].astype(np.int64)
        # "travel": from the start position; "displacement": from the seat (as the lab records it)
        seat = float(seat)
        cap = c.seating.max_approach * c.agglomerate.diameter
        seated = bool(self.seating_force() <= 0 or (hist["force"] >= self.seating_force()).any())
        hist.insert(2, "travel", hist["displacement"].to_numpy())
        hist["displacement"] = hist["travel"] - seat
        on = hist[hist["displacement"] >= -1e-15]
        a = c.agglomerate
        agg = self._agg
        rec = CrushingRecord(
            particle_id=f"sim-d{a.diameter * 1e3:g}mm-de{a.ball_diameter * 1e3:g}mm-s{a.seed}",
            diameter=a.diameter, displacement=np.maximum(on["displacement"].to_numpy(), 0.0),
            force=on["force"].to_numpy(), size_class="simulation", origin="simulation",
            meta=dict(loading_rate=c.run.loading_rate, n_balls=agg.n_balls, n_bonds=agg.n_bonds, seed=a.seed,
                      ball_diameter=a.ball_diameter, builder=a.builder, dt=scene.dt, seat=seat, seated=seated))
        fail = find_failure(rec)
        b = scene.bonds
        breaks = b.breaks_table()
        peak_step = int(on["step"].iloc[fail.index])
        upto = breaks[breaks["step"] < peak_step]
        frag = find_fragments(scene.particles.radius, np.stack([b.list.i, b.list.j], 1), b.list.intact)
        cracks = find_crack_pieces(scene.particles.pos, scene.particles.radius, np.stack([b.list.i, b.list.j], 1),
                                   b.list.intact)
        pos = np.asarray(scene.particles.pos)
        # break positions: a ball thrown off after its break does not drag the plane away
        plane = fit_crack_planes(pos, np.stack([b.list.i, b.list.j], 1), b.list.intact, center=agg.center,
                                 bond_points=b.list.break_pos)
        ph = pd.DataFrame(np.array(pieces, float).reshape(-1, len(_PIECE_COLS)), columns=list(_PIECE_COLS))
        for k in ("step", "bond_pieces", "crack_pieces"):
            ph[k] = ph[k].astype(np.int64)
        ph.insert(2, "displacement", ph["travel"] - seat)
        return CrushingTestResult(
            record=rec, peak_force=float(fail.force), strength=float(fail.force) / a.diameter ** 2,
            displacement_at_peak=float(fail.displacement), n_balls=int(scene.particles.n), n_bonds=int(b.list.k),
            breaks=breaks, broken_at_peak=(int((upto["mode"] == "tensile").sum()), int((upto["mode"] == "shear").sum())),
            fragments=frag, wall_time=float(wall), steps=int(scene.step_count), history=hist, dt=float(scene.dt),
            rule=fail.rule, seat=seat, seated=seated and seat < cap * (1 - 1e-12) if self.seating_force() > 0
            else True, removed_balls=int(agg.meta.get("unsupported_removed", 0)), crack_pieces=cracks,
            pieces_history=ph, n_touching=int(agg.n_touching), crack_plane=plane[0] if plane else None,
            pole_balls=agg.pole_balls())


def run_crushing(config: CrushingConfig | dict | None = None, **kwargs) -> CrushingTestResult:
    """Shortcut: ``SingleParticleCrushingTest(config).run(**kwargs)``."""
    return SingleParticleCrushingTest(config).run(**kwargs)


__all__ = ["AgglomerateSection", "CrushingConfig", "CrushingTestResult", "MaterialSection", "PlatenSection",
           "RunSection", "SeatingSection", "SingleParticleCrushingTest", "run_crushing"]
