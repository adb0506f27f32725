"""Unsupported balls removed before a crushing test (the seating rule, SPEC C2)."""

import numpy as np
import pytest

from rockfill.breakage.agglomerates import (
    Agglomerate,
    build_agglomerate,
    build_agglomerate_yade,
    drop_unsupported_balls,
    find_unsupported_balls,
)
from rockfill.breakage.flaws import delete_volume_fraction
from rockfill.errors import InputError


@pytest.mark.parametrize("builder", [build_agglomerate, build_agglomerate_yade])
@pytest.mark.parametrize("d_e", [0.5e-3, 0.75e-3, 1.0e-3, 1.9e-3])
@pytest.mark.parametrize("orientation", [0.0, 30.0, 90.0])
def test_intact_hcp_spheres_lose_no_ball(builder, d_e, orientation):
    agg = builder(7.76e-3, d_e, orientation=orientation)
    assert find_unsupported_balls(agg).size == 0
    assert drop_unsupported_balls(agg) is agg


def test_apex_on_two_supports_is_removed_and_builders_agree():
    # the 0° sphere at d_e = 0.75 mm has one apex ball resting on three balls one layer
    # (0.61 mm) below; deleting one support leaves it on two: it must go, whatever the bonds
    out = []
    for builder in (build_agglomerate, build_agglomerate_yade):
        agg = builder(7.76e-3, 0.75e-3)
        apex = int(np.argmax(agg.positions[:, 2]))
        supports = np.unique(agg.touching_pairs()[np.any(agg.touching_pairs() == apex, axis=1)])
        supports = supports[supports != apex]
        assert supports.size == 3
        assert agg.positions[apex, 2] - agg.positions[supports, 2].max() == pytest.approx(0.75e-3 * np.sqrt(2 / 3))
        cut = agg.without_balls([supports[0]])
        gone = find_unsupported_balls(cut)
        apex_cut = apex - int(supports[0] < apex)
        assert apex_cut in gone
        dropped = drop_unsupported_balls(cut)
        assert dropped.n_balls == cut.n_balls - gone.size
        assert dropped.meta["unsupported_removed"] == gone.size
        # every ball left touches at least three others
        assert np.bincount(dropped.touching_pairs().ravel(), minlength=dropped.n_balls).min() >= 3
        out.append(gone)
    np.testing.assert_array_equal(out[0], out[1])


def test_removal_cascades():
    # a chain hanging off a tetrahedron: 0-1-2-3 all touching, then 4 touching 3, 5 touching 4
    a = 1.0
    tet = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0.5, np.sqrt(3) / 6, np.sqrt(2 / 3)]]) * a
    chain = tet[3] + np.array([[0, 0, 1], [0, 0, 2]]) * a
    pos = np.vstack([tet, chain])
    agg = Agglomerate(positions=pos, radii=np.full(6, a / 2), bonds=np.zeros((0, 2)), center=pos.mean(0),
                      diameter=4.0, ball_diameter=a)
    assert find_unsupported_balls(agg, 3).tolist() == [4, 5]
    assert find_unsupported_balls(agg, 1).size == 0
    assert find_unsupported_balls(agg, 0).size == 0
    # with four contacts required nothing is left (each tetrahedron ball touches three)
    assert find_unsupported_balls(agg, 4).size == 6


def test_flawed_agglomerates_lose_a_few_balls():
    base = build_agglomerate_yade(7.76e-3, 0.75e-3)
    removed = [find_unsupported_balls(delete_volume_fraction(base, 0.1, seed=s).agglomerate).size for s in range(10)]
    assert 0 < sum(removed) <= 20  # a handful per agglomerate of ~540 balls


@pytest.mark.parametrize("k", [-1, 13, 2.5])
def test_bad_min_contacts_raises(k):
    with pytest.raises(InputError, match="min_contacts"):
        find_unsupported_balls(build_agglomerate(7.76e-3, 1.9e-3), k)
