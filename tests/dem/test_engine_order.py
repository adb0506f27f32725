"""Bond kernel thread-count independence and Scene.sort_spatially (row order of the spheres)."""

import numba
import numpy as np
import pytest
from scipy.spatial import cKDTree

from rockfill.dem import LinearLaw, Material, Scene, plane
from rockfill.dem.bonds import attach_bonds
from rockfill.dem.laws.jcfpm import JCFPMLaw
from rockfill.dem.scene import layer_order, morton_order
from rockfill.dem.testing import box_walls, lattice_spheres
from rockfill.errors import InputError


def bonded_cube(threads, sort=False):
    """A bonded 6³ lattice crushed between two platens until bonds break in both modes."""
    pos, rad = lattice_spheres(6, 0.002, 0.00101, 0.01, seed=3)
    s = Scene([Material(1e8, 0.3, 2600.0, friction_angle=0.5)], LinearLaw(), damping=0.2, threads=threads)
    s.add_spheres(pos, rad)
    s.add_wall(plane((0, 0, 0), (0, 0, 1)))
    s.add_wall(plane((0, 0, 0.012), (0, 0, -1), velocity=(0, 0, -2.0)))
    attach_bonds(s, JCFPMLaw(2e5, 2e6, 0.5, 0.2), gamma_int=1.05)
    perm = s.sort_spatially() if sort else None
    return s, perm


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_bonds_one_and_two_threads_bit_identical():
    # one thread: fused scatter bond kernel; two: parallel kernel + CSR gather
    runs = []
    for thr in (1, 2):
        s, _ = bonded_cube(thr)
        s.run(1000)
        runs.append(s)
    a, b = runs
    c = a.bonds.counts()
    assert c["tensile"] > 0 and c["shear"] > 0, c  # the run exercises both break modes
    for name in ("pos", "vel", "angvel", "force", "torque"):
        assert getattr(a.particles, name).tobytes() == getattr(b.particles, name).tobytes(), name
    for name in ("state", "fs", "fn", "break_step", "break_mode"):
        assert getattr(a.bonds.list, name).tobytes() == getattr(b.bonds.list, name).tobytes(), name


def test_morton_order_is_a_permutation_that_groups_neighbours():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 1, (4000, 3))
    perm = morton_order(pos)
    assert np.array_equal(np.sort(perm), np.arange(4000))
    # consecutive rows are near each other: mean step far below a random order's (~0.66)
    step = np.linalg.norm(np.diff(pos[perm], axis=0), axis=1).mean()
    assert step < 0.1
    assert morton_order(np.zeros((3, 3))).tolist() == [0, 1, 2]  # all at one point: kept in order


def test_layer_order_keeps_every_pair_of_neighbours_within_two_layers():
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 1, (6000, 3)) * [1.0, 2.0, 0.5]  # y longest, then x, then z
    h = 0.05
    perm = layer_order(pos, h)
    assert np.array_equal(np.sort(perm), np.arange(6000))
    q = pos[perm]
    # rows run through y layers, x rows inside them, z inside a row of cells
    key = np.floor((q - pos.min(0)) / h).astype(int)
    assert np.all(np.diff(key[:, 1]) >= 0)
    lay = key[:, 1]
    same = np.diff(lay) == 0
    assert np.all(np.diff(key[:, 0])[same] >= 0)
    # any two points closer than h lie at most two layers apart in rows: their row distance
    # is bounded by the points of three layers, against a random order's ~N
    rank = np.empty(6000, int)
    rank[perm] = np.arange(6000)
    i, j = cKDTree(pos).query_pairs(h, output_type="ndarray").T
    per_layer = np.bincount(lay).max()
    assert i.size > 1000 and np.abs(rank[i] - rank[j]).max() <= 3 * per_layer < 6000 / 5
    assert layer_order(np.zeros((3, 3)), h).tolist() == [0, 1, 2]
    assert layer_order(np.zeros((0, 3)), h).shape == (0,)


def test_sort_spatially_moves_rows_keeps_ids_and_bonds():
    s, _ = bonded_cube(1)
    s.run(300)  # contacts and bonds with history
    ids = s.particles.ids.copy()
    pos = s.particles.pos.copy()
    bonds = {(int(ids[i]), int(ids[j])): (fn, fs.copy()) for i, j, fn, fs in
             zip(s.bonds.list.i, s.bonds.list.j, s.bonds.list.fn, s.bonds.list.fs)}
    hist = {(int(ids[i]), int(ids[j])): f.copy() for i, j, f, r in
            zip(s.pairs.i, s.pairs.j, s.pairs.fs_el, s.pairs.real) if r}
    perm = s.sort_spatially()
    assert not np.array_equal(perm, np.arange(perm.size))
    p = s.particles
    assert np.array_equal(p.ids, ids[perm]) and np.array_equal(p.pos, pos[perm])
    b = s.bonds.list
    assert np.all(b.i < b.j) and np.all(np.diff(b.i * p.n + b.j) > 0)
    for i, j, fn, fs in zip(b.i, b.j, b.fn, b.fs):
        a, c = int(p.ids[i]), int(p.ids[j])
        key, sign = ((a, c), 1.0) if (a, c) in bonds else ((c, a), -1.0)  # i, j swapped: fs acts on the other ball
        assert fn == bonds[key][0]
        np.testing.assert_array_equal(fs, sign * bonds[key][1])
    for i, j, f, r in zip(s.pairs.i, s.pairs.j, s.pairs.fs_el, s.pairs.real):
        if r:
            a, c = int(p.ids[i]), int(p.ids[j])
            key, sign = ((a, c), 1.0) if (a, c) in hist else ((c, a), -1.0)
            np.testing.assert_array_equal(f, sign * hist[key])
    assert s.bonds.keep_pairs(s, b.i, b.j).sum() == 0  # bonded pairs stay out of the contact list


def test_sorted_scene_runs_as_the_unsorted_one():
    # the same physics in another row order: equal to round-off (sums run in another order)
    a, _ = bonded_cube(1)
    b, perm = bonded_cube(1, sort=True)
    a.run(600)  # loaded, before the lattice fails (a chaotic event that amplifies round-off)
    b.run(600)
    assert a.bonds.counts() == b.bonds.counts()
    assert np.abs(a.bonds.list.fn).max() > 0.05 * a.bonds.list.fn_max.max()
    np.testing.assert_allclose(b.particles.pos, a.particles.pos[perm], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.particles.vel, a.particles.vel[perm], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(b.wall_forces, a.wall_forces, rtol=1e-6)


@pytest.mark.parametrize("order", ["layers", "morton"])
def test_sort_spatially_before_the_first_step_of_a_box(order):
    pos, rad = lattice_spheres(5, 0.01, 0.0051, 0.02, seed=8)
    s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.5)], gravity=(0, 0, -9.81), damping=0.2)
    s.add_spheres(pos[::-1], rad[::-1])
    box_walls(s, 0.05)
    with pytest.raises(InputError, match="order"):
        s.sort_spatially("hilbert")
    perm = s.sort_spatially(order)
    assert np.array_equal(s.particles.ids, perm)
    s.run(200)
    assert s.contacts.fn.size > 50 and np.all(np.isfinite(s.particles.pos))
