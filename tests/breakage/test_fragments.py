"""Fragments as connected components of intact bonds."""

import numpy as np
import pytest

from rockfill.breakage.agglomerates import build_agglomerate, build_agglomerate_yade
from rockfill.breakage.fragments import count_main_pieces, find_fragments
from rockfill.errors import InputError


@pytest.mark.parametrize("builder", [build_agglomerate, build_agglomerate_yade])
@pytest.mark.parametrize("x_cut_in_balls", [0.0, 2.0])
def test_plane_of_removed_bonds_splits_in_two(builder, x_cut_in_balls):
    agg = builder(7.76e-3, 0.36e-3, gamma_int=1.0 if builder is build_agglomerate else 1.001)
    # a vertical plane between lattice columns (centres sit at multiples of a/2)
    x0 = agg.positions[np.argmin(np.abs(agg.positions[:, 0] - x_cut_in_balls * 0.36e-3)), 0]
    x0 += 0.36e-3 / 4
    xa = agg.positions[agg.bonds[:, 0], 0]
    xb = agg.positions[agg.bonds[:, 1], 0]
    crossing = (xa - x0) * (xb - x0) < 0
    assert crossing.sum() > 100
    frag = find_fragments(agg.radii, agg.bonds, intact=~crossing)
    assert frag.n_fragments == 2
    left = agg.positions[:, 0] < x0
    assert frag.ball_counts.sum() == agg.n_balls
    assert sorted(frag.ball_counts.tolist()) == sorted([int(left.sum()), int((~left).sum())])
    # labels agree with the side of the plane
    assert len(set(frag.labels[left])) == 1 and len(set(frag.labels[~left])) == 1
    assert count_main_pieces(agg.radii, agg.bonds, ~crossing) == 2
    np.testing.assert_allclose(frag.volumes.sum(), agg.solid_volume, rtol=1e-12)


def test_intact_agglomerate_is_one_fragment():
    agg = build_agglomerate(7.76e-3, 0.75e-3)
    frag = find_fragments(agg.radii, agg.bonds)
    assert frag.n_fragments == 1
    assert frag.diameters[0] == pytest.approx((6 * agg.solid_volume / np.pi) ** (1 / 3))


def test_sorting_volume_and_equivalent_diameter():
    r = np.array([1.0, 1.0, 2.0, 1.0, 1.0, 1.0])
    bonds = [[0, 1], [3, 4], [4, 5]]
    f = find_fragments(r, bonds)
    # fragments: {2} (V=8), {3,4,5} (V=3), {0,1} (V=2); units of 4pi/3
    assert f.ball_counts.tolist() == [1, 3, 2]
    np.testing.assert_allclose(f.volumes / (4 / 3 * np.pi), [8, 3, 2])
    np.testing.assert_allclose(f.diameters, 2 * np.array([8, 3, 2]) ** (1 / 3))
    assert f.labels.tolist() == [2, 2, 0, 1, 1, 1]
    assert f.main_pieces(0.2).tolist() == [0, 1]


def test_no_intact_bonds_gives_single_balls():
    f = find_fragments([1.0] * 4, [[0, 1], [1, 2]], intact=[False, False])
    assert f.n_fragments == 4 and np.all(f.ball_counts == 1)


@pytest.mark.parametrize("radii, bonds, intact", [([1.0, -1.0], [[0, 1]], None),
                                                  ([1.0, 1.0], [[0, 2]], None),
                                                  ([1.0, 1.0], [[0, 1]], [True, True])])
def test_bad_inputs_raise(radii, bonds, intact):
    with pytest.raises(InputError):
        find_fragments(radii, bonds, intact)


def _split_with_ligament(ligament):
    agg = build_agglomerate(7.76e-3, 0.5e-3)
    x = agg.positions[:, 0]
    x0 = x[np.argmin(np.abs(x - x.mean()))] + 0.5e-3 / 4  # between lattice columns
    xa, xb = agg.positions[agg.bonds[:, 0], 0], agg.positions[agg.bonds[:, 1], 0]
    crossing = (xa - x0) * (xb - x0) < 0
    zlow = np.minimum(agg.positions[agg.bonds[:, 0], 2], agg.positions[agg.bonds[:, 1], 2])
    held = crossing & (zlow > agg.positions[:, 2].max() - ligament)
    intact = ~crossing | held
    return agg, x0, intact


@pytest.mark.parametrize("ligament", [0.0, 2.0e-3])
def test_open_crack_splits_even_across_a_ligament_of_crack_balls(ligament):
    from rockfill.breakage.fragments import find_crack_pieces

    agg, x0, intact = _split_with_ligament(ligament)
    right = agg.positions[:, 0] > x0
    opened = agg.positions.copy()
    opened[right, 0] += 5e-6  # the crack opened by 5 µm
    bonded = find_fragments(agg.radii, agg.bonds, intact)
    cracked = find_crack_pieces(opened, agg.radii, agg.bonds, intact)
    closed = find_crack_pieces(agg.positions, agg.radii, agg.bonds, intact)
    assert closed.n_fragments == bonded.n_fragments  # closed cracks (balls still touching) do not cut
    if ligament == 0.0:
        assert bonded.main_pieces().size == 2 and cracked.main_pieces().size == 2
        np.testing.assert_array_equal(np.sort(cracked.ball_counts), np.sort(bonded.ball_counts))
    else:
        # 2 mm of intact bonds hold the halves: one piece by bonds; the uncracked balls of the
        # ligament still join them, so one piece by cracks too
        assert bonded.n_fragments == 1
        assert cracked.main_pieces().size == 1


def test_crack_band_cuts_a_one_layer_ligament():
    from rockfill.breakage.fragments import find_crack_pieces

    # the halves held only by the in-layer bonds of one horizontal layer: every ligament ball
    # also has open broken bonds to the layers above and below, so the crack band cuts it
    agg = build_agglomerate(7.76e-3, 0.5e-3)
    p, b = agg.positions, agg.bonds
    x0 = p[np.argmin(np.abs(p[:, 0] - p[:, 0].mean())), 0] + 0.5e-3 / 4  # between lattice columns
    crossing = (p[b[:, 0], 0] - x0) * (p[b[:, 1], 0] - x0) < 0
    za, zb = p[b[:, 0], 2], p[b[:, 1], 2]
    in_layer = crossing & np.isclose(za, zb, rtol=0, atol=1e-9)
    levels = np.unique(np.round(za[in_layer], 9))
    layer = levels[levels.size // 4]  # (at the equator the rim balls of the layer touch no other layer)
    held = in_layer & np.isclose(za, layer, rtol=0, atol=1e-9)
    assert held.sum() > 10
    intact = ~crossing | held
    opened = p.copy()
    right = p[:, 0] > x0
    opened[right, 0] += 5e-6
    assert find_fragments(agg.radii, b, intact).n_fragments == 1
    pieces = find_crack_pieces(opened, agg.radii, b, intact)
    assert pieces.main_pieces().size == 2
    assert pieces.ball_counts.sum() == agg.n_balls
    # the pieces are the two sides, up to the ligament's crack balls (bonded to both sides,
    # they join the larger one)
    assert len(set(pieces.labels[~right])) == 1
    assert abs(int(pieces.ball_counts[1]) - int(right.sum())) <= held.sum()


def test_crack_pieces_bad_inputs():
    from rockfill.breakage.fragments import find_crack_pieces

    with pytest.raises(InputError, match="positions"):
        find_crack_pieces(np.zeros((2, 2)), [1.0, 1.0], [[0, 1]], [False])
    with pytest.raises(InputError, match="gap"):
        find_crack_pieces(np.zeros((2, 3)), [1.0, 1.0], [[0, 1]], [False], gap=-1.0)


@pytest.mark.parametrize("tilt_deg", [0.0, 30.0, 90.0])
def test_crack_plane_of_a_cut_agglomerate_has_the_cut_orientation(tilt_deg):
    from rockfill.breakage.fragments import fit_crack_planes

    agg = build_agglomerate(7.76e-3, 0.5e-3)
    p, b = agg.positions, agg.bonds
    c = p.mean(axis=0)
    # a cut plane through c + 0.4 mm along its normal, tilted tilt_deg from the loading axis z
    t = np.radians(tilt_deg)
    n = np.array([np.cos(t), 0.0, np.sin(t)])
    side = (p - c) @ n > 0.4e-3
    crossing = side[b[:, 0]] != side[b[:, 1]]
    frag = find_fragments(agg.radii, b, ~crossing)
    assert frag.n_fragments == 2
    planes = fit_crack_planes(p, b, ~crossing, frag.labels, center=c)
    assert len(planes) == 1
    cp = planes[0]
    assert cp.pieces == (0, 1) and cp.n_bonds == crossing.sum()
    # bond midpoints sit within half a ball gap of the cut: the fitted plane has its tilt
    assert cp.axis_angle == pytest.approx(tilt_deg, abs=4.0)
    assert abs(abs(cp.normal @ n) - 1) < 0.01
    assert cp.thickness < 0.5e-3 / 2
    if tilt_deg == 0.0:
        # a vertical plane 0.4 mm off the loading line
        assert cp.axis_offset == pytest.approx(0.4e-3, abs=0.15e-3)


def test_crack_planes_skip_pieces_without_broken_bonds_and_bad_inputs():
    from rockfill.breakage.fragments import fit_crack_planes

    agg = build_agglomerate(7.76e-3, 0.75e-3)
    lab = np.zeros(agg.n_balls, int)
    assert fit_crack_planes(agg.positions, agg.bonds, np.ones(agg.n_bonds, bool), lab) == []
    with pytest.raises(InputError, match="labels"):
        fit_crack_planes(agg.positions, agg.bonds, np.ones(agg.n_bonds, bool), lab[:-1])
    with pytest.raises(InputError, match="axis"):
        fit_crack_planes(agg.positions, agg.bonds, np.ones(agg.n_bonds, bool), lab, axis=(0, 0, 0))


def test_crack_plane_of_all_broken_bonds_before_the_particle_splits():
    from rockfill.breakage.fragments import fit_crack_planes

    # a vertical crack through the centre that stops 1.5 mm short of the rim: one piece,
    # but the broken bonds still make one vertical plane through the loading line
    agg = build_agglomerate(7.76e-3, 0.5e-3)
    p, b = agg.positions, agg.bonds
    c = p.mean(axis=0)
    y0 = p[np.argmin(np.abs(p[:, 1] - c[1])), 1] + 0.2e-3
    crossing = ((p[b[:, 0], 1] - y0) * (p[b[:, 1], 1] - y0) < 0) & (np.abs(p[b, 0].mean(1) - c[0]) < 2.0e-3)
    assert find_fragments(agg.radii, b, ~crossing).n_fragments == 1
    (cp,) = fit_crack_planes(p, b, ~crossing, center=c)
    assert cp.pieces == (0, 0) and cp.n_bonds == crossing.sum()
    assert cp.axis_angle < 3.0 and abs(cp.normal[1]) > 0.99
    assert cp.axis_offset == pytest.approx(abs(y0 - c[1]), abs=0.1e-3)


def test_bridges_of_small_graphs():
    from rockfill.breakage.fragments import find_bridges

    # a triangle with a tail: only the tail edge is a bridge
    assert find_bridges(4, [[0, 1], [1, 2], [2, 0], [2, 3]]).tolist() == [False, False, False, True]
    # a doubled edge is two edges: neither is a bridge
    assert find_bridges(3, [[0, 1], [0, 1], [1, 2]]).tolist() == [False, False, True]
    # a path: every edge; two components and an isolated node are fine
    assert find_bridges(6, [[0, 1], [1, 2], [3, 4]]).all()
    assert find_bridges(2, np.zeros((0, 2), int)).size == 0


def test_bridges_match_brute_force_on_a_random_graph():
    from rockfill.breakage.fragments import _components, find_bridges

    rng = np.random.default_rng(3)
    n = 40
    e = np.unique(np.sort(rng.integers(0, n, (70, 2)), axis=1), axis=0)
    e = e[e[:, 0] != e[:, 1]]
    base = np.unique(_components(n, e)).size
    brute = [np.unique(_components(n, np.delete(e, k, axis=0))).size > base for k in range(len(e))]
    assert find_bridges(n, e).tolist() == brute and any(brute)


def test_a_split_held_by_one_bond_is_two_crack_pieces():
    from rockfill.breakage.fragments import find_crack_pieces

    # the 603-ball particle at 3 %: a vertical split plane whose last intact bond is a pivot
    agg = build_agglomerate(7.76e-3, 0.75e-3)
    p, b = agg.positions, agg.bonds
    x0 = p[np.argmin(np.abs(p[:, 0] - p[:, 0].mean())), 0] + 0.75e-3 / 4
    crossing = np.flatnonzero((p[b[:, 0], 0] - x0) * (p[b[:, 1], 0] - x0) < 0)
    keep = crossing[np.argmin(p[b[crossing, 0], 2])]  # the lowest crossing bond holds
    intact = np.ones(len(b), bool)
    intact[crossing] = False
    intact[keep] = True
    right = p[:, 0] > x0
    # the crack has opened except near the pivot: there its broken bonds still touch
    opened = p.copy()
    opened[right, 0] -= 1e-8  # pressed together (a touching lattice pair's gap is ±rounding)
    opened[right & (p[:, 2] > p[b[keep], 2].max() + 1.5e-3), 0] += 5e-6
    assert find_fragments(agg.radii, b, intact).n_fragments == 1
    assert find_crack_pieces(opened, agg.radii, b, intact, cut_hinges=False).main_pieces().size == 1
    pieces = find_crack_pieces(opened, agg.radii, b, intact)
    assert pieces.main_pieces().size == 2
    assert sorted(pieces.ball_counts[:2].tolist()) == sorted([int(right.sum()), int((~right).sum())])
