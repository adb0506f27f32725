"""Generic force loops: one per interaction family, the law chosen by the type of ``law``.

Every loop writes per-contact results (normal, contact point, normal and shear force,
total force on ``j``) into the contact arrays and adds each contact's force and torques to
its two spheres at once (scatter). The sphere–sphere loops take a flag ``keep``: with
``keep=False`` they skip the stores of the outputs that no later step reads (normal force,
contact point, total force), which the scene does on the steps after which nobody can look
at them (:meth:`rockfill.dem.scene.Scene.run`). On several threads the spheres are cut into slabs, one
per thread (:func:`slab_labels`, :func:`slab_order`): the contacts that join two slabs are
summed first on one thread, then every slab in parallel, each thread writing only its own
spheres' rows. Every sphere receives its contacts in the same order on any thread count,
so results are bit-identical between 1 and N threads for a given number of slabs. A bond
kernel (JCFPM) does the same with its own list. The scene runs the slabs' loops, their
walls and bonds and their integration in one parallel launch,
:func:`rockfill.dem.kernels.step.slab_steps`, which calls the same bodies. Torques follow the law's YADE form
(``lever_torque`` of :func:`~rockfill.dem.laws.base.register_law`): at the contact point
(Hertz–Mindlin) or with the levers ``R_k - δ/2`` (linear, JCFPM bonds); walls always at
the contact point.

The sphere–sphere loops run in two passes per fixed block of candidates: a branch-free
distance test that lists the candidates that touch (or stopped touching), then the force
computation on that list only. They index flat views of the arrays with unsigned
integers. Results are bit-identical to the plain one-pass loop (same operations in the
same order per contact, sums in contact order); the speed-up is about 1.25x on a dense
pack where half of the candidates touch (benchmarks/engine_throughput.py).
The force pass itself runs in chunks of :data:`PAIR_CHUNK` listed candidates: gather into
scratch rows, SIMD kinematics, then the law contact by contact (see :func:`_pair_range`);
bit-identical again, and 11-25 % more contact updates per CPU-second on the 10k FCC and
random packs (one thread), pair kernel 319 -> ~275 µs a step on the Table IV.3 agglomerate.

On one thread the engine calls the serial kernels (``*_scatter``): a ``prange`` launch
costs ~20 µs of CPU with the workqueue layer even on one thread. Their per-contact loops
sit inside the inlined ``_pair_range``/``_wall_range`` helpers, which take the arrays once
per block: a plain loop that calls an inlined helper with ~20 array arguments per contact
pays reference counting at every contact (5x slower, measured).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel, shared
from rockfill.dem.kernels.geometry import PAIR_ROWS, gather_pair, pair_kinematics, rotate_shear, sphere_wall
from rockfill.dem.laws.base import law_energy, law_force, law_lever_torque, law_mix


# Unsigned flat indices: numba wraps negative signed indices (two extra integer ops per
# access) and multiplies by a runtime row stride for 2-D arrays; with ~30 accesses per
# contact that was a third of the instructions of the pair loop (measured).
_U = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)
#: candidates per block of the pair loops: blocks are fixed, so results do not depend on
#: the thread count
PAIR_BLOCK = 2048


@inline
def _flat(a):
    return a.reshape(a.size)


@inline
def _select_pairs(pos, radius, ci, cj, real, order, lo, hi, idx):
    """Candidates ``order[lo:hi]`` that touch or did touch (to be cleared) into ``idx``.

    Branch-free: whether a candidate touches is a coin flip in a dense pack, and a
    mispredicted branch in front of the long force computation stalled the pair loop.
    """
    n = 0
    for k in range(lo, hi):
        c = order[k]
        i = _U(ci[c])
        j = _U(cj[c])
        i3 = _U3 * i
        j3 = _U3 * j
        dx = pos[j3] - pos[i3]
        dy = pos[j3 + _U1] - pos[i3 + _U1]
        dz = pos[j3 + _U2] - pos[i3 + _U2]
        rs = radius[i] + radius[j]
        idx[n] = c
        n += (dx * dx + dy * dy + dz * dz < rs * rs) | (real[c] != 0)
    return n


#: touching candidates per chunk of the force pass of :func:`_pair_range` (its 43 scratch rows, 22 KB, stay in L1)
PAIR_CHUNK = 64
_PG = PAIR_ROWS  # gathered rows per chunk
_PK = 17  # kinematics rows per chunk
#: scratch doubles a :func:`_pair_range` call needs
PAIR_SCRATCH = (_PG + _PK) * PAIR_CHUNK


@inline
def _pair_range(law, order, lo, hi, idx, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params,
                deltas, normal, cpoint, fn_a, fs_el, force, dt, keep, out_f, out_t, scr):
    """Sphere–sphere candidates ``order[lo:hi]`` (flat arrays): select the touching ones, then their forces.

    The force pass runs in chunks of :data:`PAIR_CHUNK` selected candidates and three
    loops, as the bond loop: gather the two spheres' data and the contact's history into
    contiguous rows of ``scr`` (flat, :data:`PAIR_SCRATCH` doubles); the ScGeom kinematics
    (normal, overlap, rotated shear history, relative velocity, contact point) elementwise
    on those rows, straight-line code that LLVM turns into SIMD; then, contact by
    contact in order, the law, the stores and the scatter. The same operations per
    contact as one pass (the rotation of the history of a new contact is computed and
    dropped by a select), so results are bit-identical to it.

    ``keep``: store the outputs ``fn_a``, ``cpoint``, ``force`` of the touching contacts
    (False: leave them as they were; seven scattered stores less per contact, 8-14 % of a
    one-thread step of the 10k random pack). Candidates that stopped touching are cleared
    either way, so a row that does not touch always holds zeros.

    The loops are inside the helper, so the ~20 arrays are handed over once per block: a
    per-contact call of an inlined helper with array arguments pays reference counting at
    every contact in a serial kernel (5x slower, measured), which is why the serial path
    used to be a ``prange(1)`` (and paid a ~20 µs launch per step).
    """
    n = _select_pairs(pos, radius, ci, cj, real, order, lo, hi, idx)
    W = _U(PAIR_CHUNK)
    g = scr
    K0 = _U(_PG) * W
    for k0 in range(0, n, PAIR_CHUNK):
        m = min(n, k0 + PAIR_CHUNK) - k0
        for k in range(m):
            c = _U(idx[k0 + k])
            gather_pair(g, _U(k), W, pos, vel, angvel, normal, fs_el, radius, _U(ci[c]), _U(cj[c]), _U3 * c)
        for k in range(m):
            q = _U(k)
            # computed for candidates that stopped touching too, and dropped there
            (pix, piy, piz, ri, rj, rs, d2, delta, nx, ny, nz, rx, ry, rz, vrx, vry, vrz,
             vn) = pair_kinematics(g, q, W, dt)
            lever = ri - 0.5 * delta
            g[K0 + q] = d2 - rs * rs  # >= 0: no longer touching
            g[K0 + q + W] = delta
            g[K0 + q + _U(2) * W] = nx
            g[K0 + q + _U(3) * W] = ny
            g[K0 + q + _U(4) * W] = nz
            g[K0 + q + _U(5) * W] = rx
            g[K0 + q + _U(6) * W] = ry
            g[K0 + q + _U(7) * W] = rz
            g[K0 + q + _U(8) * W] = vn
            g[K0 + q + _U(9) * W] = vrx - vn * nx
            g[K0 + q + _U(10) * W] = vry - vn * ny
            g[K0 + q + _U(11) * W] = vrz - vn * nz
            g[K0 + q + _U(12) * W] = pix + lever * nx
            g[K0 + q + _U(13) * W] = piy + lever * ny
            g[K0 + q + _U(14) * W] = piz + lever * nz
            g[K0 + q + _U(15) * W] = ri
            g[K0 + q + _U(16) * W] = rj
        for k in range(m):
            c = _U(idx[k0 + k])
            q = _U(k)
            c3 = _U3 * c
            c4 = _U4 * c
            if g[K0 + q] >= 0.0:
                # always, kept or not: a row that does not touch holds zeros, whichever steps kept
                real[c] = 0
                deltas[c] = 0.0
                fn_a[c] = 0.0
                for a in range(3):
                    fs_el[c3 + _U(a)] = 0.0
                    force[c3 + _U(a)] = 0.0
                    cpoint[c3 + _U(a)] = 0.0
                continue
            delta = g[K0 + q + W]
            nx = g[K0 + q + _U(2) * W]
            ny = g[K0 + q + _U(3) * W]
            nz = g[K0 + q + _U(4) * W]
            if real[c] == 0:
                bi = ci[c]
                bj = cj[c]
                mi = mass[bi]
                mj = mass[bj]
                a = material[bi]
                b = material[bj]
                p = law_mix(law, mats[a, 0], mats[a, 1], mats[a, 3], g[K0 + q + _U(15) * W], mats[b, 0],
                            mats[b, 1], mats[b, 3], g[K0 + q + _U(16) * W], mi * mj / (mi + mj))
                params[c4] = p[0]
                params[c4 + _U1] = p[1]
                params[c4 + _U2] = p[2]
                params[c4 + _U3] = p[3]
                real[c] = 1
                fx0 = 0.0
                fy0 = 0.0
                fz0 = 0.0
            else:
                fx0 = g[K0 + q + _U(5) * W]
                fy0 = g[K0 + q + _U(6) * W]
                fz0 = g[K0 + q + _U(7) * W]
            vn = g[K0 + q + _U(8) * W]
            vtx = g[K0 + q + _U(9) * W]
            vty = g[K0 + q + _U(10) * W]
            vtz = g[K0 + q + _U(11) * W]
            cx = g[K0 + q + _U(12) * W]
            cy = g[K0 + q + _U(13) * W]
            cz = g[K0 + q + _U(14) * W]
            fn, fex, fey, fez, ftx, fty, ftz = law_force(
                law, params[c4], params[c4 + _U1], params[c4 + _U2], params[c4 + _U3], delta, vn,
                vtx, vty, vtz, vtx * dt, vty * dt, vtz * dt, fx0, fy0, fz0)
            deltas[c] = delta
            normal[c3] = nx
            normal[c3 + _U1] = ny
            normal[c3 + _U2] = nz
            fs_el[c3] = fex
            fs_el[c3 + _U1] = fey
            fs_el[c3 + _U2] = fez
            gx = fn * nx + ftx
            gy = fn * ny + fty
            gz = fn * nz + ftz
            if keep:
                fn_a[c] = fn
                cpoint[c3] = cx
                cpoint[c3 + _U1] = cy
                cpoint[c3 + _U2] = cz
                force[c3] = gx
                force[c3 + _U1] = gy
                force[c3 + _U2] = gz
            i = _U3 * _U(ci[c])
            j = _U3 * _U(cj[c])
            if law_lever_torque(law):
                _add_lever(i, j, gx, gy, gz, nx, ny, nz, g[K0 + q + _U(15) * W] - 0.5 * delta,
                           g[K0 + q + _U(16) * W] - 0.5 * delta, out_f, out_t)
            else:
                _add_flat(i, -1.0, gx, gy, gz, cx, cy, cz, pos, out_f, out_t)
                _add_flat(j, 1.0, gx, gy, gz, cx, cy, cz, pos, out_f, out_t)


@inline
def _add_flat(p, sign, fx, fy, fz, cx, cy, cz, pos, out_f, out_t):
    # per body: force and the torque of its lever, added at once
    # a zero force adds nothing (the sums are never -0.0): no test, no branch
    gx = sign * fx
    gy = sign * fy
    gz = sign * fz
    q = p
    lx = cx - pos[q]
    ly = cy - pos[q + _U1]
    lz = cz - pos[q + _U2]
    out_f[q] += gx
    out_f[q + _U1] += gy
    out_f[q + _U2] += gz
    out_t[q] += ly * gz - lz * gy
    out_t[q + _U1] += lz * gx - lx * gz
    out_t[q + _U2] += lx * gy - ly * gx


@inline
def _add_lever(i, j, fx, fy, fz, nx, ny, nz, li, lj, out_f, out_t):
    """``-f`` on sphere ``i``, ``+f`` on ``j`` (flat offsets), torques ``l_k n × (-f)`` on both.

    YADE's form for spherical bodies (Law2_ScGeom_FrictPhys_CundallStrack,
    JCFPM): the lever ``l_k = R_k - δ/2`` runs from each centre to the middle of the
    overlap, so ``(x_c - x_k) × (∓f)`` is ``-l_k n × f`` for both spheres. ``x - f`` is
    ``x + (-f)`` in IEEE arithmetic, so the force sums are those of :func:`_add_flat`.
    """
    tx = ny * fz - nz * fy
    ty = nz * fx - nx * fz
    tz = nx * fy - ny * fx
    out_f[i] -= fx
    out_f[i + _U1] -= fy
    out_f[i + _U2] -= fz
    out_t[i] -= li * tx
    out_t[i + _U1] -= li * ty
    out_t[i + _U2] -= li * tz
    out_f[j] += fx
    out_f[j + _U1] += fy
    out_f[j + _U2] += fz
    out_t[j] -= lj * tx
    out_t[j + _U1] -= lj * ty
    out_t[j + _U2] -= lj * tz


@kernel
def pair_forces_scatter(law, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params,
                        deltas, normal, cpoint, fn_a, fs_el, force, dt, keep, order, out_f, out_t):
    """Sphere–sphere contact forces (ScGeom + law) summed onto the spheres, one thread.

    Overwrites ``out_f``, ``out_t`` with the sums over the candidates in the order
    ``order`` (a permutation of the contacts, see :func:`slab_order`). Relative velocity
    as YADE's ``avoidGranularRatcheting``: ``v = α(v_j - v_i) + ω_j × (-R_j n) - ω_i × (R_i n)``,
    ``α = (R_i+R_j)/|x_j - x_i|``. ``keep``: also store the outputs ``fn_a``, ``cpoint``
    and ``force`` (see :func:`_pair_range`). A serial kernel: a ``prange`` launch costs ~20 µs of
    CPU with the workqueue layer even on one thread; the per-contact loop sits inside
    :func:`_pair_range`, so it pays no reference counting.
    """
    _zero(out_f, out_t)
    # int64 bounds, as the slab kernel passes: one compilation of the body for both
    _pairs_in_order(law, order, np.int64(0), order.shape[0], _flat(pos), _flat(vel), _flat(angvel), radius, mass,
                    material, mats, ci, cj, real, _flat(params), deltas, _flat(normal), _flat(cpoint), fn_a,
                    _flat(fs_el), _flat(force), dt, keep, _flat(out_f), _flat(out_t))


@shared
def _pairs_in_order(law, order, lo, hi, pos_, vel_, ang_, radius, mass, material, mats, ci, cj, real, par_, deltas,
                    nor_, cpt_, fn_a, fs_, frc_, dt, keep, of_, ot_):
    """Candidates ``order[lo:hi]`` (flat arrays), their forces summed onto ``of_``, ``ot_`` in that order.

    The body of both :func:`pair_forces_scatter` and :func:`pair_forces_slabs` (one call per
    slab), compiled once for both (:func:`~rockfill.dem.kernels._jit.shared`).
    """
    # one block at a time, in order: the sums must run in the order of ``order``
    idx = np.empty(PAIR_BLOCK, np.int64)
    scr = np.empty(PAIR_SCRATCH)
    for b in range(lo, hi, PAIR_BLOCK):
        _pair_range(law, order, b, min(hi, b + PAIR_BLOCK), idx, pos_, vel_, ang_, radius, mass, material, mats,
                    ci, cj, real, par_, deltas, nor_, cpt_, fn_a, fs_, frc_, dt, keep, of_, ot_, scr)


@kernel
def _zero(out_f, out_t):
    of_ = _flat(out_f)
    ot_ = _flat(out_t)
    for k in range(of_.shape[0]):
        of_[k] = 0.0
        ot_[k] = 0.0


@pkernel
def pair_forces_slabs(law, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params,
                      deltas, normal, cpoint, fn_a, fs_el, force, dt, keep, order, starts, out_f, out_t):
    """Add the forces of the contacts inside each slab to ``out_f``, ``out_t``: one slab per thread.

    ``order`` lists the contacts that join two slabs first (``order[starts[0]:starts[1]]``),
    then those inside slab ``s`` (``order[starts[s+1]:starts[s+2]]``), see :func:`slab_order`.
    Call :func:`pair_forces_scatter` on ``order[:starts[1]]`` first (it zeroes the sums and
    adds the joining contacts, on the calling thread). A slab's contacts touch only its own
    spheres, so the threads scatter into disjoint rows without atomics, and every sphere
    still receives its contacts in the order of ``order``: the sums are bit-identical to
    :func:`pair_forces_scatter` over all of ``order``, whatever the thread count, for one
    parallel launch a step (the per-contact stores plus a per-sphere gather it replaces
    cost 1.5x the CPU of the scatter). The serial part is a separate call: serial loops
    before a ``prange`` in one kernel made numba's parfor pass warn about variable scopes.
    Each slab is one call of :func:`_pairs_in_order`, the serial kernel's body.
    """
    pos_ = _flat(pos)
    vel_ = _flat(vel)
    ang_ = _flat(angvel)
    par_ = _flat(params)
    nor_ = _flat(normal)
    cpt_ = _flat(cpoint)
    fs_ = _flat(fs_el)
    frc_ = _flat(force)
    of_ = _flat(out_f)
    ot_ = _flat(out_t)
    for s in prange(starts.shape[0] - 2):
        _pairs_in_order(law, order, starts[s + 1], starts[s + 2], pos_, vel_, ang_, radius, mass, material, mats,
                        ci, cj, real, par_, deltas, nor_, cpt_, fn_a, fs_, frc_, dt, keep, of_, ot_)


def slab_labels(pos, nslab):
    """Slab of each sphere (int64): ``nslab`` slabs of equal count along the axis of largest extent.

    Equal counts balance the threads of :func:`pair_forces_slabs`; slabs (rather than rows)
    keep the contacts that join two slabs, summed on one thread, to a surface: 2.5 % of the
    candidates of the 10k benchmark packs cut in two. Any labelling is race-free; this one is
    deterministic (the cuts are order statistics of the coordinates, ``np.partition``; ties
    at a cut go to the lower slab). Plain NumPy, once per rebuild (~0.1 ms for 10k spheres).
    """
    pos = np.asarray(pos, float)
    n = pos.shape[0]
    if nslab <= 1 or n == 0:
        return np.zeros(n, np.int64)
    x = np.ascontiguousarray(pos[:, int(np.argmax(np.ptp(pos, axis=0)))])
    kth = [(s * n) // nslab for s in range(1, nslab)]
    cuts = np.partition(x, kth)[kth]
    return np.searchsorted(cuts, x, side="left").astype(np.int64)


@kernel
def slab_order(label, ci, cj, nslab):
    """Contact order for the slab kernels: ``(order, starts)``.

    A contact (or bond) belongs to a slab when both its spheres do (``label``, from
    :func:`slab_labels`), otherwise it joins two slabs. ``order`` lists the joining
    contacts, then each slab's, each group in increasing contact index (the detector's
    order, so the memory walk stays monotone); ``starts`` (``nslab + 2``) are the group
    boundaries. With one slab ``order`` is ``0 .. m-1``.
    """
    m = ci.shape[0]
    key = np.empty(m, np.int64)
    counts = np.zeros(nslab + 2, np.int64)
    for c in range(m):
        a = label[ci[c]]
        k = a + 1 if a == label[cj[c]] else 0
        key[c] = k
        counts[k + 1] += 1
    for k in range(nslab + 1):
        counts[k + 1] += counts[k]
    starts = counts.copy()
    fill = counts[:-1].copy()
    order = np.empty(m, np.int64)
    for c in range(m):
        k = key[c]
        order[fill[k]] = c
        fill[k] += 1
    return order, starts


@inline
def _wall_range(law, order, lo, hi, pos, vel, angvel, radius, mass, material, mats, walls, ci, cj, real, params,
                deltas, normal, cpoint, fn_a, fs_el, force, dt, out_f, out_t):
    """Sphere–wall candidates ``order[lo:hi]``, their forces added to ``out_f``, ``out_t``.

    ``walls = (kind, point, axis, radius, length, velocity, material)`` (read-only). The
    loop is inside the helper, as in :func:`_pair_range`, so a serial kernel pays no
    reference counting per contact.
    """
    wkind, wpoint, waxis, wradius, wlength, wvel, wmat = walls
    for k in range(lo, hi):
        c = order[k]
        i = ci[c]
        w = cj[c]
        ri = radius[i]
        delta, nx, ny, nz = sphere_wall(wkind[w], wpoint[w, 0], wpoint[w, 1], wpoint[w, 2], waxis[w, 0],
                                        waxis[w, 1], waxis[w, 2], wradius[w], wlength[w], pos[i, 0],
                                        pos[i, 1], pos[i, 2], ri)
        if not delta > 0.0:
            if real[c]:
                real[c] = 0
                deltas[c] = 0.0
                fn_a[c] = 0.0
                for k in range(3):
                    fs_el[c, k] = 0.0
                    force[c, k] = 0.0
            continue
        if real[c] == 0:
            a = material[i]
            b = wmat[w]
            p = law_mix(law, mats[a, 0], mats[a, 1], mats[a, 3], ri, mats[b, 0], mats[b, 1], mats[b, 3],
                        math.inf, mass[i])
            params[c, 0] = p[0]
            params[c, 1] = p[1]
            params[c, 2] = p[2]
            params[c, 3] = p[3]
            real[c] = 1
            fx0 = 0.0
            fy0 = 0.0
            fz0 = 0.0
        else:
            ox = normal[c, 0]
            oy = normal[c, 1]
            oz = normal[c, 2]
            spin = 0.5 * dt * (ox * angvel[i, 0] + oy * angvel[i, 1] + oz * angvel[i, 2])
            fx0, fy0, fz0 = rotate_shear(fs_el[c, 0], fs_el[c, 1], fs_el[c, 2], ox, oy, oz, nx, ny, nz, spin)
        wx = ri * angvel[i, 0]
        wy = ri * angvel[i, 1]
        wz = ri * angvel[i, 2]
        vrx = wvel[w, 0] - vel[i, 0] - (wy * nz - wz * ny)
        vry = wvel[w, 1] - vel[i, 1] - (wz * nx - wx * nz)
        vrz = wvel[w, 2] - vel[i, 2] - (wx * ny - wy * nx)
        lever = ri - 0.5 * delta
        cx = pos[i, 0] + lever * nx
        cy = pos[i, 1] + lever * ny
        cz = pos[i, 2] + lever * nz
        cpoint[c, 0] = cx
        cpoint[c, 1] = cy
        cpoint[c, 2] = cz
        vn = vrx * nx + vry * ny + vrz * nz
        vtx = vrx - vn * nx
        vty = vry - vn * ny
        vtz = vrz - vn * nz
        fn, fex, fey, fez, ftx, fty, ftz = law_force(
            law, params[c, 0], params[c, 1], params[c, 2], params[c, 3], delta, vn,
            vtx, vty, vtz, vtx * dt, vty * dt, vtz * dt, fx0, fy0, fz0)
        deltas[c] = delta
        normal[c, 0] = nx
        normal[c, 1] = ny
        normal[c, 2] = nz
        fn_a[c] = fn
        fs_el[c, 0] = fex
        fs_el[c, 1] = fey
        fs_el[c, 2] = fez
        gx = fn * nx + ftx
        gy = fn * ny + fty
        gz = fn * nz + ftz
        force[c, 0] = gx
        force[c, 1] = gy
        force[c, 2] = gz
        # the operations of _add_flat for the sphere (body i: -force); a zero
        # force adds nothing (the sums are never -0.0)
        lx = cx - pos[i, 0]
        ly = cy - pos[i, 1]
        lz = cz - pos[i, 2]
        hx = -1.0 * gx
        hy = -1.0 * gy
        hz = -1.0 * gz
        out_f[i, 0] += hx
        out_f[i, 1] += hy
        out_f[i, 2] += hz
        out_t[i, 0] += ly * hz - lz * hy
        out_t[i, 1] += lz * hx - lx * hz
        out_t[i, 2] += lx * hy - ly * hx


@kernel
def wall_forces_scatter(law, pos, vel, angvel, radius, mass, material, mats, wkind, wpoint, waxis, wradius,
                        wlength, wvel, wmat, ci, cj, real, params, deltas, normal, cpoint, fn_a, fs_el,
                        force, dt, order, out_f, out_t):
    """Sphere–wall contact forces added to ``out_f``, ``out_t`` (serial: walls touch few spheres).

    The wall is body ``j``, of infinite radius, not rotating. ``order``: the contacts in
    the order they are taken, any permutation in which each sphere's contacts keep their
    increasing order (the slab order of :func:`slab_order` is one), so the sums do not
    depend on it.
    """
    _wall_range(law, order, 0, order.shape[0], pos, vel, angvel, radius, mass, material, mats,
                (wkind, wpoint, waxis, wradius, wlength, wvel, wmat), ci, cj, real, params, deltas, normal,
                cpoint, fn_a, fs_el, force, dt, out_f, out_t)


@kernel
def sum_wall_forces(cj, real, force, fn, deltas, nwall, out_f, out_k):
    """Total force on each wall [N] into ``out_f``; sum of secant stiffnesses ``fn/δ`` [N/m] into ``out_k``.

    The outputs are arguments, not a returned array: boxing a returned array (numba
    unpickles its dtype at every call) cost more than the loop on a scene with 6 walls.
    """
    for w in range(nwall):
        out_k[w] = 0.0
        for a in range(3):
            out_f[w, a] = 0.0
    for c in range(cj.shape[0]):
        if real[c]:
            w = cj[c]
            for a in range(3):
                out_f[w, a] += force[c, a]
            if deltas[c] > 0.0:
                out_k[w] += fn[c] / deltas[c]


@kernel
def contact_energy(law, real, params, deltas, fs_el):
    """Elastic energy stored in the touching contacts of a list [J]."""
    e = 0.0
    for c in range(real.shape[0]):
        if real[c]:
            e += law_energy(law, params[c, 0], params[c, 1], params[c, 2], params[c, 3], deltas[c],
                            fs_el[c, 0], fs_el[c, 1], fs_el[c, 2])
    return e
