"""Rigid walls: infinite planes, finite discs (platens), cylinders (inner surface).

A wall moves by a prescribed velocity, by a stress servo that moves it along its normal so
that the normal force on it equals ``target_stress · area``, or as a loaded rigid body
(:class:`DeadLoad`: a mass pushed by a constant force and by the spheres). A
:class:`Vibration` adds a harmonic displacement along the normal to any of the three (a
vibrating plate, a shaking table).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rockfill.errors import InputError
from rockfill.dem.kernels.geometry import CYLINDER, DISC, PLANE
from rockfill.dem.portable import norm3


def _unit(v, src, name):
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError("must be 3 finite numbers", source=src, field=name, value=list(a))
    n = norm3(a)
    if n == 0.0:
        raise InputError("zero vector", source=src, field=name, value=list(a), allowed="non-zero direction")
    return a / n


def _point(v, src, name):
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError("must be 3 finite numbers", source=src, field=name, value=list(a))
    return a


@dataclass
class Servo:
    """Stress servo: moves the wall along its normal ``a`` to hold ``target_stress``.

    Each step the wall velocity along ``a`` (into the spheres) is
    ``v = gain · (σ_target A - F_n) / (k_w dt)``, capped at ``max_speed``, where ``F_n``
    is the normal force the spheres exert on the wall and ``k_w`` the sum of its
    contacts' secant stiffnesses: ``gain`` is the fraction of the force error closed per
    step (YADE's TriaxialStressController uses the same idea).

    Parameters
    ----------
    target_stress : float
        Stress to hold [Pa], compression positive.
    area : float
        Loaded area [m²] (defaults to ``π R²`` for a disc).
    max_speed : float
        Largest wall speed [m/s].
    gain : float
        Fraction of the force error corrected per step [-], 0 < gain <= 1.
    """

    target_stress: float
    area: float | None = None
    max_speed: float = 0.1
    gain: float = 0.05

    def __post_init__(self):
        for name in ("target_stress", "max_speed", "gain"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError("must be a finite number", source="Servo", field=name, value=v)
        if self.target_stress < 0:
            raise InputError("must be >= 0", source="Servo", field="target_stress", value=self.target_stress)
        if not self.max_speed > 0:
            raise InputError("must be > 0", source="Servo", field="max_speed", value=self.max_speed)
        if not 0 < self.gain <= 1:
            raise InputError("out of range", source="Servo", field="gain", value=self.gain, allowed="0 < gain <= 1")
        if self.area is not None and not self.area > 0:
            raise InputError("must be > 0", source="Servo", field="area", value=self.area)


@dataclass
class DeadLoad:
    """The wall as a rigid body of ``mass`` pushed along its normal by a constant ``force``.

    Along its normal ``a`` the wall obeys ``M dv/dt = F − F_n`` (``F_n`` the push of the
    spheres on it), integrated with the spheres' step (semi-implicit Euler); across the normal
    it does not move. A weight resting on a sample is ``force = M g``; a press with a heavy
    frame is a larger force on the same mass. Without contacts the wall accelerates at
    ``F/M`` towards the spheres. The body is damped as the spheres are, by Cundall's local
    damping (YADE's NewtonIntegrator damps every dynamic body, a plate clump included):
    without it a heavy plate on an elastic pack rings for ever, the light spheres under it
    dissipating almost nothing.

    Parameters
    ----------
    force : float
        Constant push [N] along the normal (towards the spheres), >= 0.
    mass : float
        Mass [kg] of the moving body, > 0.
    damping : float, optional
        Local damping coefficient [-], 0 <= damping < 1; ``None``: the scene's.
    """

    force: float
    mass: float
    damping: float | None = None

    def __post_init__(self):
        if self.damping is not None and not (isinstance(self.damping, (int, float)) and 0 <= self.damping < 1):
            raise InputError("out of range", source="DeadLoad", field="damping", value=self.damping,
                             allowed="0 <= damping < 1")
        for name in ("force", "mass"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError("must be a finite number", source="DeadLoad", field=name, value=v)
        if self.force < 0:
            raise InputError("must be >= 0", source="DeadLoad", field="force", value=self.force)
        if not self.mass > 0:
            raise InputError("must be > 0", source="DeadLoad", field="mass", value=self.mass)


@dataclass
class Vibration:
    """A harmonic displacement of the wall along its normal, added to its other motion.

    From ``start`` the wall is displaced by ``u(τ) = A [sin(ω τ + φ₀) − sin φ₀]``, ``τ = t −
    start``, along its normal (towards the spheres): continuous at the start, the stroke of the
    thesis's plate ``Z(t) = A sin(ωt + φ₀)`` (Ch. III §5.1) shifted so that the plate starts
    where it stands. The velocity of each step is the difference of ``u`` over the step divided
    by ``dt``, so the displacement is exact at every step and does not drift.

    Parameters
    ----------
    amplitude : float
        ``A`` [m], > 0. A motion along the outward direction is the phase ``φ₀ + π``.
    angular_frequency : float
        ``ω`` [rad/s], > 0 (50 Hz: ``100 π``).
    phase : float
        ``φ₀`` [rad].
    start : float, optional
        Scene time [s] of ``τ = 0``; ``None``: the scene's time when the vibration is set.
    """

    amplitude: float
    angular_frequency: float
    phase: float = 0.0
    start: float | None = None

    def __post_init__(self):
        for name in ("amplitude", "angular_frequency", "phase"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError("must be a finite number", source="Vibration", field=name, value=v)
        for name in ("amplitude", "angular_frequency"):
            if not getattr(self, name) > 0:
                raise InputError("must be > 0", source="Vibration", field=name, value=getattr(self, name))
        if self.start is not None and not (isinstance(self.start, (int, float)) and math.isfinite(self.start)):
            raise InputError("must be a finite number", source="Vibration", field="start", value=self.start)

    def displacement(self, t: float) -> float:
        """``u`` [m] at scene time ``t`` (0 before the start)."""
        tau = t - (self.start or 0.0)
        if tau <= 0.0:
            return 0.0
        w, ph = self.angular_frequency, self.phase
        return self.amplitude * (math.sin(w * tau + ph) - math.sin(ph))


#: columns of :attr:`WallArrays.drive`: the dead load's force and mass, the vibration's
#: amplitude, ω, φ₀ and start, then state: the loaded body's speed along the normal and the
#: vibration's speed of the current step (both [m/s], along the normal); then the dead load's damping
#: and the largest ``dt² k_w / M`` its body met (above 1 its explicit integration is unstable);
#: then a servo cylinder's state: the summed normal push of its contacts [N], the rate of its
#: radius [m/s] and its radius at the last contact-list rebuild [m]
(DRIVE_FORCE, DRIVE_MASS, DRIVE_AMP, DRIVE_OMEGA, DRIVE_PHASE, DRIVE_START, DRIVE_SPEED, DRIVE_VIB, DRIVE_DAMP,
 DRIVE_STIFF, DRIVE_PUSH, DRIVE_RADIAL_SPEED, DRIVE_RADIUS_REF) = range(13)
DRIVE_COLUMNS = 13
#: flags of the drive kernel's per-wall ``on`` array (``DRIVE_RADIAL``: a cylinder whose servo
#: drives its radius)
DRIVE_SERVO, DRIVE_LOAD, DRIVE_VIBRATION, DRIVE_RADIAL = 1, 2, 4, 8


@dataclass
class Wall:
    """A rigid wall. Build with :func:`plane`, :func:`disc` or :func:`cylinder`."""

    kind: int
    point: np.ndarray
    axis: np.ndarray
    radius: float = math.inf
    length: float = math.inf
    material: int = 0
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    servo: Servo | None = None
    name: str = ""
    load: DeadLoad | None = None
    vibration: Vibration | None = None

    def __post_init__(self):
        if self.servo is not None and self.load is not None:
            raise InputError("a wall moves by a servo or by a dead load, not both", source=f"wall {self.name!r}",
                             field="load", value=f"servo and {self.load}", allowed="servo=None or load=None")
        if self.load is not None and np.any(np.asarray(self.velocity) != 0.0):
            raise InputError("a dead-load wall starts at rest; its velocity comes from its load",
                             source=f"wall {self.name!r}", field="velocity", value=list(map(float, self.velocity)),
                             allowed="(0, 0, 0) with a load")

    def drive_flags(self) -> int:
        """The drive kernel's flags for this wall (0: it moves at its set velocity)."""
        if self.kind == CYLINDER:
            return DRIVE_RADIAL if self.servo is not None else 0
        return ((DRIVE_SERVO if self.servo is not None else 0) | (DRIVE_LOAD if self.load is not None else 0)
                | (DRIVE_VIBRATION if self.vibration is not None else 0))

    def area(self, radius: float | None = None) -> float:
        """The servo's loaded area [m²]: its own, a disc's ``π R²``, a finite cylinder's ``2π R L``.

        ``radius``: a servo cylinder's radius of the moment (``WallArrays.radius``; default the built one).
        """
        if self.servo is not None and self.servo.area is not None:
            return self.servo.area
        if self.kind == DISC:
            return math.pi * self.radius ** 2
        if self.kind == CYLINDER and math.isfinite(self.length):
            return 2.0 * math.pi * (self.radius if radius is None else radius) * self.length
        raise InputError("a servo on a plane or an endless cylinder needs an area", source=f"wall {self.name!r}",
                         field="area", value=None, allowed="Servo(area=...) in m²")


def plane(point, normal, *, material=0, velocity=(0, 0, 0), servo=None, load=None, vibration=None,
          name="") -> Wall:
    """Infinite one-sided plane through ``point``; ``normal`` points to the spheres' side."""
    src = f"plane {name!r}"
    return Wall(PLANE, _point(point, src, "point"), _unit(normal, src, "normal"), material=int(material),
                velocity=_point(velocity, src, "velocity"), servo=servo, name=name, load=load, vibration=vibration)


def disc(center, normal, radius, *, material=0, velocity=(0, 0, 0), servo=None, load=None, vibration=None,
         name="") -> Wall:
    """Finite disc (platen) of ``radius`` [m]; ``normal`` points to the spheres' side."""
    src = f"disc {name!r}"
    if not (isinstance(radius, (int, float)) and radius > 0 and math.isfinite(radius)):
        raise InputError("must be > 0", source=src, field="radius", value=radius)
    return Wall(DISC, _point(center, src, "center"), _unit(normal, src, "normal"), float(radius),
                material=int(material), velocity=_point(velocity, src, "velocity"), servo=servo, name=name,
                load=load, vibration=vibration)


def cylinder(base, axis, radius, length=math.inf, *, material=0, velocity=(0, 0, 0), servo=None, name="") -> Wall:
    """Cylinder of ``radius`` [m] from ``base`` along ``axis`` over ``length`` [m]; spheres inside.

    With a :class:`Servo` the radius is driven (a rigid stand-in for a triaxial test's membrane):
    it shrinks or grows at ``dR/dt = −g (σ_target A − F_n)/(k_w dt)``, capped at the servo's
    ``max_speed``, where ``F_n`` is the summed normal push of the spheres on the wall and ``A``
    the servo's area (``2π R L`` of a finite cylinder, else ``Servo.area``, which the caller
    keeps up to date as the radius and the loaded height change). The radius's rate is not
    part of the contacts' relative velocity: a viscous normal damping of the law (off by
    default) does not see it; at servo speeds against sphere speeds this is small.
    """
    src = f"cylinder {name!r}"
    if not (isinstance(radius, (int, float)) and radius > 0 and math.isfinite(radius)):
        raise InputError("must be > 0", source=src, field="radius", value=radius)
    if not (isinstance(length, (int, float)) and length > 0):
        raise InputError("must be > 0", source=src, field="length", value=length)
    return Wall(CYLINDER, _point(base, src, "base"), _unit(axis, src, "axis"), float(radius), float(length),
                material=int(material), velocity=_point(velocity, src, "velocity"), servo=servo, name=name)


@dataclass
class WallArrays:
    """Walls packed for the kernels (one row per wall)."""

    kind: np.ndarray
    point: np.ndarray
    axis: np.ndarray
    radius: np.ndarray
    length: np.ndarray
    velocity: np.ndarray
    material: np.ndarray
    force: np.ndarray
    ref_point: np.ndarray
    drive: np.ndarray

    @classmethod
    def of(cls, walls) -> "WallArrays":
        w = len(walls)
        a = cls(np.array([x.kind for x in walls], np.int64).reshape(w),
                np.array([x.point for x in walls], float).reshape(w, 3),
                np.array([x.axis for x in walls], float).reshape(w, 3),
                np.array([x.radius for x in walls], float).reshape(w),
                np.array([x.length for x in walls], float).reshape(w),
                np.array([x.velocity for x in walls], float).reshape(w, 3),
                np.array([x.material for x in walls], np.int64).reshape(w),
                np.zeros((w, 3)), np.zeros((w, 3)), np.zeros((w, DRIVE_COLUMNS)))
        a.ref_point[:] = a.point
        a.drive[:, DRIVE_RADIUS_REF] = a.radius
        for k, x in enumerate(walls):
            a.set_drive(k, x)
        return a

    def set_drive(self, k: int, wall: Wall, damping: float = 0.0) -> None:
        """Write ``wall``'s dead load and vibration into row ``k`` of :attr:`drive` (the state columns kept).

        ``damping``: the scene's, for a dead load that does not give its own.
        """
        d = self.drive[k]
        d[DRIVE_FORCE:DRIVE_SPEED] = 0.0
        d[DRIVE_DAMP] = 0.0
        d[DRIVE_STIFF] = 0.0
        if wall.load is not None:
            d[DRIVE_FORCE], d[DRIVE_MASS] = wall.load.force, wall.load.mass
            d[DRIVE_DAMP] = damping if wall.load.damping is None else wall.load.damping
        v = wall.vibration
        if v is not None:
            d[DRIVE_AMP], d[DRIVE_OMEGA], d[DRIVE_PHASE] = v.amplitude, v.angular_frequency, v.phase
            d[DRIVE_START] = v.start or 0.0
