"""One parallel launch per step: each slab's contact, wall and bond forces, then its integration.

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
"""

from __future__ import annotations

import numpy as np
from numba import prange

from rockfill.dem.kernels._jit import inline, pkernel, shared
from rockfill.dem.kernels.bonds import BOND_SCRATCH, _bond_range, joining_bonds_onto_slab
from rockfill.dem.kernels.forces import _pairs_in_order, _wall_range
from rockfill.dem.kernels.integrate import _leap_range_staged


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
