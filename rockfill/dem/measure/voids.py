"""Solid volumes of spheres cut by a box or a cylinder, and the void ratio e = V_void/V_solid.

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds :func:`solid_volumes_in_box`, :func:`solid_volumes_in_cylinder` (Gauss–Legendre slice
integrals, :data:`QUADRATURE_POINTS`), :func:`void_ratio_box` and :func:`void_ratio_cylinder`.
May touch :mod:`rockfill.dem.kernels.measure`, :mod:`._validate`, :mod:`rockfill.errors`.
"""

from __future__ import annotations

import numpy as np

from rockfill.dem.kernels import measure as _k
from rockfill.dem.measure._validate import _bodies_iv, _float_array
from rockfill.errors import InputError

__all__ = ["QUADRATURE_POINTS", "solid_volumes_in_box", "solid_volumes_in_cylinder", "void_ratio_box",
           "void_ratio_cylinder"]

#: Gauss–Legendre points per smooth piece of the slice-area integral (error ~5e-8 of a cut sphere)
QUADRATURE_POINTS = 32


def _gauss_legendre():
    return np.polynomial.legendre.leggauss(QUADRATURE_POINTS)


def solid_volumes_in_box(positions, radii, lower, upper) -> np.ndarray:
    """Volume of each sphere inside an axis-aligned box [m³].

    Parameters
    ----------
    positions : array_like (N, 3)
        Sphere centres [m].
    radii : array_like (N,)
        Radii [m].
    lower, upper : array_like (3,)
        Opposite corners of the box [m].

    Returns
    -------
    ndarray (N,)

    Notes
    -----
    Each sphere is sliced along z; the area of a slice (disc ∩ rectangle) is exact, and it
    is integrated with Gauss–Legendre between the heights where it has kinks (slice circle
    tangent to a side or passing a corner). Exact for uncut spheres and for cuts by the
    top/bottom planes (polynomial integrand); relative error ~5e-8 for spheres cut by the
    side planes. Overlaps between spheres are not subtracted.
    """
    positions, radii = _bodies_iv(positions, radii, "solid_volumes_in_box")
    lo = _float_array(lower, "lower", (), "box")
    hi = _float_array(upper, "upper", (), "box")
    if lo.shape != (3,) or hi.shape != (3,) or not (hi > lo).all():
        raise InputError("box needs lower < upper in x, y and z", field="upper",
                         value=(lo.tolist(), hi.tolist()))
    x, w = _gauss_legendre()
    return _k.clipped_volumes_box_kernel(positions, radii, lo, hi, x, w)


def solid_volumes_in_cylinder(positions, radii, radius, z_bottom, z_top, *,
                              center=(0.0, 0.0)) -> np.ndarray:
    """Volume of each sphere inside a vertical closed cylinder [m³].

    Parameters
    ----------
    positions : array_like (N, 3)
        Sphere centres [m].
    radii : array_like (N,)
        Radii [m].
    radius : float
        Inner radius of the cylinder [m].
    z_bottom, z_top : float
        Bottom and top planes [m].
    center : (float, float)
        x, y of the axis [m]; the axis is along z.

    Returns
    -------
    ndarray (N,)

    Notes
    -----
    As :func:`solid_volumes_in_box`, with slices disc ∩ disc (exact lens area).
    """
    positions, radii = _bodies_iv(positions, radii, "solid_volumes_in_cylinder")
    radius, z_bottom, z_top = float(radius), float(z_bottom), float(z_top)
    cx, cy = (float(c) for c in center)
    if not np.isfinite([radius, z_bottom, z_top, cx, cy]).all() or radius <= 0:
        raise InputError("cylinder radius must be > 0 and all sizes finite", field="radius",
                         value=radius)
    if not z_top > z_bottom:
        raise InputError("cylinder needs z_top > z_bottom", field="z_top",
                         value=(z_bottom, z_top))
    x, w = _gauss_legendre()
    return _k.clipped_volumes_cylinder_kernel(positions, radii, cx, cy, radius, z_bottom,
                                              z_top, x, w)


def _void_ratio(container, solid):
    if solid <= 0:
        raise InputError("no solid inside the container", field="positions", value=solid)
    return float((container - solid) / solid)


def void_ratio_box(positions, radii, lower, upper) -> float:
    """Void ratio ``e = V_v / V_s`` of the spheres in an axis-aligned box (Eq. II.22).

    Spheres cut by the box count with their part inside (:func:`solid_volumes_in_box`).

    Returns
    -------
    float
        ``e`` [-]; porosity is ``e / (1 + e)``.

    Examples
    --------
    >>> import numpy as np
    >>> g = np.arange(4) + 0.5
    >>> pos = np.array(np.meshgrid(g, g, g)).reshape(3, -1).T   # simple cubic, d = 1
    >>> e = void_ratio_box(pos, np.full(len(pos), 0.5), [0, 0, 0], [4, 4, 4])
    >>> bool(np.isclose(e, 6 / np.pi - 1))
    True
    """
    v = solid_volumes_in_box(positions, radii, lower, upper)
    size = np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float)
    return _void_ratio(float(np.prod(size)), float(v.sum()))


def void_ratio_cylinder(positions, radii, radius, z_bottom, z_top, *,
                        center=(0.0, 0.0)) -> float:
    """Void ratio ``e = V_v / V_s`` of the spheres in a vertical cylinder (Eq. II.22).

    Spheres cut by the wall or the end planes count with their part inside
    (:func:`solid_volumes_in_cylinder`).

    Returns
    -------
    float
        ``e`` [-].
    """
    v = solid_volumes_in_cylinder(positions, radii, radius, z_bottom, z_top, center=center)
    container = np.pi * float(radius) ** 2 * (float(z_top) - float(z_bottom))
    return _void_ratio(container, float(v.sum()))
