"""The virtual drained triaxial test with particle breakage (SPEC C7, thesis Ch. V §6, Ch. VI §2).

``TriaxialTest(config).run() → TriaxialResult``: balls of uniform size (a Table V.2 grading)
are deposited under gravity, frictionless, in a box of square base; gravity is switched off,
and six rigid walls consolidate the sample isotropically with stress servos (the four side
walls and the top; the bottom stays): by default first frictionless under a seating stress
(``loading.frictionless_consolidation``, ``loading.seating_stress``: a dense sample, as the lab
compacts its specimens to D_r = 0.9), then with friction restored to σ_3. Then the top platen
shears it by axial strain increments while the four side walls hold σ_3: after each
increment the platen stands still, the sample is balanced and read, then the breakage processor
of the oedometer (Fig. V.8, q_CN or any other criterion) breaks what that load breaks, the
platen still and the sides holding σ_3, and the next increment loads the broken sample again. Hertz–Mindlin with Table V.3, strengths
of Table V.2 with size hardening (Eqs. V.12, V.16), as in the oedometer.

The boundary (``sample.shape``) is by default the one of YADE's ``TriaxialTest`` (six
servo-controlled rigid walls round a cuboid); ``"cylinder"`` gives the lab's specimen shape, a
rigid cylinder whose radius a servo drives to hold σ_3 (:func:`rockfill.dem.cylinder` with a
:class:`~rockfill.dem.Servo`) between a fixed bottom and the top platen. In both the side walls
stay plane (the cylinder round and straight), so the sample cannot bulge or form a shear band
that meets a wall. The servo of a side wall holds ``σ_3 · H · W`` (the cylinder's
``σ_3 · 2π R H``) with the height and width of the moment (updated every ``loading.area_every``
steps). ``"membrane"`` is deposited and consolidated as ``"cylinder"`` (from the same deposit),
then the rigid cylinder is moved clear and a flexible membrane
(:class:`~rockfill.dem.membrane.FlexibleMembrane`) holds σ_3 through the shear: forces on the
outermost balls, updated every ``loading.membrane_every`` steps, so the sample bulges and a shear
band may run out through its side, as in the lab; its platens are then rough
(``loading.membrane_platen_friction``). Its volume is the one the membrane encloses, its
cross-section that volume over the height (the lab's mean-area correction), σ_3 the pressure
the membrane's forces stand for.

The readings are a :class:`~rockfill.records.TriaxialRecord` (ε_a, q = σ_1 − σ_3, ε_v,
contraction positive) that goes through the lab's own analysis
(:func:`rockfill.lab.triaxial.triaxial_indexes`: failure, φ_f, E_1, K_1, M_f, M_d), with the
gradation by mass and by number at every reading for the lab's breakage indices.

Room: experiments, the virtual triaxial test. May touch :mod:`rockfill.dem`,
:mod:`rockfill.breakage`, :mod:`rockfill.config`, :mod:`rockfill.records`, :mod:`rockfill.lab`
(gradations, triaxial indexes, breakage indices), :mod:`.triaxial_config`, :mod:`.packing` and the
oedometer's per-step row builders.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.breakage.processor import BreakageProcessor, BreakageSettings, unbalanced_force_ratio
from rockfill.breakage.replacement import comminution_limit
from rockfill.config import config_changes, json_digest
from rockfill.dem import HertzMindlinLaw, Material, Scene, Servo, cylinder, load_checkpoint, plane, save_checkpoint
from rockfill.dem.measure import local_bond_orders, solid_volumes_in_cylinder, void_ratio_box, void_ratio_cylinder
from rockfill.dem.membrane import FlexibleMembrane
from rockfill.dem.measure.interactions import count_scene_contacts
from rockfill.dem.portable import cube, dot3
from rockfill.dem.resize import set_material
from rockfill.errors import InputError
from rockfill.experiments.oedometer_config import processor_settings
from rockfill.experiments.oedometer_result import gradation_rows
from rockfill.experiments.packing import place_in_box, place_in_cylinder
from rockfill.experiments.triaxial_config import TriaxialConfig
from rockfill.records import TriaxialRecord

__all__ = ["TriaxialConfig", "TriaxialResult", "TriaxialTest", "read_triaxial_result", "run_triaxial"]

#: wall rows of the box: the bottom, the four sides (normals +x, −x, +y, −y), the top
BOTTOM, X_LOW, X_HIGH, Y_LOW, Y_HIGH, TOP = range(6)
SIDES = (X_LOW, X_HIGH, Y_LOW, Y_HIGH)
#: wall rows of the cylinder: the bottom, the cylinder, the top
CYLINDER_WALL, CYLINDER_TOP = 1, 2

#: bump when the deposition changes (invalidates cached deposits)
_DEPOSIT_VERSION = 1

#: packing fraction the deposited sample is sized for (frictionless balls poured under gravity)
_DEPOSIT_FRACTION = 0.6


@dataclass(frozen=True)
class TriaxialResult:
    """Result of :meth:`TriaxialTest.run`.

    Attributes
    ----------
    record : TriaxialRecord
        ε_a, q = σ_1 − σ_3 [Pa] and ε_v (contraction positive) from the start of the shear, at
        σ_3 = ``loading.confining_stress`` (origin ``"simulation"``).
    curve : DataFrame
        One row per reading (``reading`` 0 = end of consolidation): ``eps_target``, ``eps_a``,
        ``eps_v``, ``q``,
        ``sigma_1``, ``sigma_3`` (mean of the side walls), ``sigma_x``, ``sigma_y``, ``p``,
        ``q_moving`` (q as the platen stopped, before the balance), ``q_after_breakage`` (as the
        breakage processor leaves the sample after the breakage that reading's load caused, the
        platen still; NaN where nothing broke), ``sigma_3_after_breakage`` (the sides' mean
        stress then) [Pa],
        ``e``, ``height``, ``width_x``, ``width_y`` [m], ``n_particles``, ``mass`` [kg],
        ``solid_volume`` [m³], ``mean_cn`` (walls and a membrane count as a contact of the balls
        they push), ``q6`` and ``q6_averaged`` (the bulk's bond order,
        :meth:`TriaxialTest.bulk_bond_order`: a random packing about 0.42 and 0.20, FCC 0.575;
        NaN for a box too small to have a bulk), ``broken`` (at that reading), ``broken_total``,
        ``waves``, ``steps``, ``sim_time``, ``wall_time`` [s], ``dt`` [s], ``d_min`` [m],
        ``unbalanced``, ``settled`` (False where a balance ran out of ``loading.max_hold_time``,
        before the reading or after its breakage), and the steps and wall times [s] by phase:
        ``steps_shear``/``wall_shear`` (the platen moving), ``steps_hold``/``wall_hold``
        (balancing), ``steps_breakage``/``wall_breakage`` (the breakage processor).
    gradation : DataFrame
        ``reading, eps_a, size, passing_mass, passing_count`` [%]: the sample of each reading
        (before the breakage its load causes).
    initial_diameters, diameters : ndarray
        Sphere diameters [m] at the start of the shear and at the end (after the breakage of
        the last reading).
    config : TriaxialConfig
    events : list of dict
        The breakage processor's event log.
    """

    record: TriaxialRecord
    curve: pd.DataFrame
    gradation: pd.DataFrame
    initial_diameters: np.ndarray
    diameters: np.ndarray
    config: TriaxialConfig
    events: list = field(default_factory=list, repr=False)

    def indexes(self):
        """The lab's indexes of the record (:func:`rockfill.lab.triaxial.triaxial_indexes`)."""
        from rockfill.lab.triaxial import triaxial_indexes

        return triaxial_indexes(self.record)

    def relative_breakage(self) -> float:
        """Hardin's relative breakage B_r [-] of the final sample (by mass) against the consolidated one."""
        from rockfill.lab.breakage_indices import relative_breakage_hardin
        from rockfill.lab.gradation import Gradation

        sieves = np.unique(self.gradation["size"].to_numpy())
        g0, g1 = (Gradation.from_particles(d, cube(d), sizes=sieves, by="mass", name=name)
                  for d, name in ((self.initial_diameters, "consolidated"), (self.diameters, "final")))
        return float(relative_breakage_hardin(g0, g1).B_r)

    def summary(self) -> dict:
        ix = self.indexes()
        c = self.curve
        return dict(name=self.config.name, nominal_diameter=self.config.sample.nominal_diameter,
                    confining_stress=self.record.confining_stress,
                    criterion=self.config.breakage.criterion if self.config.breakage.enabled else "none",
                    n_initial=int(self.initial_diameters.size), n_final=int(self.diameters.size),
                    broken_total=int(c["broken_total"].iloc[-1]), relative_breakage=self.relative_breakage(),
                    failure_criterion=ix.failure_criterion, failure_axial_strain=ix.failure_axial_strain,
                    failure_deviator=ix.failure_deviator, friction_angle_deg=math.degrees(ix.friction_angle),
                    failure_stress_ratio=ix.failure_stress_ratio, secant_modulus=ix.secant_modulus,
                    bulk_modulus=ix.bulk_modulus, dilatancy_stress_ratio=ix.dilatancy_stress_ratio,
                    e_start=float(c["e"].iloc[0]), e_end=float(c["e"].iloc[-1]),
                    # older results have no bond order
                    q6_start=float(c["q6"].iloc[0]) if "q6" in c else float("nan"),
                    width=float(c["width_x"].iloc[0]), height=float(c["height"].iloc[0]),
                    steps=int(c["steps"].sum()), wall_time=float(c["wall_time"].sum()),
                    all_settled=bool(c["settled"].all()))

    def plot(self, axes=None):
        """q–ε_a and ε_v–ε_a with the failure and phase-transformation points (the lab's figure)."""
        return self.indexes().plot(axes=axes)

    def write(self, directory) -> list[Path]:
        """``curve.csv``, ``gradation.csv``, ``diameters.csv``, ``initial_diameters.csv``, ``events.csv``,
        the record as a lab table (``triaxial_record.csv``, which ``rockfill lab triaxial`` reads),
        ``summary.json``, the figure ``triaxial.png``/``.svg`` and the page ``triaxial.html``."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from rockfill.breakage.processor import events_table
        from rockfill.lab.triaxial import triaxial_records_table
        from rockfill.report.output import save_figure, write_csv, write_json

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        diam = pd.DataFrame({"diameter": self.diameters})
        out = [write_csv(d / "curve.csv", self.curve), write_csv(d / "gradation.csv", self.gradation),
               write_csv(d / "triaxial_record.csv", triaxial_records_table([self.record]), float_format="%.17g"),
               write_csv(d / "diameters.csv", diam),
               write_csv(d / "initial_diameters.csv", pd.DataFrame({"diameter": self.initial_diameters})),
               write_csv(d / "events.csv", events_table(self.events)),
               write_json(d / "summary.json", dict(config=self.config.model_dump(), summary=self.summary()))]
        fig, axes = plt.subplots(2, 1, figsize=(5.5, 6.5), sharex=True)
        self.plot(axes=axes)
        axes[0].set_title(f"{self.config.name}: σ_3 = {self.record.confining_stress / 1e3:g} kPa, "
                          f"d_n = {self.config.sample.nominal_diameter * 1e3:g} mm")
        fig.tight_layout()
        figs = save_figure(fig, d / "triaxial")
        plt.close(fig)
        return out + figs + [self._write_page(d, [p for p in figs if p.suffix == ".svg"])]

    def _write_page(self, d: Path, figures) -> Path:
        """``triaxial.html``: the lab's indexes of this test in words, its summary table and figure."""
        from rockfill.report.html import Section, summary_table, write_html_report
        from rockfill.report.lab_strength import lab_strength_section

        s = self.summary()
        text = (f"d_n = {s['nominal_diameter'] * 1e3:g} mm, σ_3 = {s['confining_stress'] / 1e3:g} kPa, breakage: "
                f"{s['criterion']}; {s['n_initial']} → {s['n_final']} particles ({s['broken_total']} breakages, "
                f"B_r = {s['relative_breakage']:.3g}). Failure ({s['failure_criterion']}) at ε_a = "
                f"{100 * s['failure_axial_strain']:.3g} %: q_f = {s['failure_deviator'] / 1e3:.4g} kPa, "
                f"φ_f = {s['friction_angle_deg']:.3g}°, M_f = {s['failure_stress_ratio']:.3g}; "
                f"E_1 = {s['secant_modulus'] / 1e6:.4g} MPa; e from {s['e_start']:.3f} to {s['e_end']:.3f}.")
        sections = [Section("Result", text, tables=[("summary (SI units)", summary_table(s))], figures=list(figures))]
        strength = lab_strength_section(d)
        return write_html_report(d / "triaxial.html", f"Virtual triaxial test: {self.config.name}",
            sections + ([strength] if strength is not None else []),
            note="rockfill triaxial run; the curve goes through rockfill.lab's triaxial analysis as a measured "
                 "test's would (ASTM D7181 failure: the peak, or 15 % axial strain).")


def _record(config: TriaxialConfig, curve: pd.DataFrame) -> TriaxialRecord:
    """The shear's record; ``max_size`` is the grading's d_M (the lab's d_M is its gradation's too)."""
    c = curve
    return TriaxialRecord(config.name, c["eps_a"].to_numpy(), c["q"].to_numpy(), c["eps_v"].to_numpy(),
                          config.loading.confining_stress, max_size=config.sample.grading()[1], origin="simulation",
                          meta=dict(nominal_diameter=config.sample.nominal_diameter,
                                    criterion=config.breakage.criterion if config.breakage.enabled else "none"))


class TriaxialTest:
    """Virtual drained triaxial test (SPEC C7). See the module docstring.

    Parameters
    ----------
    config : TriaxialConfig

    Examples
    --------
    >>> t = TriaxialTest(TriaxialConfig())
    >>> round(t.config.strain_rate(), 4)   # 1/s at I = 1e-4, d_n = 10 mm, σ_3 = 300 kPa
    0.1095
    """

    def __init__(self, config: TriaxialConfig):
        if not isinstance(config, TriaxialConfig):
            raise InputError("not a TriaxialConfig", source="TriaxialTest", value=type(config).__name__)
        self.config = config
        self.scene: Scene | None = None
        self.processor: BreakageProcessor | None = None
        #: deposited and consolidated in the servo cylinder (a membrane sample too, until its shear)
        self.cylindrical = config.sample.shape in ("cylinder", "membrane")
        #: the top platen's wall row and the confining walls' rows (none once a membrane holds σ_3)
        self.top, self.sides = (CYLINDER_TOP, (CYLINDER_WALL,)) if self.cylindrical else (TOP, SIDES)
        #: the flexible membrane of a ``"membrane"`` sample, from the start of its shear
        self.membrane: FlexibleMembrane | None = None
        lc = config.loading
        if config.sample.shape == "membrane" and lc.membrane_platen_friction == 0.0 and config.sample.slenderness > 1.5:
            import warnings

            warnings.warn(f"triaxial test {config.name!r}: a membrane sample {config.sample.slenderness:g} times as "
                          "high as wide between frictionless platens may lean over (nothing holds its ends "
                          "sideways); lubricated ends want sample.slenderness = 1, as in the lab", RuntimeWarning,
                          stacklevel=2)

    # ------------------------------------------------------------------ geometry and measures
    def widths(self) -> tuple[float, float]:
        """The box's widths along x and y [m]; the cylinder's diameter twice (the membrane's: of the
        upright cylinder of its volume and height)."""
        w = self.scene.wall_arrays
        if self.membrane is not None:
            d = 2.0 * self.membrane.cells(self.scene).mean_radius
            return d, d
        if self.cylindrical:
            d = 2.0 * float(w.radius[CYLINDER_WALL])
            return d, d
        pt = w.point
        return float(pt[X_HIGH, 0] - pt[X_LOW, 0]), float(pt[Y_HIGH, 1] - pt[Y_LOW, 1])

    def height(self) -> float:
        pt = self.scene.wall_arrays.point
        return float(pt[self.top, 2] - pt[BOTTOM, 2])

    def cross_section(self) -> float:
        """The area [m²] the top platen loads: ``W_x W_y``, the cylinder's ``π R²``."""
        wx, wy = self.widths()
        return math.pi * wx * wx / 4.0 if self.cylindrical else wx * wy

    def volume(self) -> float:
        """The sample's volume between its walls [m³]."""
        return self.cross_section() * self.height()

    def _push(self, k) -> float:
        if self.cylindrical and k == CYLINDER_WALL:
            # the cylinder's force vector sums to ~0: its push is the sum of its contacts' normal forces
            wc = self.scene.wall_contacts
            return float(wc.fn[wc.j == k].sum())
        w = self.scene.wall_arrays
        return -dot3(w.force[k], w.axis[k])

    def stresses(self) -> dict:
        """``sigma_1`` (top), ``sigma_x``, ``sigma_y`` (means of the two walls of each pair), ``sigma_3`` [Pa].

        The cylinder: ``sigma_3`` its push over ``2π R H``, and ``sigma_x = sigma_y = sigma_3``; the
        membrane: the pressure its forces (of its last update) stand for on its hulls of now
        (:meth:`~rockfill.dem.membrane.FlexibleMembrane.measured_stress`).
        """
        wx, wy = self.widths()
        h = self.height()
        s1 = self._push(self.top) / self.cross_section()
        if self.membrane is not None:
            s3 = self.membrane.measured_stress(self.scene)
            return dict(sigma_1=s1, sigma_x=s3, sigma_y=s3, sigma_3=s3)
        if self.cylindrical:
            s3 = self._push(CYLINDER_WALL) / (math.pi * wx * h)
            return dict(sigma_1=s1, sigma_x=s3, sigma_y=s3, sigma_3=s3)
        sx = 0.5 * (self._push(X_LOW) + self._push(X_HIGH)) / (h * wy)
        sy = 0.5 * (self._push(Y_LOW) + self._push(Y_HIGH)) / (h * wx)
        return dict(sigma_1=s1, sigma_x=sx, sigma_y=sy, sigma_3=0.5 * (sx + sy))

    def bond_order(self) -> tuple[np.ndarray, np.ndarray]:
        """Steinhardt's local q6 and Lechner–Dellago's q̄6 of every sphere
        (:func:`rockfill.dem.measure.local_bond_orders`, neighbours within 1.2 (R_i + R_j))."""
        p = self.scene.particles
        return local_bond_orders(p.pos, p.radius)

    def bulk_bond_order(self, orders=None) -> tuple[float, float]:
        """Mean q6 and q̄6 of the bulk: the spheres whose centres lie more than 3.4 R_max from
        every wall. Their shell of 1.2 (R_i + R_j) ≈ 2.4 R then lies where other centres can be
        (no closer than R to a wall): the wall layers, which lack part of it, read higher. q̄6
        also reads the neighbours' shells, some of which touch a wall: a small bias left, since
        a margin for it (5.8 R) would leave no bulk in a box six balls wide. NaN below 10 such
        spheres (a box under about six balls wide). 500 balls of 10 mm consolidated to 300 kPa
        read 0.42 and 0.20; the same deposit pressed frictionless to 1.5 MPa (``seating_stress
        = 1.5e6``), which orders it, 0.51 and 0.48 at e = 0.53; FCC 0.575 in both.
        ``orders``: the pair of :meth:`bond_order`, if already computed."""
        p = self.scene.particles
        w = self.scene.wall_arrays
        gap = 3.4 * float(p.radius.max())
        planes = [BOTTOM, self.top] if self.cylindrical else list(range(w.point.shape[0]))
        # signed distance of every centre from every plane, along its normal (into the sample)
        dist = np.einsum("wpk,wk->wp", p.pos[None, :, :] - w.point[planes, None, :], w.axis[planes])
        inside = np.all(dist > gap, axis=0)
        if self.membrane is not None:
            cx, cy = p.pos[:, 0].mean(), p.pos[:, 1].mean()
            inside &= self.membrane.cells(self.scene).mean_radius - np.hypot(p.pos[:, 0] - cx, p.pos[:, 1] - cy) > gap
        elif self.cylindrical:
            inside &= float(w.radius[CYLINDER_WALL]) - np.hypot(p.pos[:, 0], p.pos[:, 1]) > gap
        if inside.sum() < 10:
            return float("nan"), float("nan")
        q, q_avg = self.bond_order() if orders is None else orders
        return float(np.nanmean(q[inside])), float(np.nanmean(q_avg[inside]))

    def void_ratio(self) -> float:
        p = self.scene.particles
        pt = self.scene.wall_arrays.point
        if self.membrane is not None:
            # the membrane encloses every ball: only the platens cut them
            wide = float(np.hypot(p.pos[:, 0], p.pos[:, 1]).max() + 2.0 * p.radius.max())
            solid = float(solid_volumes_in_cylinder(p.pos, p.radius, wide, pt[BOTTOM, 2], pt[self.top, 2]).sum())
            return self.membrane.cells(self.scene).volume / solid - 1.0
        if self.cylindrical:
            return void_ratio_cylinder(p.pos, p.radius, 0.5 * self.widths()[0], pt[BOTTOM, 2], pt[self.top, 2])
        lower = (pt[X_LOW, 0], pt[Y_LOW, 1], pt[BOTTOM, 2])
        upper = (pt[X_HIGH, 0], pt[Y_HIGH, 1], pt[TOP, 2])
        return void_ratio_box(p.pos, p.radius, lower, upper)

    def face_areas(self) -> dict:
        """The present area [m²] of each moving wall's face of the box (of the cylinder: its mantle, its top)."""
        wx, wy = self.widths()
        h = self.height()
        if self.cylindrical:
            return {CYLINDER_WALL: math.pi * wx * h, CYLINDER_TOP: self.cross_section()}
        return {X_LOW: h * wy, X_HIGH: h * wy, Y_LOW: h * wx, Y_HIGH: h * wx, TOP: wx * wy}

    def update_areas(self, scene=None) -> None:
        """Set each servo's loaded area to the present face of the box.

        ``scene``: unused, the signature of a scene recorder (it runs every ``loading.area_every``
        steps); the areas are then up to that many steps old.
        """
        s = self.scene
        servos = [k for k in (self.top, *self.sides) if k < len(s.walls) and s.walls[k].servo is not None]
        if servos:  # none in the shear of a membrane sample: nothing to measure
            areas = self.face_areas()
            for k in servos:
                s.walls[k].servo.area = areas[k]

    # ------------------------------------------------------------------ building
    def _generate(self):
        sc = self.config.sample
        rng = np.random.default_rng(sc.seed)
        lo, hi = sc.grading()
        d = rng.uniform(lo, hi, sc.n_balls)
        r = np.sort(0.5 * d)[::-1]
        vol = 4.0 / 3.0 * math.pi * float(cube(r).sum())
        base = math.pi / 4.0 if self.cylindrical else 1.0  # cross-section over width²
        width = (vol / (_DEPOSIT_FRACTION * sc.slenderness * base)) ** (1.0 / 3.0)
        what = "a cylinder" if self.cylindrical else "a box"
        if width < 3 * hi:
            raise InputError(f"too few balls for {what} 3 balls wide", source=self.config.name,
                             field="sample.n_balls", value=sc.n_balls,
                             allowed=f"more balls ({what} would be {width * 1e3:.3g} mm wide)")
        h = vol / (self.config.loading.deposit_packing * base * width * width) + 2 * hi
        if self.cylindrical:
            return place_in_cylinder(r, 0.5 * width, h, rng, grow=2 * hi), r, width
        return place_in_box(r, width, h, rng, grow=2 * hi), r, width

    def deposit_key(self) -> str:
        """Hash of what the deposition depends on (the cache file name): sample, material, deposit settings."""
        c = json.loads(self.config.model_dump_json())
        dep = {k: v for k, v in c["loading"].items() if k.startswith("deposit_")}
        if c["sample"]["shape"] == "box":
            del c["sample"]["shape"]  # the key of a box deposit from before the cylinder
        elif c["sample"]["shape"] == "membrane":
            c["sample"]["shape"] = "cylinder"  # deposited as the cylinder's sample: one deposit for both
        return json_digest(dict(version=_DEPOSIT_VERSION, sample=c["sample"], material=c["material"], loading=dep), 16)

    def _deposit(self):
        c = self.config
        m = c.material
        pos, r, width = self._generate()
        ball0 = Material(m.young, m.poisson, m.density, 0.0, name="ball (deposition)")
        wall = Material(m.wall_young, m.wall_poisson, m.density, m.wall_friction_angle, name="wall")
        s = Scene([ball0, wall], HertzMindlinLaw(), gravity=(0, 0, -c.loading.deposit_gravity), damping=m.damping,
                  dt_safety=m.dt_safety, slabs=Scene.PORTABLE_SLABS)
        s.add_spheres(pos, r, 0)
        half = 0.5 * width
        s.add_wall(plane((0, 0, 0), (0, 0, 1), material=1, name="bottom"))
        if self.cylindrical:
            s.add_wall(cylinder((0, 0, 0), (0, 0, 1), half, material=1, name="cylinder"))
        else:
            s.add_wall(plane((-half, 0, 0), (1, 0, 0), material=1, name="x-"))
            s.add_wall(plane((half, 0, 0), (-1, 0, 0), material=1, name="x+"))
            s.add_wall(plane((0, -half, 0), (0, 1, 0), material=1, name="y-"))
            s.add_wall(plane((0, half, 0), (0, -1, 0), material=1, name="y+"))
        s.dt = m.dt_safety * s.critical_timestep()
        self.scene = s
        g = c.loading.deposit_gravity
        e_ref = float((s.particles.mass * g * r).sum())
        while s.time < c.loading.deposit_max_time:
            s.run(500)
            n_c = s.contacts.fn.size + s.wall_contacts.fn.size
            if n_c >= s.particles.n and s.kinetic_energy_now() < c.loading.deposit_energy_ratio * e_ref:
                break
        self.deposit_time = s.time

    def build(self, *, cache=None) -> Scene:
        """Deposit the sample (or load the deposit from ``cache``), add the top, consolidate to σ_3.

        ``cache``: a folder of deposits (:meth:`deposit_key`); tests at several σ_3 of one
        sample share one deposition, bit for bit.
        """
        path = None if cache is None else Path(cache) / f"triaxial_deposit_{self.deposit_key()}"
        if path is not None and path.with_suffix(".npz").exists() and path.with_suffix(".json").exists():
            self.scene = load_checkpoint(path.with_suffix(".npz"))
            self.deposit_time = json.loads(path.with_suffix(".json").read_text())["deposit_time"]
        else:
            self._deposit()
            if path is not None:
                from rockfill.atomic import atomic_write_text

                path.parent.mkdir(parents=True, exist_ok=True)
                save_checkpoint(self.scene, path.with_suffix(".npz"))
                atomic_write_text(path.with_suffix(".json"), json.dumps(dict(deposit_time=self.deposit_time)))
        c = self.config
        s = self.scene
        if not c.loading.frictionless_consolidation:
            self._restore_friction()
        s.gravity[:] = 0.0
        p = s.particles
        ztop = float((p.pos[:, 2] + p.radius).max())
        lc = c.loading
        s.add_wall(plane((0, 0, ztop + 0.05 * float(p.radius.min())), (0, 0, -1), material=1, name="top",
                         servo=Servo(lc.confining_stress, 1.0, c.wall_speed(), lc.servo_gain)))
        for k in self.sides:
            s.walls[k].servo = Servo(lc.confining_stress, 1.0, c.wall_speed(), lc.servo_gain)
        self.update_areas()
        s.add_recorder(self.update_areas, lc.area_every)
        return s

    def _set_targets(self, walls, stress):
        for k in walls:
            self.scene.walls[k].servo.target_stress = float(stress)

    def _restore_friction(self):
        m = self.config.material
        set_material(self.scene, 0, Material(m.young, m.poisson, m.density, m.friction_angle, name="ball"))

    # ------------------------------------------------------------------ phases
    def _balanced(self, walls) -> bool:
        lc = self.config.loading
        area = self.face_areas()
        ok = True
        for k in walls:
            target = self.scene.walls[k].servo.target_stress
            ok &= abs(self._push(k) / area[k] - target) < lc.stress_tolerance * target
        # the top need not touch during the shear: a sample that broke may stand clear of the still platen
        return ok and unbalanced_force_ratio(self.scene) < lc.unbalanced_tolerance

    def _settle(self, walls) -> bool:
        """Run until each servo wall of ``walls`` holds its target and the pack is balanced; False on time-out."""
        s = self.scene
        lc = self.config.loading
        t0 = s.time
        while True:
            s.run(lc.check_every)
            if self._balanced(walls):
                return True
            if s.time - t0 > lc.max_hold_time:
                return False

    def _hold(self, walls, ph) -> tuple[bool, int, int]:
        """Balance, break, balance again … until nothing breaks (Fig. V.8 at one reading)."""
        broken = waves = 0
        while True:
            w0, k0 = _time.perf_counter(), self.scene.step_count
            settled = self._settle(walls)
            ph["steps_hold"] += self.scene.step_count - k0
            ph["wall_hold"] += _time.perf_counter() - w0
            if self.processor is None:
                return settled, broken, waves
            rep = self.processor.process()
            broken += rep.broken
            waves += rep.waves
            ph["steps_breakage"] += rep.steps
            ph["wall_breakage"] += rep.wall_expansion + rep.wall_dynamic + rep.wall_critical
            if rep.broken == 0:
                return settled, broken, waves

    def _move_platen(self, target_height) -> int:
        """Move the top down to ``target_height`` at the platen speed; the last step lands on it exactly."""
        s = self.scene
        dist = self.height() - target_height
        if dist <= 0:
            return 0
        v = self.config.platen_speed(self._h0)
        n = int(math.floor(dist / (v * s.dt)))
        done = 0
        if n:
            s.set_wall_velocity(self.top, (0.0, 0.0, -v))
            done += s.run(n)
        rest = self.height() - target_height
        if rest > 0:
            s.set_wall_velocity(self.top, (0.0, 0.0, -rest / s.dt))
            done += s.run(1)
        s.set_wall_velocity(self.top, (0.0, 0.0, 0.0))
        return done

    def _start_membrane(self, cell: float) -> None:
        """Hand σ_3 from the rigid cylinder to the flexible membrane (slices of height ``cell`` [m]).

        The cylinder stops and is moved out to three times its radius, clear of any bulge, so
        that it loses its contacts and is never met again. The platens, the only walls left in
        play, become rough (``loading.membrane_platen_friction``, default the balls' friction
        angle: the lab's porous stones); between frictionless ones a sample twice as high as wide
        leans over, as a column with free ends (see the config: make it squat). The membrane's
        forces are set now and every ``membrane_every`` steps from here on.
        """
        s = self.scene
        c = self.config
        lc = c.loading
        m = c.material
        s.walls[CYLINDER_WALL].servo = None
        s.set_wall_radius(CYLINDER_WALL, 3.0 * float(s.wall_arrays.radius[CYLINDER_WALL]))
        phi = m.friction_angle if lc.membrane_platen_friction is None else lc.membrane_platen_friction
        set_material(s, 1, Material(m.wall_young, m.wall_poisson, m.density, phi, name="platen"))
        self._attach_membrane(cell)
        self.membrane.apply(s)

    def _attach_membrane(self, cell: float) -> None:
        """The membrane of slices ``cell`` [m] high holds σ_3 from now on (a resumed run: its forces
        of the last update come from the checkpoint)."""
        self.membrane = FlexibleMembrane(self.config.loading.confining_stress, BOTTOM, self.top, cell)
        self._membrane_cell = cell
        self.sides = ()
        self.scene.add_recorder(self.membrane.apply, self.config.loading.membrane_every)

    def _new_processor(self, d50):
        b = self.config.breakage
        # without an expansion_time of its own the expansion lasts the rule of the shipped
        # oedometer configs (TriaxialConfig.reference_expansion_time), whatever d_n
        st = processor_settings(b, d50, self.config.reference_expansion_time())
        return BreakageProcessor(self.scene, self.config.strength_law(), st, rng=self.config.sample.seed + 7919,
                                 dt_target=b.target_dt if b.density_scaling else None, loading_walls=(self.top,))

    # ------------------------------------------------------------------ readings
    def coordination_numbers(self) -> np.ndarray:
        """Contacts of each ball now, walls included and a membrane too (the curve's ``mean_cn``).

        The membrane is one more contact of each ball it pushes, as a wall is of the balls it
        touches: the breakage criteria count it so
        (:func:`~rockfill.breakage.processor.compute_sphere_stresses`).
        """
        cn = count_scene_contacts(self.scene, include_walls=True)
        if self.membrane is not None:
            cn = cn + np.any(self.scene.particles.ext_force != 0.0, axis=1)
        return cn

    def _measure(self, k, eps_target, rows, extra):
        s = self.scene
        p = s.particles
        c = self.config
        d = 2.0 * p.radius
        true_mass = c.material.density * 4.0 / 3.0 * math.pi * cube(p.radius)
        st = self.stresses()
        h = self.height()
        wx, wy = self.widths()
        vol = self.volume()
        if k == 0:
            self._h0, self._v0 = h, vol
        cn = self.coordination_numbers()
        q6, q6_avg = self.bulk_bond_order()
        if self.membrane is not None:
            # the barrel: the widest band a ball high against the two at the platens
            cells = self.membrane.cells(s)
            rr = cells.slice_radius
            band = min(rr.size, max(1, round(1.0 / c.loading.membrane_cell)))
            rr = np.convolve(rr, np.full(band, 1.0 / band), mode="valid")
            # the balls the membrane pushes (one alone in a slice is wrapped all round but pushed nowhere),
            # as the VTK frames' `membrane` field marks them
            pushed = int(np.count_nonzero(np.any(cells.force != 0.0, axis=1)))
            extra = dict(extra, membrane_balls=pushed, bulge=float(rr.max() / (0.5 * (rr[0] + rr[-1])) - 1.0))
        rows["curve"].append(dict(reading=k, eps_target=eps_target, eps_a=(self._h0 - h) / self._h0,
                                  eps_v=(self._v0 - vol) / self._v0, q=st["sigma_1"] - st["sigma_3"],
                                  p=(st["sigma_1"] + 2.0 * st["sigma_3"]) / 3.0, **st, e=self.void_ratio(),
                                  height=h, width_x=wx, width_y=wy, n_particles=p.n, mass=float(true_mass.sum()),
                                  solid_volume=float(4.0 / 3.0 * math.pi * cube(p.radius).sum()),
                                  mean_cn=float(cn.mean()), q6=q6, q6_averaged=q6_avg, d_min=float(d.min()),
                                  dt=float(s.dt),
                                  unbalanced=unbalanced_force_ratio(s), sim_time=s.time, **extra))
        eps = rows["curve"][-1]["eps_a"]
        rows["gradation"] += [dict(reading=k, eps_a=eps, size=r["size"], passing_mass=r["passing_mass"],
                                   passing_count=r["passing_count"])
                              for r in gradation_rows(k, 0.0, d, true_mass, self._sieves)]

    def _vtk(self, k):
        from rockfill.dem.io.vtk import VtkSeriesWriter, cylinder_surface, plane_surface, slice_bands_surface

        if self._vtk_writer is None:
            self._vtk_writer = VtkSeriesWriter(Path(self.config.output.directory) / "vtk", "triaxial",
                                               resume=self._resumed)
            if self._resumed:
                # frames written after the checkpoint by the run that was killed are written again
                self._vtk_writer.truncate_after(self.scene.time)
        s = self.scene
        p = s.particles
        w = s.wall_arrays
        size = 1.2 * max(self.height(), *self.widths())
        walls = []
        for j in range(len(s.walls)):
            if self.membrane is not None and j == CYLINDER_WALL:
                continue  # moved clear of the sample: the membrane holds it
            centre = w.point[j].copy()
            if j in self.sides:
                centre[2] = w.point[BOTTOM, 2] + 0.5 * self.height()
            if self.cylindrical and j == CYLINDER_WALL:
                walls.append(cylinder_surface(centre, w.axis[j], float(w.radius[j]), self.height()))
            else:
                walls.append(plane_surface(centre, w.axis[j], size if j in self.sides else 1.05 * max(self.widths())))
        if self.membrane is not None:
            walls.append(slice_bands_surface(*self.membrane.outline(s)))  # the last surface
        gen = self.processor.generations() if self.processor else np.zeros(p.n, np.int64)
        fields = dict(generation=gen, strength=p.strength, q6=self.bond_order()[0])
        if self.membrane is not None:
            # 1 where the membrane pushes (the balls of its last update)
            fields["membrane"] = np.any(p.ext_force != 0.0, axis=1).astype(np.int64)
        self._vtk_writer.write(s.time, p.pos, p.radius, velocities=p.vel, fields=fields, walls=walls)

    # ------------------------------------------------------------------ run
    def run(self, *, checkpoint=None, resume: bool = False, progress=None, max_readings: int | None = None,
            deposit_cache=None) -> TriaxialResult:
        """Run the test.

        Parameters
        ----------
        checkpoint : str or Path, optional
            Folder for ``scene.npz`` + ``state.json``, written after every reading.
        resume : bool
            Continue from the checkpoint in ``checkpoint`` (same config; ``loading.final_strain``
            and ``output`` may differ: a run carried on further is the uninterrupted one).
        progress : callable, optional
            ``progress(row_dict)`` after every reading.
        max_readings : int, optional
            Stop after that many readings of the shear (tests, interrupted runs).
        deposit_cache : str or Path, optional
            Folder of deposited samples (:meth:`build`).
        """
        c = self.config
        self._vtk_writer = None
        self._resumed = resume
        ck = None if checkpoint is None else Path(checkpoint)
        strains = c.strains()
        rows = dict(curve=[], gradation=[])
        phases = ("steps_shear", "wall_shear", "steps_hold", "wall_hold", "steps_breakage", "wall_breakage")
        start = 0
        if resume:
            if ck is None:
                raise InputError("resume needs a checkpoint folder", source=c.name, field="output.checkpoint",
                                 value=c.output.checkpoint, allowed="true (or a checkpoint= folder)")
            if not (ck / "state.json").exists():
                raise InputError("no checkpoint to resume from", source=str(ck), field="checkpoint",
                                 value="state.json missing")
            meta = json.loads((ck / "state.json").read_text())
            changed = config_changes(meta["config"], c, ignore=("output", "loading.final_strain"))
            if changed:
                raise InputError(f"checkpoint was written by another config (differs in {', '.join(changed)})",
                                 source=str(ck / "state.json"), field=changed[0])
            # the servos come back with their areas of the moment (the checkpoint keeps them): the
            # recorder goes on updating them on the same steps as in the uninterrupted run
            self.scene = load_checkpoint(ck / "scene.npz")
            s = self.scene
            s.add_recorder(self.update_areas, c.loading.area_every)
            if c.sample.shape == "membrane":
                # the checkpoint holds the membrane's forces, the rough platens and the cylinder moved clear
                self._attach_membrane(meta["membrane_cell"])
            self._h0, self._v0 = meta["h0"], meta["v0"]
            self._sieves = np.array(meta["sieves"])
            self._d0 = np.array(meta["initial_diameters"])
            rows = meta["rows"]
            start = meta["next_reading"]
            if start > strains.size + 1:
                last = rows["curve"][-1]["eps_target"]
                raise InputError("the checkpoint is past the final strain", source=str(ck / "state.json"),
                                 field="loading.final_strain", value=c.loading.final_strain,
                                 allowed=f">= {last:g} (its last reading)")
            self.processor = None
            if c.breakage.enabled:
                self.processor = self._new_processor(1.0)
                self.processor.load_state_dict(meta["processor"])
                self.processor.settings = BreakageSettings(**meta["settings"])
            s.dt = meta["dt"]
        else:
            self.build(cache=deposit_cache)
            d0 = 2.0 * self.scene.particles.radius
            d50 = float(np.median(d0))
            self.processor = self._new_processor(d50) if c.breakage.enabled else None
            dl = comminution_limit(d50, c.breakage.d_limit_factor)
            self._sieves = np.geomspace(dl * 0.9, d0.max() * 1.0001, 40)
            ph = dict.fromkeys(phases, 0)
            n0, tw = self.scene.step_count, _time.perf_counter()
            moving = (self.top,) + self.sides
            broken = waves = 0
            if c.loading.frictionless_consolidation:
                # compacted frictionless under the seating stress only: pressed frictionless to a
                # high σ_3, the near-uniform balls order (a 10 mm sample at 1.5 MPa came out as a
                # crystal, local q6 0.59, and carried 5 times the deviator of the others)
                self._set_targets(moving, min(c.loading.seating_stress, c.loading.confining_stress))
                _, broken, waves = self._hold(moving, ph)
                self._restore_friction()
                self._set_targets(moving, c.loading.confining_stress)
            settled, more, w2 = self._hold(moving, ph)
            broken, waves = broken + more, waves + w2
            if c.sample.shape == "membrane":
                # the cylinder hands σ_3 to the membrane; the sample settles in it, the top's servo
                # still holding σ_3, before reading 0
                self._start_membrane(c.loading.membrane_cell * d50)
                again, more, w2 = self._hold((self.top,), ph)
                settled, broken, waves = settled and again, broken + more, waves + w2
            # the shear starts from here: the top is driven by its speed from now on
            self.scene.walls[self.top].servo = None
            self.scene.set_wall_velocity(self.top, (0.0, 0.0, 0.0))
            self._d0 = 2.0 * self.scene.particles.radius.copy()
            total = self.processor.total_broken if self.processor else 0
            self._measure(0, 0.0, rows, dict(q_moving=0.0, q_after_breakage=np.nan, sigma_3_after_breakage=np.nan,
                                             broken=broken, broken_total=total, waves=waves, settled=settled,
                                             steps=self.scene.step_count - n0, wall_time=_time.perf_counter() - tw,
                                             **ph))
            if ck is not None:
                self._save(ck, 1, rows)
            if progress is not None:
                progress(rows["curve"][-1])
        for k in range(max(start, 1), strains.size + 1):
            if max_readings is not None and k - max(start, 1) >= max_readings:
                break
            eps = float(strains[k - 1])
            ph = dict.fromkeys(phases, 0)
            n0, tw = self.scene.step_count, _time.perf_counter()
            ph["steps_shear"] = self._move_platen(self._h0 * (1.0 - eps))
            ph["wall_shear"] = _time.perf_counter() - tw
            # the deviator while the platen moved, before the hold lets it relax
            st = self.stresses()
            q_moving = st["sigma_1"] - st["sigma_3"]
            w0, k0 = _time.perf_counter(), self.scene.step_count
            settled = self._settle(self.sides)
            ph["steps_hold"] += self.scene.step_count - k0
            ph["wall_hold"] += _time.perf_counter() - w0
            # the reading is the balanced sample that carries the load at ε_a; what that load breaks is
            # broken after it, the platen standing still (Fig. V.8: loading paused), and the next
            # increment loads the broken sample again. A reading after the breakage would catch the
            # deviator at the bottom of its drop, the platen not following the sample that gives way.
            self._measure(k, eps, rows, dict(q_moving=q_moving, q_after_breakage=np.nan,
                                             sigma_3_after_breakage=np.nan, broken=0, broken_total=0, waves=0,
                                             settled=settled))
            row = rows["curve"][-1]
            broken = waves = 0
            if self.processor is not None:
                # the sample was just balanced: look for breakage first, balance again only after one
                # (a crushable sample that breaks nothing runs exactly as a rigid one)
                rep = self.processor.process()
                ph["steps_breakage"] += rep.steps
                ph["wall_breakage"] += rep.wall_expansion + rep.wall_dynamic + rep.wall_critical
                broken, waves = rep.broken, rep.waves
                if rep.broken:
                    # as the processor leaves it (quasi-static, before balancing again)
                    st = self.stresses()
                    row["q_after_breakage"] = st["sigma_1"] - st["sigma_3"]
                    row["sigma_3_after_breakage"] = st["sigma_3"]
                    again, more, w2 = self._hold(self.sides, ph)
                    broken, waves = broken + more, waves + w2
                    row["settled"] = bool(settled and again)
            row.update(broken=broken, waves=waves, broken_total=self.processor.total_broken if self.processor else 0,
                       steps=self.scene.step_count - n0, wall_time=_time.perf_counter() - tw, **ph)
            if c.output.vtk_every and k % c.output.vtk_every == 0:
                self._vtk(k)
            if ck is not None:
                self._save(ck, k + 1, rows)
            if progress is not None:
                progress(rows["curve"][-1])
        return self._result(rows)

    def _save(self, ck: Path, next_reading, rows):
        from rockfill.atomic import atomic_write_text
        from rockfill.report.output import to_jsonable

        ck.mkdir(parents=True, exist_ok=True)
        save_checkpoint(self.scene, ck / "scene.npz")
        meta = dict(config=json.loads(self.config.model_dump_json()), next_reading=next_reading, h0=self._h0,
                    v0=self._v0, sieves=self._sieves.tolist(), initial_diameters=self._d0.tolist(), rows=rows,
                    dt=self.scene.dt, processor=None if self.processor is None else self.processor.state_dict(),
                    settings=None if self.processor is None else self.processor.settings.__dict__)
        if self.membrane is not None:
            meta["membrane_cell"] = self._membrane_cell
        atomic_write_text(ck / "state.json", json.dumps(to_jsonable(meta)))

    def _result(self, rows) -> TriaxialResult:
        curve = pd.DataFrame(rows["curve"])
        # the record starts at the shear: reading 0 is the consolidated sample
        return TriaxialResult(_record(self.config, curve), curve,
                              pd.DataFrame(rows["gradation"]), np.asarray(self._d0, float),
                              2.0 * self.scene.particles.radius.copy(), self.config,
                              list(self.processor.events) if self.processor else [])


def run_triaxial(config: TriaxialConfig, **kwargs) -> TriaxialResult:
    """``TriaxialTest(config).run(**kwargs)``."""
    return TriaxialTest(config).run(**kwargs)


def read_triaxial_result(directory) -> TriaxialResult:
    """A :class:`TriaxialResult` from the folder :meth:`TriaxialResult.write` filled (events not read back)."""
    d = Path(directory)
    need = [d / n for n in ("curve.csv", "gradation.csv", "diameters.csv", "initial_diameters.csv", "summary.json")]
    for f in need:
        if not f.exists():
            raise InputError("not a finished triaxial run", source=str(d), field=f.name, value="missing")
    cfg = TriaxialConfig.model_validate(json.loads((d / "summary.json").read_text())["config"])
    curve = pd.read_csv(need[0], comment="#")
    d0 = pd.read_csv(need[3])["diameter"].to_numpy()
    return TriaxialResult(_record(cfg, curve), curve, pd.read_csv(need[1], comment="#"), d0,
                          pd.read_csv(need[2])["diameter"].to_numpy(), cfg)
