"""Config of the virtual single-particle crushing test (SPEC C2); defaults = Table IV.3.

Room: experiments, single-particle crushing (see :mod:`.single_crushing`). Holds the pydantic
sections (agglomerate, material, platen, run, seating) and :class:`CrushingConfig`; every
field in SI units, validated with a one-line :class:`~rockfill.errors.InputError`. May touch
:mod:`rockfill.config` only.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator

from rockfill.config import ConfigModel

__all__ = ["AgglomerateSection", "CrushingConfig", "MaterialSection", "PlatenSection", "RunSection",
           "SeatingSection"]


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
    lattice_offset: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="shift of the lattice against the carving sphere, in ball diameters d_e "
                                     "(builder 'lattice' only): where the sphere cuts the layers, hence the "
                                     "balls each platen meets first")

    @field_validator("lattice_offset")
    @classmethod
    def _offset_lattice_only(cls, v, info):
        if any(x != 0.0 for x in v) and info.data.get("builder") == "yade":
            raise ValueError("a lattice offset needs builder = 'lattice' (the 'yade' builder is YADE's lattice)")
        if not all(math.isfinite(x) and abs(x) <= 2.0 for x in v):
            raise ValueError("each component must be finite and within ±2 ball diameters")
        return v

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
