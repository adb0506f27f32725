"""The chunked (gather / SIMD kinematics / law) pair and bond loops against plain one-pass loops.

The engine's loops gather each chunk's data into scratch rows and compute the kinematics
elementwise; the references below are the textbook one-pass loops (one contact at a
time, 2-D indexing). Same operations in the same order per contact, so the results must
agree bit for bit, over several steps with history, across chunk boundaries, with fresh
and old contacts and bonds that break.
"""

import math

import numba
import numpy as np
import pytest

from rockfill.dem.kernels import bonds as KB
from rockfill.dem.kernels import forces as KF
from rockfill.dem.kernels.geometry import rotate_shear
from rockfill.dem.laws.base import law_force, law_mix
from rockfill.dem.laws.hertz_mindlin import HertzMindlinLaw
from rockfill.dem.laws.jcfpm import GONE, NO_BREAK, JCFPMLaw, bond_force
from rockfill.dem.laws.linear import LinearLaw
from rockfill.dem.materials import Material, pack_materials
from rockfill.dem.state import ContactList


@numba.njit
def _relative_velocity(vel, w, i, j, ri, rj, alpha, nx, ny, nz):
    # YADE's avoidGranularRatcheting: α(v_j - v_i) - (R_j ω_j + R_i ω_i) × n
    wx = rj * w[j, 0] + ri * w[i, 0]
    wy = rj * w[j, 1] + ri * w[i, 1]
    wz = rj * w[j, 2] + ri * w[i, 2]
    return (alpha * (vel[j, 0] - vel[i, 0]) - (wy * nz - wz * ny),
            alpha * (vel[j, 1] - vel[i, 1]) - (wz * nx - wx * nz),
            alpha * (vel[j, 2] - vel[i, 2]) - (wx * ny - wy * nx))


@numba.njit
def _add_to_bodies(pos, i, j, g, cp, out_f, out_t):
    # -g on i, +g on j, torques about each centre, component by component
    for body, sign in ((i, -1.0), (j, 1.0)):
        h = (sign * g[0], sign * g[1], sign * g[2])
        lx, ly, lz = cp[0] - pos[body, 0], cp[1] - pos[body, 1], cp[2] - pos[body, 2]
        for k in range(3):
            out_f[body, k] += h[k]
        out_t[body, 0] += ly * h[2] - lz * h[1]
        out_t[body, 1] += lz * h[0] - lx * h[2]
        out_t[body, 2] += lx * h[1] - ly * h[0]


@numba.njit
def _add_with_levers(i, j, g, n, li, lj, out_f, out_t):
    # YADE's form for spherical bodies: -g on i, +g on j, torques l_k n × (-g) on both
    h = (-g[0], -g[1], -g[2])
    for body, lev in ((i, li), (j, lj)):
        sign = -1.0 if body == i else 1.0
        for k in range(3):
            out_f[body, k] += sign * g[k]
        out_t[body, 0] += lev * (n[1] * h[2] - n[2] * h[1])
        out_t[body, 1] += lev * (n[2] * h[0] - n[0] * h[2])
        out_t[body, 2] += lev * (n[0] * h[1] - n[1] * h[0])


@numba.njit
def _pair_reference(law, pos, vel, w, rad, mass, mat, mats, ci, cj, real, params, deltas, normal, cpoint, fn_a,
                    fs, force, dt, out_f, out_t, levers):
    out_f[:] = 0.0
    out_t[:] = 0.0
    for c in range(ci.shape[0]):
        i, j = ci[c], cj[c]
        d = pos[j] - pos[i]
        ri, rj = rad[i], rad[j]
        rs = ri + rj
        d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        if d2 >= rs * rs:
            if real[c]:
                real[c] = 0
                deltas[c] = 0.0
                fn_a[c] = 0.0
                fs[c, :] = 0.0
                force[c, :] = 0.0
                cpoint[c, :] = 0.0
            continue
        dist = math.sqrt(d2)
        delta = rs - dist
        inv = 1.0 / dist
        nx, ny, nz = d[0] * inv, d[1] * inv, d[2] * inv
        if real[c] == 0:
            a, b = mat[i], mat[j]
            p = law_mix(law, mats[a, 0], mats[a, 1], mats[a, 3], ri, mats[b, 0], mats[b, 1], mats[b, 3], rj,
                        mass[i] * mass[j] / (mass[i] + mass[j]))
            for k in range(4):
                params[c, k] = p[k]
            real[c] = 1
            f0 = (0.0, 0.0, 0.0)
        else:
            o = normal[c]
            spin = 0.5 * dt * (o[0] * (w[i, 0] + w[j, 0]) + o[1] * (w[i, 1] + w[j, 1]) + o[2] * (w[i, 2] + w[j, 2]))
            f0 = rotate_shear(fs[c, 0], fs[c, 1], fs[c, 2], o[0], o[1], o[2], nx, ny, nz, spin)
        vrx, vry, vrz = _relative_velocity(vel, w, i, j, ri, rj, rs * inv, nx, ny, nz)
        lever = ri - 0.5 * delta
        cp = (pos[i, 0] + lever * nx, pos[i, 1] + lever * ny, pos[i, 2] + lever * nz)
        vn = vrx * nx + vry * ny + vrz * nz
        vtx, vty, vtz = vrx - vn * nx, vry - vn * ny, vrz - vn * nz
        fn, fex, fey, fez, ftx, fty, ftz = law_force(law, params[c, 0], params[c, 1], params[c, 2], params[c, 3],
                                                     delta, vn, vtx, vty, vtz, vtx * dt, vty * dt, vtz * dt,
                                                     f0[0], f0[1], f0[2])
        deltas[c] = delta
        normal[c, 0], normal[c, 1], normal[c, 2] = nx, ny, nz
        fn_a[c] = fn
        fs[c, 0], fs[c, 1], fs[c, 2] = fex, fey, fez
        g = (fn * nx + ftx, fn * ny + fty, fn * nz + ftz)
        for k in range(3):
            cpoint[c, k] = cp[k]
            force[c, k] = g[k]
        if levers:
            _add_with_levers(i, j, g, (nx, ny, nz), lever, rj - 0.5 * delta, out_f, out_t)
        else:
            _add_to_bodies(pos, i, j, g, cp, out_f, out_t)


@numba.njit
def _bond_reference(law, pos, vel, w, rad, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max, init_delta,
                    normal, fs, fn_a, force, cpoint, delta_a, bmode, dt, out_f, out_t):
    gone = 0
    for c in range(bi.shape[0]):
        st = state[c]
        if st == GONE:
            continue
        i, j = bi[c], bj[c]
        d = pos[j] - pos[i]
        ri, rj = rad[i], rad[j]
        rs = ri + rj
        dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        delta = rs - dist
        inv = 1.0 / dist
        nx, ny, nz = d[0] * inv, d[1] * inv, d[2] * inv
        if fresh[c]:
            init_delta[c] = delta
            fresh[c] = 0
            f0 = (0.0, 0.0, 0.0)
        else:
            o = normal[c]
            spin = 0.5 * dt * (o[0] * (w[i, 0] + w[j, 0]) + o[1] * (w[i, 1] + w[j, 1]) + o[2] * (w[i, 2] + w[j, 2]))
            f0 = rotate_shear(fs[c, 0], fs[c, 1], fs[c, 2], o[0], o[1], o[2], nx, ny, nz, spin)
        vrx, vry, vrz = _relative_velocity(vel, w, i, j, ri, rj, rs * inv, nx, ny, nz)
        vn = vrx * nx + vry * ny + vrz * nz
        tx = f0[0] - ks[c] * (vrx - vn * nx) * dt
        ty = f0[1] - ks[c] * (vry - vn * ny) * dt
        tz = f0[2] - ks[c] * (vrz - vn * nz) * dt
        lever = ri - 0.5 * delta
        cp = (pos[i, 0] + lever * nx, pos[i, 1] + lever * ny, pos[i, 2] + lever * nz)
        new, mode, fn, sx, sy, sz, tp = bond_force(law, st, kn[c], ks[c], tanphi[c], fn_max[c], fs_max[c],
                                                   delta - init_delta[c], tx, ty, tz)
        if mode != NO_BREAK:
            bmode[c] = mode
            tanphi[c] = tp
        state[c] = new
        delta_a[c] = delta
        normal[c, 0], normal[c, 1], normal[c, 2] = nx, ny, nz
        fn_a[c] = fn
        fs[c, 0], fs[c, 1], fs[c, 2] = sx, sy, sz
        g = (fn * nx + sx, fn * ny + sy, fn * nz + sz)
        for k in range(3):
            cpoint[c, k] = cp[k]
            force[c, k] = g[k]
        if new == GONE:
            gone += 1
            continue
        _add_with_levers(i, j, g, (nx, ny, nz), lever, rj - 0.5 * delta, out_f, out_t)
    return gone


def _cloud(seed, n=700):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 0.04, (n, 3))
    rad = rng.uniform(0.0018, 0.0026, n)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    i, j = np.nonzero(np.triu(d < rad[:, None] + rad[None] + 0.001, 1))
    return rng, pos, rad, np.ascontiguousarray(i), np.ascontiguousarray(j)


@pytest.mark.parametrize("law, levers", [(LinearLaw(beta_n=0.05, beta_s=0.05), True),
                                         (HertzMindlinLaw(beta_n=0.05, beta_s=0.05), False)])
def test_chunked_pair_loop_bit_identical_to_one_pass(law, levers):
    """Linear: torques with YADE's CundallStrack levers; Hertz–Mindlin: at the contact point."""
    rng, pos, rad, i, j = _cloud(11)
    n = len(rad)
    c = ContactList.allocate(i, j)
    # several chunks of touching candidates, the last one partial
    touch = np.linalg.norm(pos[j] - pos[i], axis=1) < rad[i] + rad[j]
    assert touch.sum() > 3 * KF.PAIR_CHUNK and touch.sum() % KF.PAIR_CHUNK
    mats = pack_materials([Material(1e8, 0.3, 2600.0, friction_angle=0.5), Material(3e8, 0.2, 2600.0, 0.3)])
    mat = rng.integers(0, 2, n)
    mass = 2600 * 4 / 3 * np.pi * rad ** 3
    vel = rng.normal(0, 0.05, (n, 3))
    w = rng.normal(0, 20.0, (n, 3))
    ref = ContactList(**{k: v.copy() for k, v in c.arrays().items()})
    fa, ta, fb, tb = (np.zeros((n, 3)) for _ in range(4))
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        for step in range(4):  # contacts open and close, history rotates and slips
            p = pos + step * 2e-4 * vel
            KF.pair_forces_scatter(law, p, vel, w, rad, mass, mat, mats, c.i, c.j, c.real, c.params, c.delta,
                                   c.normal, c.cpoint, c.fn, c.fs_el, c.force, 1e-4, True, np.arange(c.m), fa, ta)
            _pair_reference(law, p, vel, w, rad, mass, mat, mats, ref.i, ref.j, ref.real, ref.params, ref.delta,
                            ref.normal, ref.cpoint, ref.fn, ref.fs_el, ref.force, 1e-4, fb, tb, levers)
    finally:
        numba.set_num_threads(old)
    assert np.any(c.fs_el != 0) and 0 < c.real.mean() < 1
    for name in ("real", "params", "delta", "normal", "cpoint", "fn", "fs_el", "force"):
        assert getattr(c, name).tobytes() == getattr(ref, name).tobytes(), name
    assert fa.tobytes() == fb.tobytes() and ta.tobytes() == tb.tobytes()
    # either form is the torque of the contact force about each centre, (x_c - x_k) × (∓f),
    # up to rounding (the last step's positions p)
    k = c.real != 0
    t = np.zeros((n, 3))
    np.add.at(t, c.i[k], np.cross(c.cpoint[k] - p[c.i[k]], -c.force[k]))
    np.add.at(t, c.j[k], np.cross(c.cpoint[k] - p[c.j[k]], c.force[k]))
    assert np.abs(t).max() > 0
    assert np.allclose(ta, t, rtol=0, atol=1e-9 * np.abs(t).max())


def test_chunked_bond_loop_bit_identical_to_one_pass():
    rng, pos, rad, i, j = _cloud(12)
    n, k = len(rad), len(i)
    assert k > 3 * KB.BOND_CHUNK and k % KB.BOND_CHUNK
    kn = rng.uniform(1e5, 2e5, k)
    ks = 0.3 * kn
    # weak bonds: some break in tension, some in shear within the steps
    fn_max = rng.uniform(0.5, 5.0, k) * 1e-2
    fs_max = rng.uniform(0.5, 5.0, k) * 1e-2
    tanphi = np.full(k, math.tan(0.5))
    state = np.ones(k, np.uint8)
    state[::17] = GONE
    fresh = np.ones(k, np.uint8)
    vel = rng.normal(0, 0.05, (n, 3))
    w = rng.normal(0, 20.0, (n, 3))
    arrays = dict(state=state, fresh=fresh, tanphi=tanphi, init_delta=np.zeros(k), normal=np.zeros((k, 3)),
                  fs=np.zeros((k, 3)), fn=np.zeros(k), force=np.zeros((k, 3)), cpoint=np.zeros((k, 3)),
                  delta=np.zeros(k), mode=np.zeros(k, np.uint8))
    a = {key: v.copy() for key, v in arrays.items()}
    b = {key: v.copy() for key, v in arrays.items()}
    law = JCFPMLaw(1e6, 1e6, 0.5, 0.3)
    fa, ta, fb, tb = (np.zeros((n, 3)) for _ in range(4))
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    gone_a = gone_b = 0
    try:
        for step in range(4):
            p = pos + step * 2e-4 * vel
            if step == 2:
                a["fresh"][1::5] = 1  # fresh bonds among old ones
                b["fresh"][1::5] = 1
            gone_a += KB.bond_forces_scatter(law, p, vel, w, rad, i, j, a["state"], a["fresh"], kn, ks, a["tanphi"],
                                             fn_max, fs_max, a["init_delta"], a["normal"], a["fs"], a["fn"],
                                             a["force"], a["cpoint"], a["delta"], np.zeros(k, np.int64), a["mode"],
                                             np.zeros((k, 3)), np.zeros(k), step, 0.0, 1e-4, np.arange(k), fa, ta)
            gone_b += _bond_reference(law, p, vel, w, rad, i, j, b["state"], b["fresh"], kn, ks, b["tanphi"],
                                      fn_max, fs_max, b["init_delta"], b["normal"], b["fs"], b["fn"], b["force"],
                                      b["cpoint"], b["delta"], b["mode"], 1e-4, fb, tb)
    finally:
        numba.set_num_threads(old)
    assert gone_a == gone_b > 0 and np.any(a["mode"] == 1) and np.any(a["mode"] == 2)
    for key in arrays:
        assert a[key].tobytes() == b[key].tobytes(), key
    assert fa.tobytes() == fb.tobytes() and ta.tobytes() == tb.tobytes()
