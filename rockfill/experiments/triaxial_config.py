"""Config of the virtual drained triaxial test with particle breakage (SPEC C7); SI units.

Room: experiments, the virtual triaxial test (see :mod:`.triaxial`). Holds the pydantic
sections (sample, loading, output) and :class:`TriaxialConfig`, which takes its material and
breakage sections from the oedometer's (Table V.3 contacts, the PBM of Ch. V §3 with Table
V.2 strengths), so that the two virtual tests of one material share every parameter but the
boundary conditions. May touch :mod:`.oedometer_config`, :mod:`rockfill.config`,
:mod:`rockfill.breakage.strength` and :mod:`rockfill.errors`; nothing runs here.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from rockfill.breakage.strength import WeibullStrength
from rockfill.config import ConfigModel
from rockfill.experiments.oedometer_config import (BreakageConfig, MaterialConfig, _row, reference_expansion_time,
                                                  table_v2_strength)

__all__ = ["TriaxialConfig", "TriaxialLoadingConfig", "TriaxialOutputConfig", "TriaxialSampleConfig"]


class TriaxialSampleConfig(ConfigModel):
    """Sample: ``n_balls`` of uniform sizes, ``slenderness`` = height/width.

    Sizes [m]; unset ``d_min``/``d_max`` come from the Table V.2 row of ``nominal_diameter``
    (2.5, 5 or 10 mm), as in the oedometer. ``shape``: ``"box"``, a box of square base in six
    servo walls (YADE's ``TriaxialTest``), or ``"cylinder"``, the lab's specimen shape: a
    cylinder whose radius a servo drives to hold σ_3 (a rigid stand-in for the membrane: it
    stays round and straight, the sample cannot bulge), or ``"membrane"``: deposited and
    consolidated in that cylinder, then sheared in a flexible membrane
    (:class:`rockfill.dem.membrane.FlexibleMembrane`: σ_3 as forces on the outermost balls,
    so the sample may bulge and a shear band may run out through its side). The width (the cylinder's diameter)
    follows from the balls' volume so that the deposited sample is about ``slenderness``
    times as high as it is wide (the lab's 300 × 600 mm specimens: 2).
    """

    shape: Literal["box", "cylinder", "membrane"] = "box"
    nominal_diameter: float = Field(10e-3, gt=0)
    n_balls: int = Field(1000, ge=8, le=100000)
    d_min: float | None = Field(None, gt=0)
    d_max: float | None = Field(None, gt=0)
    slenderness: float = Field(2.0, ge=0.5, le=4.0)
    seed: int = 1

    @model_validator(mode="after")
    def _sizes(self):
        if _row(self.nominal_diameter) is None and None in (self.d_min, self.d_max):
            raise ValueError("no Table V.2 row for this nominal_diameter: give d_min and d_max")
        lo, hi = self.grading()
        if not lo <= hi:
            raise ValueError("d_min must be <= d_max")
        return self

    def grading(self) -> tuple[float, float]:
        row = _row(self.nominal_diameter)
        return (self.d_min if self.d_min is not None else row.grading[0],
                self.d_max if self.d_max is not None else row.grading[1])


class TriaxialLoadingConfig(ConfigModel):
    """Deposition, isotropic consolidation to ``confining_stress`` and strain-controlled shear.

    The shear moves the top platen by ``strain_increment`` of the height at a time, then holds
    it still (the confining walls keep σ_3) until the sample is balanced and the breakage
    processor finds nothing more to break; the record takes one reading per increment.
    ``inertial_number`` sets the platen's speed: ``ε̇ = I / (d_n sqrt(ρ/σ_3))`` (GDR MiDi's
    inertial number; below 1e-3 the shear is quasi-static), unless ``axial_speed`` [m/s] is
    given. ``wall_speed`` caps the confining walls (default 0.05 m/s × d_n/2.5 mm, the
    oedometer's pre-compression speed). ``frictionless_consolidation``: compact the
    frictionless deposit under ``seating_stress`` (the oedometer's pre-compression, 30 kPa),
    then restore friction and consolidate to σ_3 (a dense sample, as the lab's specimens
    compacted to D_r = 0.9; pressed frictionless to a high σ_3 the near-uniform balls order
    into a crystal); false: restore friction first and consolidate to σ_3 with it, as the
    oedometer does (a looser sample). ``sample.shape = "membrane"``: ``membrane_cell``, the
    height of the membrane's slices over the initial d_50 (a ball counts in every slice it
    reaches into); ``membrane_every``, steps between two updates
    of its forces; ``membrane_platen_friction`` [rad], the platens' friction angle once the
    membrane holds σ_3 (default the balls' ``friction_angle``: rough platens, as the lab's
    porous stones). Frictionless platens (lubricated ends) want a squat sample, as in the lab
    (``sample.slenderness = 1``, Rowe & Barden 1964): nothing then holds the sample's ends
    sideways, and 500 balls of 10 mm at 300 kPa twice as high as wide leaned over as a column
    with free ends (the top's centroid 47 mm beside the bottom's), q fell to a sixth of its peak
    by 9 % and the readings at 9.5 and 10 % did not settle; as high as wide the same balls run
    to 15 % and settle at every reading. With rough platens the slender sample peaks at 4.5 %,
    keeps 74 % of its peak at 10 % and barrels.
    """

    deposit_gravity: float = Field(9.81, gt=0)
    deposit_packing: float = Field(0.25, gt=0.01, lt=0.45)
    deposit_max_time: float = Field(0.5, gt=0)
    deposit_energy_ratio: float = Field(0.01, gt=0)
    frictionless_consolidation: bool = True
    seating_stress: float = Field(30e3, gt=0)
    confining_stress: float = Field(300e3, gt=0)
    strain_increment: float = Field(0.0025, gt=0, le=0.05)
    final_strain: float = Field(0.15, gt=0, le=0.5)
    inertial_number: float = Field(1e-4, gt=0, le=1e-2)
    axial_speed: float | None = Field(None, gt=0)
    wall_speed: float | None = Field(None, gt=0)
    servo_gain: float = Field(0.05, gt=0, le=1)
    stress_tolerance: float = Field(0.01, gt=0, lt=0.5)
    unbalanced_tolerance: float = Field(0.02, gt=0, lt=1)
    check_every: int = Field(200, ge=1)
    area_every: int = Field(50, ge=1)
    max_hold_time: float = Field(0.5, gt=0)
    membrane_cell: float = Field(0.25, ge=0.05, le=4.0)
    membrane_every: int = Field(50, ge=1)
    membrane_platen_friction: float | None = Field(None, ge=0, lt=math.pi / 2)

    @model_validator(mode="after")
    def _order(self):
        if self.final_strain < self.strain_increment:
            raise ValueError("final_strain must be >= strain_increment")
        return self


class TriaxialOutputConfig(ConfigModel):
    """Where and what to write. ``vtk_every``: a VTK frame every that many increments (0 = none)."""

    directory: str = "triaxial_out"
    vtk_every: int = Field(0, ge=0)
    checkpoint: bool = True


class TriaxialConfig(ConfigModel):
    """A virtual drained triaxial test (SPEC C7); sections as the TOML tables of the same names.

    The breakage section is the oedometer's, with density scaling on by default (the shipped
    oedometer configs turn it on too), and an unset ``breakage.expansion_time`` meaning
    :meth:`reference_expansion_time` of this sample (the rule the oedometer configs write out
    per size) rather than a step count.
    """

    name: str = "triaxial"
    sample: TriaxialSampleConfig = TriaxialSampleConfig()
    material: MaterialConfig = MaterialConfig()
    loading: TriaxialLoadingConfig = TriaxialLoadingConfig()
    breakage: BreakageConfig = BreakageConfig(density_scaling=True)
    output: TriaxialOutputConfig = TriaxialOutputConfig()

    @model_validator(mode="after")
    def _strength(self):
        if self.breakage.enabled and self.breakage.q_s is None and _row(self.sample.nominal_diameter) is None:
            raise ValueError(f"no Table V.2 row for nominal_diameter = {self.sample.nominal_diameter:g} m: "
                             "set breakage.q_s (the strength at d_n)")
        return self

    def strain_rate(self) -> float:
        """Axial strain rate of the shear [1/s] at ``loading.inertial_number``: ``I / (d_n sqrt(ρ/σ_3))``."""
        m, lc = self.material, self.loading
        return lc.inertial_number / (self.sample.nominal_diameter * math.sqrt(m.density / lc.confining_stress))

    def platen_speed(self, height: float) -> float:
        """The top platen's speed [m/s] for a sample of ``height`` [m]."""
        if self.loading.axial_speed is not None:
            return self.loading.axial_speed
        return self.strain_rate() * height

    def wall_speed(self) -> float:
        """Cap of the confining walls' (and the consolidating platen's) speed [m/s]."""
        if self.loading.wall_speed is not None:
            return self.loading.wall_speed
        return 0.05 * self.sample.nominal_diameter / 2.5e-3

    def strains(self):
        """Axial strains [-] of the readings after the start: k·increment up to ``final_strain``."""
        import numpy as np

        inc, top = self.loading.strain_increment, self.loading.final_strain
        return inc * np.arange(1, int(math.floor(top / inc + 1e-9)) + 1)

    def reference_expansion_time(self) -> float:
        """As :meth:`OedometerConfig.reference_expansion_time`, for this sample's grading [s]."""
        return reference_expansion_time(self.sample.grading()[0], self.breakage, self.material)

    def strength_law(self) -> WeibullStrength:
        """Table V.2's ``q_s`` at ``d_n`` (or ``breakage.q_s``), size hardening with ``m`` (Eqs. V.12, V.16)."""
        return table_v2_strength(self.sample.nominal_diameter, self.breakage)
