"""Contact detection kernels: a single grid with multi-cell registration.

Each sphere is registered in every cell its skin-enlarged box (half size ``e_i``) touches;
candidate pairs share a cell and pass the sphere test ``|x_i - x_j| < R_i + R_j + skin``;
a pair is reported only by the cell holding the lower corner of the intersection of the
two boxes, so it comes out once. The cell size ``h`` is picked from the size distribution
by :func:`grid_cost` (dem_algorithms.md §8.3): big spheres cost registrations, small
cells full of fines cost pair tests. All passes are count-then-fill, so the result does
not depend on the thread count.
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
def _fill_regs(pos, ext, lo, h, dims, start, keys, who):
    for p in prange(pos.shape[0]):
        x0 = _cell(pos[p, 0] - ext[p], lo[0], h)
        x1 = _cell(pos[p, 0] + ext[p], lo[0], h)
        y0 = _cell(pos[p, 1] - ext[p], lo[1], h)
        y1 = _cell(pos[p, 1] + ext[p], lo[1], h)
        z0 = _cell(pos[p, 2] - ext[p], lo[2], h)
        z1 = _cell(pos[p, 2] + ext[p], lo[2], h)
        k = start[p]
        for ix in range(x0, x1 + 1):
            for iy in range(y0, y1 + 1):
                for iz in range(z0, z1 + 1):
                    keys[k] = (ix * dims[1] + iy) * dims[2] + iz
                    who[k] = p
                    k += 1


def find_pairs(pos, radius, skin, h):
    """Candidate sphere pairs ``(i, j)``, ``i < j``, sorted by ``(i, j)``."""
    n = pos.shape[0]
    if n < 2:
        z = np.zeros(0, np.int64)
        return z, z.copy()
    ext = radius + 0.5 * skin
    span = (pos + ext[:, None]).max(axis=0) - (pos - ext[:, None]).min(axis=0)
    # cell keys are int64: a sphere far away from the others must not make them overflow
    while float(np.prod(np.floor(span / h) + 4.0)) > 2.0 ** 62:
        h *= 2.0
    lo = (pos - ext[:, None]).min(axis=0) - h
    hi = (pos + ext[:, None]).max(axis=0) + h
    dims = np.floor((hi - lo) / h).astype(np.int64) + 2
    counts = np.empty(n, np.int64)
    _count_regs(pos, ext, lo, h, counts)
    start = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    keys = np.empty(start[-1], np.int64)
    who = np.empty(start[-1], np.int64)
    _fill_regs(pos, ext, lo, h, dims, start, keys, who)
    order = np.argsort(keys, kind="stable")
    skeys = keys[order]
    del keys
    swho = who[order]
    del who, order
    rs, re = _multi_runs(skeys)
    count = np.zeros(rs.shape[0], np.int64)
    seg = np.empty(rs.shape[0] + 1, np.int64)
    return _pairs_from_segments(pos, radius, ext, skin, lo, h, dims, skeys, swho, rs, re, count, seg)


@kernel
def _multi_runs(skeys):
    """Start and end of each run of equal keys longer than one (cells that can hold a pair)."""
    n = skeys.shape[0]
    m = 0
    a = 0
    while a < n:
        b = a + 1
        while b < n and skeys[b] == skeys[a]:
            b += 1
        if b - a > 1:
            m += 1
        a = b
    rs = np.empty(m, np.int64)
    re = np.empty(m, np.int64)
    m = 0
    a = 0
    while a < n:
        b = a + 1
        while b < n and skeys[b] == skeys[a]:
            b += 1
        if b - a > 1:
            rs[m] = a
            re[m] = b
            m += 1
        a = b
    return rs, re


@pkernel
def _pairs_segments(pos, radius, ext, skin, lo, h, dims, skeys, swho, rs, re, offs, out_i, out_j, fill):
    for r in prange(rs.shape[0]):
        a0 = rs[r]
        a1 = re[r]
        key = skeys[a0]
        cz = key % dims[2]
        cy = (key // dims[2]) % dims[1]
        cx = key // (dims[2] * dims[1])
        k = offs[r]
        nfound = 0
        for u in range(a0, a1):
            p = swho[u]
            for v in range(u + 1, a1):
                q = swho[v]
                dx = pos[q, 0] - pos[p, 0]
                dy = pos[q, 1] - pos[p, 1]
                dz = pos[q, 2] - pos[p, 2]
                cut = radius[p] + radius[q] + skin
                if dx * dx + dy * dy + dz * dz >= cut * cut:
                    continue
                if _cell(max(pos[p, 0] - ext[p], pos[q, 0] - ext[q]), lo[0], h) != cx:
                    continue
                if _cell(max(pos[p, 1] - ext[p], pos[q, 1] - ext[q]), lo[1], h) != cy:
                    continue
                if _cell(max(pos[p, 2] - ext[p], pos[q, 2] - ext[q]), lo[2], h) != cz:
                    continue
                if fill:
                    out_i[k + nfound] = min(p, q)
                    out_j[k + nfound] = max(p, q)
                nfound += 1
        if not fill:
            offs[r] = nfound


def _pairs_from_segments(pos, radius, ext, skin, lo, h, dims, skeys, swho, rs, re, count, seg):
    dummy = np.zeros(0, np.int64)
    _pairs_segments(pos, radius, ext, skin, lo, h, dims, skeys, swho, rs, re, count, dummy, dummy, False)
    seg[0] = 0
    np.cumsum(count, out=seg[1:])
    m = int(seg[-1])
    out_i = np.empty(m, np.int64)
    out_j = np.empty(m, np.int64)
    _pairs_segments(pos, radius, ext, skin, lo, h, dims, skeys, swho, rs, re, seg[:-1].copy(), out_i, out_j, True)
    key = out_i * pos.shape[0] + out_j
    del out_i
    o = np.argsort(key, kind="stable")
    key = key[o]
    del o
    n = pos.shape[0]
    return key // n, key % n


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
