"""Rigid walls: infinite planes, finite discs (platens), cylinders (inner surface).

A wall moves by a prescribed velocity or by a stress servo that moves it along its
normal so that the normal force on it equals ``target_stress · area``.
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

    def area(self) -> float:
        if self.servo is not None and self.servo.area is not None:
            return self.servo.area
        if self.kind == DISC:
            return math.pi * self.radius ** 2
        raise InputError("a servo on a plane or cylinder needs an area", source=f"wall {self.name!r}", field="area")


def plane(point, normal, *, material=0, velocity=(0, 0, 0), servo=None, name="") -> Wall:
    """Infinite one-sided plane through ``point``; ``normal`` points to the spheres' side."""
    src = f"plane {name!r}"
    return Wall(PLANE, _point(point, src, "point"), _unit(normal, src, "normal"), material=int(material),
                velocity=_point(velocity, src, "velocity"), servo=servo, name=name)


def disc(center, normal, radius, *, material=0, velocity=(0, 0, 0), servo=None, name="") -> Wall:
    """Finite disc (platen) of ``radius`` [m]; ``normal`` points to the spheres' side."""
    src = f"disc {name!r}"
    if not (isinstance(radius, (int, float)) and radius > 0 and math.isfinite(radius)):
        raise InputError("must be > 0", source=src, field="radius", value=radius)
    return Wall(DISC, _point(center, src, "center"), _unit(normal, src, "normal"), float(radius),
                material=int(material), velocity=_point(velocity, src, "velocity"), servo=servo, name=name)


def cylinder(base, axis, radius, length=math.inf, *, material=0, velocity=(0, 0, 0), name="") -> Wall:
    """Cylinder of ``radius`` [m] from ``base`` along ``axis`` over ``length`` [m]; spheres inside."""
    src = f"cylinder {name!r}"
    if not (isinstance(radius, (int, float)) and radius > 0 and math.isfinite(radius)):
        raise InputError("must be > 0", source=src, field="radius", value=radius)
    if not (isinstance(length, (int, float)) and length > 0):
        raise InputError("must be > 0", source=src, field="length", value=length)
    return Wall(CYLINDER, _point(base, src, "base"), _unit(axis, src, "axis"), float(radius), float(length),
                material=int(material), velocity=_point(velocity, src, "velocity"), name=name)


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
                np.zeros((w, 3)), np.zeros((w, 3)))
        a.ref_point[:] = a.point
        return a
