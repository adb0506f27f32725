"""Bond force loops (JCFPM): ScGeom kinematics of the bonded pair + :func:`bond_force`.

Same geometry as the sphere–sphere loop of :mod:`rockfill.dem.kernels.forces` (normal,
overlap, rotation of the shear history, relative velocity with YADE's
``avoidGranularRatcheting``, contact point at ``R_i − δ/2``), so a bond and a plain
contact of the same pair see the same kinematics. Each bond writes its own row (force on
``j``, contact point, break record) and adds its force to its two balls at once; on
several threads the balls are cut into slabs (one per thread) and the bonds joining two
slabs go first, on one thread, as for the contacts
(:func:`~rockfill.dem.kernels.forces.pair_forces_slabs`): the same sums in the same order
on any thread count.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel, shared
from rockfill.dem.kernels.forces import _add_lever, _flat
from rockfill.dem.kernels.geometry import PAIR_ROWS, gather_pair, pair_kinematics
from rockfill.dem.laws.jcfpm import GONE, NO_BREAK, bond_force


_U = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)


#: bonds per chunk of :func:`_bond_range`: its scratch rows (38 x 64 doubles, 19 KB) stay in L1
BOND_CHUNK = 64
#: rows of the gathered sphere and bond data, and of the kinematics, per chunk
_NG = PAIR_ROWS + 2  # + the shear stiffness and the fresh flag
_NK = 10
#: scratch doubles of one :func:`_bond_range` call
BOND_SCRATCH = (_NG + _NK) * BOND_CHUNK


@shared
def _bond_range(law, lo, hi, pos, vel, angvel, radius, ends, state, fresh, stiff, tanphi, init_delta, normal, fs,
                fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, clock, out_f, out_t, gone, scr):
    """Bonds ``order[lo:hi]`` for one step (flat arrays); counts the bonds erased in ``gone[slot]``.

    Three passes per chunk of :data:`BOND_CHUNK` bonds: (1) gather the two balls' data and
    the bond's history into contiguous rows of ``scr`` (flat, ``(_NG + _NK) * BOND_CHUNK``);
    (2) the ScGeom kinematics, elementwise on those rows, straight-line code that LLVM
    turns into SIMD (4 bonds per instruction); (3) the law, the stores and the scatter,
    bond by bond in order. The same operations per bond as one pass (the ``fresh`` branch
    is a select), so results are bit-identical to it; 33.5 -> 30.6 ns per bond on the
    Table IV.3 agglomerate (one thread). Rows of 64 doubles: with 256 the rows were 2 KB
    apart and the 38 rows thrashed two L1 sets (3x slower).

    The loops are inside the helper, so the arrays are handed over once per range: a
    per-bond call of an inlined helper with ~25 array arguments pays reference counting
    at every bond in a serial kernel (5x slower, measured on the pair loop). It is a
    compiled body (:func:`~rockfill.dem.kernels._jit.shared`), called once by the serial
    kernel and once per slab by the parallel one: one compilation for both, and a
    ``prange`` body that the parfor pass reads in no time.
    ``ends = (bi, bj, order)``, ``stiff = (kn, ks, fn_max, fs_max)``, ``clock = (step, time, dt, slot)``:
    read-only tuples (grouped when the helper was inlined: a call with more than 30 arguments compiles to
    ``f(*args)``, which numba cannot inline; arrays written stay plain arguments). Unless
    ``out_f`` is empty, the force and its torques are added to ``out_f``, ``out_t`` (flat)
    at once, from registers (:func:`~rockfill.dem.kernels.forces._add_lever`). (Not a
    flag: a literal ``True`` and ``False`` from the callers would compile the body twice.)
    """
    scatter = out_f.shape[0] > 0
    kn, ks, fn_max, fs_max = stiff
    step, time, dt, slot = clock
    bi, bj, order = ends
    W = _U(BOND_CHUNK)
    g = scr  # gathered rows 0 .. _NG-1, kinematics rows _NG .. _NG+_NK-1
    K0 = _U(_NG) * W
    # the count goes to an array: a scalar counter in the inlined loop trips numba's
    # reduction analysis of the enclosing prange
    for c0 in range(lo, hi, BOND_CHUNK):
        m = min(hi, c0 + BOND_CHUNK) - c0
        for k in range(m):
            c = _U(order[c0 + k])
            q = _U(k)
            gather_pair(g, q, W, pos, vel, angvel, normal, fs, radius, _U(bi[c]), _U(bj[c]), _U3 * c)
            g[q + _U(PAIR_ROWS) * W] = ks[c]
            g[q + _U(PAIR_ROWS + 1) * W] = 1.0 if fresh[c] != 0 else 0.0
        for k in range(m):
            q = _U(k)
            (pix, piy, piz, ri, rj, rs, d2, delta, nx, ny, nz, rx, ry, rz, vrx, vry, vrz,
             vn) = pair_kinematics(g, q, W, dt)
            # a fresh bond (YADE isFresh) starts without shear history: computed anyway and
            # dropped by a select, so that the loop has no branch
            fr = g[q + _U(PAIR_ROWS + 1) * W] != 0.0
            fx0 = 0.0 if fr else rx
            fy0 = 0.0 if fr else ry
            fz0 = 0.0 if fr else rz
            ksc = g[q + _U(PAIR_ROWS) * W]
            lever = ri - 0.5 * delta
            g[K0 + q] = fx0 - ksc * (vrx - vn * nx) * dt
            g[K0 + q + W] = fy0 - ksc * (vry - vn * ny) * dt
            g[K0 + q + _U(2) * W] = fz0 - ksc * (vrz - vn * nz) * dt
            g[K0 + q + _U(3) * W] = pix + lever * nx
            g[K0 + q + _U(4) * W] = piy + lever * ny
            g[K0 + q + _U(5) * W] = piz + lever * nz
            g[K0 + q + _U(6) * W] = nx
            g[K0 + q + _U(7) * W] = ny
            g[K0 + q + _U(8) * W] = nz
            g[K0 + q + _U(9) * W] = delta
        for k in range(m):
            c = _U(order[c0 + k])
            st = state[c]
            if st == GONE:
                continue
            q = _U(k)
            c3 = _U3 * c
            i = _U3 * _U(bi[c])
            j = _U3 * _U(bj[c])
            tx = g[K0 + q]
            ty = g[K0 + q + W]
            tz = g[K0 + q + _U(2) * W]
            px = g[K0 + q + _U(3) * W]
            py = g[K0 + q + _U(4) * W]
            pz = g[K0 + q + _U(5) * W]
            nx = g[K0 + q + _U(6) * W]
            ny = g[K0 + q + _U(7) * W]
            nz = g[K0 + q + _U(8) * W]
            delta = g[K0 + q + _U(9) * W]
            if fresh[c]:
                # YADE isFresh: the bond is stress free at the distance of its first step
                init_delta[c] = delta
                fresh[c] = 0
            new_state, mode, fn, sx, sy, sz, tp = bond_force(law, st, kn[c], ks[c], tanphi[c], fn_max[c],
                                                             fs_max[c], delta - init_delta[c], tx, ty, tz)
            if mode != NO_BREAK:
                bmode[c] = mode
                bstep[c] = step
                btime[c] = time
                bpos[c3] = px
                bpos[c3 + _U1] = py
                bpos[c3 + _U2] = pz
                tanphi[c] = tp
            # a store only on a change: the state of a bond changes at most twice in a run
            if new_state != st:
                state[c] = new_state
            delta_a[c] = delta
            normal[c3] = nx
            normal[c3 + _U1] = ny
            normal[c3 + _U2] = nz
            cpoint[c3] = px
            cpoint[c3 + _U1] = py
            cpoint[c3 + _U2] = pz
            # an erased bond returns zero forces: the same stores as a live one, no branch
            fn_a[c] = fn
            fs[c3] = sx
            fs[c3 + _U1] = sy
            fs[c3 + _U2] = sz
            gx = fn * nx + sx
            gy = fn * ny + sy
            gz = fn * nz + sz
            force[c3] = gx
            force[c3 + _U1] = gy
            force[c3 + _U2] = gz
            if new_state == GONE:
                gone[slot] += 1
                continue
            if scatter:
                # torques l_k n × (-f) on both balls, as YADE's JCFPM law for spherical bodies
                _add_lever(i, j, gx, gy, gz, nx, ny, nz, g[q + _U(24) * W] - 0.5 * delta,
                           g[q + _U(25) * W] - 0.5 * delta, out_f, out_t)


@kernel
def bond_forces_scatter(law, pos, vel, angvel, radius, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max,
                        init_delta, normal, fs, fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, step,
                        time, dt, order, out_f, out_t):
    """Forces of the bonds ``order`` (in that order), added to ``out_f``, ``out_t``; one thread.

    ``force[c]`` is the force on ``bj[c]`` [N]. Returns the number of bonds erased this
    step. With empty ``out_f``, ``out_t`` only the bonds' rows are written (the joining
    bonds of the one-launch step, :func:`~rockfill.dem.kernels.step.slab_steps`, which each
    slab's thread then adds to its own balls with :func:`joining_bonds_onto_slab`). A serial kernel: a parallel launch costs ~20 µs of CPU with the workqueue layer
    even on one thread.
    """
    cnt = np.zeros(1, np.int64)
    scr = np.empty(BOND_SCRATCH)
    # int64 bounds and slot, as the slab kernel passes: one compilation of the body for both
    _bond_range(law, np.int64(0), order.shape[0], _flat(pos), _flat(vel), _flat(angvel), radius, (bi, bj, order),
                state, fresh, (kn, ks, fn_max, fs_max), tanphi, init_delta, _flat(normal), _flat(fs), fn_a,
                _flat(force), _flat(cpoint), delta_a, bstep, bmode, _flat(bpos), btime, (step, time, dt, np.int64(0)),
                _flat(out_f), _flat(out_t), cnt, scr)
    return cnt[0]


@inline
def joining_bonds_onto_slab(order, lo, hi, label, s, bi, bj, state, radius, normal, force, delta_a, out_f, out_t):
    """Add the forces of bonds ``order[lo:hi]``, already computed, to the balls of slab ``s`` (2-D arrays).

    The operations of the scatter of :func:`_bond_range` (:func:`~rockfill.dem.kernels.forces._add_lever`),
    from the bond's stored force, normal and overlap, for each end whose ball has label
    ``s``: the other end is left to its own slab's thread. Erased bonds add nothing.
    """
    for k in range(lo, hi):
        c = order[k]
        if state[c] == GONE:
            continue
        a = bi[c]
        b = bj[c]
        fx = force[c, 0]
        fy = force[c, 1]
        fz = force[c, 2]
        nx = normal[c, 0]
        ny = normal[c, 1]
        nz = normal[c, 2]
        d = delta_a[c]
        tx = ny * fz - nz * fy
        ty = nz * fx - nx * fz
        tz = nx * fy - ny * fx
        if label[a] == s:
            li = radius[a] - 0.5 * d
            out_f[a, 0] -= fx
            out_f[a, 1] -= fy
            out_f[a, 2] -= fz
            out_t[a, 0] -= li * tx
            out_t[a, 1] -= li * ty
            out_t[a, 2] -= li * tz
        if label[b] == s:
            lj = radius[b] - 0.5 * d
            out_f[b, 0] += fx
            out_f[b, 1] += fy
            out_f[b, 2] += fz
            out_t[b, 0] -= lj * tx
            out_t[b, 1] -= lj * ty
            out_t[b, 2] -= lj * tz


@pkernel
def bond_forces_slabs(law, pos, vel, angvel, radius, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max,
                      init_delta, normal, fs, fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, step, time,
                      dt, order, starts, out_f, out_t):
    """The bonds inside each slab (``order``, ``starts`` of :func:`~rockfill.dem.kernels.forces.slab_order`), one slab per thread.

    As :func:`~rockfill.dem.kernels.forces.pair_forces_slabs`: call
    :func:`bond_forces_scatter` on ``order[:starts[1]]`` (the bonds joining two slabs)
    first; the sums are then bit-identical to :func:`bond_forces_scatter` over all of
    ``order``. Returns the number of bonds erased by the slabs this step.
    """
    pos_ = _flat(pos)
    vel_ = _flat(vel)
    ang_ = _flat(angvel)
    nor_ = _flat(normal)
    fs_ = _flat(fs)
    frc_ = _flat(force)
    cpt_ = _flat(cpoint)
    bps_ = _flat(bpos)
    of_ = _flat(out_f)
    ot_ = _flat(out_t)
    ns = starts.shape[0] - 2
    cnt = np.zeros(ns, np.int64)  # bonds erased per slab
    scr = np.empty((ns, BOND_SCRATCH))  # one scratch row per slab
    for s in prange(ns):
        _bond_range(law, starts[s + 1], starts[s + 2], pos_, vel_, ang_, radius, (bi, bj, order), state, fresh,
                    (kn, ks, fn_max, fs_max), tanphi, init_delta, nor_, fs_, fn_a, frc_, cpt_, delta_a, bstep,
                    bmode, bps_, btime, (step, time, dt, np.int64(s)), of_, ot_, cnt, scr[s])
    return cnt.sum()
