"""Leapfrog integration as YADE's NewtonIntegrator, with Cundall's local damping."""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel, serial_twin, shared

_NCHUNK = 64  # fixed chunking: reductions do not depend on the thread count


@inline
def _damped(a, v, lam, dt):
    # YADE's second-order form: sign of a·v(t), with v(t) ≈ v(t-dt/2) + dt/2·a.
    # Written without branches: the sign is random per component and a mispredicted
    # branch made the whole kernel four times slower (measured).
    s = a * (v + 0.5 * dt * a)
    sg = (s > 0.0) * 1.0 - (s < 0.0) * 1.0
    return a * (1.0 - lam * sg)


_U = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)


@inline
def _flat(a):
    return a.reshape(a.size)


@inline
def _dof(x, v0, f, m, g, lam, dt, free):
    """One degree of freedom: ``(v(t+dt/2), x(t+dt))``; a blocked one keeps ``v0``."""
    a = f / m + g
    v1 = v0 + dt * _damped(a, v0, lam, dt)
    # a select, not a branch: the same value as skipping the update
    v1 = v1 if free else v0
    return v1, x + dt * v1


@inline
def _rot(w0, t, inr, lam, dt, free):
    """One rotational degree of freedom: ``ω(t+dt/2)`` (no gravity term: ``-0.0`` stays)."""
    w1 = w0 + dt * _damped(t / inr, w0, lam, dt)
    return w1 if free else w0


#: spheres per staged block of :func:`_leap_range_staged`, and its scratch rows
LEAP_BLOCK = 32
_LR = 37
#: scratch doubles of one :func:`_leap_range_staged` call
LEAP_SCRATCH = _LR * LEAP_BLOCK


@inline
def _kinetic(m, inr, v0x, v0y, v0z, v1x, v1y, v1z, w0x, w0y, w0z, w1x, w1y, w1z):
    """Kinetic energy of one sphere at mid-step velocities [J], its six terms summed first."""
    vmx = 0.5 * (v0x + v1x)
    vmy = 0.5 * (v0y + v1y)
    vmz = 0.5 * (v0z + v1z)
    wmx = 0.5 * (w0x + w1x)
    wmy = 0.5 * (w0y + w1y)
    wmz = 0.5 * (w0z + w1z)
    return 0.5 * (m * (vmx * vmx + vmy * vmy + vmz * vmz) + inr * (wmx * wmx + wmy * wmy + wmz * wmz))


@inline
def _leap_range_staged(pos_, vel_, ang_, frc_, trq_, ext_, ref_, mass, inertia, fixed, g0, g1, g2, damping, dt,
                       lo, hi, s, members, ke):
    """:func:`_leap_range` without orientation, in staged blocks of :data:`LEAP_BLOCK` spheres.

    Each block is copied into contiguous rows of a scratch array, updated there by an
    elementwise loop that LLVM turns into SIMD (on the sphere arrays themselves it does
    not: it cannot rule out that they overlap), and copied back; the reductions run last.
    The same operations per degree of freedom as :func:`_leap_range`, so positions and
    velocities are bit-identical to it. ``s``: the calling thread's scratch row,
    :data:`LEAP_SCRATCH` doubles.

    With an empty ``members`` the spheres are rows ``lo .. hi-1``; otherwise they are
    ``members[lo:hi]`` (one slab's spheres, :func:`rockfill.dem.kernels.step.slab_steps`)
    and each one's kinetic energy also goes to ``ke[row]``, so that the energy can be
    summed afterwards in the order of the contiguous chunks (:func:`chunked_kinetic`).
    """
    W = _U(LEAP_BLOCK)
    listed = members.shape[0] > 0
    e = 0.0
    dm = 0.0
    nb = 0.0
    for b0 in range(lo, hi, LEAP_BLOCK):
        m_ = min(hi, b0 + LEAP_BLOCK) - b0
        for k in range(m_):
            u = _U(members[b0 + k]) if listed else _U(b0 + k)
            q = _U3 * u
            r = _U(k)
            fx = fixed[u]
            for a in range(3):
                ua = _U(a)
                s[r + ua * W] = pos_[q + ua]
                s[r + (_U3 + ua) * W] = vel_[q + ua]
                s[r + (_U(6) + ua) * W] = ang_[q + ua]
                s[r + (_U(9) + ua) * W] = frc_[q + ua] + ext_[q + ua]
                s[r + (_U(12) + ua) * W] = trq_[q + ua]
                s[r + (_U(15) + ua) * W] = ref_[q + ua]
            s[r + _U(18) * W] = mass[u]
            s[r + _U(19) * W] = inertia[u]
            for a in range(6):
                s[r + _U(20 + a) * W] = 1.0 if ((fx >> a) & 1) == 0 else 0.0
        for k in range(m_):
            r = _U(k)
            m = s[r + _U(18) * W]
            inr = s[r + _U(19) * W]
            v0x = s[r + _U3 * W]
            v0y = s[r + _U(4) * W]
            v0z = s[r + _U(5) * W]
            w0x = s[r + _U(6) * W]
            w0y = s[r + _U(7) * W]
            w0z = s[r + _U(8) * W]
            v1x, xx = _dof(s[r], v0x, s[r + _U(9) * W], m, g0, damping, dt, s[r + _U(20) * W] != 0.0)
            v1y, xy = _dof(s[r + W], v0y, s[r + _U(10) * W], m, g1, damping, dt, s[r + _U(21) * W] != 0.0)
            v1z, xz = _dof(s[r + _U2 * W], v0z, s[r + _U(11) * W], m, g2, damping, dt, s[r + _U(22) * W] != 0.0)
            w1x = _rot(w0x, s[r + _U(12) * W], inr, damping, dt, s[r + _U(23) * W] != 0.0)
            w1y = _rot(w0y, s[r + _U(13) * W], inr, damping, dt, s[r + _U(24) * W] != 0.0)
            w1z = _rot(w0z, s[r + _U(14) * W], inr, damping, dt, s[r + _U(25) * W] != 0.0)
            s[r + _U(26) * W] = v1x
            s[r + _U(27) * W] = v1y
            s[r + _U(28) * W] = v1z
            s[r + _U(29) * W] = w1x
            s[r + _U(30) * W] = w1y
            s[r + _U(31) * W] = w1z
            s[r + _U(32) * W] = xx
            s[r + _U(33) * W] = xy
            s[r + _U(34) * W] = xz
            s[r + _U(35) * W] = _kinetic(m, inr, v0x, v0y, v0z, v1x, v1y, v1z, w0x, w0y, w0z, w1x, w1y, w1z)
            d0 = xx - s[r + _U(15) * W]
            d1 = xy - s[r + _U(16) * W]
            d2 = xz - s[r + _U(17) * W]
            s[r + _U(36) * W] = d0 * d0 + d1 * d1 + d2 * d2
        for k in range(m_):
            u = _U(members[b0 + k]) if listed else _U(b0 + k)
            q = _U3 * u
            r = _U(k)
            for a in range(3):
                ua = _U(a)
                vel_[q + ua] = s[r + (_U(26) + ua) * W]
                ang_[q + ua] = s[r + (_U(29) + ua) * W]
                pos_[q + ua] = s[r + (_U(32) + ua) * W]
            e += s[r + _U(35) * W]
            if listed:
                ke[u] = s[r + _U(35) * W]
            dd = s[r + _U(36) * W]
            if not (dd <= 1e300):  # also catches NaN
                nb += 1.0
            elif dd > dm:
                dm = dd
    return e, dm, nb


@inline
def _leap_range(pos_, vel_, ang_, ori_, frc_, trq_, ext_, ref_, mass, inertia, fixed, g0, g1, g2, damping, dt,
                track_orientation, lo, hi):
    """Spheres ``lo .. hi-1`` (flat arrays); returns ``(kinetic energy, max |x - ref|², n_bad)`` of the range."""
    e = 0.0
    dm = 0.0
    nb = 0.0
    for p in range(lo, hi):
        u = _U(p)
        q = _U3 * u
        m = mass[u]
        inr = inertia[u]
        fx = fixed[u]
        v0x = vel_[q]
        v0y = vel_[q + _U1]
        v0z = vel_[q + _U2]
        w0x = ang_[q]
        w0y = ang_[q + _U1]
        w0z = ang_[q + _U2]
        v1x, xx = _dof(pos_[q], v0x, frc_[q] + ext_[q], m, g0, damping, dt, (fx & 1) == 0)
        v1y, xy = _dof(pos_[q + _U1], v0y, frc_[q + _U1] + ext_[q + _U1], m, g1, damping, dt, (fx & 2) == 0)
        v1z, xz = _dof(pos_[q + _U2], v0z, frc_[q + _U2] + ext_[q + _U2], m, g2, damping, dt, (fx & 4) == 0)
        w1x = _rot(w0x, trq_[q], inr, damping, dt, (fx & 8) == 0)
        w1y = _rot(w0y, trq_[q + _U1], inr, damping, dt, (fx & 16) == 0)
        w1z = _rot(w0z, trq_[q + _U2], inr, damping, dt, (fx & 32) == 0)
        vel_[q] = v1x
        vel_[q + _U1] = v1y
        vel_[q + _U2] = v1z
        ang_[q] = w1x
        ang_[q + _U1] = w1y
        ang_[q + _U2] = w1z
        pos_[q] = xx
        pos_[q + _U1] = xy
        pos_[q + _U2] = xz
        e += _kinetic(m, inr, v0x, v0y, v0z, v1x, v1y, v1z, w0x, w0y, w0z, w1x, w1y, w1z)
        if track_orientation:
            wn = math.sqrt(w1x * w1x + w1y * w1y + w1z * w1z)
            if wn > 0.0:
                o = _U(4) * u
                h = 0.5 * wn * dt
                s = math.sin(h) / wn
                qw = math.cos(h)
                qx = s * w1x
                qy = s * w1y
                qz = s * w1z
                ow = ori_[o]
                ox = ori_[o + _U1]
                oy = ori_[o + _U2]
                oz = ori_[o + _U3]
                rw = qw * ow - qx * ox - qy * oy - qz * oz
                rx = qw * ox + qx * ow + qy * oz - qz * oy
                ry = qw * oy - qx * oz + qy * ow + qz * ox
                rz = qw * oz + qx * oy - qy * ox + qz * ow
                nq = math.sqrt(rw * rw + rx * rx + ry * ry + rz * rz)
                ori_[o] = rw / nq
                ori_[o + _U1] = rx / nq
                ori_[o + _U2] = ry / nq
                ori_[o + _U3] = rz / nq
        d0 = xx - ref_[q]
        d1 = xy - ref_[q + _U1]
        d2 = xz - ref_[q + _U2]
        dd = d0 * d0 + d1 * d1 + d2 * d2
        if not (dd <= 1e300):  # also catches NaN
            nb += 1.0
        elif dd > dm:
            dm = dd
    return e, dm, nb


@shared
def _leap_group(t, ng, n, chunk, pos_, vel_, ang_, ori_, frc_, trq_, ext_, ref_, mass, inertia, fixed, g0, g1, g2,
                damping, dt, track_orientation, acc, row):
    """Group ``t`` of ``ng`` of the fixed chunks of :func:`leapfrog`, one after the other; sums into ``acc[k]``.

    The body of the ``prange`` of :func:`leapfrog` and of its serial twin, compiled once for
    both (:func:`~rockfill.dem.kernels._jit.shared`). ``row``: the group's staging row.
    """
    # no member list: the chunks are contiguous rows (writable empties, not frozen globals:
    # the listed branch stores into the second)
    rows = np.empty(0, np.int64)
    rows_ke = np.empty(0)
    for k in range(t * _NCHUNK // ng, (t + 1) * _NCHUNK // ng):
        lo = k * chunk
        hi = min(n, lo + chunk)
        if track_orientation:
            e, dm, nb = _leap_range(pos_, vel_, ang_, ori_, frc_, trq_, ext_, ref_, mass, inertia, fixed, g0, g1, g2,
                                    damping, dt, True, lo, hi)
        else:
            e, dm, nb = _leap_range_staged(pos_, vel_, ang_, frc_, trq_, ext_, ref_, mass, inertia, fixed, g0, g1,
                                           g2, damping, dt, lo, hi, row, rows, rows_ke)
        acc[k, 0] = e
        acc[k, 1] = dm
        acc[k, 2] = nb


@pkernel
def leapfrog(pos, vel, angvel, orient, force, torque, ext_force, mass, inertia, fixed, gravity,
             damping, dt, ref_pos, track_orientation, out, stage):
    """Advance all spheres by one step.

    ``a = F/m + g`` (gravity damped too, YADE ``dampGravity=True``), per component
    ``a_k ← a_k (1 - λ sgn(a_k (v_k + dt/2 a_k)))``, ``v(t+dt/2) = v(t-dt/2) + dt a``,
    ``x(t+dt) = x(t) + dt v(t+dt/2)``; the same for ``ω`` with ``M/I``; orientation
    ``q ← Q(|ω| dt, ω/|ω|) q`` (only with ``track_orientation``: spheres do not need it
    and it costs half of the kernel). Blocked DOFs keep their velocity.

    ``out`` receives ``[kinetic energy at t (mid-step velocities), max |x - ref|², n_bad]``.
    ``stage``: staging rows, ``(k, LEAP_SCRATCH)`` for ``k`` parallel groups of chunks (the
    thread count; any ``k`` in 1..64 gives the same results, see :func:`leap_stage`).

    Notes
    -----
    Flat views indexed with unsigned integers and one straight-line body per sphere (the
    blocked-DOF tests are selects): the same operations in the same order as the plain
    per-component loop, so results are bit-identical to it. Measured on one thread:
    26 -> 23.5 ns per sphere (10k spheres), call overhead 5.9 -> 2.9 µs (one scratch array
    instead of three, reduced in a loop). The divisions by ``m`` and ``I`` stay (YADE
    divides; a reciprocal would save ~3 ns per sphere but change results by round-off).
    Without orientation the spheres go through staged blocks (:func:`_leap_range_staged`):
    SIMD, 145 -> 121 µs a step on the 6433-ball agglomerate (one thread), positions and
    velocities bit-identical. The kinetic energy sums each sphere's six terms first and
    then the spheres: equal to the component-by-component sum to round-off (a diagnostic,
    not state; 3e-16 relative on the crushing test).
    """
    n = pos.shape[0]
    # one scratch row per chunk: [kinetic energy, max |x - ref|², n_bad]
    acc = np.empty((_NCHUNK, 3))
    chunk = (n + _NCHUNK - 1) // _NCHUNK
    pos_ = _flat(pos)
    vel_ = _flat(vel)
    ang_ = _flat(angvel)
    ori_ = _flat(orient)
    frc_ = _flat(force)
    trq_ = _flat(torque)
    ext_ = _flat(ext_force)
    ref_ = _flat(ref_pos)
    g0 = gravity[0]
    g1 = gravity[1]
    g2 = gravity[2]
    # the 64 chunks in one group per staging row of ``stage``, run one after the other: one
    # row per thread instead of one allocation per chunk (64 a step were ~10 µs, most of a
    # small scene's integration); the chunks, hence the results, do not depend on the groups
    ng = stage.shape[0]
    for t in prange(ng):
        # an int64 group index in both twins (prange's is unsigned): one compilation of the body
        _leap_group(np.int64(t), ng, n, chunk, pos_, vel_, ang_, ori_, frc_, trq_, ext_, ref_, mass, inertia, fixed,
                    g0, g1, g2, damping, dt, track_orientation, acc, stage[t])
    # the same left-to-right order as ndarray.sum / max over the chunks
    e = 0.0
    dm = 0.0
    nb = 0.0
    for t in range(_NCHUNK):
        e += acc[t, 0]
        dm = max(dm, acc[t, 1])
        nb += acc[t, 2]
    out[0] = e
    out[1] = dm
    out[2] = nb


@kernel
def chunked_kinetic(ke, parts, out):
    """``out = [kinetic energy, max |x - ref|², n_bad]`` of a step integrated slab by slab.

    ``ke``: each sphere's kinetic energy (rows); ``parts[s] = (max |x - ref|², n_bad)``
    of slab ``s``. The energy is summed in the fixed chunks of :func:`leapfrog` and in
    the same order, so ``out`` is bit-identical to what :func:`leapfrog` returns for the
    same spheres (a maximum and a count do not depend on the order).
    """
    n = ke.shape[0]
    chunk = (n + _NCHUNK - 1) // _NCHUNK
    e = 0.0
    for k in range(_NCHUNK):
        ek = 0.0
        for p in range(k * chunk, min(n, (k + 1) * chunk)):
            ek += ke[p]
        e += ek
    dm = 0.0
    nb = 0.0
    for s in range(parts.shape[0]):
        dm = max(dm, parts[s, 0])
        nb += parts[s, 1]
    out[0] = e
    out[1] = dm
    out[2] = nb


def leap_stage(threads: int = 1, reuse: np.ndarray | None = None) -> np.ndarray:
    """Staging rows for :func:`leapfrog`: one per thread (at most one per chunk); ``reuse`` if it has that many."""
    rows = max(1, min(int(threads), _NCHUNK))
    if reuse is not None and reuse.shape == (rows, LEAP_SCRATCH):
        return reuse
    return np.empty((rows, LEAP_SCRATCH))


#: One-thread :func:`leapfrog`: the same source compiled without ``parallel`` (``prange``
#: is ``range`` there), so the same chunks run in the same order and the results are
#: bit-identical. A parallel launch costs ~20 µs of CPU with numba's workqueue layer even
#: on one thread and ~1.5 µs with OpenMP; a serial kernel ~0.3 µs. The per-chunk helper
#: takes the arrays once per chunk, so the per-sphere loop has no reference counting
#: (which makes a plain loop over an inlined helper with array arguments several times
#: slower than ``prange``).
leapfrog_serial = serial_twin(leapfrog, "leapfrog_serial")


@kernel
def move_walls(point, velocity, ref_point, dt):
    """Move the walls by ``v dt`` [m]; returns the largest distance from ``ref_point`` [m]."""
    dw = 0.0
    for k in range(point.shape[0]):
        s = 0.0
        for a in range(3):
            point[k, a] += dt * velocity[k, a]
            d = point[k, a] - ref_point[k, a]
            s += d * d
        dw = max(dw, math.sqrt(s))
    return dw


@kernel
def p_wave_step(radius, mass, material, mats):
    """YADE's ``PWaveTimeStep``, ``min_i R_i / sqrt(E_i/ρ_i)`` [s], in one pass.

    ``E_i = mats[material[i], 0]``, ``ρ_i`` from the mass and volume. The same formula as
    :func:`rockfill.dem.timestep.p_wave_timestep` (equal to round-off) without its NumPy
    temporaries: the scene checks its time step against it at every ``run`` call, and
    callers that step one at a time (breakage expansion) paid more for the check than
    for the step.
    """
    t = math.inf
    for p in range(radius.shape[0]):
        r = radius[p]
        rho = mass[p] / (4.0 / 3.0 * math.pi * r * r * r)
        t = min(t, r / math.sqrt(mats[material[p], 0] / rho))
    return t
