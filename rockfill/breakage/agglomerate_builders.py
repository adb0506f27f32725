"""Builders of agglomerates carved from a hexagonal close packing (SPEC C1, Fig. IV.11, Eq. IV.11).

Room: breakage, agglomerates (see :mod:`.agglomerates`). Holds the HCP lattice (YADE's
``regularHexa`` and a centred variant), the carving test, the tilt, the two bond rules and
the builders: :func:`build_agglomerate_yade` with :func:`bond_pairs_yade` (YADE's float64
first-step bond test), :func:`build_agglomerate` (lattice neighbours in integer index space)
and :func:`hcp_block`. May touch :mod:`.agglomerate_record`, numpy, scipy and
:mod:`rockfill.errors`.
"""

from __future__ import annotations

import math
from math import sqrt

import numpy as np
from scipy.spatial import cKDTree

from rockfill.breakage.agglomerate_record import _TOUCH_RTOL, Agglomerate, _touching_pairs
from rockfill.errors import InputError

__all__ = ["THESIS_ORIENTATIONS", "bond_pairs_yade", "build_agglomerate", "build_agglomerate_yade", "hcp_block"]

#: orientations of Fig. IV.11 [deg]; any angle is accepted, these are the thesis's
THESIS_ORIENTATIONS = (0.0, 30.0, 60.0, 90.0)


# ----------------------------------------------------------------------------- validation


def _check_geometry(diameter, ball_diameter, gap, orientation, axis, center, gamma_int):
    for name, v in (("diameter", diameter), ("ball_diameter", ball_diameter)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(f"{name} must be a positive finite length [m]", field=name, value=v,
                             allowed="> 0")
    if ball_diameter > diameter:
        raise InputError("ball_diameter must not exceed the agglomerate diameter",
                         field="ball_diameter", value=ball_diameter, allowed=f"<= {diameter}")
    if not np.isfinite(gap) or gap < 0:
        raise InputError("gap must be >= 0 [m]", field="gap", value=gap, allowed=">= 0")
    if not np.isfinite(orientation):
        raise InputError("orientation must be finite [deg]", field="orientation", value=orientation)
    if axis not in ("x", "y"):
        raise InputError("rotation axis must be horizontal", field="axis", value=axis,
                         allowed="'x' or 'y'")
    c = np.asarray(center, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise InputError("center must be 3 finite coordinates [m]", field="center", value=center)
    if not np.isfinite(gamma_int) or gamma_int < 1.0:
        raise InputError("gamma_int must be >= 1 (Eq. IV.11)", field="gamma_int", value=gamma_int,
                         allowed=">= 1")
    return c


# ----------------------------------------------------------------------------- lattice


def _yade_lattice(center, half, r, gap):
    """Index grid and centres of YADE's ``pack.regularHexa`` for ``inSphere(center, half)``.

    The float operations follow py/pack/pack.py (2023.02a) step for step so the centres
    are bit-identical to YADE's.
    """
    a = 2 * r + gap
    hy, hz = a * sqrt(3) / 2.0, a * sqrt(6) / 3.0
    mn = center - half
    mx = center + half
    dim = mx - mn
    ni, nj, nk = int(dim[0] / a) + 1, int(dim[1] / hy) + 1, int(dim[2] / hz) + 1
    i, j, k = (g.ravel() for g in np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk),
                                               indexing="ij"))
    x = (2.0 * i + ((j + k) % 2)) * (a / 2.0) + mn[0]
    y = (sqrt(3.0) * (j + 1.0 / 3.0 * (k % 2))) * (a / 2.0) + mn[1]
    z = (2.0 * sqrt(6.0) / 3.0 * k) * (a / 2.0) + mn[2]
    return np.stack([i, j, k], axis=1), np.stack([x, y, z], axis=1)


def _centered_lattice(center, half, r, gap):
    """HCP grid with the same formula but a ball at the centre of the sphere."""
    a = 2 * r + gap
    n = int(np.ceil(half / (a * sqrt(2.0 / 3.0)))) + 2
    rng = np.arange(-n, n + 1)
    i, j, k = (g.ravel() for g in np.meshgrid(rng, rng, rng, indexing="ij"))
    x = (2.0 * i + ((j + k) % 2)) * (a / 2.0)
    y = (sqrt(3.0) * (j + 1.0 / 3.0 * (k % 2))) * (a / 2.0)
    z = (2.0 * sqrt(6.0) / 3.0 * k) * (a / 2.0)
    return np.stack([i, j, k], axis=1), np.stack([x, y, z], axis=1) + center


def _in_sphere(points, center, half, pad, rtol=0.0):
    # YADE inSphere::operator(): (pt - center).norm() <= radius - pad, summed x²+y²+z²
    d = points - center
    dist = np.sqrt((d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) + d[:, 2] * d[:, 2])
    return dist <= (half - pad) * (1.0 + rtol)


def _lattice_offsets(parity_j, parity_k, gamma):
    """Index offsets (di, dj, dk) of the neighbours within ``gamma·a`` of a site.

    Distances are exact integers: with x = 2i + (j+k)%2, y = √3 (j + (k%2)/3) and
    z = (2√6/3) k in units of a/2, ``12 (D/a)² = 3Δx² + (3Δj + Δ(k%2))² + 8Δk²``.
    """
    w = int(np.ceil(gamma)) + 2
    rng = np.arange(-w, w + 1)
    di, dj, dk = (g.ravel() for g in np.meshgrid(rng, rng, rng, indexing="ij"))
    j2, k2 = parity_j + dj, parity_k + dk
    dx = 2 * di + ((j2 + k2) % 2) - ((parity_j + parity_k) % 2)
    dkp = (k2 % 2) - (parity_k % 2)
    s = 3 * dx * dx + (3 * dj + dkp) ** 2 + 8 * dk * dk
    # one part in 1e9 so that gamma_int = sqrt(2) exactly includes the second shell
    sel = (s > 0) & (s <= 12.0 * gamma * gamma * (1.0 + 1e-9))
    return np.stack([di[sel], dj[sel], dk[sel]], axis=1)


def _lattice_bonds(index, gamma):
    """Bonds between carved sites that are lattice neighbours within ``gamma·a``."""
    lo = index.min(axis=0)
    shape = index.max(axis=0) - lo + 1
    grid = -np.ones(shape + 2 * (int(np.ceil(gamma)) + 3), dtype=np.int64)
    off0 = int(np.ceil(gamma)) + 3
    loc = index - lo + off0
    grid[loc[:, 0], loc[:, 1], loc[:, 2]] = np.arange(index.shape[0])
    pairs = []
    for pj in (0, 1):
        for pk in (0, 1):
            # parity of the absolute index decides the neighbour pattern
            members = np.nonzero(((index[:, 1] % 2) == pj) & ((index[:, 2] % 2) == pk))[0]
            if members.size == 0:
                continue
            for d in _lattice_offsets(pj, pk, gamma):
                t = loc[members] + d
                other = grid[t[:, 0], t[:, 1], t[:, 2]]
                ok = other > members
                pairs.append(np.stack([members[ok], other[ok]], axis=1))
    if not pairs:
        return np.zeros((0, 2), dtype=np.int64)
    b = np.concatenate(pairs)
    return b[np.lexsort((b[:, 1], b[:, 0]))]


def _rotation(orientation_deg, axis):
    # the C library's cos and sin (NumPy's differ in the last bit between CPUs)
    t = math.radians(orientation_deg)
    c, s = math.cos(t), math.sin(t)
    if axis == "x":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rotate_about(points, center, orientation, axis):
    if orientation == 0.0:
        return points
    # x R^T as three elementwise products (``@`` goes to OpenBLAS, whose rounding depends on the CPU)
    x = points - center
    r = _rotation(orientation, axis)
    return x[:, :1] * r[:, 0] + x[:, 1:2] * r[:, 1] + x[:, 2:3] * r[:, 2] + center


def bond_pairs_yade(positions, radii, gamma_int=1.0) -> np.ndarray:
    """Bonds that YADE's JCFPM creates at the first step (Eq. IV.11, as YADE evaluates it).

    A pair bonds iff ``(γ_int (R_A + R_B))² − |x_B − x_A|² ≥ 0`` in float64 with
    ``|n|² = n_x² + (n_y² + n_z²)`` summed in that order, the test of
    ``Ig2_Sphere_Sphere_ScGeom`` with ``interactionDetectionFactor = γ_int``; every geometry
    created at iteration 0 becomes cohesive (``cohesiveTresholdIteration = 1``).

    Parameters
    ----------
    positions : array_like, shape (N, 3)
        Ball centres [m].
    radii : array_like, shape (N,)
        Ball radii [m].
    gamma_int : float
        Interaction range coefficient (≥ 1).

    Returns
    -------
    ndarray of int, shape (K, 2)
        Bonded pairs ``(i, j)``, ``i < j``, sorted.

    Notes
    -----
    Eq. IV.11 of the thesis: ``D⁰_AB ≤ γ_int (R_A + R_B)``. For touching lattice pairs
    with ``γ_int = 1`` the two sides are equal in exact arithmetic, so the outcome is the
    last bit of the squared distance.
    """
    p = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    if p.shape[0] < 2:
        return np.zeros((0, 2), dtype=np.int64)
    tree = cKDTree(p)
    # candidates a little beyond the threshold, then YADE's exact comparison
    cand = tree.query_pairs(gamma_int * 2.0 * r.max() * (1.0 + 1e-6), output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    cand = np.sort(cand, axis=1)
    a, b = cand[:, 0], cand[:, 1]
    n = p[b] - p[a]
    # YADE 2023.02a's squaredNorm sums as x² + (y² + z²): on 300 pairs at 2r whose rounding
    # tells the orders apart it bonded exactly those; (x² + y²) + z² differs on 12 of the
    # 24,997 bonds of the 8.625 mm particle and on 34 of 38,027 at 9.75 mm
    sq = n[:, 0] * n[:, 0] + (n[:, 1] * n[:, 1] + n[:, 2] * n[:, 2])
    reach = gamma_int * (r[a] + r[b])
    ok = reach * reach - sq >= 0.0
    out = cand[ok]
    return out[np.lexsort((out[:, 1], out[:, 0]))]


# ----------------------------------------------------------------------------- builders


def build_agglomerate_yade(
    diameter: float,
    ball_diameter: float,
    *,
    orientation: float = 0.0,
    axis: str = "x",
    gamma_int: float = 1.0,
    center=(0.0, 0.0, 0.0),
    gap: float = 0.0,
) -> Agglomerate:
    """Agglomerate exactly as YADE builds it: ``regularHexa`` in ``inSphere`` + JCFPM bonds.

    Parameters
    ----------
    diameter : float
        Diameter of the carving sphere [m]; YADE's ``inSphere`` radius is ``diameter/2``.
        The thesis's 6433-ball particle needs 7.76e-3 (radius 3.88 mm), not the quoted
        7.50e-3 (5768 balls).
    ball_diameter : float
        Ball diameter ``d_e`` [m].
    orientation : float
        Tilt of the HCP layers from the horizontal [deg] (Fig. IV.11).
    axis : {"x", "y"}
        Horizontal axis of the tilt.
    gamma_int : float
        Interaction range coefficient of Eq. IV.11 (≥ 1).
    center : array_like, shape (3,)
        Centre of the sphere [m]; it also moves YADE's lattice origin (the bounding-box
        corner), hence the rounding.
    gap : float
        Gap between lattice neighbours [m] (``regularHexa``'s ``gap``).

    Returns
    -------
    Agglomerate

    Notes
    -----
    Lattice: ``x = (2i + (j+k)%2)·a/2``, ``y = √3 (j + (k%2)/3)·a/2``, ``z = (2√6/3) k·a/2``,
    ``a = d_e + gap``, offset by the corner ``center − d/2``; a ball is kept if
    ``|x − c| ≤ d/2 − d_e/2``. A tilted agglomerate is the 0° one rotated about its centre
    (YADE has no tilted lattice; rotating the carved pack, e.g. with ``SpherePack.rotate``,
    is assumed), so the ball count does not depend on the orientation but, for
    ``γ_int = 1``, the rounding-made bonds do. Only the 0° case is checked against YADE.

    Examples
    --------
    >>> agg = build_agglomerate_yade(7.76e-3, 0.36e-3)
    >>> agg.n_balls, agg.n_bonds, agg.n_touching
    (6433, 15728, 35782)
    """
    c = _check_geometry(diameter, ball_diameter, gap, orientation, axis, center, gamma_int)
    half, r = diameter / 2.0, ball_diameter / 2.0
    index, pts = _yade_lattice(c, half, r, gap)
    keep = _in_sphere(pts, c, half, r)
    if not keep.any():
        raise InputError("no ball fits in the agglomerate", field="ball_diameter",
                         value=ball_diameter, allowed=f"much smaller than diameter {diameter}")
    pts = _rotate_about(pts[keep], c, orientation, axis)
    radii = np.full(pts.shape[0], r)
    bonds = bond_pairs_yade(pts, radii, gamma_int)
    return Agglomerate(
        positions=pts, radii=radii, bonds=bonds, center=c, diameter=float(diameter),
        ball_diameter=float(ball_diameter), orientation=float(orientation), axis=axis,
        builder="yade", gamma_int=float(gamma_int),
        n_touching=int(_touching_pairs(pts, radii, _TOUCH_RTOL).shape[0]),
        meta={"gap": float(gap), "lattice_index": index[keep]},
    )


def build_agglomerate(
    diameter: float,
    ball_diameter: float,
    *,
    orientation: float = 0.0,
    axis: str = "x",
    gamma_int: float = 1.0,
    center=(0.0, 0.0, 0.0),
    origin: str = "yade",
    gap: float = 0.0,
    lattice_offset=(0.0, 0.0, 0.0),
) -> Agglomerate:
    """Agglomerate with bonds between lattice neighbours (rockfill's default).

    Parameters
    ----------
    diameter : float
        Diameter of the carving sphere [m].
    ball_diameter : float
        Ball diameter ``d_e`` [m].
    orientation : float
        Tilt of the HCP layers from the horizontal [deg] (Fig. IV.11).
    axis : {"x", "y"}
        Horizontal axis of the tilt.
    gamma_int : float
        Interaction range coefficient (Eq. IV.11): pairs of sites whose *lattice*
        distance is ≤ ``γ_int·a`` bond; ``1`` bonds the 12 nearest neighbours,
        ``√2`` adds the 6 second neighbours of HCP.
    center : array_like, shape (3,)
        Centre of the sphere [m].
    origin : {"yade", "centered"}
        ``"yade"``: the lattice and carving of :func:`build_agglomerate_yade` (same balls,
        bit for bit); ``"centered"``: a ball at the centre, carved with a 1e-9 relative
        tolerance so that balls exactly on the boundary are kept.
    gap : float
        Gap between lattice neighbours [m].
    lattice_offset : array_like, shape (3,)
        Shift of the lattice against the carving sphere [m], before the tilt (``origin =
        "yade"`` only; zero gives YADE's balls). It moves where the sphere cuts the layers:
        whether the platens meet a flat facet or a single pole ball
        (:meth:`~rockfill.breakage.agglomerates.Agglomerate.pole_balls`), which sets σ_f
        more than the ball count does.

    Returns
    -------
    Agglomerate

    Notes
    -----
    Eq. IV.11 applied to the lattice in exact integer arithmetic (see
    :func:`_lattice_offsets`), so the bond count never depends on float rounding:
    every touching pair is bonded when ``γ_int = 1``.

    Examples
    --------
    >>> agg = build_agglomerate(7.76e-3, 0.36e-3)
    >>> agg.n_balls, agg.n_bonds
    (6433, 35782)
    """
    c = _check_geometry(diameter, ball_diameter, gap, orientation, axis, center, gamma_int)
    if origin not in ("yade", "centered"):
        raise InputError("unknown lattice origin", field="origin", value=origin,
                         allowed="'yade' or 'centered'")
    half, r = diameter / 2.0, ball_diameter / 2.0
    off = np.asarray(lattice_offset, float).reshape(-1)
    if off.shape != (3,) or not np.all(np.isfinite(off)):
        raise InputError("must be 3 finite numbers [m]", field="lattice_offset", value=lattice_offset)
    if np.any(off != 0.0) and origin != "yade":
        raise InputError("a lattice offset needs origin 'yade'", field="lattice_offset", value=off.tolist(),
                         allowed="(0, 0, 0) with origin 'centered'")
    if origin == "yade" and np.any(off != 0.0):
        # a lattice one spacing wider on each side, shifted, so that it still covers the sphere
        index, pts = _yade_lattice(c + off, half + 2.0 * (2 * r + gap) + np.abs(off).max(), r, gap)
        keep = _in_sphere(pts, c, half, r)
    elif origin == "yade":
        index, pts = _yade_lattice(c, half, r, gap)
        keep = _in_sphere(pts, c, half, r)
    else:
        index, pts = _centered_lattice(c, half, r, gap)
        keep = _in_sphere(pts, c, half, r, rtol=1e-9)
    if not keep.any():
        raise InputError("no ball fits in the agglomerate", field="ball_diameter",
                         value=ball_diameter, allowed=f"much smaller than diameter {diameter}")
    index = index[keep]
    pts = _rotate_about(pts[keep], c, orientation, axis)
    radii = np.full(pts.shape[0], r)
    bonds = _lattice_bonds(index, gamma_int)
    return Agglomerate(
        positions=pts, radii=radii, bonds=bonds, center=c, diameter=float(diameter),
        ball_diameter=float(ball_diameter), orientation=float(orientation), axis=axis,
        builder="lattice", gamma_int=float(gamma_int),
        n_touching=int(_touching_pairs(pts, radii, _TOUCH_RTOL).shape[0]),
        meta={"gap": float(gap), "origin": origin, "lattice_index": index, "lattice_offset": off.tolist()},
    )


def hcp_block(ni: int, nj: int, nk: int, ball_diameter: float, *, gamma_int: float = 1.0):
    """A rectangular block of ``ni × nj × nk`` HCP sites and its lattice bonds.

    Used to count bonds by hand: in-layer rows along x give ``(ni−1)·nj·nk`` pairs, and so
    on (see the tests).

    Returns
    -------
    positions : ndarray, shape (ni·nj·nk, 3) [m]
    bonds : ndarray of int, shape (K, 2)
    index : ndarray of int, shape (ni·nj·nk, 3)
    """
    for name, v in (("ni", ni), ("nj", nj), ("nk", nk)):
        if int(v) != v or v < 1:
            raise InputError("block size must be a positive integer", field=name, value=v,
                             allowed=">= 1")
    a = float(ball_diameter)
    i, j, k = (g.ravel() for g in np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk),
                                               indexing="ij"))
    pos = np.stack([(2.0 * i + ((j + k) % 2)) * (a / 2.0),
                    sqrt(3.0) * (j + (k % 2) / 3.0) * (a / 2.0),
                    2.0 * sqrt(6.0) / 3.0 * k * (a / 2.0)], axis=1)
    index = np.stack([i, j, k], axis=1)
    return pos, _lattice_bonds(index, gamma_int), index
