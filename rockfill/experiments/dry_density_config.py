"""Config of the virtual dry density test by vibration (SPEC C6, thesis Ch. III §5.1).

Room: experiments, the dry density test (see :mod:`.dry_density`). Holds the pydantic
sections (sample, material, vibration, run) and :class:`DryDensityConfig`; every field in SI
units, validated with a one-line :class:`~rockfill.errors.InputError`. May touch
:mod:`rockfill.config`.

The thesis gives the mould (303 × 418 mm for d_M = 60 mm), the vibration (A = 2 mm,
ω = 100π, φ₀ = π/2, for 1 min), the scaling of mould, amplitude and pressure by
``f = d_M / 60 mm``, the linear law with E = 60 MPa, ν = 0.45 and a density of 2680 kg/m³,
and the replacement of the fines below 5 mm by 5 mm balls. It does not give the friction,
the damping, the plate's pressure or the mass poured: the pressure is the lab's 14 kPa
(Ch. III §4.1, scaled by ``f`` as the thesis says), friction and damping YADE's defaults
(``FrictMat.frictionAngle = 0.5``, ``NewtonIntegrator.damping = 0.2``), and the mass the one
that fills the mould at a solid fraction of 0.6.
"""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from rockfill.config import ConfigModel

__all__ = ["DensityMaterialSection", "DensityRunSection", "DensitySampleSection", "DryDensityConfig",
           "VibrationSection"]

#: the built-in (synthetic) H-gradations, by name: rockfill/data/examples/gradations_synthetic.csv
BUILTIN_GRADATIONS = ("H10", "H20", "H40", "H60", "H80", "H100")


class DensitySampleSection(ConfigModel):
    """The particles and the mould (Ch. III §5.1)."""

    gradation: str = Field("H10", min_length=1,
                           description="a built-in H-gradation (H10 ... H100, synthetic) or 'FILE.csv:COLUMN' "
                                       "(a gradation table as rockfill lab reads it)")
    reference_size: float = Field(60e-3, gt=0, le=10.0,
                                  description="d_M of the reference mould [m] (f = d_M / reference_size)")
    mould_diameter: float = Field(0.303, gt=0, le=100.0, description="mould diameter at the reference d_M [m]")
    mould_height: float = Field(0.418, gt=0, le=100.0, description="mould height at the reference d_M [m]")
    fines_size: float = Field(5e-3, gt=0, le=10.0,
                              description="every particle finer than this is a ball of this diameter [m]")
    fill_solid_fraction: float = Field(0.6, gt=0.1, lt=0.75,
                                       description="solid volume poured / mould volume [-]")
    max_particles: int = Field(200_000, ge=1, description="refuse samples of more particles than this")
    seed: int = Field(0, ge=0, description="seed of the sizes drawn and of the starting positions")

    @model_validator(mode="after")
    def _sizes(self):
        if self.fines_size >= self.reference_size:
            raise ValueError(f"fines_size {self.fines_size:g} m must be below reference_size "
                             f"{self.reference_size:g} m")
        return self


class DensityMaterialSection(ConfigModel):
    """The linear contact law of the thesis (Cundall & Strack) and the walls."""

    young: float = Field(60e6, gt=0, le=1e13, description="Young's modulus [Pa] (thesis: 60 MPa)")
    poisson: float = Field(0.45, ge=0.0, le=1.0, description="k_s/k_n, YADE's 'Poisson's ratio' [-] (0.45)")
    density: float = Field(2680.0, gt=0, le=1e5, description="particle density [kg/m³] (2680)")
    friction_angle: float = Field(0.5, ge=0.0, lt=math.pi / 2,
                                  description="ball friction angle [rad] (thesis silent: YADE's default)")
    wall_young: float = Field(60e6, gt=0, le=1e13, description="mould and plate Young's modulus [Pa]")
    wall_friction_angle: float = Field(0.0, ge=0.0, lt=math.pi / 2,
                                       description="mould and plate friction angle [rad]")
    damping: float = Field(0.2, ge=0.0, lt=1.0,
                           description="Cundall local damping [-] (thesis silent: YADE's default)")
    dt_safety: float = Field(0.5, gt=0.0, le=1.0, description="dt = dt_safety × P-wave step [-]")


class VibrationSection(ConfigModel):
    """The plate and its vibration ``Z(t) = A sin(ωt + φ₀)``, both scaled by f."""

    amplitude: float = Field(2e-3, gt=0, le=1.0, description="A at the reference d_M [m] (2 mm)")
    frequency: float = Field(50.0, gt=0, le=1e4, description="ω / 2π [Hz] (ω = 100π)")
    phase: float = Field(math.pi / 2, ge=-2 * math.pi, le=2 * math.pi, description="φ₀ [rad] (π/2)")
    pressure: float = Field(14e3, gt=0.0, le=1e7,
                            description="static pressure of plate and vibrator at the reference d_M [Pa] (14 kPa)")
    plate_mass: float | None = Field(None, gt=0,
                                     description="mass of plate and vibrator [kg]; None = their weight is the "
                                                 "pressure (a dead weight, pressure × area / g)")
    duration: float = Field(60.0, gt=0, le=3600.0, description="vibration time [s] (thesis: 1 min)")
    record_every: int = Field(5, ge=1, description="cycles between rows of the compaction history")
    scale_with_size: bool = Field(True, description="scale mould, amplitude and pressure by f (the thesis)")


class DensityRunSection(ConfigModel):
    """Deposition and numerics."""

    gravity: float = Field(9.81, gt=0, le=1e3, description="gravity [m/s²]")
    deposit_max_time: float = Field(3.0, gt=0, le=100.0, description="longest deposition [s]")
    settle_max_time: float = Field(1.0, gt=0, le=100.0, description="longest rest under the plate [s]")
    energy_ratio: float = Field(1e-4, gt=0, lt=1.0,
                                description="a phase ends once the kinetic energy is below this fraction of "
                                            "Σ m g R [-]")
    threads: int | None = Field(None, ge=1, le=256, description="numba threads; None = engine default")


class DryDensityConfig(ConfigModel):
    """Dry density test by vibration; every field in SI units. Defaults: the thesis's d_M = 10 mm sample."""

    name: str = "dry_density"
    sample: DensitySampleSection = DensitySampleSection()
    material: DensityMaterialSection = DensityMaterialSection()
    vibration: VibrationSection = VibrationSection()
    run: DensityRunSection = DensityRunSection()

    def scale(self, d_max: float) -> float:
        """``f = d_M / reference_size`` (1 with ``scale_with_size`` off)."""
        return d_max / self.sample.reference_size if self.vibration.scale_with_size else 1.0

    def mould_diameter_for(self, d_max: float) -> float:
        return self.sample.mould_diameter * self.scale(d_max)

    def mould_height_for(self, d_max: float) -> float:
        return self.sample.mould_height * self.scale(d_max)
