"""Steinhardt's local bond order: the perfect lattices' known values, rotation invariance, random packings."""

import numpy as np
import pytest

from rockfill.dem.measure import local_bond_order, local_bond_orders
from rockfill.errors import InputError


def _cubic(basis, n=6):
    idx = np.array([(i, j, k) for i in range(n) for j in range(n) for k in range(n)], float)
    return (idx[:, None, :] + np.asarray(basis, float)[None]).reshape(-1, 3)


def _hcp(n=7):
    # close-packed layers A B A B of unit spheres (diameter 1)
    p = [(i + 0.5 * ((j + k) % 2), np.sqrt(3) / 2 * (j + (k % 2) / 3), np.sqrt(6) / 3 * k)
         for k in range(n) for j in range(n) for i in range(n)]
    return np.array(p)


def _inner(p, margin):
    lo, hi = p.min(0) + margin, p.max(0) - margin
    return np.all((p > lo) & (p < hi), axis=1)


@pytest.mark.parametrize("name, basis, diameter, q6, q4", [
    ("simple cubic", [[0, 0, 0]], 1.0, np.sqrt(2) / 4, 0.763763),
    ("FCC", [[0, 0, 0], [.5, .5, 0], [.5, 0, .5], [0, .5, .5]], np.sqrt(0.5), 0.574524, 0.190941),
    ("BCC, 8 neighbours", [[0, 0, 0], [.5, .5, .5]], np.sqrt(3) / 2, 0.628539, 0.509175),
])
def test_cubic_lattices_give_their_known_values(name, basis, diameter, q6, q4):
    p = _cubic(basis)
    r = np.full(len(p), diameter / 2)
    inner = _inner(p, 1.01)
    assert inner.sum() >= 8
    np.testing.assert_allclose(local_bond_order(p, r, gap_factor=1.1)[inner], q6, rtol=1e-5)
    np.testing.assert_allclose(local_bond_order(p, r, l=4, gap_factor=1.1)[inner], q4, rtol=1e-5)


def test_hcp_against_fcc_and_rotation_invariance():
    p = _hcp()
    r = np.full(len(p), 0.5)
    inner = _inner(p, 1.01)
    q6 = local_bond_order(p, r, gap_factor=1.1)
    np.testing.assert_allclose(q6[inner], 0.484762, rtol=1e-5)
    np.testing.assert_allclose(local_bond_order(p, r, l=4, gap_factor=1.1)[inner], 0.097222, rtol=1e-4)
    # any rotation and translation of the packing: the same order
    a, b, c = 0.3, 1.1, -0.7
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    ry = np.array([[np.cos(c), 0, np.sin(c)], [0, 1, 0], [-np.sin(c), 0, np.cos(c)]])
    moved = p @ (rz @ rx @ ry).T + [3.0, -2.0, 5.0]
    np.testing.assert_allclose(local_bond_order(moved, r, gap_factor=1.1), q6, rtol=1e-9)
    # the surface spheres miss part of their shell, and read differently
    assert np.nanmax(np.abs(q6[~inner] - 0.484762)) > 0.05


def _random_packing(seed=3, box=10.0):
    """Random sequential addition of unit spheres in batches (solid fraction about 0.4)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    p = np.empty((0, 3))
    for _ in range(60):
        c = rng.random((2000, 3)) * box
        if len(p):
            c = c[cKDTree(p).query(c)[0] >= 1.0]
        close = cKDTree(c).query_pairs(1.0, output_type="ndarray")
        c = c[~np.isin(np.arange(len(c)), close[:, 1])]
        p = np.vstack([p, c])
    return p


def test_a_random_packing_is_far_below_the_crystals():
    p = _random_packing()
    r = np.full(len(p), 0.5)
    # two shells from the faces: the averaged form reads the neighbours' shells too
    bulk = _inner(p, 2.5)
    assert bulk.sum() > 50
    q6 = local_bond_order(p, r, gap_factor=1.4)[bulk]
    q6_avg = local_bond_order(p, r, gap_factor=1.4, averaged=True)[bulk]
    assert np.all(np.isfinite(q6)) and 0.35 < q6.mean() < 0.45
    assert q6_avg.mean() < 0.3 and np.all(q6_avg < q6)


def test_the_averaged_form_keeps_a_lattice_value():
    p = _cubic([[0, 0, 0], [.5, .5, 0], [.5, 0, .5], [0, .5, .5]])
    q = local_bond_order(p, np.full(len(p), np.sqrt(0.5) / 2), gap_factor=1.1, averaged=True)
    np.testing.assert_allclose(q[_inner(p, 1.51)], 0.574524, rtol=1e-5)


def test_both_forms_from_one_search_and_numpy_numbers():
    p = _random_packing(seed=5)
    r = np.full(len(p), 0.5)
    q, qa = local_bond_orders(p, r, l=np.int64(4), gap_factor=np.float32(1.3))
    np.testing.assert_array_equal(q, local_bond_order(p, r, l=4, gap_factor=float(np.float32(1.3))))
    np.testing.assert_array_equal(qa, local_bond_order(p, r, l=4, gap_factor=float(np.float32(1.3)), averaged=True))


def test_lonely_spheres_and_bad_input():
    p = np.array([[0.0, 0, 0], [1.0, 0, 0], [10.0, 0, 0]])
    q = local_bond_order(p, np.full(3, 0.5))
    # a single neighbour is a perfectly ordered shell of one; no neighbour: NaN
    assert q[0] == pytest.approx(1.0) and q[1] == pytest.approx(1.0) and np.isnan(q[2])
    with pytest.raises(InputError, match="gap_factor"):
        local_bond_order(p, np.full(3, 0.5), gap_factor=1.0)
    with pytest.raises(InputError, match="field 'l'"):
        local_bond_order(p, np.full(3, 0.5), l=-1)
    with pytest.raises(InputError, match="radii"):
        local_bond_order(p, [0.5, 0.5, -1.0])
