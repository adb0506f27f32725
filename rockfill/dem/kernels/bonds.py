"""Bond force loops (JCFPM): ScGeom kinematics of the bonded pair + :func:`bond_force`.

Same geometry as the sphere–sphere loop of :mod:`rockfill.dem.kernels.forces` (normal,
overlap, rotation of the shear history, relative velocity with YADE's
``avoidGranularRatcheting``, contact point at ``R_i − δ/2``), so a bond and a plain
contact of the same pair see the same kinematics. Each bond writes only its own row
(force on ``j``, contact point, break record), so the loop is parallel and the per-sphere
sums go through :func:`~rockfill.dem.kernels.forces.gather_forces` with the bond CSR index;
the serial variant scatters in the same order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel
from rockfill.dem.kernels.forces import _add_flat, _flat
from rockfill.dem.kernels.geometry import rotate_shear
from rockfill.dem.laws.jcfpm import GONE, NO_BREAK, bond_force


_U = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)


@inline
def _bond_range(law, lo, hi, pos, vel, angvel, radius, bi, bj, state, fresh, stiff, tanphi, init_delta, normal, fs,
                fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, clock, scatter, out_f, out_t, gone):
    """Bonds ``lo .. hi-1`` for one step (flat arrays); counts the bonds erased in ``gone[slot]``.

    The loop is inside the helper, so the arrays are handed over once per range: a
    per-bond call of an inlined helper with ~25 array arguments pays reference counting
    at every bond in a serial kernel (5x slower, measured on the pair loop).
    ``stiff = (kn, ks, fn_max, fs_max)``, ``clock = (step, time, dt, slot)``: read-only tuples,
    because a call with more than 30 arguments compiles to ``f(*args)``, which numba cannot
    inline (and an array written through a tuple lost its writes inside ``prange``). With
    ``scatter`` the force and its torques are added to ``out_f``, ``out_t`` (flat) at once,
    from registers, in the order of :func:`~rockfill.dem.kernels.forces.gather_forces`.
    """
    kn, ks, fn_max, fs_max = stiff
    step, time, dt, slot = clock
    # the count goes to an array: a scalar counter in the inlined loop trips numba's
    # reduction analysis of the enclosing prange
    for cc in range(lo, hi):
        c = _U(cc)
        st = state[c]
        if st == GONE:
            continue
        bi_ = _U(bi[c])
        bj_ = _U(bj[c])
        i = _U3 * bi_
        j = _U3 * bj_
        c3 = _U3 * c
        pix = pos[i]
        piy = pos[i + _U1]
        piz = pos[i + _U2]
        dx = pos[j] - pix
        dy = pos[j + _U1] - piy
        dz = pos[j + _U2] - piz
        ri = radius[bi_]
        rj = radius[bj_]
        rs = ri + rj
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        delta = rs - dist
        inv = 1.0 / dist
        nx = dx * inv
        ny = dy * inv
        nz = dz * inv
        if fresh[c]:
            # YADE isFresh: the bond is stress free at the distance of its first step
            init_delta[c] = delta
            fresh[c] = 0
            fx0 = 0.0
            fy0 = 0.0
            fz0 = 0.0
        else:
            ox = normal[c3]
            oy = normal[c3 + _U1]
            oz = normal[c3 + _U2]
            spin = 0.5 * dt * (ox * (angvel[i] + angvel[j]) + oy * (angvel[i + _U1] + angvel[j + _U1])
                               + oz * (angvel[i + _U2] + angvel[j + _U2]))
            fx0, fy0, fz0 = rotate_shear(fs[c3], fs[c3 + _U1], fs[c3 + _U2], ox, oy, oz, nx, ny, nz, spin)
        alpha = rs * inv
        wx = rj * angvel[j] + ri * angvel[i]
        wy = rj * angvel[j + _U1] + ri * angvel[i + _U1]
        wz = rj * angvel[j + _U2] + ri * angvel[i + _U2]
        vrx = alpha * (vel[j] - vel[i]) - (wy * nz - wz * ny)
        vry = alpha * (vel[j + _U1] - vel[i + _U1]) - (wz * nx - wx * nz)
        vrz = alpha * (vel[j + _U2] - vel[i + _U2]) - (wx * ny - wy * nx)
        vn = vrx * nx + vry * ny + vrz * nz
        ksc = ks[c]
        tx = fx0 - ksc * (vrx - vn * nx) * dt
        ty = fy0 - ksc * (vry - vn * ny) * dt
        tz = fz0 - ksc * (vrz - vn * nz) * dt
        lever = ri - 0.5 * delta
        px = pix + lever * nx
        py = piy + lever * ny
        pz = piz + lever * nz
        new_state, mode, fn, sx, sy, sz, tp = bond_force(law, st, kn[c], ksc, tanphi[c], fn_max[c], fs_max[c],
                                                         delta - init_delta[c], tx, ty, tz)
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
            _add_flat(i, -1.0, gx, gy, gz, px, py, pz, pos, out_f, out_t)
            _add_flat(j, 1.0, gx, gy, gz, px, py, pz, pos, out_f, out_t)


#: bonds per block of the parallel loop (fixed: results do not depend on the thread count)
BOND_BLOCK = 1024


@pkernel
def bond_forces(law, pos, vel, angvel, radius, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max,
                init_delta, normal, fs, fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, step, time, dt):
    """Forces of all bonds (in parallel); returns the number of bonds erased this step.

    ``force[c]`` is the force on ``bj[c]`` [N]; sum per sphere with ``gather_forces``.
    """
    pos_ = _flat(pos)
    vel_ = _flat(vel)
    ang_ = _flat(angvel)
    nor_ = _flat(normal)
    fs_ = _flat(fs)
    frc_ = _flat(force)
    cpt_ = _flat(cpoint)
    bps_ = _flat(bpos)
    k = bi.shape[0]
    nblk = (k + BOND_BLOCK - 1) // BOND_BLOCK
    cnt = np.zeros(nblk, np.int64)  # bonds erased per block
    for b in prange(nblk):
        lo = b * BOND_BLOCK
        _bond_range(law, lo, min(k, lo + BOND_BLOCK), pos_, vel_, ang_, radius, bi, bj, state, fresh,
                    (kn, ks, fn_max, fs_max), tanphi, init_delta, nor_, fs_, fn_a, frc_, cpt_, delta_a, bstep,
                    bmode, bps_, btime, (step, time, dt, b), False, pos_, pos_, cnt)
    return cnt.sum()


@kernel
def bond_forces_scatter(law, pos, vel, angvel, radius, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max,
                        init_delta, normal, fs, fn_a, force, cpoint, delta_a, bstep, bmode, bpos, btime, step,
                        time, dt, out_f, out_t):
    """:func:`bond_forces` fused with the per-sphere sums (adds to ``out_f``, ``out_t``); one thread only.

    A serial kernel: a parallel launch costs ~20 µs of CPU with the workqueue layer even
    on one thread.
    """
    cnt = np.zeros(1, np.int64)
    _bond_range(law, 0, bi.shape[0], _flat(pos), _flat(vel), _flat(angvel), radius, bi, bj, state, fresh,
                (kn, ks, fn_max, fs_max), tanphi, init_delta, _flat(normal), _flat(fs), fn_a, _flat(force),
                _flat(cpoint), delta_a, bstep, bmode, _flat(bpos), btime, (step, time, dt, 0), True,
                _flat(out_f), _flat(out_t), cnt)
    return cnt[0]
