"""Config of the virtual oedometer test (SPEC C5); defaults = Tables V.2–V.3.

Room: experiments, the virtual oedometer (see :mod:`.oedometer`). Holds the pydantic
sections (sample, material, loading, breakage, output), :class:`OedometerConfig` with the
quantities derived from it (platen speed cap, strength law, stress levels), and the Table V.2
row lookup by nominal size; every field in SI units. May touch :mod:`rockfill.config`,
:mod:`rockfill.breakage.strength` (and :mod:`rockfill.breakage.criteria`, lazily, for the
criterion names) and :mod:`rockfill.errors`; nothing runs here.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from rockfill.breakage.strength import TABLE_V2, WEIBULL_MODULUS, WeibullStrength, m_t_from_friction
from rockfill.config import ConfigModel
from rockfill.errors import InputError

__all__ = ["BreakageConfig", "LoadingConfig", "MaterialConfig", "OedometerConfig", "OutputConfig", "SampleConfig",
           "processor_settings", "reference_expansion_time", "table_v2_strength"]

_ROWS = {round(k, 6): v for k, v in TABLE_V2.items()}


def _row(d_n: float):
    key = round(d_n * 1e3, 6)
    if key not in _ROWS:
        return None
    return _ROWS[key]


def table_v2_strength(nominal_diameter: float, breakage: "BreakageConfig") -> WeibullStrength:
    """The strength law of a sample of nominal size ``d_n`` [m] (Eqs. V.12, V.16).

    ``q_0`` is ``breakage.q_s`` at ``breakage.strength_diameter`` (unset: at ``d_n``), or else
    Table V.2's ``q_s`` of the row of ``d_n``; Weibull modulus ``breakage.weibull_modulus``;
    size hardening ``q_0 ∝ d^b`` with ``b = breakage.size_exponent`` (unset: ``−3/m``, Eq. V.12).
    """
    d_ref = nominal_diameter
    if breakage.q_s is not None:
        q0 = breakage.q_s
        if breakage.strength_diameter is not None:
            d_ref = breakage.strength_diameter
    else:
        row = _row(nominal_diameter)
        if row is None:
            raise InputError("no Table V.2 row: set breakage.q_s", field="breakage.q_s", value=nominal_diameter)
        q0 = row.q_s
    return WeibullStrength(q0, d_ref, breakage.weibull_modulus, breakage.size_exponent)


def reference_expansion_time(d_min: float, breakage: "BreakageConfig", material: "MaterialConfig") -> float:
    """``expansion_steps · dynamic_dt_factor · dt_safety · (d_min/2) sqrt(ρ/E)`` [s]: the expansion's
    reduced steps at the P-wave step of the smallest initial ball ``d_min`` [m]."""
    b, m = breakage, material
    return b.expansion_steps * b.dynamic_dt_factor * m.dt_safety * 0.5 * d_min * math.sqrt(m.density / m.young)


def processor_settings(breakage: "BreakageConfig", d50: float, expansion_time: float | None = None):
    """The breakage processor's settings (:class:`~rockfill.breakage.processor.BreakageSettings`) of a
    breakage section, for a sample of median size ``d50`` [m] (``d_limit = d_limit_factor · d50``).

    ``expansion_time`` [s]: used where the section gives none.
    """
    from rockfill.breakage.processor import BreakageSettings
    from rockfill.breakage.replacement import comminution_limit

    b = breakage
    return BreakageSettings(criterion=b.criterion, m_s=b.m_s, m_t=b.resolved_m_t(),
                            d_limit=comminution_limit(d50, b.d_limit_factor), expansion_steps=b.expansion_steps,
                            initial_fraction=b.initial_fraction, dynamic_dt_factor=b.dynamic_dt_factor,
                            critical_unbalanced=b.critical_unbalanced, max_dynamic_time=b.max_dynamic_time,
                            quiet_time=b.quiet_time, detect_every=b.detect_every, expansion_every=b.expansion_every,
                            expansion_time=b.expansion_time if b.expansion_time is not None else expansion_time,
                            density_scaling=b.density_scaling)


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

    The strength law: ``q_0(d) = q_s (d/d_s)^b`` (Eqs. V.12, IV.5) with ``d_s =
    strength_diameter`` (unset: the sample's ``d_n``; needs ``q_s``) and ``b = size_exponent``
    (unset: ``−3/m``, ``m = weibull_modulus``). ``rockfill … --strength-from FILE`` sets the
    four from measured crushing tests (:mod:`rockfill.breakage.lab_strength`).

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
    strength_diameter: float | None = Field(None, gt=0)
    size_exponent: float | None = Field(None, le=0)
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
        if self.strength_diameter is not None and self.q_s is None:
            raise ValueError("strength_diameter is the size at which q_s is given: set q_s too")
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
        return reference_expansion_time(self.sample.grading()[0], self.breakage, self.material)

    def strength_law(self) -> WeibullStrength:
        return table_v2_strength(self.sample.nominal_diameter, self.breakage)

    def levels(self) -> np.ndarray:
        """Stress levels after the pre-compression [Pa]: k·increment up to ``final_stress``."""
        lo, inc, hi = self.loading.precompression, self.loading.increment, self.loading.final_stress
        k0 = int(math.floor(lo / inc)) + 1
        k1 = int(math.floor(hi / inc + 1e-9))
        lv = inc * np.arange(k0, k1 + 1)
        return lv if lv.size else np.array([hi])
