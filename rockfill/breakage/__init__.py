"""Crushable particles, above the engine and the lab: what breaks, when, and into what.

* ``agglomerates`` — spheres carved from a hexagonal close packing (thesis Ch. IV §3, Fig. IV.11);
  a YADE-compatible builder (same lattice, carving and bond test, bond for bond) and a robust
  default (explicit lattice neighbours). The entry point; the code is in ``agglomerate_record``
  (the ``Agglomerate`` type), ``agglomerate_builders`` and ``agglomerate_seating`` (balls that
  would roll off the platens).
* ``flaws`` — random deletion of a volume fraction, clusters of touching balls (Ch. IV §3.3).
* ``fragments`` — pieces of an agglomerate as connected components of intact bonds.
* ``strength`` — per-particle strength q_s with Weibull scatter and size hardening (Eqs. V.12, V.16).
* ``criteria`` — q_CN (Eqs. V.6-V.9) and the comparison criteria, as interchangeable functions.
* ``replacement`` — splitting a broken sphere into two equal fragments (mass exact, Fig. V.7).
* ``processor`` — the breakage processor of Fig. V.8 (dynamic, critical and quasi-static states).
"""
