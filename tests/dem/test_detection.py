"""Contact detection against brute force, for size ratios up to 60."""

import numpy as np
import pytest

from rockfill.dem import LinearLaw, Material, Scene
from rockfill.dem.detection.grid import choose_cell_size
from rockfill.dem.kernels.detect import find_pairs


def brute_pairs(pos, rad, cut):
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    i, j = np.nonzero(np.triu(d < rad[:, None] + rad[None, :] + cut, k=1))
    return set(zip(i.tolist(), j.tolist()))


def polydisperse(n_big, n_small, ratio, seed, box=1.0):
    """A few coarse grains and many fines, radii spread over ``ratio``, overlaps allowed."""
    rng = np.random.default_rng(seed)
    rmax = 0.08 * box
    r_big = rng.uniform(0.5, 1.0, n_big) * rmax
    # fines log-uniform over the rest of the range down to rmax / ratio
    r_small = np.exp(rng.uniform(np.log(rmax / ratio), np.log(0.5 * rmax), n_small))
    rad = np.concatenate([r_big, r_small])
    pos = rng.uniform(0, box, (rad.shape[0], 3))
    return pos, rad


@pytest.mark.parametrize("seed,ratio", [(0, 60.0), (1, 60.0), (2, 10.0), (3, 2.0)])
def test_candidate_pairs_equal_brute_force(seed, ratio):
    pos, rad = polydisperse(30, 1500, ratio, seed)
    skin = 0.3 * rad.min()
    expect = brute_pairs(pos, rad, skin)
    for h in (choose_cell_size(pos, rad, skin), 2 * (rad.min() + skin / 2), 4 * rad.max()):
        i, j = find_pairs(pos, rad, skin, h)
        got = list(zip(i.tolist(), j.tolist()))
        assert len(got) == len(set(got)), "a pair was reported twice"
        assert set(got) == expect
        assert np.all(i < j)
        assert np.all(np.diff(i * len(rad) + j) > 0), "pairs sorted by (i, j)"


def test_contact_set_equals_brute_force_after_motion():
    # soft, frictionless spheres with random velocities: many list rebuilds
    pos, rad = polydisperse(20, 1000, 60.0, seed=5, box=0.2)
    rng = np.random.default_rng(6)
    mat = Material(1e4, 0.3, 2000.0)
    s = Scene([mat], LinearLaw(), dt=2e-5)
    s.add_spheres(pos, rad, vel=rng.normal(0, 0.05, pos.shape))
    for _ in range(6):
        s.run(250)
        p = s.particles
        # contact arrays hold x(t) of the last force evaluation: recompute at those positions
        x_t = p.pos - s.dt * p.vel
        expect = brute_pairs(x_t, p.radius, 0.0)
        cv = s.contacts
        assert set(zip(cv.i.tolist(), cv.j.tolist())) == expect
    assert s.detector.builds > 3


def test_far_away_sphere_does_not_overflow_cell_keys():
    # tiny cells over a huge span would overflow the int64 cell keys
    pos = np.array([[0.0, 0, 0], [0.0019, 0, 0], [1e12, 1e12, 1e12]])
    rad = np.full(3, 0.001)
    i, j = find_pairs(pos, rad, 1e-4, 2.1e-3)
    assert list(zip(i.tolist(), j.tolist())) == [(0, 1)]


def test_cells_with_more_pairs_than_room_and_sparse_grids_give_all_pairs(monkeypatch):
    # the cell pass writes each group's pairs into a stretch sized from its pair tests and
    # runs again where a group found more; no room at all forces that second run everywhere
    import rockfill.dem.kernels.detect as detect

    pos, rad = polydisperse(20, 800, 60.0, seed=7)
    skin = 0.3 * rad.min()
    expect = brute_pairs(pos, rad, skin)
    h = choose_cell_size(pos, rad, skin)
    ref = find_pairs(pos, rad, skin, h)
    monkeypatch.setattr(detect, "_ROOM", 0.0)
    tight = find_pairs(pos, rad, skin, h)
    assert set(zip(tight[0].tolist(), tight[1].tolist())) == expect
    assert np.array_equal(tight[0], ref[0]) and np.array_equal(tight[1], ref[1])
    # a grid with far more cells than registrations is sorted by argsort, not by counting:
    # the counting sort then sorts only the pairs (by i, keys below the sphere count)
    monkeypatch.setattr(detect, "_ROOM", 0.2)
    sorted_keys = []
    counting = detect._counting_sort

    def spy(keys, vals, nkeys):
        sorted_keys.append(nkeys)
        return counting(keys, vals, nkeys)

    monkeypatch.setattr(detect, "_counting_sort", spy)
    find_pairs(pos, rad, skin, h)
    assert len(sorted_keys) == 2, "the dense grid's cells, then the pairs"
    sorted_keys.clear()
    far = np.vstack([pos, [[50.0, 50.0, 50.0]]])
    i, j = find_pairs(far, np.append(rad, rad[0]), skin, h)
    assert sorted_keys == [len(rad) + 1]
    assert np.array_equal(i, ref[0]) and np.array_equal(j, ref[1])
