"""Agglomerates carved from HCP: YADE-compatible and lattice-bonded builders (SPEC C1)."""

from pathlib import Path

import numpy as np
import pytest

from rockfill.breakage.agglomerates import (
    THESIS_ORIENTATIONS,
    bond_pairs_yade,
    build_agglomerate,
    build_agglomerate_yade,
    hcp_block,
)
from rockfill.errors import InputError

YADE = np.load(Path(__file__).parent / "data" / "yade_agglomerates.npz")
D_E = 0.36e-3


@pytest.fixture(scope="module")
def thesis_yade():
    return build_agglomerate_yade(7.76e-3, D_E)


@pytest.fixture(scope="module")
def thesis_lattice():
    return build_agglomerate(7.76e-3, D_E)


def test_yade_builder_gives_thesis_counts(thesis_yade):
    # Thesis Table IV.3 / issue 4: 6433 balls and 15,728 bonds (inSphere radius 3.88 mm)
    assert thesis_yade.n_balls == 6433
    assert thesis_yade.n_bonds == 15728
    assert thesis_yade.n_touching == 35782


def test_yade_builder_quoted_diameter_gives_5768():
    agg = build_agglomerate_yade(7.50e-3, D_E)
    assert agg.n_balls == 5768
    assert agg.n_bonds == YADE["d7.50_de0.36_bonds"].shape[0] == 14392


def test_coarsest_ball_size_gives_24_balls():
    # Fig. IV.10: d_e from 1.90 mm (24 balls) to 0.36 mm (6433 balls)
    assert build_agglomerate_yade(7.76e-3, 1.90e-3).n_balls == 24


# every carving YADE made (data/make_yade_reference.py), named d<carving mm>_de<ball mm>; the
# 8.924 and 10.088 mm ones (the size_flaws study's 8.625 and 9.75 mm particles) tell YADE's
# order of summing |n|², x² + (y² + z²), from (x² + y²) + z², which misses 12 and 34 bonds
YADE_CASES = sorted({k.rsplit("_", 1)[0] for k in YADE.files})


@pytest.mark.parametrize("name", YADE_CASES)
def test_yade_builder_matches_yade_bond_for_bond(name):
    d_mm, de_mm = name[1:].split("_de")
    # parsed from text as the literals 7.76e-3 etc.: the network depends on their last bit
    agg = build_agglomerate_yade(float(d_mm + "e-3"), float(de_mm + "e-3"))
    np.testing.assert_array_equal(agg.positions, YADE[name + "_positions"])
    np.testing.assert_array_equal(agg.bonds, YADE[name + "_bonds"].astype(np.int64))


def test_yade_rounding_bonds_few_x_pairs(thesis_yade, thesis_lattice):
    # issue 4: ~10 % of in-layer x pairs bonded against 46-62 % in the other directions
    bonded = {tuple(b) for b in thesis_yade.bonds}
    pos, bonds = thesis_lattice.positions, thesis_lattice.bonds
    d = pos[bonds[:, 1]] - pos[bonds[:, 0]]
    along_x = np.abs(d[:, 0]) > 0.99 * D_E
    is_b = np.array([tuple(b) in bonded for b in thesis_lattice.bonds])
    assert 0.08 < is_b[along_x].mean() < 0.12
    assert 0.4 < is_b[~along_x].mean() < 0.65


def test_yade_gamma_above_one_bonds_every_touching_pair():
    agg = build_agglomerate_yade(7.76e-3, 0.75e-3, gamma_int=1.001)
    assert agg.n_bonds == agg.n_touching


def test_bond_pairs_yade_threshold():
    r = np.array([1.0, 1.0])
    assert bond_pairs_yade([[0, 0, 0], [2.0, 0, 0]], r).shape[0] == 1
    assert bond_pairs_yade([[0, 0, 0], [np.nextafter(2.0, 3.0), 0, 0]], r).shape[0] == 0
    assert bond_pairs_yade([[0, 0, 0], [2.4, 0, 0]], r, gamma_int=1.2).shape[0] == 1


def test_lattice_builder_same_balls_all_touching_pairs(thesis_yade, thesis_lattice):
    np.testing.assert_array_equal(thesis_lattice.positions, thesis_yade.positions)
    np.testing.assert_array_equal(thesis_lattice.bonds, thesis_lattice.touching_pairs())
    assert thesis_lattice.n_bonds == 35782


def test_lattice_builder_interior_coordination_is_12(thesis_lattice):
    agg = thesis_lattice
    dist = np.linalg.norm(agg.positions - agg.center, axis=1)
    interior = dist < agg.diameter / 2 - 2.5 * D_E
    assert interior.sum() > 3000
    assert np.all(agg.coordination[interior] == 12)
    assert agg.coordination.max() == 12


@pytest.mark.parametrize("ni, nj, nk", [(1, 1, 1), (2, 1, 1), (4, 3, 2), (5, 4, 3), (7, 6, 5)])
def test_hcp_block_bond_count_by_hand(ni, nj, nk):
    pos, bonds, _ = hcp_block(ni, nj, nk, 1.0)
    # x rows; neighbouring rows in a layer (2ni-1 each); layer pairs (nj(2ni-1) + ni(nj-1))
    expected = ((ni - 1) * nj * nk + (nj - 1) * nk * (2 * ni - 1)
                + (nk - 1) * (nj * (2 * ni - 1) + ni * (nj - 1)))
    assert bonds.shape[0] == expected
    # every bond has length a, and no touching pair is missed
    length = np.linalg.norm(pos[bonds[:, 1]] - pos[bonds[:, 0]], axis=1)
    np.testing.assert_allclose(length, 1.0, rtol=1e-12)
    dd = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    assert (np.sum(np.abs(dd - 1.0) < 1e-9) // 2) == expected


def test_hcp_block_interior_has_12_and_second_shell_6():
    pos, bonds, idx = hcp_block(8, 8, 8, 1.0)
    coord = np.bincount(bonds.ravel(), minlength=len(pos))
    interior = np.all((idx >= 2) & (idx <= 5), axis=1)
    assert np.all(coord[interior] == 12)
    _, bonds2, _ = hcp_block(8, 8, 8, 1.0, gamma_int=np.sqrt(2.0))
    coord2 = np.bincount(bonds2.ravel(), minlength=len(pos))
    assert np.all(coord2[interior] == 18)  # HCP: 12 at a, 6 at sqrt(2) a


@pytest.mark.parametrize("orientation", THESIS_ORIENTATIONS)
def test_orientation_rotates_about_centre(orientation, thesis_lattice):
    agg = build_agglomerate(7.76e-3, 0.75e-3, orientation=orientation)
    ref = build_agglomerate(7.76e-3, 0.75e-3)
    assert agg.n_balls == ref.n_balls and agg.n_bonds == ref.n_bonds
    np.testing.assert_allclose(np.linalg.norm(agg.positions, axis=1),
                               np.linalg.norm(ref.positions, axis=1), rtol=1e-12)
    np.testing.assert_array_equal(agg.bonds, agg.touching_pairs())
    # the stacking direction (z at 0 deg) tilts by the orientation angle about x
    t = np.deg2rad(orientation)
    np.testing.assert_allclose(agg.positions[:, 0], ref.positions[:, 0], atol=1e-15)
    np.testing.assert_allclose(agg.positions[:, 2],
                               np.sin(t) * ref.positions[:, 1] + np.cos(t) * ref.positions[:, 2],
                               atol=1e-15)


def test_centered_origin_puts_a_ball_at_the_centre():
    agg = build_agglomerate(7.5e-3, D_E, origin="centered", center=(1e-3, 2e-3, 3e-3))
    assert np.min(np.linalg.norm(agg.positions - agg.center, axis=1)) < 1e-15
    assert np.all(np.linalg.norm(agg.positions - agg.center, axis=1)
                  <= (7.5e-3 - D_E) / 2 * (1 + 1e-9))
    assert agg.solid_fraction < np.pi / np.sqrt(18)


def test_without_balls_remaps_bonds():
    agg = build_agglomerate(7.76e-3, 0.75e-3)
    cut = agg.without_balls([0, 5, 17])
    assert cut.n_balls == agg.n_balls - 3
    lost = np.isin(agg.bonds, [0, 5, 17]).any(axis=1).sum()
    assert cut.n_bonds == agg.n_bonds - lost
    np.testing.assert_array_equal(cut.bonds, cut.touching_pairs())


@pytest.mark.parametrize("kwargs", [dict(diameter=-1.0), dict(ball_diameter=np.nan),
                                    dict(ball_diameter=1.0), dict(gamma_int=0.9),
                                    dict(axis="z"), dict(center=(0, 0))])
def test_bad_inputs_raise(kwargs):
    args = dict(diameter=7.5e-3, ball_diameter=D_E) | kwargs
    with pytest.raises(InputError):
        build_agglomerate(**args)


def test_plot_runs(thesis_yade):
    import matplotlib

    matplotlib.use("Agg")
    ax = build_agglomerate(7.76e-3, 1.9e-3).plot()
    assert "24 balls" in ax.get_title()


def test_pole_balls_count_the_layer_each_platen_meets_first():
    from rockfill.breakage.agglomerates import Agglomerate

    d_e = 1e-3
    r = 0.5 * d_e
    # three balls of a flat top facet, one 0.1 d_e lower, one pole ball at the bottom
    pos = [[0, 0, 5e-3], [d_e, 0, 5e-3], [0, d_e, 5e-3], [d_e, d_e, 4.9e-3], [0, 0, 0]]
    agg = Agglomerate(pos, [r] * 5, np.zeros((0, 2)), (0, 0, 2.5e-3), 6e-3, d_e)
    assert agg.pole_balls() == (3, 1)
    assert agg.pole_balls(tol=0.15) == (4, 1)
    with pytest.raises(InputError):
        agg.pole_balls(tol=-1.0)


@pytest.mark.parametrize("d_e", [0.892e-3, 0.767e-3])
def test_pole_balls_of_a_carved_sphere_are_its_top_hcp_layer(d_e):
    # at 0° the HCP layers are horizontal, sqrt(2/3) d_e apart: the top platen meets the
    # whole top layer (1 ball or a facet, depending on where the carving sphere cuts it)
    agg = build_agglomerate(7.5e-3, d_e)
    z = agg.positions[:, 2]
    layer = int(np.count_nonzero(z > z.max() - 1e-9 * d_e))
    assert agg.pole_balls()[0] == layer
    assert np.sort(np.unique(np.round(z / d_e, 6)))[-2] * d_e < z.max() - 0.8 * d_e  # next layer far below


def test_lattice_offset_moves_the_cut_not_the_particle():
    d_e = 0.767e-3
    base = build_agglomerate(7.76e-3, d_e)
    np.testing.assert_array_equal(build_agglomerate(7.76e-3, d_e, lattice_offset=(0, 0, 0)).positions,
                                  base.positions)
    shifted = build_agglomerate(7.76e-3, d_e, lattice_offset=(0, 0, 0.4 * d_e))
    # the same sphere, carved from a shifted lattice: about the same balls, all inside, all
    # lattice neighbours bonded, but a different top layer
    assert abs(shifted.n_balls - base.n_balls) <= 0.02 * base.n_balls
    r = np.linalg.norm(shifted.positions - shifted.center, axis=1)
    assert np.all(r <= (7.76e-3 - d_e) / 2 * (1 + 1e-12))
    np.testing.assert_array_equal(shifted.bonds, shifted.touching_pairs())
    assert shifted.pole_balls() != base.pole_balls()
    with pytest.raises(InputError):
        build_agglomerate(7.76e-3, d_e, lattice_offset=(0, 0, 0.1 * d_e), origin="centered")
    with pytest.raises(InputError):
        build_agglomerate(7.76e-3, d_e, lattice_offset=(0, np.nan, 0))
