"""Scene of the virtual crushing test: the agglomerate between two platens (thesis Ch. IV §3.2).

Room: experiments, single-particle crushing (see :mod:`.single_crushing`). Builds, from a
:class:`~.crushing_config.CrushingConfig`, the bonded agglomerate (flaws, seating rule) and the
scene at the start of the test (materials, JCFPM bonds, platens). May touch :mod:`rockfill.dem`
and :mod:`rockfill.breakage` (lazily) and :mod:`rockfill.errors`; nothing runs here.
"""

from __future__ import annotations

import numpy as np

from rockfill.errors import InputError

__all__ = ["build_crushing_agglomerate", "build_crushing_scene"]


def build_crushing_agglomerate(config):
    """The agglomerate of a :class:`CrushingConfig` (flaws included, unsupported balls removed).

    Raises :class:`~rockfill.errors.InputError` if it has no bonds.
    """
    from rockfill.breakage.agglomerates import build_agglomerate, build_agglomerate_yade, drop_unsupported_balls
    from rockfill.breakage.flaws import delete_volume_fraction, insert_flaws

    a = config.agglomerate
    d = a.carve_diameter or a.diameter
    if a.builder == "yade":
        agg = build_agglomerate_yade(d, a.ball_diameter, orientation=a.orientation, gamma_int=a.gamma_int)
    else:
        agg = build_agglomerate(d, a.ball_diameter, orientation=a.orientation, gamma_int=a.gamma_int,
                                lattice_offset=tuple(a.ball_diameter * x for x in a.lattice_offset))
    if a.flaw_volume_ratio > 0:
        agg = delete_volume_fraction(agg, a.flaw_volume_ratio, seed=a.seed).agglomerate
    if a.n_flaws > 0:
        agg = insert_flaws(agg, a.n_flaws, a.flaw_size, seed=a.seed + 1).agglomerate
    agg = drop_unsupported_balls(agg, config.seating.min_contacts)
    if agg.n_balls < 2 or agg.n_bonds == 0:
        raise InputError("agglomerate has no bonds", source="agglomerate", field="ball_diameter",
                         value=a.ball_diameter, allowed="a ball much smaller than the agglomerate")
    return agg


def build_crushing_scene(config, agg):
    """Scene with the balls and bonds of ``agg`` and the platens of ``config`` at the start of the test.

    Returns ``(scene, top, bottom)``: the scene and the wall indices of the two platens.
    """
    from rockfill.dem import LinearLaw, Material, Scene, disc, plane
    from rockfill.dem.bonds import attach_bonds
    from rockfill.dem.laws.jcfpm import JCFPMLaw

    c = config
    m, pl, r = c.material, c.platen, c.run
    phi_c = m.friction_angle if m.residual_friction_angle is None else m.residual_friction_angle
    # the residual angle is the friction of every contact that is not a bond (YADE:
    # interactions created after the bonding step get residualFrictionAngle)
    ball = Material(m.young, m.poisson, m.density, phi_c, name="ball")
    platen = Material(pl.young, pl.poisson, m.density, pl.friction_angle, name="platen")
    # slabs from the config, not from the machine's cores: the same run on any machine
    scene = Scene([ball, platen], LinearLaw(yade_wall=True), damping=r.damping, dt_safety=r.dt_safety,
                  threads=r.threads, slabs=max(Scene.PORTABLE_SLABS, r.threads or 1))
    pos = np.array(agg.positions)
    rad = np.array(agg.radii)
    scene.add_spheres(pos, rad, 0)
    law = JCFPMLaw(m.tensile_strength, m.cohesion, m.friction_angle, phi_c,
                   yade_tension_cutoff=(m.tension_cutoff == "yade"),
                   sheared_keeps_peak=(m.sheared_bond_friction == "peak"))
    attach_bonds(scene, law, pairs=agg.bonds)
    ztop = float((pos[:, 2] + rad).max())
    zbot = float((pos[:, 2] - rad).min())
    ctr = np.array(agg.center, float)
    v = (0.0, 0.0, -r.loading_rate)
    if pl.shape == "disc":
        rp = 0.5 * (c.agglomerate.carve_diameter or c.agglomerate.diameter)
        bottom = scene.add_wall(disc((ctr[0], ctr[1], zbot), (0, 0, 1), rp, material=1, name="bottom"))
        top = scene.add_wall(disc((ctr[0], ctr[1], ztop), (0, 0, -1), rp, material=1, velocity=v, name="top"))
    else:
        bottom = scene.add_wall(plane((ctr[0], ctr[1], zbot), (0, 0, 1), material=1, name="bottom"))
        top = scene.add_wall(plane((ctr[0], ctr[1], ztop), (0, 0, -1), material=1, velocity=v, name="top"))
    return scene, top, bottom
