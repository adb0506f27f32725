"""Config of the virtual multi-particle crushing test (SPEC C4); defaults = Table V.1.

Room: experiments, multi-particle crushing (see :mod:`.multi_crushing`). Holds the pydantic
sections (pack, agglomerate, rigid, bonded — the single-particle test's
:class:`~.crushing_config.MaterialSection` with Table V.1's values —, run) and :class:`MultiCrushingConfig`; every field in SI
units, validated with a one-line :class:`~rockfill.errors.InputError`. May touch
:mod:`rockfill.config` and :mod:`.crushing_config`.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from rockfill.config import ConfigModel
from rockfill.experiments.crushing_config import MaterialSection

__all__ = ["BondedSection", "MultiAgglomerateSection", "MultiCrushingConfig", "MultiRunSection", "PackSection",
           "RigidSection"]


class PackSection(ConfigModel):
    """The pack of rigid balls and its container (Ch. V §2.1)."""

    n_balls: int = Field(75, ge=2, le=5000, description="number of balls, the agglomerate included [-]")
    ball_diameter: float = Field(7.76e-3, gt=0, le=1.0, description="rigid ball diameter [m] (Table V.1)")
    container_diameter: float = Field(40e-3, gt=0, le=10.0, description="cylinder diameter [m]")
    container_height: float = Field(80e-3, gt=0, le=10.0, description="cylinder height [m]")
    seed: int = Field(0, ge=0, description="seed of the balls' starting positions (one pack per seed)")
    gravity: float = Field(9.81, ge=0.0, le=1e3, description="gravity [m/s²], during deposition and compression")
    deposit_max_time: float = Field(2.0, gt=0, le=100.0, description="longest deposition [s]")
    deposit_energy_ratio: float = Field(1e-5, gt=0, lt=1.0,
                                        description="deposition ends when the kinetic energy falls below this "
                                                    "fraction of Σ m g R [-]")

    @model_validator(mode="after")
    def _fits(self):
        if self.ball_diameter >= self.container_diameter:
            raise ValueError(f"ball_diameter {self.ball_diameter:g} m does not fit the container "
                             f"(container_diameter {self.container_diameter:g} m)")
        rc = 0.5 * self.container_diameter
        v_balls = self.n_balls * math.pi / 6.0 * self.ball_diameter ** 3
        if v_balls > 0.35 * math.pi * rc * rc * self.container_height:
            raise ValueError(f"{self.n_balls} balls of {self.ball_diameter:g} m fill more than 35 % of the container: "
                             "they cannot be placed apart before the deposition")
        return self


class MultiAgglomerateSection(ConfigModel):
    """The crushable particle that replaces one ball of the pack (C1, 487 balls by default)."""

    ball_diameter: float = Field(0.8e-3, gt=0, description="elementary ball diameter d_e [m] (Table V.1)")
    builder: Literal["yade", "lattice"] = Field(
        "yade", description="'yade': YADE's first-step bond test; 'lattice': every lattice neighbour bonded")
    gamma_int: float = Field(1.0, ge=1.0, le=2.0, description="interaction range coefficient γ_int [-] (Eq. IV.11)")
    orientation: float = Field(0.0, ge=-180.0, le=180.0, description="HCP tilt from the horizontal [deg]")
    replaced: int | None = Field(None, ge=0, description="row of the ball replaced (by height, 0 = lowest); "
                                                         "None = drawn from choice_seed")
    choice_seed: int = Field(0, ge=0, description="seed of the ball drawn when replaced is None")


class RigidSection(ConfigModel):
    """Table V.1: the unbreakable balls and the container walls (the linear law of Eq. IV.8)."""

    young: float = Field(0.06e9, gt=0, le=1e13, description="Young's modulus [Pa]")
    poisson: float = Field(0.45, ge=0.0, le=1.0, description="Poisson's ratio = k_s/k_n [-]")
    density: float = Field(2680.0, gt=0, le=1e5, description="ball density ρ [kg/m³]")
    friction_angle: float = Field(0.52, ge=0.0, lt=math.pi / 2,
                                  description="friction angle [rad]; 0 while the pack is poured")


class BondedSection(MaterialSection):
    """Table V.1: the agglomerate's balls and bonds; the single-particle test's fields and rules."""

    friction_angle: float = Field(0.52, ge=0.0, lt=math.pi / 2, description="bond friction angle φ_b [rad]")
    tensile_strength: float = Field(4.6e6, ge=0.0, le=1e11, description="bond tensile strength t [Pa]")
    cohesion: float = Field(46.0e6, ge=0.0, le=1e12, description="bond cohesion c [Pa]")


class MultiRunSection(ConfigModel):
    """Loading, failure rule and numerics."""

    loading_rate: float = Field(0.1, gt=0.0, le=10.0, description="top wall speed [m/s] (Ch. V §2.1)")
    failure_fraction: float = Field(0.05, gt=0.0, le=1.0,
                                    description="the agglomerate has failed once this fraction of its bonds broke "
                                                "(Cil & Alshibli 2014b, Ch. V §2.1) [-]")
    max_travel: float = Field(0.5, gt=0.0, le=0.9,
                              description="top wall travel / pack height at which an unbroken test stops [-]")
    damping: float = Field(0.3, ge=0.0, lt=1.0, description="Cundall local damping λ [-] (Table V.1)")
    dt_safety: float = Field(0.5, gt=0.0, le=1.0, description="dt = dt_safety × P-wave step [-]")
    record_every: int = Field(200, ge=1, description="steps between history rows (and failure checks)")
    threads: int | None = Field(None, ge=1, le=256, description="numba threads; None = engine default")


class MultiCrushingConfig(ConfigModel):
    """Multi-particle crushing test; every field in SI units. Defaults = Table V.1."""

    pack: PackSection = PackSection()
    agglomerate: MultiAgglomerateSection = MultiAgglomerateSection()
    rigid: RigidSection = RigidSection()
    bonded: BondedSection = BondedSection()
    run: MultiRunSection = MultiRunSection()

    @field_validator("agglomerate")
    @classmethod
    def _ball_fits(cls, v, info):
        pack = info.data.get("pack")
        if pack is not None and v.ball_diameter >= pack.ball_diameter / 2.0:
            raise ValueError(f"ball_diameter {v.ball_diameter:g} m: an agglomerate ball must be smaller than half "
                             f"the rigid ball it replaces ({pack.ball_diameter:g} m)")
        if pack is not None and v.replaced is not None and v.replaced >= pack.n_balls:
            raise ValueError(f"replaced = {v.replaced}: the pack has balls 0..{pack.n_balls - 1}")
        return v
