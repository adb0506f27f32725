"""Loads on a group of spheres taken as one body (rockfill.dem.measure.groups), Eq. V.1."""

import math

import numpy as np
import pytest

from rockfill.dem.measure import compute_group_loads, compute_particle_stress, compute_scene_group_loads
from rockfill.errors import InputError


def _hydrostatic(F=3.0, R=2.0):
    """Member 0 at the origin; six outside spheres push on it with F along ±x, ±y, ±z at distance R."""
    dirs = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    pos = np.vstack([[0, 0, 0], 2 * R * dirs])
    i = np.zeros(6, int)
    j = np.arange(1, 7)
    cp = R * dirs
    f = -F * dirs  # on the member, pointing to its centre
    return pos, i, j, cp, f


def test_six_equal_pushes_give_a_pure_mean_stress():
    F, R, V = 3.0, 2.0, 7.0
    pos, i, j, cp, f = _hydrostatic(F, R)
    g = compute_group_loads(pos, np.ones(7), [0], i, j, cp, f, volume=V)
    assert g.p == pytest.approx(2 * F * R / V, rel=1e-12)
    assert g.q == pytest.approx(0.0, abs=1e-12)
    assert g.coordination_number() == 6 and g.wall_contacts() == 0
    assert np.allclose(g.neighbour_normal_force, F)
    assert g.max_normal_force() == pytest.approx(F)
    assert g.strong_contacts(2.9) == 6 and g.strong_contacts(F) == 0


def test_the_contact_order_does_not_matter():
    # the same contacts written with the member as j (force on i = the outside sphere = −f)
    pos, i, j, cp, f = _hydrostatic()
    a = compute_group_loads(pos, np.ones(7), [0], i, j, cp, f, volume=5.0)
    b = compute_group_loads(pos, np.ones(7), np.arange(7) == 0, j, i, cp, -f, volume=5.0)
    assert np.array_equal(a.tensor, b.tensor) and np.array_equal(a.neighbours, b.neighbours)


def test_one_outside_body_on_three_members_is_one_contact():
    # three members in a row along x, one big sphere above touching all three, the floor (wall 0) below
    pos = np.array([[-1, 0, 0], [0, 0, 0], [1, 0, 0], [0, 0, 5]], float)
    i = np.array([0, 1, 2, 0, 1, 2, 0, 1])
    j = np.array([3, 3, 3, -1, -1, -1, 1, 2])  # the last two: contacts inside the group
    cp = np.array([[-1, 0, .5], [0, 0, .5], [1, 0, .5], [-1, 0, -.5], [0, 0, -.5], [1, 0, -.5], [-.5, 0, 0],
                   [.5, 0, 0]])
    f = np.array([[0, 0, -1.0], [0, 0, -2.0], [0, 0, -1.0], [0, 0, 1.0], [0, 0, 2.0], [0, 0, 1.0], [9, 0, 0],
                  [-9, 0, 0]])
    g = compute_group_loads(pos, np.ones(4), [0, 1, 2], i, j, cp, f, volume=1.0)
    assert list(g.neighbours) == [-1, 3]
    assert g.coordination_number() == 2 and g.wall_contacts() == 1
    assert np.allclose(g.neighbour_force, [[0, 0, 4.0], [0, 0, -4.0]])
    assert np.allclose(g.neighbour_point, [[0, 0, -0.5], [0, 0, 0.5]])
    assert np.allclose(g.neighbour_normal_force, 4.0)
    # the internal ±9 N pair left out: σ_zz = Σ z_c F_z / V = -0.5·4 + 0.5·(-4)
    assert g.tensor[2, 2] == pytest.approx(-4.0) and g.tensor[0, 0] == pytest.approx(0.0)


def test_a_one_sphere_group_is_the_sphere_stress():
    rng = np.random.default_rng(3)
    R = 0.7
    n = rng.normal(size=(5, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    cp = R * n
    f = -rng.uniform(0.5, 2.0, 5)[:, None] * n + 0.1 * rng.normal(size=(5, 3))
    pos = np.vstack([[0, 0, 0], 2 * cp])
    i, j = np.zeros(5, int), np.arange(1, 6)
    V = 4 / 3 * math.pi * R ** 3
    g = compute_group_loads(pos, np.ones(6), [0], i, j, cp, f, volume=V)
    s = compute_particle_stress(pos, np.full(6, R), i, j, cp, f)
    assert np.allclose(g.tensor, s.tensor[0], rtol=1e-13, atol=0)


def test_bad_input_names_the_field():
    pos, i, j, cp, f = _hydrostatic()
    with pytest.raises(InputError, match="members"):
        compute_group_loads(pos, np.ones(7), [9], i, j, cp, f, volume=1.0)
    with pytest.raises(InputError, match="empty group"):
        compute_group_loads(pos, np.ones(7), np.zeros(7, bool), i, j, cp, f, volume=1.0)
    with pytest.raises(InputError, match="volume"):
        compute_group_loads(pos, np.ones(7), [0], i, j, cp, f, volume=0.0)
    with pytest.raises(InputError, match="masses"):
        compute_group_loads(pos, np.ones(3), [0], i, j, cp, f, volume=1.0)


def test_an_agglomerate_between_two_platens_is_loaded_as_in_eq_v11():
    """The whole agglomerate of a crushing test: two neighbours (the platens), q = F h / V.

    For two opposite forces ``F`` whose contact planes are ``h`` apart, Eq. V.1 gives
    ``σ_zz = −F h / V`` and nothing else, so ``q = σ_1 = F h/V`` and ``p = q/3``: with ``h = d``
    and ``V = π d³/6`` the thesis's ``q_s = (6/π) σ_f``, ``p_s = q_s/3`` (Eq. V.11).
    """
    from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest

    cfg = CrushingConfig.from_dict({"agglomerate": {"diameter": 3e-3, "carve_diameter": 3e-3, "ball_diameter": 0.6e-3},
                                    "run": {"loading_rate": 0.16}})
    scene, top, bottom = SingleParticleCrushingTest(cfg).build_scene()
    scene.run(1500)
    d = 3e-3
    V = math.pi / 6 * d ** 3
    g = compute_scene_group_loads(scene, np.ones(scene.particles.n, bool), volume=V)
    assert sorted(g.neighbours) == [-1 - top, -1 - bottom]
    assert g.coordination_number() == 2 and g.wall_contacts() == 2
    w = scene.wall_arrays
    f_top, f_bot = float(w.force[top, 2]), float(-w.force[bottom, 2])
    assert f_top > 1.0
    # the platen forces are vertical; the branch to their mean contact point is off the axis by
    # the facet's asymmetry, so the normal force is their projection on it (a few 1e-5 less)
    got = dict(zip((-1 - g.neighbours).tolist(), g.neighbour_normal_force))
    assert got[top] == pytest.approx(f_top, rel=1e-3) and got[bottom] == pytest.approx(f_bot, rel=1e-3)
    fz = dict(zip((-1 - g.neighbours).tolist(), g.neighbour_force[:, 2]))
    assert fz[top] == pytest.approx(-f_top, rel=1e-9) and fz[bottom] == pytest.approx(f_bot, rel=1e-9)
    h = float(w.point[top, 2] - w.point[bottom, 2])
    F = 0.5 * (f_top + f_bot)
    # frictionless platens: no shear, the contact points lie within the overlaps (h to ~1e-3 d)
    assert g.q == pytest.approx(F * h / V, rel=2e-3)
    assert g.p == pytest.approx(g.q / 3, rel=2e-3)
    assert g.principal[0] == pytest.approx(g.q, rel=2e-3)
