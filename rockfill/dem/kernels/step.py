"""One parallel launch per step or per burst of steps: each slab's contact, wall and bond forces, then its integration.

On several threads a step used to launch two parallel kernels, the slabs' contact forces
(:func:`~rockfill.dem.kernels.forces.pair_forces_slabs`) and the leapfrog
(:func:`~rockfill.dem.kernels.integrate.leapfrog`), with the wall forces on one thread
between them, and a third for the bonds
(:func:`~rockfill.dem.kernels.bonds.bond_forces_slabs`). With OpenMP's passive wait every
launch wakes the sleeping workers, which costs ~60-120 µs on the KVM guests measured: on
the 10k random pack the two-thread leapfrog (155 µs) was slower than the one-thread one
(143 µs), and the Table IV.3 crushing test ran slower on two threads than on one.

:func:`slab_steps` needs one launch. A slab's spheres get their forces from the contacts
and bonds that join two slabs (computed before, on one thread), the contacts and bonds
inside the slab and their wall contacts, nothing else. So each thread, once it has summed
its slab's forces, integrates its own spheres while the other threads still work on
theirs: no thread reads a sphere of another slab. Each sphere receives its forces in the
order of the multi-kernel step (joining contacts, its slab's contacts, its walls in
contact order, joining bonds, its slab's bonds) and is integrated by the same operations,
so the step is bit-identical to it, and to the one-thread step with as many slabs. The
kinetic energy is kept per sphere and summed afterwards in the leapfrog's chunks
(:func:`~rockfill.dem.kernels.integrate.chunked_kinetic`).

:func:`slab_bursts` runs many such steps in one launch (a burst, up to the next step after
which the scene must look at the state: a recorder, a checkpoint, the energy check, a
rebuild, an erased bond). The threads stay inside the ``prange`` and wait for each other at
spin barriers (:mod:`rockfill.dem.kernels.sync`), so a worker is woken once a burst instead
of once a step, and never sleeps between two steps: a core that slept runs its next slab
~20 % slower (10k random pack, two passive threads: 706-764 µs a step with one launch a
step, 584-613 µs in bursts, 657-837 µs with spinning OpenMP workers; alternated runs).
:func:`serial_bursts` is the one-thread version: the one-thread step's kernels in a loop,
without the Python between steps. Both are bit-identical to as many single steps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, kernel, pkernel, shared
from rockfill.dem.kernels.bonds import BOND_SCRATCH, _bond_range, bond_forces_scatter, joining_bonds_onto_slab
from rockfill.dem.kernels.forces import (_pairs_in_order, _wall_range, pair_forces_scatter, sum_wall_forces,
                                        wall_forces_scatter)
from rockfill.dem.kernels.integrate import _damped, _leap_range_staged, leapfrog_serial, move_walls
from rockfill.dem.kernels.sync import STOP, barrier, load_acquire, rendezvous, store_release
# the drive's flags and its columns (WallArrays.drive): compile-time constants in the kernels
from rockfill.dem.walls import (DRIVE_AMP, DRIVE_DAMP, DRIVE_FORCE, DRIVE_LOAD, DRIVE_MASS, DRIVE_OMEGA, DRIVE_PHASE,
                                DRIVE_PUSH, DRIVE_RADIAL, DRIVE_RADIAL_SPEED, DRIVE_RADIUS_REF, DRIVE_SERVO,
                                DRIVE_SPEED, DRIVE_START, DRIVE_STIFF, DRIVE_VIB, DRIVE_VIBRATION)


@pkernel
def slab_steps(law, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal, cpoint,
               fn_a, fs_el, force, keep, order, starts, walls, wall_pairs, wall_order, wall_starts, members,
               member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping, dt, ref_pos, stage, ke, parts,
               bond_law, bonds, bond_clock):
    """Slab ``s`` on one thread: its contacts, its wall contacts, its bonds, then the leapfrog of its spheres.

    Call after :func:`~rockfill.dem.kernels.forces.pair_forces_scatter` has zeroed
    ``out_f``, ``out_t`` and added the contacts that join two slabs
    (``order[:starts[1]]``). ``order``/``starts`` as for
    :func:`~rockfill.dem.kernels.forces.pair_forces_slabs`; ``wall_order``/``wall_starts``
    and ``members``/``member_starts`` list each slab's wall contacts and spheres the same
    way (:func:`~rockfill.dem.kernels.forces.slab_order`, increasing rows in each slab).
    ``walls = (kind, point, axis, radius, length, velocity, material)``, ``wall_pairs =
    (i, j, real, params, delta, normal, cpoint, fn, fs_el, force)`` of the sphere–wall list.
    ``stage``: one staging row of :data:`~rockfill.dem.kernels.integrate.LEAP_SCRATCH`
    doubles per slab. Writes each sphere's kinetic energy to ``ke`` and each slab's
    ``(max |x - ref|², n_bad)`` to ``parts[s]``. No orientation: scenes that track it
    take the two-kernel step.

    ``bonds``: ``None`` (the branch is compiled out), or ``(label, order, starts, gone,
    *rows)`` with ``rows`` the 20 arrays of the bond list in the order of
    :func:`~rockfill.dem.kernels.bonds.bond_forces_scatter`'s and ``gone`` one counter per
    slab; ``bond_law`` the bonds' law, ``bond_clock = (step, time)``. The bonds that join
    two slabs must have been computed already
    (:func:`~rockfill.dem.kernels.bonds.bond_forces_scatter` with empty force arrays): each thread adds them to
    its own balls after their walls, then its slab's bonds, the order of the multi-kernel
    step (contacts, walls, then the bonds as a force kernel).
    """
    for s in prange(starts.shape[0] - 2):
        # an int64 slab index (prange's is unsigned): the body is compiled once
        _slab_step(law, np.int64(s), pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas,
                   normal, cpoint, fn_a, fs_el, force, keep, order, starts, walls, wall_pairs, wall_order, wall_starts,
                   members, member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping, dt, ref_pos,
                   stage[s], ke, parts, bond_law, bonds, bond_clock)


@shared
def _slab_step(law, s, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal, cpoint,
               fn_a, fs_el, force, keep, order, starts, walls, wall_pairs, wall_order, wall_starts, members,
               member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping, dt, ref_pos, row, ke, parts,
               bond_law, bonds, bond_clock):
    """The body of :func:`slab_steps` for slab ``s`` (compiled once, not inlined into the ``prange``)."""
    _pairs_in_order(law, order, starts[s + 1], starts[s + 2], pos.reshape(pos.size), vel.reshape(vel.size),
                    angvel.reshape(angvel.size), radius, mass, material, mats, ci, cj, real,
                    params.reshape(params.size), deltas, normal.reshape(normal.size), cpoint.reshape(cpoint.size),
                    fn_a, fs_el.reshape(fs_el.size), force.reshape(force.size), dt, keep, out_f.reshape(out_f.size),
                    out_t.reshape(out_t.size))
    wi, wj, wreal, wparams, wdelta, wnormal, wcpoint, wfn, wfs, wforce = wall_pairs
    _wall_range(law, wall_order, wall_starts[s + 1], wall_starts[s + 2], pos, vel, angvel, radius, mass, material,
                mats, walls, wi, wj, wreal, wparams, wdelta, wnormal, wcpoint, wfn, wfs, wforce, dt, out_f,
                out_t)
    if bonds is not None:
        _slab_bonds(s, bond_law, bonds, bond_clock, pos, vel, angvel, radius, dt, out_f, out_t)
    _, dm, nb = _leap_range_staged(pos.reshape(pos.size), vel.reshape(vel.size), angvel.reshape(angvel.size),
                                   out_f.reshape(out_f.size), out_t.reshape(out_t.size),
                                   ext_force.reshape(ext_force.size), ref_pos.reshape(ref_pos.size), mass, inertia,
                                   fixed, gravity[0], gravity[1], gravity[2], damping, dt, member_starts[s + 1],
                                   member_starts[s + 2], row, members, ke)
    parts[s, 0] = dm
    parts[s, 1] = nb


@inline
def _slab_bonds(s, law, bonds, clock, pos, vel, angvel, radius, dt, out_f, out_t):
    """Slab ``s``'s share of the bonds: the joining ones onto its balls, then its own (see :func:`slab_steps`)."""
    (label, order, starts, gone, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max, init_delta, normal, fs, fn_a,
     force, cpoint, delta_a, bstep, bmode, bpos, btime) = bonds
    step, time = clock
    joining_bonds_onto_slab(order, starts[0], starts[1], label, s, bi, bj, state, radius, normal, force, delta_a,
                            out_f, out_t)
    scr = np.empty(BOND_SCRATCH)
    _bond_range(law, starts[s + 1], starts[s + 2], pos.reshape(pos.size), vel.reshape(vel.size),
                angvel.reshape(angvel.size), radius, (bi, bj, order), state, fresh, (kn, ks, fn_max, fs_max), tanphi,
                init_delta, normal.reshape(normal.size), fs.reshape(fs.size), fn_a, force.reshape(force.size),
                cpoint.reshape(cpoint.size), delta_a, bstep, bmode, bpos.reshape(bpos.size), btime,
                (step, time, dt, s), out_f.reshape(out_f.size), out_t.reshape(out_t.size), gone, scr)


# ---------------------------------------------------------------------------- bursts
#: why a burst ended (``result[1]``): all its steps done, a rebuild is due (the spheres moved
#: past the skin, or bonds were erased: ``result[2]`` of them), a non-finite position
BURST_DONE, BURST_REBUILD, BURST_NONFINITE = 0, 1, 2


@kernel
def joining_rows(order, nj, ci, cj, n):
    """``1`` for the spheres of the first ``nj`` contacts of ``order`` (those joining two slabs), else ``0``."""
    rows = np.zeros(n, np.uint8)
    for k in range(nj):
        c = order[k]
        rows[ci[c]] = 1
        rows[cj[c]] = 1
    return rows


@inline
def _zero_rows(members, lo, hi, join_rows, out_f, out_t):
    """Zero the force and torque rows of ``members[lo:hi]`` that no joining contact touches."""
    for k in range(lo, hi):
        p = members[k]
        if join_rows[p] == 0:
            for a in range(3):
                out_f[p, a] = 0.0
                out_t[p, a] = 0.0


@inline
def _servo_speed(err, kw, gain, vmax, dt):
    """A servo's speed [m/s] towards its target for a force error ``err`` [N]: ``g err/(k_w dt)``,
    clipped to ``±vmax``; at ``vmax`` towards the target while nothing touches (``k_w = 0``)."""
    if kw <= 0.0:
        v = vmax * math.copysign(1.0, err)
    else:
        v = gain * err / (kw * dt)
    return min(max(v, -vmax), vmax)


@inline
def _drive_walls(wall_axis, wall_vel, wall_force, wall_k, servo, dt, time):
    """The wall speeds for the next step from this step's wall forces (bursts and single steps).

    ``servo = (on, target_force, max_speed, gain, drive)`` per wall (``on``: the flags
    ``DRIVE_SERVO | DRIVE_LOAD | DRIVE_VIBRATION`` of :mod:`rockfill.dem.walls`,
    ``target_force = σ·A``, ``drive`` the rows of ``WallArrays.drive``); ``time`` is the
    time after the step. The walls then move by ``v dt`` (:func:`move_walls`), and the next
    step's contacts see that ``v``. Along the wall's normal ``a``:

    - a servo wall moves at ``v = g (F_target - F_n)/(k_w dt)``, clipped to the maximum
      speed (at the maximum speed towards the target while no sphere touches it,
      ``k_w = 0``); ``F_n = -F·a`` is the push of the spheres, ``k_w`` their summed stiffness;
    - a dead-load wall is a body of mass ``M`` pushed by ``F``: ``v += dt (F - F_n)/M``, with
      the spheres' local damping (its coefficient in ``drive[:, DRIVE_DAMP]``);
      ``drive[:, DRIVE_STIFF]`` keeps the largest ``dt² k_w / M`` met;
    - a vibration adds ``(u(τ) - u(τ - dt))/dt`` with ``u(τ) = A (sin(ωτ + φ₀) - sin φ₀)``,
      ``τ = time - start`` (``u = 0`` before the start), to either or to the wall's set
      velocity: the wall stands at ``u(τ)`` after every step;
    - a servo cylinder (``DRIVE_RADIAL``) drives its radius instead, by the same rule with
      ``F_n`` its summed normal push (``drive[:, DRIVE_PUSH]``, :func:`_sum_radial_push`): the
      rate ``dR/dt = −v`` goes to ``drive[:, DRIVE_RADIAL_SPEED]`` (:func:`_move_radii`).
    """
    on, target, vmax, gain, drive = servo
    for k in range(on.shape[0]):
        flags = on[k]
        if flags == 0:
            continue
        if flags & DRIVE_RADIAL:
            # a push short of the target closes the cylinder
            drive[k, DRIVE_RADIAL_SPEED] = -_servo_speed(target[k] - drive[k, DRIVE_PUSH], wall_k[k], gain[k],
                                                         vmax[k], dt)
            continue
        a0 = wall_axis[k, 0]
        a1 = wall_axis[k, 1]
        a2 = wall_axis[k, 2]
        fn = -(wall_force[k, 0] * a0 + wall_force[k, 1] * a1 + wall_force[k, 2] * a2)
        vib = 0.0
        if flags & DRIVE_VIBRATION:
            # the walls move by this speed right after (move_walls): the stroke of the step just done
            tau = time - drive[k, DRIVE_START]
            if tau > 0.0:
                amp, w, ph = drive[k, DRIVE_AMP], drive[k, DRIVE_OMEGA], drive[k, DRIVE_PHASE]
                u1 = amp * (math.sin(w * tau + ph) - math.sin(ph))
                u0 = amp * (math.sin(w * (tau - dt) + ph) - math.sin(ph)) if tau > dt else 0.0
                vib = (u1 - u0) / dt
        if flags & DRIVE_SERVO:
            v = _servo_speed(target[k] - fn, wall_k[k], gain[k], vmax[k], dt) + vib
            wall_vel[k, 0] = v * a0
            wall_vel[k, 1] = v * a1
            wall_vel[k, 2] = v * a2
        elif flags & DRIVE_LOAD:
            mass = drive[k, DRIVE_MASS]
            drive[k, DRIVE_SPEED] += dt * _damped((drive[k, DRIVE_FORCE] - fn) / mass, drive[k, DRIVE_SPEED],
                                                  drive[k, DRIVE_DAMP], dt)
            # the scene stops the run when this passes 1 (a body too light for the step)
            drive[k, DRIVE_STIFF] = max(drive[k, DRIVE_STIFF], dt * dt * wall_k[k] / mass)
            v = drive[k, DRIVE_SPEED] + vib
            wall_vel[k, 0] = v * a0
            wall_vel[k, 1] = v * a1
            wall_vel[k, 2] = v * a2
        else:
            dv = vib - drive[k, DRIVE_VIB]
            wall_vel[k, 0] += dv * a0
            wall_vel[k, 1] += dv * a1
            wall_vel[k, 2] += dv * a2
        drive[k, DRIVE_VIB] = vib


@inline
def _sum_radial_push(cj, real, fn, on, drive):
    """Each servo cylinder's summed normal push [N] into ``drive[:, DRIVE_PUSH]`` (its force vector sums to ~0)."""
    radial = False
    for k in range(on.shape[0]):
        if on[k] & DRIVE_RADIAL:
            drive[k, DRIVE_PUSH] = 0.0
            radial = True
    if radial:
        for c in range(cj.shape[0]):
            if real[c] and on[cj[c]] & DRIVE_RADIAL:
                drive[cj[c], DRIVE_PUSH] += fn[c]


@inline
def _move_radii(on, radius, drive, dt):
    """Move each servo cylinder's radius by ``dt dR/dt``; returns the largest change since the last rebuild [m]."""
    dr = 0.0
    for k in range(on.shape[0]):
        if on[k] & DRIVE_RADIAL:
            radius[k] += dt * drive[k, DRIVE_RADIAL_SPEED]
            dr = max(dr, abs(radius[k] - drive[k, DRIVE_RADIUS_REF]))
    return dr


@kernel
def drive_walls(wall_axis, wall_vel, wall_force, wall_k, on, target, vmax, gain, drive, dt, time, cj, real, fn):
    """The driven walls' speeds for the next step (:func:`_drive_walls`), for the scene's single steps.

    ``cj, real, fn``: the wall contacts' walls, touching flags and normal forces (a servo
    cylinder's push).
    """
    _sum_radial_push(cj, real, fn, on, drive)
    _drive_walls(wall_axis, wall_vel, wall_force, wall_k, (on, target, vmax, gain, drive), dt, time)


@kernel
def move_wall_radii(on, radius, drive, dt):
    """:func:`_move_radii` for the scene's single steps."""
    return _move_radii(on, radius, drive, dt)


@inline
def _after_step(k, nsteps, dm, nb, gone, walls, wall_pairs, wall_sums, servo, wall_ref, skin, dt, time, result):
    """The end of step ``k`` of a burst (driven walls, walls, checks, as :meth:`Scene._one_step`); True: stop here.

    ``gone``: bonds erased in the step; they go back to contact detection, so the burst ends.
    ``time``: the time after the step.
    """
    wkind, wpoint, waxis, wradius, wlength, wvel, wmat = walls
    wi, wj, wreal, wparams, wdelta, wnormal, wcpoint, wfn, wfs, wforce = wall_pairs
    wall_force, wall_k = wall_sums
    nw = wkind.shape[0]
    if servo[0].shape[0]:
        sum_wall_forces(wj, wreal, wforce, wfn, wdelta, nw, wall_force, wall_k)
        _sum_radial_push(wj, wreal, wfn, servo[0], servo[4])
        _drive_walls(waxis, wvel, wall_force, wall_k, servo, dt, time)
    dw = move_walls(wpoint, wvel, wall_ref, dt) if nw else 0.0
    if servo[0].shape[0]:
        dw = max(dw, _move_radii(servo[0], wradius, servo[4], dt))
    result[0] = k + 1
    result[2] += gone
    if nb > 0:
        result[1] = BURST_NONFINITE
        return True
    dp = math.sqrt(dm)
    if 2.0 * dp > skin or dp + dw > skin or gone > 0:
        result[1] = BURST_REBUILD
        return True
    result[1] = BURST_DONE
    return k + 1 == nsteps


@pkernel
def slab_bursts(law, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal, cpoint,
                fn_a, fs_el, force, order, starts, join_rows, walls, wall_pairs, wall_order, wall_starts, members,
                member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping, dt, ref_pos, stage, ke,
                parts, wall_sums, servo, wall_ref, bond_law, bonds, clock, burst, sync, result, end_time):
    """Up to ``nsteps`` steps of :func:`slab_steps` in one parallel launch, the threads kept together.

    ``burst = (nsteps, keep_last, skin, nthreads)``: the contacts keep their outputs on the
    last step only if ``keep_last``. Slab ``s`` is handled by iteration ``s % nthreads``
    (``nthreads`` at most numba's thread count, so that every iteration has a thread). A step:

    1. iteration 0 zeroes the force rows of the spheres of joining contacts and adds those
       contacts, and computes the joining bonds (what the scene does on one thread before
       :func:`slab_steps`); the others wait at a :func:`~rockfill.dem.kernels.sync.barrier`;
    2. every iteration zeroes its slabs' other rows and runs :func:`_slab_step` on them;
    3. after a second barrier, iteration 0 sums the wall forces and moves the servo walls
       (only where a servo is on), moves the walls and tests, as :meth:`Scene._one_step`,
       for non-finite positions, a rebuild and erased bonds: any of them ends the burst
       (``result = (steps done, reason, bonds erased)``). Otherwise it goes on with the
       next step's part 1 while the others wait.

    Every sphere receives its forces in the order of :func:`slab_steps`, so a burst is
    bit-identical to as many one-launch steps. ``servo = (on, target_force, max_speed,
    gain, drive)`` per wall (:func:`_drive_walls`), ``wall_sums = (wall force, wall stiffness)`` (the scene's);
    ``bonds`` as for :func:`slab_steps` (or ``None``) and ``clock = (step, time)`` before
    the burst; ``end_time[0]`` receives the time after it (``time + dt`` added step by step,
    as the scene adds it). The kinetic energy and the wall sums of the last step are left to the caller
    (:func:`~rockfill.dem.kernels.integrate.chunked_kinetic`,
    :func:`~rockfill.dem.kernels.forces.sum_wall_forces`), as after :func:`slab_steps`.
    If the iterations do not all run at once, :func:`~rockfill.dem.kernels.sync.rendezvous`
    gives up, nothing is done and ``result[0] == 0`` with ``sync`` marked aborted.
    """
    nthreads = burst[3]
    for t in prange(nthreads):
        _burst_thread(law, np.int64(t), pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas,
                      normal, cpoint, fn_a, fs_el, force, order, starts, join_rows, walls, wall_pairs, wall_order,
                      wall_starts, members, member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping,
                      dt, ref_pos, stage, ke, parts, wall_sums, servo, wall_ref, bond_law, bonds, clock, burst, sync,
                      result, end_time)


@shared
def _burst_thread(law, t, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal, cpoint,
                  fn_a, fs_el, force, order, starts, join_rows, walls, wall_pairs, wall_order, wall_starts, members,
                  member_starts, out_f, out_t, ext_force, inertia, fixed, gravity, damping, dt, ref_pos, stage, ke,
                  parts, wall_sums, servo, wall_ref, bond_law, bonds, clock, burst, sync, result, end_time):
    """Iteration ``t`` of :func:`slab_bursts` (compiled once, not inlined into the ``prange``)."""
    nsteps, keep_last, skin, nthreads = burst
    if not rendezvous(sync, nthreads):
        return
    ns = starts.shape[0] - 2
    step, time = clock
    no_sums = np.empty((0, 3))
    gone = 0
    if t == 0:
        gone = _joining(law, order, starts[1], pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params,
                        deltas, normal, cpoint, fn_a, fs_el, force, dt, keep_last and nsteps == 1, out_f, out_t,
                        bond_law, bonds, step, time, no_sums)
    barrier(sync, nthreads)
    for k in range(nsteps):
        keep = keep_last and k + 1 == nsteps
        for s in range(t, ns, nthreads):
            _zero_rows(members, member_starts[s + 1], member_starts[s + 2], join_rows, out_f, out_t)
            # without bonds the clock is None, as slab_steps gets it: the same compiled body
            if bonds is None:
                _slab_step(law, s, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas,
                           normal, cpoint, fn_a, fs_el, force, keep, order, starts, walls, wall_pairs, wall_order,
                           wall_starts, members, member_starts, out_f, out_t, ext_force, inertia, fixed, gravity,
                           damping, dt, ref_pos, stage[s], ke, parts, None, None, None)
            else:
                _slab_step(law, s, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas,
                           normal, cpoint, fn_a, fs_el, force, keep, order, starts, walls, wall_pairs, wall_order,
                           wall_starts, members, member_starts, out_f, out_t, ext_force, inertia, fixed, gravity,
                           damping, dt, ref_pos, stage[s], ke, parts, bond_law, bonds, (step, time))
        barrier(sync, nthreads)
        step += 1
        time += dt
        if t == 0:
            end_time[0] = time
            dm = 0.0
            nb = 0.0
            for s in range(ns):
                dm = max(dm, parts[s, 0])
                nb += parts[s, 1]
            if bonds is not None:
                per_slab = bonds[3]
                for s in range(ns):
                    gone += per_slab[s]
                    per_slab[s] = 0
            if _after_step(k, nsteps, dm, nb, gone, walls, wall_pairs, wall_sums, servo, wall_ref, skin, dt, time,
                           result):
                store_release(sync, STOP, 1)
            else:
                # the next step's joining contacts and bonds while the others wait at the barrier
                gone = _joining(law, order, starts[1], pos, vel, angvel, radius, mass, material, mats, ci, cj, real,
                                params, deltas, normal, cpoint, fn_a, fs_el, force, dt, keep_last and k + 2 == nsteps,
                                out_f, out_t, bond_law, bonds, step, time, no_sums)
        # the others learn here whether iteration 0 ended the burst, and see the walls it moved
        barrier(sync, nthreads)
        if load_acquire(sync, STOP) != 0:
            return


@inline
def _joining(law, order, nj, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal,
             cpoint, fn_a, fs_el, force, dt, keep, out_f, out_t, bond_law, bonds, step, time, no_sums):
    """Part 1 of a step of :func:`slab_bursts`; returns the joining bonds erased.

    Zeroes the rows of the spheres of the joining contacts ``order[:nj]``, adds those
    contacts, then computes the joining bonds' rows (into the empty ``no_sums``: each slab
    adds them to its own balls, :func:`_slab_bonds`).
    """
    for q in range(nj):
        c = order[q]
        for a in range(3):
            out_f[ci[c], a] = 0.0
            out_t[ci[c], a] = 0.0
            out_f[cj[c], a] = 0.0
            out_t[cj[c], a] = 0.0
    _pairs_in_order(law, order, np.int64(0), nj, pos.reshape(pos.size), vel.reshape(vel.size),
                    angvel.reshape(angvel.size), radius, mass, material, mats, ci, cj, real,
                    params.reshape(params.size), deltas, normal.reshape(normal.size), cpoint.reshape(cpoint.size),
                    fn_a, fs_el.reshape(fs_el.size), force.reshape(force.size), dt, keep, out_f.reshape(out_f.size),
                    out_t.reshape(out_t.size))
    if bonds is None:
        return 0
    return _bonds_scatter(bond_law, bonds, pos, vel, angvel, radius, step, time, dt, 0, bonds[2][1], no_sums,
                          no_sums)


@inline
def _bonds_scatter(bond_law, bonds, pos, vel, angvel, radius, step, time, dt, lo, hi, out_f, out_t):
    """The bonds ``bonds[1][lo:hi]`` (``bonds`` as :func:`slab_steps` takes them) summed onto ``out_f``, ``out_t``.

    Empty sums write the bonds' rows only. Returns the bonds erased.
    """
    (label, border, bstarts, per_slab, bi, bj, state, fresh, kn, ks, tanphi, fn_max, fs_max, init_delta, bnormal,
     fs, bfn, bforce, bcpoint, delta_a, bstep, bmode, bpos, btime) = bonds
    return bond_forces_scatter(bond_law, pos, vel, angvel, radius, bi, bj, state, fresh, kn, ks, tanphi, fn_max,
                               fs_max, init_delta, bnormal, fs, bfn, bforce, bcpoint, delta_a, bstep, bmode, bpos,
                               btime, step, time, dt, border[lo:hi], out_f, out_t)


@kernel
def serial_bursts(law, pos, vel, angvel, orient, radius, mass, material, mats, ci, cj, real, params, deltas, normal,
                  cpoint, fn_a, fs_el, force, order, walls, wall_pairs, wall_order, out_f, out_t, ext_force, inertia,
                  fixed, gravity, damping, dt, ref_pos, track_orientation, stage, integ, wall_sums, servo, wall_ref,
                  bond_law, bonds, clock, burst, result, end_time):
    """Up to ``nsteps`` one-thread steps in one call: :meth:`Scene._forces` and the leapfrog, as the scene runs them.

    The kernels of the one-thread step in the same order (all contacts in ``order``, the
    wall contacts, the bonds in their order ``bonds[1]`` if ``bonds`` is not ``None``,
    :func:`~rockfill.dem.kernels.integrate.leapfrog_serial`), then the end of the step as
    :func:`slab_bursts` has it: bit-identical to as many steps, without the Python between
    them (~12 µs a step; 216 spheres: 41 -> 29 µs a step). ``integ`` holds the last step's
    ``[kinetic energy, max |x - ref|², n_bad]``, ``end_time[0]`` the time after the burst.
    ``track_orientation`` is the scene's flag (a
    bool argument, not a literal ``False``: the leapfrog would be compiled a second time).
    """
    nsteps, keep_last, skin, _ = burst
    step, time = clock
    wkind, wpoint, waxis, wradius, wlength, wvel, wmat = walls
    wi, wj, wreal, wparams, wdelta, wnormal, wcpoint, wfn, wfs, wforce = wall_pairs
    for k in range(nsteps):
        keep = keep_last and k + 1 == nsteps
        pair_forces_scatter(law, pos, vel, angvel, radius, mass, material, mats, ci, cj, real, params, deltas, normal,
                            cpoint, fn_a, fs_el, force, dt, keep, order, out_f, out_t)
        if wi.shape[0]:
            wall_forces_scatter(law, pos, vel, angvel, radius, mass, material, mats, wkind, wpoint, waxis, wradius,
                                wlength, wvel, wmat, wi, wj, wreal, wparams, wdelta, wnormal, wcpoint, wfn, wfs,
                                wforce, dt, wall_order, out_f, out_t)
        gone = 0
        if bonds is not None:
            gone = _bonds_scatter(bond_law, bonds, pos, vel, angvel, radius, step, time, dt, 0, bonds[1].shape[0],
                                  out_f, out_t)
        leapfrog_serial(pos, vel, angvel, orient, out_f, out_t, ext_force, mass, inertia, fixed, gravity, damping, dt,
                        ref_pos, track_orientation, integ, stage)
        step += 1
        time += dt
        end_time[0] = time
        if _after_step(k, nsteps, integ[1], integ[2], gone, walls, wall_pairs, wall_sums, servo, wall_ref, skin, dt,
                       time, result):
            return
