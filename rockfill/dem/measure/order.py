"""Local bond-orientational order (Steinhardt q_l): is a packing random or a crystal?

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`): pure functions of
arrays, independent of the engine's state objects. Holds :func:`local_bond_orders` and
:func:`local_bond_order`. May touch
:mod:`._validate`, :mod:`rockfill.errors`, numpy and scipy.

Near-uniform spheres pressed without friction order into close-packed layers; such a sample
carries several times the deviator of a random one (the triaxial test's crystal, README C7).
The local order parameter of Steinhardt, Nelson & Ronchetti (1983), in the per-particle form of
Lechner & Dellago (2008) without their neighbour averaging,

    q_lm(i) = (1/N_b(i)) Σ_j Y_lm(r̂_ij),    q_l(i) = sqrt(4π/(2l+1) Σ_m |q_lm(i)|²),

over the neighbours ``j`` of sphere ``i`` (``r̂_ij`` the unit vector from ``i`` to ``j``), tells
them apart: for l = 6 the perfect lattices give FCC 0.575, HCP 0.485, BCC 0.511 (8 neighbours:
0.629), simple cubic 0.354; random packings of spheres about 0.35–0.45, higher the fewer
neighbours a shell holds. The averaged form ``q̄_l`` (Lechner & Dellago) keeps a lattice's value
and takes random packings down to about 0.2–0.3.
"""

from __future__ import annotations

import numbers

import numpy as np
from scipy.spatial import cKDTree

from rockfill.dem.measure._validate import _bodies_iv
from rockfill.errors import InputError

__all__ = ["local_bond_order", "local_bond_orders"]


def _harmonics(l, polar, azimuth):
    """Y_lm for m = -l..l, shape (len(polar), 2l+1) (scipy >= 1.15's ``sph_harm_y``)."""
    from scipy.special import sph_harm_y

    m = np.arange(-l, l + 1)
    return sph_harm_y(l, m[None, :], polar[:, None], azimuth[:, None])


def _check(l, gap_factor):
    if isinstance(l, bool) or not isinstance(l, numbers.Integral) or l < 0:
        raise InputError("must be a whole number >= 0", source="local_bond_order", field="l", value=l)
    if isinstance(gap_factor, bool) or not isinstance(gap_factor, numbers.Real) or not 1.0 < gap_factor < 3.0:
        raise InputError("out of range", source="local_bond_order", field="gap_factor", value=gap_factor,
                         allowed="1 < gap_factor < 3")


def local_bond_orders(positions, radii, *, l: int = 6, gap_factor: float = 1.2) -> tuple[np.ndarray, np.ndarray]:
    """Steinhardt's ``q_l`` and Lechner & Dellago's averaged ``q̄_l`` of every sphere, from one neighbour search.

    Parameters
    ----------
    positions : (N, 3) array [m]
    radii : (N,) array [m]
    l : int
        Degree of the spherical harmonics (6 tells close-packed crystals from random packings;
        4 tells FCC, 0.191, from HCP, 0.097).
    gap_factor : float
        ``i`` and ``j`` are neighbours when ``|x_j − x_i| < gap_factor (R_i + R_j)``: the first
        shell of a dense packing for the default 1.2, > 1 (the touching pairs alone make a
        noisy, pressure-dependent count).

    Returns
    -------
    q, q_avg : ndarray (N,)
        ``q_l`` of each sphere; ``q̄_l``, its ``q_lm`` averaged over the sphere and its
        neighbours before the norm is taken (a perfect lattice keeps its value, as FCC and
        simple cubic; a disordered shell falls far lower than with ``q_l``, since the
        orientations of neighbouring shells do not agree). NaN for a sphere with no neighbour.
        A sphere near a wall lacks part of its shell (fewer neighbours read higher): average
        over the spheres more than ``(1 + 2 gap_factor) R_max`` from the walls for a sample's
        order, and further still for ``q̄_l``, which reads the neighbours' shells too.
    """
    pos, rad = _bodies_iv(positions, radii, "local_bond_order")
    _check(l, gap_factor)
    l = int(l)
    n = pos.shape[0]
    q, q_avg = np.full(n, np.nan), np.full(n, np.nan)
    if n < 2:
        return q, q_avg
    pairs = cKDTree(pos).query_pairs(gap_factor * 2.0 * float(rad.max()), output_type="ndarray")
    if pairs.size:
        d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
        r = np.linalg.norm(d, axis=1)
        keep = (r < gap_factor * (rad[pairs[:, 0]] + rad[pairs[:, 1]])) & (r > 0.0)
        pairs, d, r = pairs[keep], d[keep], r[keep]
    if not pairs.size:
        return q, q_avg
    # each pair is a bond of both spheres, the vector reversed for j: Y_lm(-r̂) = (-1)^l Y_lm(r̂)
    polar = np.arccos(np.clip(d[:, 2] / r, -1.0, 1.0))
    azimuth = np.arctan2(d[:, 1], d[:, 0])
    y = _harmonics(l, polar, azimuth)
    acc = np.zeros((n, 2 * l + 1), complex)
    np.add.at(acc, pairs[:, 0], y)
    np.add.at(acc, pairs[:, 1], y if l % 2 == 0 else -y)
    count = np.bincount(pairs.ravel(), minlength=n)
    has = count > 0
    qlm = np.zeros_like(acc)
    qlm[has] = acc[has] / count[has, None]
    norm = 4.0 * np.pi / (2 * l + 1)
    q[has] = np.sqrt(norm * np.sum(np.abs(qlm[has]) ** 2, axis=1))
    # the sphere itself and each neighbour's own q_lm
    tot = qlm.copy()
    np.add.at(tot, pairs[:, 0], qlm[pairs[:, 1]])
    np.add.at(tot, pairs[:, 1], qlm[pairs[:, 0]])
    tot /= (count + 1)[:, None]
    q_avg[has] = np.sqrt(norm * np.sum(np.abs(tot[has]) ** 2, axis=1))
    return q, q_avg


def local_bond_order(positions, radii, *, l: int = 6, gap_factor: float = 1.2, averaged: bool = False) -> np.ndarray:
    """Steinhardt's ``q_l`` of every sphere (module docstring); ``averaged``: Lechner & Dellago's ``q̄_l``.

    The parameters and the caveat on spheres near a wall are those of :func:`local_bond_orders`,
    which gives both from one neighbour search.
    """
    q, q_avg = local_bond_orders(positions, radii, l=l, gap_factor=gap_factor)
    return q_avg if averaged else q
