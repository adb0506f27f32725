"""Numba kernel of the flexible membrane: each slice's hull of discs and the pressure it puts on them.

Loops over spheres, slices and directions only; the model, its parameters and its checks live
in :mod:`rockfill.dem.membrane`.
"""

from __future__ import annotations

from math import atan2, ceil, cos, floor, pi, sin, sqrt

import numpy as np

from rockfill.dem.kernels._jit import inline, kernel


@inline
def _tangent(pos, radius, a, b):
    """Outward normal of the outer common tangent from disc ``a`` to disc ``b`` (counter-clockwise
    round the hull) and whether it exists (neither disc holds the other)."""
    ddx = pos[b, 0] - pos[a, 0]
    ddy = pos[b, 1] - pos[a, 1]
    dist = sqrt(ddx * ddx + ddy * ddy)
    if dist <= abs(radius[a] - radius[b]):
        return 0.0, 0.0, False
    sb = (radius[a] - radius[b]) / dist
    cb = sqrt(1.0 - sb * sb)
    return (ddy * cb + ddx * sb) / dist, (-ddx * cb + ddy * sb) / dist, True


@inline
def _slices_reached(z, r, z0, dz, n_s):
    """The first and last slice ``[z0 + k dz, z0 + (k+1) dz)`` that a sphere's height ``z ± r``
    reaches into, clipped to ``0 … n_s − 1`` (a sphere beyond the platens counts in the end slice)."""
    a = int(floor((z - r - z0) / dz))
    b = int(ceil((z + r - z0) / dz)) - 1
    a = min(max(a, 0), n_s - 1)
    b = min(max(b, 0), n_s - 1)
    if b < a:
        b = a
    return a, b


@kernel
def membrane_outline(pos, radius, z0, dz, n_s, outline):
    """Points on each slice's hull of discs, for pictures (VTK): where its support line touches it.

    For each slice ``k`` and each of ``P = outline.shape[1]`` outward normals ``u_j`` at angles
    ``2π j / P``, ``outline[k, j]`` is the point ``c + R u_j`` of the disc (centre ``c``, radius
    ``R``, among the spheres reaching into slice ``k`` as in :func:`membrane_hull`) that reaches
    farthest along ``u_j``: a point of the hull's boundary, so that the polygon through them is
    inscribed in the hull and, for ``P`` much larger than the discs on the hull, close to it.
    Ties go to the lower row. Slices that hold no sphere get NaN.
    """
    n_pts = outline.shape[1]
    best = np.full((n_s, n_pts), -np.inf)
    cos_t = np.empty(n_pts)
    sin_t = np.empty(n_pts)
    for j in range(n_pts):
        cos_t[j] = cos(2.0 * pi * j / n_pts)
        sin_t[j] = sin(2.0 * pi * j / n_pts)
    for k in range(n_s):
        for j in range(n_pts):
            outline[k, j, 0] = np.nan
            outline[k, j, 1] = np.nan
    for i in range(pos.shape[0]):
        a, b = _slices_reached(pos[i, 2], radius[i], z0, dz, n_s)
        for k in range(a, b + 1):
            for j in range(n_pts):
                h = pos[i, 0] * cos_t[j] + pos[i, 1] * sin_t[j] + radius[i]
                if h > best[k, j]:
                    best[k, j] = h
                    outline[k, j, 0] = pos[i, 0] + radius[i] * cos_t[j]
                    outline[k, j, 1] = pos[i, 1] + radius[i] * sin_t[j]


@kernel
def membrane_hull(pos, radius, z0, dz, n_s, n_dir, unit_force, on_hull, slice_area, slice_perimeter):
    """The membrane's geometry and its forces at unit pressure, slice by slice
    (see :class:`rockfill.dem.membrane.FlexibleMembrane`).

    A sphere lies in every slice ``[z0 + k dz, z0 + (k+1) dz)`` that its height ``z ± R`` reaches
    into (clipped to ``0 … n_s − 1``), as a disc of its full radius ``R``. The slice's membrane is
    the convex hull of those discs: the discs on it are found, counter-clockwise, as the ones
    farthest out along ``n_dir`` equally spaced directions (each disc from the outside in, up
    to the first that cannot reach past the hull found so far), then any disc that pokes out of
    the tangent between two of them is put in between; between two of them the membrane
    runs along their outer common tangent and round each disc along its arc. A uniform pressure on
    the stretch of membrane from the middle of the span before a disc to the middle of the span
    after it pushes that disc, through its centre, with ``dz`` times that chord turned inwards
    (the arc's share and half of each span's, carried by the membrane's tension).

    Writes ``unit_force`` (N, 3) [N per Pa] (zero off the hull; horizontal), ``on_hull`` (N,),
    ``slice_area`` (n_s,) [m²] and ``slice_perimeter`` (n_s,) [m] of each hull of discs (a single
    disc is its own hull; 0 where a slice holds no sphere).
    """
    n = pos.shape[0]
    lo = np.empty(n, np.int64)
    hi = np.empty(n, np.int64)
    count = np.zeros(n_s, np.int64)
    for i in range(n):
        a, b = _slices_reached(pos[i, 2], radius[i], z0, dz, n_s)
        lo[i] = a
        hi[i] = b
        for k in range(a, b + 1):
            count[k] += 1
        unit_force[i, 0] = 0.0
        unit_force[i, 1] = 0.0
        unit_force[i, 2] = 0.0
        on_hull[i] = False
    # the rows of each slice together, in row order (a counting sort: the same on every run)
    start = np.zeros(n_s + 1, np.int64)
    for k in range(n_s):
        start[k + 1] = start[k] + count[k]
    fill = start[:n_s].copy()
    rows = np.empty(start[n_s], np.int64)
    for i in range(n):
        for k in range(lo[i], hi[i] + 1):
            rows[fill[k]] = i
            fill[k] += 1
    cos_t = np.empty(n_dir)
    sin_t = np.empty(n_dir)
    for j in range(n_dir):
        cos_t[j] = cos(2.0 * pi * j / n_dir)
        sin_t[j] = sin(2.0 * pi * j / n_dir)
    support = np.empty(n_dir)
    along = np.empty(n_dir)  # the winner's place along its tangent, counter-clockwise
    best = np.empty(n_dir, np.int64)
    seq = np.empty(n_dir + n + 1, np.int64)
    nx = np.empty(n_dir + n + 1)
    ny = np.empty(n_dir + n + 1)
    for k in range(n_s):
        slice_area[k] = 0.0
        slice_perimeter[k] = 0.0
        m = count[k]
        if m == 0:
            continue
        sub = rows[start[k]:start[k + 1]]
        cx = 0.0
        cy = 0.0
        for t in range(m):
            cx += pos[sub[t], 0]
            cy += pos[sub[t], 1]
        cx /= m
        cy /= m
        reach = np.empty(m)
        for t in range(m):
            i = sub[t]
            reach[t] = sqrt((pos[i, 0] - cx) ** 2 + (pos[i, 1] - cy) ** 2) + radius[i]
        order = np.argsort(-reach, kind="mergesort")
        for j in range(n_dir):
            support[j] = -np.inf
            best[j] = -1
        # supports equal to within rounding (discs on one tangent, as in a lattice) go to the disc
        # the hull meets first along that tangent, counter-clockwise: the one the direction just
        # before would pick, so that the discs found never run back along an edge
        tie = 1e-12 * reach[order[0]]
        floor_h = -np.inf  # the hull's nearest reach so far: a disc that reaches no farther adds nothing
        for t in range(m):
            if reach[order[t]] < floor_h - tie:
                break
            i = sub[order[t]]
            dx = pos[i, 0] - cx
            dy = pos[i, 1] - cy
            floor_h = np.inf
            for j in range(n_dir):
                h = dx * cos_t[j] + dy * sin_t[j] + radius[i]
                gain = h - support[j]
                if gain > tie or (gain >= -tie and dy * cos_t[j] - dx * sin_t[j] < along[j]):
                    support[j] = h
                    best[j] = i
                    along[j] = dy * cos_t[j] - dx * sin_t[j]
                if support[j] < floor_h:
                    floor_h = support[j]
        # the discs on the hull, counter-clockwise, each once per stretch it holds
        q = 0
        for j in range(n_dir):
            if q == 0 or best[j] != seq[q - 1]:
                seq[q] = best[j]
                q += 1
        if q > 1 and seq[q - 1] == seq[0]:
            q -= 1
        # a disc between two directions can be missed (it pokes out of a long span by up to about
        # the span's length times the directions' spacing): put each such disc into the hull
        s = 0
        while q > 1 and s < q:
            a = seq[s]
            b = seq[s + 1] if s + 1 < q else seq[0]
            tx, ty, ok = _tangent(pos, radius, a, b)
            far = -1
            if ok:
                lift = (pos[a, 0] - cx) * tx + (pos[a, 1] - cy) * ty + radius[a]
                top = lift + 1e-12 * (abs(lift) + radius[a])
                for t in range(m):  # from the outside in: a disc reaches no farther than its reach
                    if reach[order[t]] <= top:
                        break
                    i = sub[order[t]]
                    if i != a and i != b:
                        h = (pos[i, 0] - cx) * tx + (pos[i, 1] - cy) * ty + radius[i]
                        if h > top:
                            top = h
                            far = i
            if far < 0:
                s += 1
                continue
            if q + 1 >= seq.size:
                break  # cannot happen on a hull (each disc goes in once); guards the buffer
            for u in range(q, s + 1, -1):
                seq[u] = seq[u - 1]
            seq[s + 1] = far
            q += 1
        if q == 1:
            r = radius[seq[0]]
            slice_area[k] = pi * r * r
            slice_perimeter[k] = 2.0 * pi * r
            on_hull[seq[0]] = True
            continue
        # the outward normal of the common tangent from disc seq[s] to disc seq[s+1]
        for s in range(q):
            a = seq[s]
            b = seq[s + 1] if s + 1 < q else seq[0]
            tx, ty, ok = _tangent(pos, radius, a, b)
            if not ok:  # one disc holds the other (a fragment inside its parent): the direction between them
                theta = 0.0
                for j in range(n_dir):
                    jn = j + 1 if j + 1 < n_dir else 0
                    if best[j] == a and best[jn] == b:
                        theta = 2.0 * pi * (j + 0.5) / n_dir
                        break
                tx = cos(theta)
                ty = sin(theta)
            nx[s] = tx
            ny[s] = ty
        area = 0.0
        per = 0.0
        for s in range(q):
            a = seq[s]
            b = seq[s + 1] if s + 1 < q else seq[0]
            c = seq[s + 2 - q] if s + 2 >= q else seq[s + 2]  # the disc after b
            # tangent points: leaving a, reaching b; b's arc to where it leaves for c
            ax = pos[a, 0] - cx + radius[a] * nx[s]
            ay = pos[a, 1] - cy + radius[a] * ny[s]
            bx = pos[b, 0] - cx + radius[b] * nx[s]
            by = pos[b, 1] - cy + radius[b] * ny[s]
            s1 = s + 1 if s + 1 < q else 0
            b2x = pos[b, 0] - cx + radius[b] * nx[s1]
            b2y = pos[b, 1] - cy + radius[b] * ny[s1]
            reach_x = pos[c, 0] - cx + radius[c] * nx[s1]
            reach_y = pos[c, 1] - cy + radius[c] * ny[s1]
            area += ax * by - bx * ay + bx * b2y - b2x * by
            per += sqrt((bx - ax) ** 2 + (by - ay) ** 2)
            phi = atan2(nx[s] * ny[s1] - ny[s] * nx[s1], nx[s] * nx[s1] + ny[s] * ny[s1])
            if phi < 0.0:
                phi = phi + 2.0 * pi if phi < -1e-9 else 0.0
            rb = radius[b]
            area += rb * rb * (phi - sin(phi))  # twice the segment between the arc and its chord
            per += rb * phi
            # b's stretch: from the middle of span a→b to the middle of span b→c
            hx = 0.5 * (b2x + reach_x) - 0.5 * (ax + bx)
            hy = 0.5 * (b2y + reach_y) - 0.5 * (ay + by)
            unit_force[b, 0] -= dz * hy
            unit_force[b, 1] += dz * hx
            on_hull[b] = True
        slice_area[k] = 0.5 * area
        slice_perimeter[k] = per
