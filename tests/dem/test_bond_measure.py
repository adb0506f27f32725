"""Bonds in the measurements (Eq. V.1 stress, CN) and removing balls from a bonded scene."""

import math

import numpy as np
import pytest

from rockfill.breakage.processor import compute_sphere_stresses
from rockfill.dem import FIX_ALL, LinearLaw, Material, Scene, load_checkpoint, plane, save_checkpoint
from rockfill.dem import measure as m
from rockfill.dem.bonds import attach_bonds
from rockfill.dem.laws.jcfpm import COHESIVE, FRICTIONAL, GONE, JCFPMLaw
from rockfill.errors import InputError

R = 1e-3
E = 1e8
NU = 0.3
T = 1e6       # tensile strength [Pa]
C = 1e7       # cohesion [Pa]
KN = E * R    # 2 E R E R / (E R + E R)
KS = NU * KN
V = 4.0 / 3.0 * math.pi * R ** 3
DT = 1e-6
MAT = Material(E, NU, 2600.0, 0.3)
LAW = JCFPMLaw(T, C, 0.5, 0.2)


def _pair():
    s = Scene([MAT], LinearLaw(), dt=DT, slabs=1)
    s.add_spheres([[0.0, 0.0, 0.0], [2 * R, 0.0, 0.0]], R, fixed=FIX_ALL)
    b = attach_bonds(s, LAW, pairs=[[0, 1]])
    s.run(1)  # bonding step: stress free at contact (δ0 = 0)
    return s, b


# --------------------------------------------------------------------------- stress of a bonded pair


@pytest.mark.parametrize("dd", [2e-7, -2e-7])  # pushed, pulled: δ − δ0 [m]
def test_bond_force_in_particle_stress_by_hand(dd):
    s, b = _pair()
    v = 0.01  # ball 1 slides along y during one step: shear increment k_s v dt
    s.particles.pos[1, 0] = 2 * R - dd
    s.particles.vel[1] = [0.0, v, 0.0]
    before = s.particles.pos.copy()
    s.run(1)
    # the force was evaluated at the positions before the step: measure there
    s.particles.pos[:] = before
    assert s.contacts.i.size == 0 and b.list.state[0] == COHESIVE
    fn = KN * dd                               # Eq. IV.12, tension negative
    # Eq. IV.14 increment k_s Δu_s, opposing the slide of ball 1; YADE's avoidGranularRatcheting
    # scales the relative velocity by α = (R_i + R_j)/|x_j − x_i|
    fs = KS * v * DT * 2 * R / (2 * R - dd)
    assert b.list.fn[0] == pytest.approx(fn, rel=1e-12)
    lever = R - dd / 2                          # contact point at R_i − δ/2 from either centre
    want = np.zeros((3, 3))
    want[0, 0] = -lever * fn / V                # Eq. V.1: (x_c − x_p)_x F_x / V
    want[0, 1] = lever * fs / V                 # the shear force loads both balls alike
    st = m.compute_scene_stress(s)
    for p in (0, 1):
        np.testing.assert_allclose(st.tensor[p], want, rtol=1e-9, atol=1e-12 * abs(want[0, 0]))
    assert np.sign(st.tensor[0, 0, 0]) == np.sign(-dd)   # tension positive
    # the contact-only view misses it all
    assert np.all(m.compute_scene_stress(s, include_bonds=False).tensor == 0.0)
    cv = b.view()
    assert cv.i.tolist() == [0] and cv.j.tolist() == [1]
    np.testing.assert_array_equal(cv.fn, b.list.fn)
    np.testing.assert_allclose(cv.force, b.list.force, rtol=1e-15, atol=0)
    np.testing.assert_allclose(cv.shear_force, b.list.fs, rtol=1e-12, atol=1e-12 * abs(fn))


def test_view_keeps_cohesive_and_frictional_bonds_only():
    s = Scene([MAT], LinearLaw(), dt=DT, slabs=1)
    s.add_spheres([[0, 0, 0], [2 * R, 0, 0], [4 * R, 0, 0], [6 * R, 0, 0]], R, fixed=FIX_ALL)
    b = attach_bonds(s, LAW, pairs=[[0, 1], [1, 2], [2, 3]])
    assert b.view().i.size == 0  # fresh: never evaluated, no contact point yet
    s.run(1)
    s.particles.pos[1:, 0] -= [1e-7, 2e-7, 3e-7]  # every bond pressed by 1e-7
    b.list.state[1] = FRICTIONAL   # broken in shear, still pressed: a frictional contact
    b.list.state[2] = GONE         # erased
    s.run(1)
    cv = b.view()
    assert cv.i.tolist() == [0, 1] and cv.j.tolist() == [1, 2]
    np.testing.assert_allclose(cv.fn, KN * 1e-7, rtol=1e-9)
    # a frictional bond pulled open (δ < δ0) is erased by the law and leaves the view
    s.particles.pos[2:, 0] += 3e-7
    s.run(1)
    assert b.list.state[1] == GONE and b.view().i.tolist() == [0]


# --------------------------------------------------------------------------- a bonded lattice under a platen


def _lattice():
    """2 x 2 x 3 simple cubic bonded at contact between two planes; balls move as prescribed."""
    g = 2 * R * np.arange(3)
    pos = np.array([[x, y, z] for z in g for y in g[:2] for x in g[:2]])
    s = Scene([MAT], LinearLaw(), dt=DT, slabs=1)
    s.add_spheres(pos, R, fixed=FIX_ALL)
    s.add_wall(plane([0, 0, -R], [0, 0, 1]))
    s.add_wall(plane([0, 0, 4 * R + R - 2e-7], [0, 0, -1], velocity=(0, 0, -0.01)))
    b = attach_bonds(s, LAW, gamma_int=1.01)
    s.run(1)
    rng = np.random.default_rng(7)
    s.particles.vel[:] = rng.normal(scale=0.01, size=(12, 3))
    s.particles.angvel[:] = rng.normal(scale=10.0, size=(12, 3))
    s.run(30)
    # last step at rest: contact points and forces belong to the current positions
    s.particles.vel[:] = 0.0
    s.particles.angvel[:] = 0.0
    s.set_wall_velocity(1, (0, 0, 0))
    s.run(1)
    return s, b


def _outer(a, f):
    return (a[:, :, None] * f[:, None, :]).sum(0)


def test_lattice_stress_sums_to_interactions_and_counts_bonds():
    s, b = _lattice()
    p, lst = s.particles, b.list
    assert lst.k == 20 and np.all(lst.state == COHESIVE)
    assert s.contacts.i.size == 0 and s.wall_contacts.i.size >= 4
    st = m.compute_scene_stress(s)
    total = (V * np.asarray(st.tensor)).sum(0)
    # Σ_p V_p σ_p = Σ_bonds (x_j − x_i) ⊗ F_on_i + Σ_walls (x_c − x_i) ⊗ F_on_i, from the raw lists
    live = lst.state != GONE
    w = s.wall_pairs
    wr = w.real == 1
    want = (_outer(p.pos[lst.j[live]] - p.pos[lst.i[live]], -lst.force[live])
            + _outer(w.cpoint[wr] - p.pos[w.i[wr]], -w.force[wr]))
    scale = np.abs(want).max()
    assert scale > 0
    np.testing.assert_allclose(total, want, rtol=0, atol=1e-12 * scale)
    # Gauss: internal forces cancel; what is left is the walls' moment and the spheres' resultants
    gauss = _outer(w.cpoint[wr], -w.force[wr]) - _outer(p.pos, p.force)
    np.testing.assert_allclose(total, gauss, rtol=0, atol=1e-9 * scale)
    # the bonds carry the load: without them an interior layer has no stress at all
    st0 = m.compute_scene_stress(s, include_bonds=False)
    assert np.all(np.asarray(st0.tensor)[4:8] == 0.0) and np.abs(np.asarray(st.tensor)[4:8]).max() > 0
    # coordination: 1 neighbour in x, 1 in y, 1 or 2 in z; 20 bonds over 12 balls
    cn = m.count_scene_contacts(s)
    np.testing.assert_array_equal(cn, [3] * 4 + [4] * 4 + [3] * 4)
    assert m.mean_coordination_number(cn) == pytest.approx(2 * 20 / 12)
    assert np.all(m.count_scene_contacts(s, include_bonds=False) == 0)
    np.testing.assert_array_equal(m.count_scene_contacts(s, include_walls=True) - cn,
                                  np.bincount(w.i[wr], minlength=12))
    sc = m.count_scene_strong_contacts(s)
    assert 0 < sc.count < 20 and sc.per_particle.sum() == 2 * sc.count
    fm = m.compute_scene_max_force_stress(s, include_walls=False)
    assert fm[5] == pytest.approx(np.abs(lst.fn[(lst.i == 5) | (lst.j == 5)]).max() / (2 * R) ** 2, rel=1e-6)


def test_scene_without_bonds_gives_the_same_arrays():
    rng = np.random.default_rng(3)
    s = Scene([MAT], LinearLaw(), gravity=(0, 0, -9.81), dt=DT, slabs=1)
    g = 1.95 * R * np.arange(3)  # overlapping lattice, jittered, on a plane it overlaps too
    pos = np.array([[x, y, z] for z in g for y in g[:2] for x in g[:2]]) + rng.normal(scale=0.01 * R, size=(12, 3))
    s.add_spheres(pos, R * rng.uniform(0.98, 1.02, 12))
    s.add_wall(plane([0, 0, -0.97 * R], [0, 0, 1]))
    s.run(20)
    assert s.contacts.i.size > 0 and s.wall_contacts.i.size > 0
    ref = compute_sphere_stresses(s)            # the breakage processor's own (contacts + walls)
    for inc in (True, False):
        np.testing.assert_array_equal(m.compute_scene_stress(s, include_bonds=inc).tensor, ref.tensor)
    c = s.contacts
    a = m.all_interactions(s)
    for name in ("i", "j", "cpoint", "normal", "delta", "fn", "normal_force", "shear_force"):
        np.testing.assert_array_equal(getattr(a, name), getattr(c, name))
    np.testing.assert_array_equal(m.count_scene_contacts(s), m.count_contacts(s.particles.n, c.i, c.j, -c.force))
    # a bonded scene with include_bonds=False is the contacts-and-walls-only view of before
    sb, _ = _lattice()
    np.testing.assert_array_equal(m.compute_scene_stress(sb, include_bonds=False).tensor,
                                  compute_sphere_stresses(sb).tensor)


# --------------------------------------------------------------------------- removing balls after bonding


def _chain_and_pair():
    """Chain 0-1-2 along x and a bonded pair 3-4 that is sheared (ball 4 moves along y)."""
    s = Scene([MAT], LinearLaw(), dt=DT, slabs=1)
    s.add_spheres([[0, 0, 0], [2 * R, 0, 0], [4 * R, 0, 0], [0, 10 * R, 0], [2 * R - 1e-7, 10 * R, 0]], R,
                  fixed=FIX_ALL, vel=[[0, 0, 0]] * 4 + [[0, 0.01, 0]])
    b = attach_bonds(s, LAW, pairs=[[0, 1], [1, 2], [3, 4]])
    s.run(5)
    return s, b


def test_remove_ball_of_bonded_chain(tmp_path):
    s, b = _chain_and_pair()
    fs_kept = b.list.fs[2].copy()
    assert np.abs(fs_kept).max() > 0
    s.remove_spheres([1])
    lst = b.list
    assert lst.k == 1 and lst.i.tolist() == [2] and lst.j.tolist() == [3]  # old (3, 4)
    assert b._order is None and b._n == 4
    np.testing.assert_array_equal(lst.fs[0], fs_kept)
    assert m.count_scene_contacts(s).tolist()[:2] == [0, 0]  # the chain's ends keep no bond
    # the old third ball, now row 1, pressed onto ball 0: an ordinary contact, not a bond
    s.particles.pos[1] = [2 * R - 1e-7, 0, 0]
    s.particles.vel[1] = 0.0
    s.run(5)
    assert s.contacts.i.tolist() == [0] and s.contacts.j.tolist() == [1]
    assert b.list.k == 1 and b.list.state[0] == COHESIVE
    save_checkpoint(s, tmp_path / "c.npz")
    s.run(5)
    s2 = load_checkpoint(tmp_path / "c.npz")
    s2.run(5)
    for name, a in b.list.arrays().items():
        np.testing.assert_array_equal(getattr(s2.bonds.list, name), a, err_msg=name)
    np.testing.assert_array_equal(s2.particles.force, s.particles.force)


def test_remove_unbonded_ball_renames_bonds_and_keeps_forces():
    # an unbonded ball in row 0: every bond is renamed
    a, _ = _chain_and_pair_after(1)
    b, _ = _chain_and_pair_after(1)
    before = {k: v.copy() for k, v in a.bonds.list.arrays().items()}
    a.remove_spheres([0])
    la, lb = a.bonds.list, b.bonds.list
    np.testing.assert_array_equal(la.i, lb.i - 1)
    np.testing.assert_array_equal(la.j, lb.j - 1)
    for name, v in before.items():
        if name not in ("i", "j"):
            np.testing.assert_array_equal(getattr(la, name), v, err_msg=name)
    a.run(1)
    b.run(1)
    np.testing.assert_array_equal(la.force, lb.force)
    np.testing.assert_array_equal(a.particles.force, b.particles.force[1:])
    np.testing.assert_array_equal(m.compute_scene_stress(a).tensor, m.compute_scene_stress(b).tensor[1:])


def _chain_and_pair_after(n_free):
    """``n_free`` unbonded balls first (rows 0..), then :func:`_chain_and_pair`'s balls."""
    s = Scene([MAT], LinearLaw(), dt=DT, slabs=1)
    free = [[k * 3 * R, 0, 20 * R] for k in range(n_free)]
    s.add_spheres(free + [[0, 0, 0], [2 * R, 0, 0], [4 * R, 0, 0], [0, 10 * R, 0], [2 * R - 1e-7, 10 * R, 0]], R,
                  fixed=FIX_ALL, vel=[[0, 0, 0]] * (n_free + 4) + [[0, 0.01, 0]])
    o = n_free
    b = attach_bonds(s, LAW, pairs=[[o, o + 1], [o + 1, o + 2], [o + 3, o + 4]])
    s.run(5)
    return s, b


def test_added_balls_still_refused_with_a_clear_message():
    s, b = _chain_and_pair()
    s.add_spheres([[0, 0, 30 * R]], R)
    with pytest.raises(InputError, match="spheres were added after bonding"):
        s.run(1)
    with pytest.raises(InputError, match="added after bonding"):
        s.remove_spheres([0])
    assert s.particles.n == 6 and b.list.k == 3  # refused before anything changed
    with pytest.raises(InputError, match="renamed"):
        b.remove_balls(np.array([0, 0, 1, 2, 3]))
