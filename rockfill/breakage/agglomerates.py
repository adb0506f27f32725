"""Spherical agglomerates of bonded balls carved from a hexagonal close packing (SPEC C1).

A crushable particle of the bonded particle model (thesis Ch. IV §3) is a sphere of
diameter ``d`` filled with equal balls of diameter ``d_e`` on a hexagonal close packing
(HCP), the lattice tilted by 0°, 30°, 60° or 90° about a horizontal axis (Fig. IV.11;
loading is along ``z``). Two builders give the same balls and differ only in the bonds:

* :func:`build_agglomerate_yade` reproduces YADE 2023.02a bond for bond:
  ``pack.regularHexa(pack.inSphere(c, d/2), radius=d_e/2, gap)`` (same lattice formula,
  origin at the corner of the sphere's bounding box, same carving test) and the first-step
  bond test of ``Ig2_Sphere_Sphere_ScGeom`` + ``Ip2_JCFpmMat_JCFpmMat_JCFpmPhys``,
  ``(γ_int (R_A + R_B))² − |x_B − x_A|² ≥ 0`` evaluated in float64. With ``γ_int = 1`` the
  touching pairs of the lattice sit exactly on that threshold, so which of them bond is
  decided by rounding (15,728 of 35,782 pairs for the thesis's particle).
* :func:`build_agglomerate` bonds lattice-adjacent pairs found in integer index space,
  so the bond count is that of the lattice (12 per interior ball) whatever the rounding.

:func:`find_unsupported_balls` / :func:`drop_unsupported_balls` peel off the balls that touch
fewer than three others (after flaws, a surface ball on two supports rolls off a frictionless
platen): the seating rule of the crushing test, by geometric contacts, so the same for both
builders and a no-op on every intact carved sphere.

Modules (the breakage room, agglomerates):

- :mod:`.agglomerate_record`: the :class:`Agglomerate` record and its touching-pair test;
- :mod:`.agglomerate_builders`: the HCP lattice, the two bond rules and the builders
  (:func:`build_agglomerate_yade`, :func:`bond_pairs_yade`, :func:`build_agglomerate`,
  :func:`hcp_block`, :data:`THESIS_ORIENTATIONS`);
- :mod:`.agglomerate_seating`: :func:`find_unsupported_balls`, :func:`drop_unsupported_balls`;
- this module: the names above re-exported (they were defined here before the split), so
  ``rockfill.breakage.agglomerates`` stays the place to import them from. May touch only
  those three modules.
"""

from __future__ import annotations

from rockfill.breakage.agglomerate_builders import (
    THESIS_ORIENTATIONS, bond_pairs_yade, build_agglomerate, build_agglomerate_yade, hcp_block)
from rockfill.breakage.agglomerate_record import Agglomerate
from rockfill.breakage.agglomerate_seating import drop_unsupported_balls, find_unsupported_balls

__all__ = ["THESIS_ORIENTATIONS", "Agglomerate", "bond_pairs_yade", "build_agglomerate", "build_agglomerate_yade",
           "drop_unsupported_balls", "find_unsupported_balls", "hcp_block"]
