"""Loose starting positions of spheres in a cylinder or a box, for a deposition under gravity.

Room: experiments, sample preparation shared by the virtual tests that pour balls into a
container (the oedometer, C5, the multi-particle crushing test, C4, and the triaxial test, C7).
Pure NumPy; nothing of the engine. Holds :func:`place_in_cylinder` and :func:`place_in_box`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["place_in_box", "place_in_cylinder"]


def place_in_cylinder(radii, rc: float, height: float, rng: np.random.Generator, *, grow: float) -> np.ndarray:
    """Positions of non-overlapping spheres drawn at random inside a vertical cylinder.

    Spheres are placed in the given order, each by rejection: up to 20,000 uniform draws in the
    cylinder of radius ``rc`` (centres at ``rc − r`` at most) between ``z = r`` and
    ``height − r``; a sphere that finds no free place makes the column ``grow`` taller and is put
    on its axis at the new top.

    Parameters
    ----------
    radii : array_like (n,)
        Sphere radii [m], placed in this order (largest first places most easily).
    rc : float
        Cylinder radius [m]; its axis is the z axis through the origin, its base at ``z = 0``.
    height : float
        Height of the column to fill [m].
    rng : numpy.random.Generator
        Source of the draws (seeded by the caller: the same seed gives the same positions).
    grow : float
        Extra height [m] added each time a sphere finds no room.

    Returns
    -------
    ndarray (n, 3)
        Sphere centres [m].
    """
    def draw_xy(rk):
        rr = (rc - rk) * math.sqrt(rng.random())
        t = 2 * math.pi * rng.random()
        return rr * math.cos(t), rr * math.sin(t)

    return _place(radii, height, draw_xy, rng, grow)


def place_in_box(radii, width: float, height: float, rng: np.random.Generator, *, grow: float) -> np.ndarray:
    """Positions of non-overlapping spheres drawn at random inside a box of square base.

    As :func:`place_in_cylinder`, in the box ``|x|, |y| <= width/2``, ``0 <= z <= height``
    (centres at least ``r`` from every face); a sphere that finds no free place makes the box
    ``grow`` taller and is put at its centre line at the new top.

    Parameters
    ----------
    radii : array_like (n,)
        Sphere radii [m], placed in this order.
    width : float
        Side of the square base [m], centred on the z axis.
    height : float
        Height of the box to fill [m].
    rng : numpy.random.Generator
    grow : float
        Extra height [m] added each time a sphere finds no room.

    Returns
    -------
    ndarray (n, 3)
        Sphere centres [m].
    """
    half = 0.5 * float(width)

    def draw_xy(rk):
        return rng.uniform(rk - half, half - rk), rng.uniform(rk - half, half - rk)

    return _place(radii, height, draw_xy, rng, grow)


def _place(radii, height, draw_xy, rng, grow) -> np.ndarray:
    """The rejection loop of both: ``draw_xy(r)`` draws a centre's x, y, then z is drawn in ``[r, h − r]``."""
    r = np.asarray(radii, float)
    h = float(height)
    pos = np.zeros((r.size, 3))
    for k, rk in enumerate(r):
        for _ in range(20000):
            x, y = draw_xy(rk)
            c = np.array([x, y, rng.uniform(rk, h - rk)])
            if k == 0 or np.all(((pos[:k] - c) ** 2).sum(1) >= (r[:k] + rk) ** 2):
                break
        else:
            h += grow  # too dense: grow the column and go on
            c = np.array([0.0, 0.0, h - rk])
        pos[k] = c
    return pos
