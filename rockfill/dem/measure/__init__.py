"""Measurements on a sphere packing: particle stress, coordination, force chains, void ratio.

Pure functions of arrays (SPEC B6), independent of the engine's state objects. Everything
is SI: positions and radii [m], forces [N], stresses [Pa], volumes [m³].

Contact convention
------------------
A contact list is four arrays of length ``M``:

``i`` (M,) int
    First body of each contact (always a sphere, ``0 <= i < N``).
``j`` (M,) int
    Second body, ``0 <= j < N``, or **negative for a sphere–wall contact**. Only the sign
    is read here; the engine may encode the wall as ``j = -1 - wall_index`` (that is what
    :func:`sum_wall_forces` expects).
``contact_points`` (M, 3) float
    Contact point ``x_c`` [m].
``forces`` (M, 3) float
    Total contact force (normal + shear) **on body i from body j** [N]; body ``j`` gets
    ``-forces``.

Sign convention of the stress tensor
------------------------------------
:func:`compute_particle_stress` returns Eq. V.1 as written,
``σ_ab = (1/V) Σ_c (x_c − x_p)_a F_b``, with ``F`` the force *on* the particle. A force
pushing into the particle is antiparallel to its branch vector, so **compression is
negative** (tension positive, as YADE's ``bodyStressTensors``). The invariants in
:class:`StressInvariants` are given **compression positive** (soil mechanics, as the
thesis uses ``p``, ``q``, ``σ_1`` in Ch. V): ``p = −tr σ / 3`` and ``σ_1 ≥ σ_2 ≥ σ_3``
are the principal values of ``−σ``.

Modules
-------
- :mod:`.stress`: :class:`StressInvariants`, :class:`ParticleStress`, Eq. V.1;
- :mod:`.coordination`: contact counts, CN and CN_m;
- :mod:`.force_chains`: normal forces, strong contacts, F_max/d² (Eq. V.2);
- :mod:`.walls`: :func:`sum_wall_forces`;
- :mod:`.voids`: solid volumes in a box or a cylinder, void ratios;
- :mod:`.groups`: the loads on a group of spheres taken as one body (an agglomerate), Eq. V.1;
- :mod:`.order`: Steinhardt's local bond order q_l (a random packing or a crystal);
- :mod:`.interactions`: a scene's contacts, bonds and walls in this convention, and the
  scene entry points (stress, CN, strong contacts, F_max/d²) that count bonds by default;
- :mod:`._validate`: the input checks they share.

This package re-exports every public name, so ``rockfill.dem.measure.<name>`` is the import path.
"""

from __future__ import annotations

from rockfill.dem.measure.coordination import count_contacts, mean_coordination_number, mechanical_coordination_number
from rockfill.dem.measure.force_chains import (
    StrongContacts, compute_max_force_stress, count_strong_contacts, normal_force_magnitudes)
from rockfill.dem.measure.stress import (
    ParticleStress, StressInvariants, compute_particle_stress, compute_stress_invariants)
from rockfill.dem.measure.voids import (
    QUADRATURE_POINTS, solid_volumes_in_box, solid_volumes_in_cylinder, void_ratio_box, void_ratio_cylinder)
from rockfill.dem.measure.walls import sum_wall_forces
from rockfill.dem.measure.interactions import (
    BOND, CONTACT, WALL, Interactions, all_interactions, compute_scene_max_force_stress, compute_scene_stress,
    count_scene_contacts, count_scene_strong_contacts, gather_interactions)
from rockfill.dem.measure.groups import GroupLoads, compute_group_loads, compute_scene_group_loads
from rockfill.dem.measure.order import local_bond_order, local_bond_orders

__all__ = [
    "GroupLoads",
    "compute_group_loads",
    "compute_scene_group_loads",
    "local_bond_order",
    "local_bond_orders",
    "StressInvariants",
    "ParticleStress",
    "normal_force_magnitudes",
    "compute_particle_stress",
    "compute_stress_invariants",
    "compute_max_force_stress",
    "count_contacts",
    "mean_coordination_number",
    "mechanical_coordination_number",
    "count_strong_contacts",
    "sum_wall_forces",
    "solid_volumes_in_box",
    "solid_volumes_in_cylinder",
    "void_ratio_box",
    "void_ratio_cylinder",
    "CONTACT",
    "BOND",
    "WALL",
    "Interactions",
    "all_interactions",
    "gather_interactions",
    "compute_scene_stress",
    "count_scene_contacts",
    "count_scene_strong_contacts",
    "compute_scene_max_force_stress",
]
