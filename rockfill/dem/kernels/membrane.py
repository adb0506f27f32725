"""Numba kernel of the flexible membrane: each ring's convex hull and the pressure on its corners.

Loops over spheres and rings only; the model, its parameters and its checks live in
:mod:`rockfill.dem.membrane`.
"""

from __future__ import annotations

from math import floor, sqrt

import numpy as np

from rockfill.dem.kernels._jit import inline, kernel


@inline
def _turn(qx, qy, o, a, b):
    """``(a − o) × (b − o)``: > 0 where ``o → a → b`` turns left."""
    return (qx[a] - qx[o]) * (qy[b] - qy[o]) - (qy[a] - qy[o]) * (qx[b] - qx[o])


@kernel
def membrane_hull(pos, radius, z0, dz, n_z, stress, force, outer, carrier, ring_area, ring_perimeter):
    """The membrane's forces and geometry, ring by ring (see :class:`rockfill.dem.membrane.FlexibleMembrane`).

    A sphere belongs to ring ``floor((z − z0)/dz)`` (clipped to ``0 … n_z − 1``); its outer
    point is ``c + R û`` with ``û`` the horizontal unit vector from the ring's centroid to its
    centre. The ring's membrane is the convex hull of those points (Andrew's monotone chain,
    counter-clockwise); each hull edge of length ``L`` and outward normal ``n`` takes the
    pressure ``stress`` over ``L dz``, half on each of its two end spheres.

    Writes ``force`` (N, 3) [N] (zero off the hull), ``outer`` (N, 2) [m] (outer points from
    the ring centroid), ``carrier`` (N,) (on a hull), ``ring_area`` (n_z,) [m²] and
    ``ring_perimeter`` (n_z,) [m] of each hull (0 where a ring holds fewer than three spheres
    or its points are all on a line).
    """
    n = pos.shape[0]
    ring = np.empty(n, np.int64)
    count = np.zeros(n_z, np.int64)
    cx = np.zeros(n_z)
    cy = np.zeros(n_z)
    for i in range(n):
        r = int(floor((pos[i, 2] - z0) / dz))
        r = min(max(r, 0), n_z - 1)
        ring[i] = r
        count[r] += 1
        cx[r] += pos[i, 0]
        cy[r] += pos[i, 1]
    for r in range(n_z):
        if count[r] > 0:
            cx[r] /= count[r]
            cy[r] /= count[r]
    # the rows of each ring together, in row order (a counting sort: the same on every run)
    start = np.zeros(n_z + 1, np.int64)
    for r in range(n_z):
        start[r + 1] = start[r] + count[r]
    fill = start[:n_z].copy()
    rows = np.empty(n, np.int64)
    for i in range(n):
        rows[fill[ring[i]]] = i
        fill[ring[i]] += 1
    qx = outer[:, 0]
    qy = outer[:, 1]
    for i in range(n):
        dx = pos[i, 0] - cx[ring[i]]
        dy = pos[i, 1] - cy[ring[i]]
        rho = sqrt(dx * dx + dy * dy)
        ux = 1.0
        uy = 0.0
        if rho > 0.0:
            ux = dx / rho
            uy = dy / rho
        qx[i] = dx + radius[i] * ux
        qy[i] = dy + radius[i] * uy
        force[i, 0] = 0.0
        force[i, 1] = 0.0
        force[i, 2] = 0.0
        carrier[i] = False
    hull = np.empty(2 * n + 2, np.int64)
    half = 0.5 * stress * dz
    for r in range(n_z):
        ring_area[r] = 0.0
        ring_perimeter[r] = 0.0
        m = count[r]
        if m < 3:
            continue
        sub = rows[start[r]:start[r + 1]]
        # sorted by x, then y (two stable sorts)
        sub = sub[np.argsort(qy[sub], kind="mergesort")]
        sub = sub[np.argsort(qx[sub], kind="mergesort")]
        k = 0
        for t in range(m):
            while k >= 2 and _turn(qx, qy, hull[k - 2], hull[k - 1], sub[t]) <= 0.0:
                k -= 1
            hull[k] = sub[t]
            k += 1
        low = k + 1
        for t in range(m - 2, -1, -1):
            while k >= low and _turn(qx, qy, hull[k - 2], hull[k - 1], sub[t]) <= 0.0:
                k -= 1
            hull[k] = sub[t]
            k += 1
        h = k - 1  # the chain ends where it began
        if h < 3:
            continue
        area = 0.0
        per = 0.0
        for a in range(h):
            i0 = hull[a]
            i1 = hull[a + 1] if a + 1 < h else hull[0]
            ex = qx[i1] - qx[i0]
            ey = qy[i1] - qy[i0]
            area += qx[i0] * qy[i1] - qx[i1] * qy[i0]
            per += sqrt(ex * ex + ey * ey)
            # −stress · L n dz with L n = (ey, −ex) outward on a counter-clockwise hull, half to each end
            fx = -half * ey
            fy = half * ex
            force[i0, 0] += fx
            force[i0, 1] += fy
            force[i1, 0] += fx
            force[i1, 1] += fy
            carrier[i0] = True
        ring_area[r] = 0.5 * area
        ring_perimeter[r] = per
