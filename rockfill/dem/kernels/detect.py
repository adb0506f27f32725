"""Contact detection kernels: a single grid with multi-cell registration.

Each sphere is registered in every cell its skin-enlarged box (half size ``e_i``) touches;
candidate pairs share a cell and pass the sphere test ``|x_i - x_j| < R_i + R_j + skin``;
a pair is reported only by the cell holding the lower corner of the intersection of the
two boxes, so it comes out once. The cell size ``h`` is picked from the size distribution
by :func:`grid_cost` (dem_algorithms.md §8.3): big spheres cost registrations, small
cells full of fines cost pair tests. The pairs are sorted by ``(i, j)`` at the end, so
the result does not depend on the thread count (nor on ``h``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel
from rockfill.dem.kernels.geometry import sphere_wall


@inline
def _cell(x, lo, h):
    return int(math.floor((x - lo) / h))


@kernel
def grid_cost(pos, ext, lo, h, dims, table_bits):
    """Registrations and estimated pair tests of a grid of cell size ``h``.

    Cells are hashed into ``2**table_bits`` buckets (collisions only overestimate).
    Returns ``(registrations, tests)``; ``-1, -1`` if more than 64 registrations per
    sphere would be needed.
    """
    n = pos.shape[0]
    regs = 0
    for p in range(n):
        c = 1
        for k in range(3):
            c *= _cell(pos[p, k] + ext[p], lo[k], h) - _cell(pos[p, k] - ext[p], lo[k], h) + 1
        regs += c
    if regs > 64 * n + 64:
        return -1, -1
    size = 1 << table_bits
    table = np.zeros(size, np.int64)
    for p in range(n):
        x0 = _cell(pos[p, 0] - ext[p], lo[0], h)
        x1 = _cell(pos[p, 0] + ext[p], lo[0], h)
        y0 = _cell(pos[p, 1] - ext[p], lo[1], h)
        y1 = _cell(pos[p, 1] + ext[p], lo[1], h)
        z0 = _cell(pos[p, 2] - ext[p], lo[2], h)
        z1 = _cell(pos[p, 2] + ext[p], lo[2], h)
        for ix in range(x0, x1 + 1):
            for iy in range(y0, y1 + 1):
                for iz in range(z0, z1 + 1):
                    key = (ix * dims[1] + iy) * dims[2] + iz
                    hsh = (key * 0x5851F42D4C957F2D) >> 23
                    table[hsh & (size - 1)] += 1
    tests = 0
    for b in range(size):
        tests += table[b] * (table[b] - 1) // 2
    return regs, tests


@pkernel
def _count_regs(pos, ext, lo, h, counts):
    for p in prange(pos.shape[0]):
        c = 1
        for k in range(3):
            c *= _cell(pos[p, k] + ext[p], lo[k], h) - _cell(pos[p, k] - ext[p], lo[k], h) + 1
        counts[p] = c


@pkernel
def _fill_regs(pos, ext, lo, h, dims, start, keys, who, low):
    for p in prange(pos.shape[0]):
        x0 = _cell(pos[p, 0] - ext[p], lo[0], h)
        x1 = _cell(pos[p, 0] + ext[p], lo[0], h)
        y0 = _cell(pos[p, 1] - ext[p], lo[1], h)
        y1 = _cell(pos[p, 1] + ext[p], lo[1], h)
        z0 = _cell(pos[p, 2] - ext[p], lo[2], h)
        z1 = _cell(pos[p, 2] + ext[p], lo[2], h)
        low[p, 0] = x0
        low[p, 1] = y0
        low[p, 2] = z0
        k = start[p]
        for ix in range(x0, x1 + 1):
            for iy in range(y0, y1 + 1):
                for iz in range(z0, z1 + 1):
                    keys[k] = (ix * dims[1] + iy) * dims[2] + iz
                    who[k] = p
                    k += 1


#: groups of cells of :func:`_pairs_cells`: each writes its pairs into its own stretch of the output
_CELL_GROUPS = 64
#: room reserved per pair test in a group's stretch (a group that finds more is run again with room for all)
_ROOM = 0.2


@kernel
def _bounds(pos, ext):
    """Lower and upper corners of the spheres' boxes ``x ± e`` (one pass instead of four NumPy reductions)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for p in range(pos.shape[0]):
        for k in range(3):
            lo[k] = min(lo[k], pos[p, k] - ext[p])
            hi[k] = max(hi[k], pos[p, k] + ext[p])
    return lo, hi


def find_pairs(pos, radius, skin, h):
    """Candidate sphere pairs ``(i, j)``, ``i < j``, sorted by ``(i, j)``.

    Registrations are sorted by cell with a counting sort where the grid has at most a
    few cells per registration (a stable ``argsort`` otherwise: the same order); cell by
    cell the members are staged in contiguous rows and tested pair by pair (one pass, each
    group of cells writing into its own stretch of the output), and the pairs are put in
    ``(i, j)`` order by the same counting sort on ``i``, then each ``i``'s ``j``. The same pairs in the same order as the
    version it replaced (two passes over the cells, each member read from the sphere
    arrays, and ``argsort`` for both sorts): 8.3 -> 2.9 ms on the 10k random benchmark pack
    and 12.5 -> 3.1 ms on the 10k FCC pack (best of 15, one thread, each at the cell size
    that its cost weight in :func:`~rockfill.dem.detection.grid.choose_cell_size` picks),
    2-3x at any one cell size on packs with size ratios 1 to 60.
    """
    n = pos.shape[0]
    if n < 2:
        z = np.zeros(0, np.int64)
        return z, z.copy()
    ext = radius + 0.5 * skin
    blo, bhi = _bounds(pos, ext)
    span = bhi - blo
    # cell keys are int64: a sphere far away from the others must not make them overflow
    while float(np.prod(np.floor(span / h) + 4.0)) > 2.0 ** 62:
        h *= 2.0
    lo = blo - h
    hi = bhi + h
    dims = np.floor((hi - lo) / h).astype(np.int64) + 2
    counts = np.empty(n, np.int64)
    _count_regs(pos, ext, lo, h, counts)
    start = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    nreg = int(start[-1])
    keys = np.empty(nreg, np.int64)
    who = np.empty(nreg, np.int64)
    low = np.empty((n, 3), np.int64)
    _fill_regs(pos, ext, lo, h, dims, start, keys, who, low)
    ncell = float(np.prod(dims.astype(float)))
    if ncell <= 8.0 * nreg + 4096.0:
        skeys, swho = _counting_sort(keys, who, int(ncell))
    else:
        # a sparse grid (a few spheres far apart): a counting sort would walk empty cells
        order = np.argsort(keys, kind="stable")
        skeys = keys[order]
        swho = who[order]
        del order
    del keys, who
    rs, re = _multi_runs(skeys)
    ng = _CELL_GROUPS
    tests = np.zeros(ng, np.int64)
    lmax = _group_tests(rs, re, ng, tests)
    room = np.ceil(_ROOM * tests).astype(np.int64) + 64
    found = np.zeros(ng, np.int64)
    while True:
        gstart = np.zeros(ng + 1, np.int64)
        np.cumsum(room, out=gstart[1:])
        out_i = np.empty(int(gstart[-1]), np.int64)
        out_j = np.empty(int(gstart[-1]), np.int64)
        _pairs_cells(pos, radius, skin, low, dims, skeys, swho, rs, re, lmax, gstart, out_i, out_j, found)
        if np.all(found <= room):
            break
        # more pairs than room in some group: once more with room for all of them
        room = np.maximum(room, found)
    del skeys, swho
    pi = np.concatenate([out_i[gstart[g]:gstart[g] + found[g]] for g in range(ng)])
    pj = np.concatenate([out_j[gstart[g]:gstart[g] + found[g]] for g in range(ng)])
    del out_i, out_j
    oi, oj = _counting_sort(pi, pj, n)
    del pi, pj
    _sort_runs(oi, oj)
    return oi, oj


@kernel
def _group_tests(rs, re, ng, tests):
    """Pair tests of each of the ``ng`` groups of cells into ``tests``; returns the largest cell's member count."""
    nseg = rs.shape[0]
    lmax = 0
    for g in range(ng):
        for r in range(g * nseg // ng, (g + 1) * nseg // ng):
            m = re[r] - rs[r]
            tests[g] += m * (m - 1) // 2
            lmax = max(lmax, m)
    return lmax


@kernel
def _counting_sort(keys, vals, nkeys):
    """``keys`` (``0 <= key < nkeys``) and ``vals`` sorted by key, stable: the order of ``argsort(kind="stable")``."""
    m = keys.shape[0]
    nxt = np.zeros(nkeys + 1, np.int64)
    for k in range(m):
        nxt[keys[k] + 1] += 1
    for c in range(nkeys):
        nxt[c + 1] += nxt[c]
    skeys = np.empty(m, np.int64)
    svals = np.empty(m, np.int64)
    for k in range(m):
        c = keys[k]
        d = nxt[c]
        skeys[d] = c
        svals[d] = vals[k]
        nxt[c] = d + 1
    return skeys, svals


@inline
def _run_end(keys, a):
    """End (exclusive) of the run of keys equal to ``keys[a]`` that starts at ``a``."""
    b = a + 1
    while b < keys.shape[0] and keys[b] == keys[a]:
        b += 1
    return b


@kernel
def _multi_runs(skeys):
    """Start and end of each run of equal keys longer than one (cells that can hold a pair)."""
    n = skeys.shape[0]
    m = 0
    a = 0
    while a < n:
        b = _run_end(skeys, a)
        if b - a > 1:
            m += 1
        a = b
    rs = np.empty(m, np.int64)
    re = np.empty(m, np.int64)
    m = 0
    a = 0
    while a < n:
        b = _run_end(skeys, a)
        if b - a > 1:
            rs[m] = a
            re[m] = b
            m += 1
        a = b
    return rs, re


@pkernel
def _pairs_cells(pos, radius, skin, low, dims, skeys, swho, rs, re, lmax, gstart, out_i, out_j, found):
    """Pairs of the cells with more than one member, group ``g`` of cells into ``out[gstart[g]:gstart[g+1]]``.

    A pair counts when the spheres are closer than ``R_i + R_j + skin`` and the cell holds
    the lower corner of the intersection of their boxes, whose cell index is the larger of
    the two boxes' lower-corner cells per axis (``floor`` is monotone), so that each pair
    comes out once. The members are staged in contiguous rows first. ``found[g]``: the
    pairs of group ``g``, also those beyond its room (not written).
    """
    ng = found.shape[0]
    nseg = rs.shape[0]
    for g in prange(ng):
        sx = np.empty(lmax)
        sy = np.empty(lmax)
        sz = np.empty(lmax)
        sr = np.empty(lmax)
        lx = np.empty(lmax, np.int64)
        ly = np.empty(lmax, np.int64)
        lz = np.empty(lmax, np.int64)
        sw = np.empty(lmax, np.int64)
        k = gstart[g]
        kend = gstart[g + 1]
        nf = 0
        for r in range(g * nseg // ng, (g + 1) * nseg // ng):
            a0 = rs[r]
            nm = re[r] - a0
            key = skeys[a0]
            cz = key % dims[2]
            cy = (key // dims[2]) % dims[1]
            cx = key // (dims[2] * dims[1])
            for t in range(nm):
                p = swho[a0 + t]
                sw[t] = p
                sx[t] = pos[p, 0]
                sy[t] = pos[p, 1]
                sz[t] = pos[p, 2]
                sr[t] = radius[p]
                lx[t] = low[p, 0]
                ly[t] = low[p, 1]
                lz[t] = low[p, 2]
            for u in range(nm):
                xu = sx[u]
                yu = sy[u]
                zu = sz[u]
                ru = sr[u]
                lxu = lx[u]
                lyu = ly[u]
                lzu = lz[u]
                pu = sw[u]
                for v in range(u + 1, nm):
                    dx = sx[v] - xu
                    dy = sy[v] - yu
                    dz = sz[v] - zu
                    cut = ru + sr[v] + skin
                    if ((dx * dx + dy * dy + dz * dz < cut * cut) and max(lxu, lx[v]) == cx
                            and max(lyu, ly[v]) == cy and max(lzu, lz[v]) == cz):
                        if k < kend:
                            out_i[k] = min(pu, sw[v])
                            out_j[k] = max(pu, sw[v])
                            k += 1
                        nf += 1
        found[g] = nf


@kernel
def _sort_runs(oi, oj):
    """Sort ``oj`` within each run of equal ``oi`` (insertion, or ``np.sort`` for a sphere with many neighbours)."""
    a = 0
    while a < oi.shape[0]:
        b = _run_end(oi, a)
        if b - a > 32:
            oj[a:b] = np.sort(oj[a:b])
        else:
            for x in range(a + 1, b):
                v = oj[x]
                y = x - 1
                while y >= a and oj[y] > v:
                    oj[y + 1] = oj[y]
                    y -= 1
                oj[y + 1] = v
        a = b


@pkernel
def _wall_candidates(pos, radius, skin, wkind, wpoint, waxis, wradius, wlength, counts, start, out_i, out_j, fill):
    nw = wkind.shape[0]
    for p in prange(pos.shape[0]):
        k = start[p]
        nf = 0
        for w in range(nw):
            d, nx, ny, nz = sphere_wall(wkind[w], wpoint[w, 0], wpoint[w, 1], wpoint[w, 2], waxis[w, 0],
                                        waxis[w, 1], waxis[w, 2], wradius[w], wlength[w], pos[p, 0],
                                        pos[p, 1], pos[p, 2], radius[p])
            if d > -skin:
                if fill:
                    out_i[k + nf] = p
                    out_j[k + nf] = w
                nf += 1
        if not fill:
            counts[p] = nf


def find_wall_pairs(pos, radius, skin, wkind, wpoint, waxis, wradius, wlength):
    """Candidate (sphere, wall) pairs within ``skin`` of contact, sorted by (sphere, wall)."""
    n = pos.shape[0]
    counts = np.zeros(n, np.int64)
    start = np.zeros(n + 1, np.int64)
    dummy = np.zeros(0, np.int64)
    if n == 0 or wkind.shape[0] == 0:
        return dummy, dummy.copy()
    _wall_candidates(pos, radius, skin, wkind, wpoint, waxis, wradius, wlength, counts, start, dummy, dummy, False)
    np.cumsum(counts, out=start[1:])
    out_i = np.empty(start[-1], np.int64)
    out_j = np.empty(start[-1], np.int64)
    _wall_candidates(pos, radius, skin, wkind, wpoint, waxis, wradius, wlength, counts, start, out_i, out_j, True)
    return out_i, out_j


@kernel
def match_keys(old_key, new_key):
    """Index of each new key in the sorted old keys, -1 if absent (two sorted lists)."""
    out = np.full(new_key.shape[0], -1, np.int64)
    a = 0
    na = old_key.shape[0]
    for b in range(new_key.shape[0]):
        kb = new_key[b]
        while a < na and old_key[a] < kb:
            a += 1
        if a < na and old_key[a] == kb:
            out[b] = a
    return out


@kernel
def carry_contact_history(oi, oj, onj, ni, nj, nnj, oreal, oparams, onormal, ofs, nreal, nparams, nnormal, nfs):
    """Copy ``real``, ``params``, ``normal``, ``fs_el`` of the pairs found in both lists.

    Pairs are matched by the key ``i·n_j + j`` (both lists sorted by it), in one merge pass
    that copies as it goes; the NumPy version (keys, :func:`match_keys`, a boolean mask and
    a fancy copy per field) cost 4 of the 17.6 ms of a rebuild of the 10k random pack.
    Returns the number of pairs carried.
    """
    a = 0
    na = oi.shape[0]
    n = 0
    for b in range(ni.shape[0]):
        kb = ni[b] * nnj + nj[b]
        while a < na and oi[a] * onj + oj[a] < kb:
            a += 1
        if a < na and oi[a] * onj + oj[a] == kb:
            nreal[b] = oreal[a]
            for k in range(oparams.shape[1]):
                nparams[b, k] = oparams[a, k]
            for k in range(3):
                nnormal[b, k] = onormal[a, k]
                nfs[b, k] = ofs[a, k]
            n += 1
    return n
