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
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator

from rockfill.atomic import atomic_savez
from rockfill.config import ConfigModel, load_config, validate_config
from rockfill.errors import InputError
from rockfill.records import CrushingRecord

# ----------------------------------------------------------------------------- config


class AgglomerateSection(ConfigModel):
    """The bonded particle (C1)."""

    diameter: float = Field(7.5e-3, gt=0, le=1.0, description="particle size d [m]: σ_f = F_f/d², strain = travel/d")
    carve_diameter: float | None = Field(7.76e-3, gt=0, le=1.0,
                                         description="diameter of the carving sphere [m]; None = diameter")
    ball_diameter: float = Field(0.36e-3, gt=0, description="elementary ball diameter d_e [m]")
    orientation: float = Field(0.0, ge=-180.0, le=180.0, description="HCP tilt from the horizontal [deg]")
    builder: Literal["yade", "lattice"] = Field(
        "yade", description="'yade': YADE's first-step bond test (rounding-made network of the thesis); "
                            "'lattice': every lattice neighbour within γ_int·d_e bonded")
    gamma_int: float = Field(1.0, ge=1.0, le=2.0, description="interaction range coefficient γ_int [-] (Eq. IV.11)")
    flaw_volume_ratio: float = Field(0.0, ge=0.0, lt=0.9, description="fraction of the ball volume deleted [-]")
    n_flaws: int = Field(0, ge=0, description="number of flaws of flaw_size touching balls")
    flaw_size: int = Field(1, ge=1, le=13, description="balls per flaw")
    seed: int = Field(0, ge=0, description="seed of the flaw positions")

    @field_validator("ball_diameter")
    @classmethod
    def _ball_fits(cls, v, info):
        d = info.data.get("carve_diameter") or info.data.get("diameter")
        if d is not None and v >= d / 2.0:
            raise ValueError(f"ball larger than the agglomerate: must be < half the carving diameter {d:g} m")
        return v


class MaterialSection(ConfigModel):
    """Elementary balls and their JCFPM bonds (B5, Table IV.3)."""

    young: float = Field(6.0e9, gt=0, le=1e13, description="ball Young's modulus E [Pa]")
    poisson: float = Field(0.3, ge=0.0, le=1.0, description="ball Poisson's ratio ν = k_s/k_n [-]")
    density: float = Field(2680.0, gt=0, le=1e5, description="ball density ρ [kg/m³]")
    friction_angle: float = Field(0.5, ge=0.0, lt=math.pi / 2, description="bond friction angle φ_b [rad]")
    residual_friction_angle: float | None = Field(None, ge=0.0, lt=math.pi / 2,
                                                  description="residual friction angle φ_c [rad]; None = φ_b")
    tensile_strength: float = Field(20.6e6, ge=0.0, le=1e11, description="bond tensile strength t [Pa]")
    cohesion: float = Field(206.0e6, ge=0.0, le=1e12, description="bond cohesion c [Pa]")
    sheared_bond_friction: Literal["residual", "peak"] = Field(
        "residual", description="friction of a bond broken in shear: 'residual' φ_c (Eq. IV.15) or 'peak' φ_b (YADE)")
    tension_cutoff: Literal["yade", "none"] = Field(
        "yade", description="'yade': shear test also fails bonds under F_n < -cA/tan φ_b; 'none': only t·A")


class PlatenSection(ConfigModel):
    """Rigid loading platens (Table IV.3)."""

    young: float = Field(60.0e9, gt=0, le=1e13, description="platen Young's modulus [Pa]")
    poisson: float = Field(0.45, ge=0.0, le=1.0, description="platen Poisson's ratio [-]")
    friction_angle: float = Field(0.0, ge=0.0, lt=math.pi / 2, description="platen friction angle [rad]")
    shape: Literal["disc", "plane"] = Field("disc", description="discs of the agglomerate's diameter, or planes")


class RunSection(ConfigModel):
    """Loading and numerics."""

    loading_rate: float = Field(0.02, gt=0.0, le=10.0, description="top platen speed [m/s]")
    max_strain: float = Field(0.03, gt=0.0, le=0.5, description="platen travel / d at which the test stops [-]")
    damping: float = Field(0.8, ge=0.0, lt=1.0, description="Cundall local damping λ [-]")
    dt_safety: float = Field(0.5, gt=0.0, le=1.0, description="dt = dt_safety × P-wave step [-]")
    record_every: int = Field(100, ge=1, description="steps between force–displacement points")
    checkpoint_every: int = Field(20000, ge=1, description="steps between checkpoints (with a checkpoint path)")
    pieces_every: int = Field(5000, ge=1, description="steps between counts of the main pieces (pieces_history)")
    threads: int | None = Field(None, ge=1, le=256, description="numba threads; None = engine default")


class SeatingSection(ConfigModel):
    """How the platens first take hold of the particle (the same for both builders).

    The platens start at the particle's extreme ball surfaces along the loading axis. Balls
    touching fewer than ``min_contacts`` others are removed first (they would roll off a
    frictionless platen: bonds carry no moment); a no-op on every intact carved HCP sphere.
    With ``stress > 0`` the platen travel is counted, as in a lab test, from the first time
    the force reaches the seating load ``F_s = stress·d²``, and the test runs on to
    ``max_strain`` beyond that point; a test not seated by ``max_approach·d`` of travel is
    flagged ``seated = False`` and its zero put there.
    """

    min_contacts: int = Field(3, ge=0, le=12,
                              description="balls touching fewer than this many others are removed, repeatedly [-]")
    stress: float = Field(0.0, ge=0.0, le=1e9,
                          description="seating load / d² [Pa]; 0 = travel counted from the start position")
    max_approach: float = Field(0.03, gt=0.0, le=0.5,
                                description="platen travel / d allowed before the seating load is reached [-]")


class CrushingConfig(ConfigModel):
    """Single-particle crushing test; every field in SI units. Defaults = Table IV.3."""

    agglomerate: AgglomerateSection = AgglomerateSection()
    material: MaterialSection = MaterialSection()
    platen: PlatenSection = PlatenSection()
    run: RunSection = RunSection()
    seating: SeatingSection = SeatingSection()

    @classmethod
    def from_toml(cls, path) -> "CrushingConfig":
        """Read and validate a TOML config (one-line InputError naming the field)."""
        return load_config(cls, path)

    @classmethod
    def from_dict(cls, data: dict, source: str = "<config>") -> "CrushingConfig":
        return validate_config(cls, data, source)


# ----------------------------------------------------------------------------- result


@dataclass(frozen=True)
class CrushingTestResult:
    """Outcome of one simulated crushing test.

    Attributes
    ----------
    record : CrushingRecord
        Top-platen force [N] against platen travel [m], ``origin="simulation"``.
    peak_force : float
        Failure force ``F_f`` [N] (``find_failure`` on the record).
    strength : float
        ``σ_f = F_f/d²`` [Pa] (Eq. IV.4, ``d`` = agglomerate.diameter).
    displacement_at_peak : float
        Platen travel at the peak [m].
    n_balls, n_bonds : int
        Balls and initial bonds.
    breaks : DataFrame
        One row per broken bond: ``step, time, mode, x, y, z`` (+ ``bond, i, j``).
    broken_at_peak : tuple of int
        ``(tensile, shear)`` bonds broken up to the peak.
    fragments : Fragments
        Connected components of the intact bonds at the end.
    crack_pieces : Fragments
        Pieces separated by the open cracks at the end
        (:func:`~rockfill.breakage.fragments.find_crack_pieces`).
    pieces_history : DataFrame
        ``step, travel, displacement, bond_pieces, crack_pieces, bond_largest, crack_largest``
        every ``run.pieces_every`` steps: main pieces (≥ 10 % of the volume) by both
        definitions and the largest piece's volume fraction.
    wall_time : float
        Seconds spent stepping (all sessions of a resumed run).
    steps : int
        Steps done.
    history : DataFrame
        ``step, time, travel, displacement, force, force_bottom, tensile, shear`` every
        ``record_every`` steps; ``travel`` [m] from the start position, ``displacement`` [m]
        from the seat (negative before it).
    dt : float
        Time step [s].
    rule : str
        Rule of ``find_failure`` that picked the peak.
    seat : float
        Platen travel at the seating load [m] (0 without one); the record starts there.
    seated : bool
        False if the seating load was not reached within ``seating.max_approach·d``.
    removed_balls : int
        Unsupported balls removed before the test (``seating.min_contacts``).
    n_touching : int
        Geometrically touching ball pairs of the agglomerate (``bonded_share = n_bonds/n_touching``).
    crack_plane : CrackPlane or None
        Plane of all broken bonds at the end (:func:`~rockfill.breakage.fragments.fit_crack_planes`
        with no pieces): ``axis_angle`` 0° is a vertical split along the loading axis (the
        Brazilian-like failure of thesis Fig. IV.14); None with fewer than 3 broken bonds.
    """

    record: CrushingRecord
    peak_force: float
    strength: float
    displacement_at_peak: float
    n_balls: int
    n_bonds: int
    breaks: pd.DataFrame
    broken_at_peak: tuple
    fragments: object
    wall_time: float
    steps: int
    history: pd.DataFrame = field(default=None, repr=False)
    dt: float = float("nan")
    rule: str = ""
    seat: float = 0.0
    seated: bool = True
    removed_balls: int = 0
    crack_pieces: object = field(default=None, repr=False)
    pieces_history: pd.DataFrame = field(default=None, repr=False)
    n_touching: int = 0
    crack_plane: object = field(default=None, repr=False)

    @property
    def bonded_share(self) -> float:
        """Initial bonds over geometrically touching pairs (1 for ``builder = "lattice"``; the
        ``"yade"`` network's share comes from YADE's rounding and varies with d_e)."""
        return self.n_bonds / self.n_touching if self.n_touching > 0 else float("nan")

    @property
    def failed(self) -> bool:
        """True if ``find_failure`` found a failure drop (not the end force of a run that never split)."""
        return self.rule != "global max"

    @property
    def main_pieces(self) -> tuple:
        """``(intact-bond pieces, crack pieces)`` holding ≥ 10 % of the ball volume each."""
        cp = self.crack_pieces
        return (int(self.fragments.main_pieces(0.1).size), int(cp.main_pieces(0.1).size) if cp is not None else -1)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall_time if self.wall_time > 0 else float("nan")

    def summary(self) -> dict:
        """Scalars of the result, JSON-ready."""
        return dict(peak_force=self.peak_force, strength=self.strength, displacement_at_peak=self.displacement_at_peak,
                    n_balls=self.n_balls, n_bonds=self.n_bonds, n_touching=self.n_touching,
                    bonded_share=self.bonded_share, failed=self.failed, broken_tensile_at_peak=self.broken_at_peak[0],
                    broken_shear_at_peak=self.broken_at_peak[1],
                    broken_tensile_end=int((self.breaks["mode"] == "tensile").sum()),
                    broken_shear_end=int((self.breaks["mode"] == "shear").sum()),
                    n_fragments=self.fragments.n_fragments,
                    largest_fragments=[int(x) for x in self.fragments.ball_counts[:5]],
                    steps=self.steps, dt=self.dt, wall_time=self.wall_time, rule=self.rule, seat=self.seat,
                    seated=self.seated, removed_balls=self.removed_balls, main_pieces=self.main_pieces[0],
                    crack_main_pieces=self.main_pieces[1],
                    crack_axis_angle=self.crack_plane.axis_angle if self.crack_plane else float("nan"),
                    crack_axis_offset=self.crack_plane.axis_offset if self.crack_plane else float("nan"),
                    crack_thickness=self.crack_plane.thickness if self.crack_plane else float("nan"),
                    crack_largest_fraction=float(self.crack_pieces.volume_fractions[0])
                    if self.crack_pieces is not None else float("nan"))

    def plot(self, ax=None):
        """Force–displacement curve with the broken-bond counts on a second axis (Fig. IV.13)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        h = self.history
        ax.plot(h["displacement"] * 1e3, h["force"], "k-", label="force")
        ax.plot([self.displacement_at_peak * 1e3], [self.peak_force], "ro")
        ax.set_xlabel("displacement [mm]")
        ax.set_ylabel("force [N]")
        ax2 = ax.twinx()
        ax2.plot(h["displacement"] * 1e3, h["tensile"], "b--", label="tensile")
        ax2.plot(h["displacement"] * 1e3, h["shear"], "g:", label="shear")
        ax2.set_ylabel("broken bonds")
        ax2.legend(loc="upper left")
        ax.set_title(f"F_f = {self.peak_force:.0f} N, σ_f = {self.strength / 1e6:.2f} MPa "
                     f"({self.n_balls} balls, {self.n_bonds} bonds)")
        return ax


# ----------------------------------------------------------------------------- test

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

    old, new = json.loads(stored_json), json.loads(config.model_dump_json())
    s_old, s_new = old["run"].pop("max_strain"), new["run"].pop("max_strain")
    if old != new:
        raise InputError("checkpoint was written by a different config", source=str(source), field="config")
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
        if config is None:
            config = CrushingConfig()
        elif isinstance(config, dict):
            config = validate_config(CrushingConfig, config)
        elif not isinstance(config, CrushingConfig):
            raise InputError("not a CrushingConfig", source="SingleParticleCrushingTest", field="config",
                             value=type(config).__name__)
        self.config = config
        self._agg = agglomerate

    # -- building
    def build_agglomerate(self):
        """The agglomerate of the config (flaws included)."""
        if self._agg is not None:
            return self._agg
        from rockfill.breakage.agglomerates import build_agglomerate, build_agglomerate_yade, drop_unsupported_balls
        from rockfill.breakage.flaws import delete_volume_fraction, insert_flaws

        a = self.config.agglomerate
        d = a.carve_diameter or a.diameter
        build = build_agglomerate_yade if a.builder == "yade" else build_agglomerate
        agg = build(d, a.ball_diameter, orientation=a.orientation, gamma_int=a.gamma_int)
        if a.flaw_volume_ratio > 0:
            agg = delete_volume_fraction(agg, a.flaw_volume_ratio, seed=a.seed).agglomerate
        if a.n_flaws > 0:
            agg = insert_flaws(agg, a.n_flaws, a.flaw_size, seed=a.seed + 1).agglomerate
        agg = drop_unsupported_balls(agg, self.config.seating.min_contacts)
        if agg.n_balls < 2 or agg.n_bonds == 0:
            raise InputError("agglomerate has no bonds", source="agglomerate", field="ball_diameter",
                             value=a.ball_diameter, allowed="a ball much smaller than the agglomerate")
        self._agg = agg
        return agg

    def build_scene(self):
        """Scene with balls, bonds and platens at the start of the test; returns ``(scene, top, bottom)``."""
        from rockfill.dem import LinearLaw, Material, Scene, disc, plane
        from rockfill.dem.bonds import attach_bonds
        from rockfill.dem.laws.jcfpm import JCFPMLaw

        c = self.config
        m, pl, r = c.material, c.platen, c.run
        agg = self.build_agglomerate()
        phi_c = m.friction_angle if m.residual_friction_angle is None else m.residual_friction_angle
        # the residual angle is the friction of every contact that is not a bond (YADE:
        # interactions created after the bonding step get residualFrictionAngle)
        ball = Material(m.young, m.poisson, m.density, phi_c, name="ball")
        platen = Material(pl.young, pl.poisson, m.density, pl.friction_angle, name="platen")
        scene = Scene([ball, platen], LinearLaw(yade_wall=True), damping=r.damping, dt_safety=r.dt_safety,
                      threads=r.threads)
        pos = np.array(agg.positions)
        rad = np.array(agg.radii)
        scene.add_spheres(pos, rad, 0)
        law = JCFPMLaw(m.tensile_strength, m.cohesion, m.friction_angle, phi_c,
                       yade_tension_cutoff=(m.tension_cutoff == "yade"),
                       sheared_keeps_peak=(m.sheared_bond_friction == "peak"))
        attach_bonds(scene, law, pairs=agg.bonds)
        ztop = float((pos[:, 2] + rad).max())
        zbot = float((pos[:, 2] - rad).min())
        ctr = np.array(agg.center, float)
        v = (0.0, 0.0, -r.loading_rate)
        if pl.shape == "disc":
            rp = 0.5 * (c.agglomerate.carve_diameter or c.agglomerate.diameter)
            bottom = scene.add_wall(disc((ctr[0], ctr[1], zbot), (0, 0, 1), rp, material=1, name="bottom"))
            top = scene.add_wall(disc((ctr[0], ctr[1], ztop), (0, 0, -1), rp, material=1, velocity=v, name="top"))
        else:
            bottom = scene.add_wall(plane((ctr[0], ctr[1], zbot), (0, 0, 1), material=1, name="bottom"))
            top = scene.add_wall(plane((ctr[0], ctr[1], ztop), (0, 0, -1), material=1, velocity=v, name="top"))
        return scene, top, bottom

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
            pieces_history=ph, n_touching=int(agg.n_touching), crack_plane=plane[0] if plane else None)


def run_crushing(config: CrushingConfig | dict | None = None, **kwargs) -> CrushingTestResult:
    """Shortcut: ``SingleParticleCrushingTest(config).run(**kwargs)``."""
    return SingleParticleCrushingTest(config).run(**kwargs)


__all__ = ["AgglomerateSection", "CrushingConfig", "CrushingTestResult", "MaterialSection", "PlatenSection",
           "RunSection", "SeatingSection", "SingleParticleCrushingTest", "run_crushing"]
