"""Contact geometry ("Ig2"): sphere–wall distances and ScGeom's rotation of the shear history."""

from __future__ import annotations

import math

import numpy as np

from rockfill.dem.kernels._jit import inline

_U = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)

#: wall kinds
PLANE, DISC, CYLINDER = 0, 1, 2


@inline
def rotate_shear(fx, fy, fz, ox, oy, oz, nx, ny, nz, spin):
    """Carry a shear force stored in the old tangent plane into the new one (YADE ScGeom::rotate).

    ``o`` is the old normal, ``n`` the new one, ``spin = dt/2 · o·(ω_i + ω_j)`` the mean
    rotation about the normal. First order, no re-projection onto the new plane, as YADE.
    """
    ax = oy * nz - oz * ny
    ay = oz * nx - ox * nz
    az = ox * ny - oy * nx
    # F <- F - F x a
    gx = fx - (fy * az - fz * ay)
    gy = fy - (fz * ax - fx * az)
    gz = fz - (fx * ay - fy * ax)
    bx = spin * ox
    by = spin * oy
    bz = spin * oz
    hx = gx - (gy * bz - gz * by)
    hy = gy - (gz * bx - gx * bz)
    hz = gz - (gx * by - gy * bx)
    return hx, hy, hz


@inline
def sphere_wall(kind, px, py, pz, ax, ay, az, wr, wl, x, y, z, r):
    """Overlap and unit normal (from sphere to wall) of a sphere against a wall.

    Plane (one-sided, ``a`` points to the side where spheres live), disc of radius ``wr``
    centred at ``p`` with normal ``a`` (nearest point, so edges work), inner surface of a
    cylinder of radius ``wr`` with axis ``a`` from ``p`` over length ``wl`` (``inf`` = endless).
    Returns ``(delta, nx, ny, nz)``; ``delta`` < 0 is a gap.
    """
    dx = x - px
    dy = y - py
    dz = z - pz
    s = dx * ax + dy * ay + dz * az
    if kind == PLANE:
        return r - s, -ax, -ay, -az
    if kind == DISC:
        ex = dx - s * ax
        ey = dy - s * ay
        ez = dz - s * az
        rho = math.sqrt(ex * ex + ey * ey + ez * ez)
        if rho > wr:
            f = wr / rho
            ex *= f
            ey *= f
            ez *= f
        # nearest disc point minus centre
        qx = ex - dx
        qy = ey - dy
        qz = ez - dz
        dist = math.sqrt(qx * qx + qy * qy + qz * qz)
        if dist <= 1e-300:
            sg = 1.0 if s >= 0.0 else -1.0
            return r, -sg * ax, -sg * ay, -sg * az
        return r - dist, qx / dist, qy / dist, qz / dist
    # cylinder, inner surface
    if s < 0.0 or s > wl:
        return -math.inf, 0.0, 0.0, 1.0
    ex = dx - s * ax
    ey = dy - s * ay
    ez = dz - s * az
    rho = math.sqrt(ex * ex + ey * ey + ez * ez)
    if rho <= 1e-300:
        return r - wr, 1.0, 0.0, 0.0
    return r - (wr - rho), ex / rho, ey / rho, ez / rho


#: rows of a pair's gathered state in a chunk's scratch (see :func:`gather_pair`)
PAIR_ROWS = 26


@inline
def gather_pair(g, q, w, pos, vel, angvel, normal, fs, radius, bi, bj, c3):
    """Copy pair ``q`` of a chunk into column ``q`` of the scratch rows ``g`` (row stride ``w``).

    Rows: position of i (0–2) and j (3–5), velocities (6–11), angular velocities (12–17),
    old normal (18–20), old elastic shear force (21–23), radii (24, 25). The chunked
    kernels gather first, so that :func:`pair_kinematics` runs as straight-line code over
    contiguous rows, which LLVM turns into SIMD instructions. Flat arrays, unsigned indices.
    """
    i = _U3 * bi
    j = _U3 * bj
    for a in range(3):  # a constant trip count: unrolled, straight-line stores
        u = _U(a)
        g[q + u * w] = pos[i + u]
        g[q + (_U3 + u) * w] = pos[j + u]
        g[q + (_U(6) + u) * w] = vel[i + u]
        g[q + (_U(9) + u) * w] = vel[j + u]
        g[q + (_U(12) + u) * w] = angvel[i + u]
        g[q + (_U(15) + u) * w] = angvel[j + u]
        g[q + (_U(18) + u) * w] = normal[c3 + u]
        g[q + (_U(21) + u) * w] = fs[c3 + u]
    g[q + _U(24) * w] = radius[bi]
    g[q + _U(25) * w] = radius[bj]


@inline
def pair_kinematics(g, q, w, dt):
    """ScGeom of gathered pair ``q``: overlap, normal, rotated shear history, relative velocity.

    Returns ``(pix, piy, piz, ri, rj, rs, d2, delta, nx, ny, nz, rx, ry, rz, vrx, vry, vrz,
    vn)``: the position of i, the radii and their sum, the squared distance, the overlap
    ``rs - |x_j - x_i|``, the unit normal from i to j, the old elastic shear force carried
    into the new tangent plane (:func:`rotate_shear`), the relative velocity at the contact
    as YADE's ``avoidGranularRatcheting`` (``α(v_j - v_i) - (R_j ω_j + R_i ω_i) × n``,
    ``α = rs/|x_j - x_i|``) and its normal part. Computed also for pairs that no longer
    touch (callers drop them), so that the chunk loop has no branch.
    """
    pix = g[q]
    piy = g[q + w]
    piz = g[q + _U(2) * w]
    dx = g[q + _U(3) * w] - pix
    dy = g[q + _U(4) * w] - piy
    dz = g[q + _U(5) * w] - piz
    ri = g[q + _U(24) * w]
    rj = g[q + _U(25) * w]
    rs = ri + rj
    d2 = dx * dx + dy * dy + dz * dz
    dist = math.sqrt(d2)
    delta = rs - dist
    inv = 1.0 / dist
    nx = dx * inv
    ny = dy * inv
    nz = dz * inv
    ox = g[q + _U(18) * w]
    oy = g[q + _U(19) * w]
    oz = g[q + _U(20) * w]
    wix = g[q + _U(12) * w]
    wiy = g[q + _U(13) * w]
    wiz = g[q + _U(14) * w]
    wjx = g[q + _U(15) * w]
    wjy = g[q + _U(16) * w]
    wjz = g[q + _U(17) * w]
    spin = 0.5 * dt * (ox * (wix + wjx) + oy * (wiy + wjy) + oz * (wiz + wjz))
    rx, ry, rz = rotate_shear(g[q + _U(21) * w], g[q + _U(22) * w], g[q + _U(23) * w], ox, oy, oz,
                              nx, ny, nz, spin)
    alpha = rs * inv
    # ω_j × (-R_j n) - ω_i × (R_i n) = -(R_j ω_j + R_i ω_i) × n
    wx = rj * wjx + ri * wix
    wy = rj * wjy + ri * wiy
    wz = rj * wjz + ri * wiz
    vrx = alpha * (g[q + _U(9) * w] - g[q + _U(6) * w]) - (wy * nz - wz * ny)
    vry = alpha * (g[q + _U(10) * w] - g[q + _U(7) * w]) - (wz * nx - wx * nz)
    vrz = alpha * (g[q + _U(11) * w] - g[q + _U(8) * w]) - (wx * ny - wy * nx)
    vn = vrx * nx + vry * ny + vrz * nz
    return pix, piy, piz, ri, rj, rs, d2, delta, nx, ny, nz, rx, ry, rz, vrx, vry, vrz, vn
