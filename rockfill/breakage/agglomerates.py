"""Spherical agglomerates of bonded balls carved from a hexagonal close packing (SPEC C1).

A crushable particle of the bonded particle model (thesis Ch. IV §3) is a sphere of
diameter ``d`` filled with equal balls of diameter ``d_e`` on a hexagonal close packing
(HCP), the lattice tilted by 0°, 30°, 60° or 90° about a horizontal axis (Fig. IV.11;
loading is along ``z``). Two builders give the same balls and differ only in the bonds:

* :func:`build_agglomerate_yade` reproduces YADE 2023.02a bond for bond:
  ``pack.regularHexa(pack.inSphere(c, d/2), radius=d_e/2, gap)`` (same lattice formula,
  origin at the corner of the sphere's bounding box, same carving test) and the first-step
  bond test of ``Ig2_Sphere_Sphere_ScGeom`` + ``Ip2_JCFpmMat_JCFpmMat_JCFpmPhys``,
  ``(γ_int (R_A + R_B))² − |x_B − x_A|² ≥ 0`` evaluated in float64. With ``γ_int = 1`` the
  touching pairs of the lattice sit exactly on that threshold, so which of them bond is
  decided by rounding (15,728 of 35,782 pairs for the thesis's particle).
* :func:`build_agglomerate` bonds lattice-adjacent pairs found in integer index space,
  so the bond count is that of the lattice (12 per interior ball) whatever the rounding.

:func:`find_unsupported_balls` / :func:`drop_unsupported_balls` peel off the balls that touch
fewer than three others (after flaws, a surface ball on two supports rolls off a frictionless
platen): the seating rule of the crushing test, by geometric contacts, so the same for both
builders and a no-op on every intact carved sphere.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from math import sqrt

import numpy as np
from scipy.spatial import cKDTree

from rockfill.errors import InputError

#: orientations of Fig. IV.11 [deg]; any angle is accepted, these are the thesis's
THESIS_ORIENTATIONS = (0.0, 30.0, 60.0, 90.0)

# Relative tolerance of the geometric "touching" test (diagnostics, flaws): far below the
# HCP gap between first (a) and second (sqrt(2) a) neighbour distances.
_TOUCH_RTOL = 1e-6


def _frozen(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Agglomerate:
    """Balls and bonds of one agglomerate.

    Attributes
    ----------
    positions : ndarray, shape (N, 3)
        Ball centres [m].
    radii : ndarray, shape (N,)
        Ball radii [m].
    bonds : ndarray of int, shape (K, 2)
        Bonded ball pairs ``(i, j)`` with ``i < j``, sorted lexicographically.
    center : ndarray, shape (3,)
        Centre of the carving sphere [m].
    diameter : float
        Diameter of the carving sphere ``d`` [m] (YADE's ``inSphere`` radius is ``d/2``).
    ball_diameter : float
        Ball diameter ``d_e`` [m].
    orientation : float
        Tilt of the HCP layers from the horizontal [deg] (Fig. IV.11).
    axis : str
        Horizontal rotation axis, ``"x"`` or ``"y"``.
    builder : str
        ``"yade"`` or ``"lattice"``.
    gamma_int : float
        Interaction range coefficient used for the bonds (Eq. IV.11).
    n_touching : int
        Number of geometrically touching ball pairs (``|x_B − x_A| ≤ R_A + R_B`` within
        1e-6 relative), whether bonded or not.
    """

    positions: np.ndarray
    radii: np.ndarray
    bonds: np.ndarray
    center: np.ndarray
    diameter: float
    ball_diameter: float
    orientation: float = 0.0
    axis: str = "x"
    builder: str = "lattice"
    gamma_int: float = 1.0
    n_touching: int = 0
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "positions", _frozen(self.positions).reshape(-1, 3))
        object.__setattr__(self, "radii", _frozen(self.radii))
        object.__setattr__(self, "bonds", _frozen(self.bonds, dtype=np.int64).reshape(-1, 2))
        object.__setattr__(self, "center", _frozen(self.center))

    @property
    def n_balls(self) -> int:
        """Number of balls."""
        return int(self.positions.shape[0])

    @property
    def n_bonds(self) -> int:
        """Number of bonds."""
        return int(self.bonds.shape[0])

    @property
    def coordination(self) -> np.ndarray:
        """Bonds per ball, shape (N,)."""
        return np.bincount(self.bonds.ravel(), minlength=self.n_balls)

    @property
    def mean_coordination(self) -> float:
        """Mean number of bonds per ball, ``2K/N``."""
        return 2.0 * self.n_bonds / self.n_balls if self.n_balls else 0.0

    @property
    def solid_volume(self) -> float:
        """Total ball volume [m³]."""
        return float(np.sum(4.0 / 3.0 * np.pi * self.radii**3))

    @property
    def solid_fraction(self) -> float:
        """Ball volume over the volume of the carving sphere (≤ π/√18 ≈ 0.7405)."""
        return self.solid_volume / (np.pi / 6.0 * self.diameter**3)

    def touching_pairs(self, rtol: float = _TOUCH_RTOL) -> np.ndarray:
        """Pairs of balls in contact, bonded or not.

        Parameters
        ----------
        rtol : float
            Relative tolerance on ``R_A + R_B`` (default 1e-6).

        Returns
        -------
        ndarray of int, shape (P, 2)
            Pairs ``(i, j)``, ``i < j``, sorted.
        """
        return _touching_pairs(self.positions, self.radii, rtol)

    def without_balls(self, indices) -> Agglomerate:
        """A copy with some balls deleted and their bonds dropped (indices remapped).

        Parameters
        ----------
        indices : array_like of int
            Balls to delete (indices into this agglomerate).
        """
        idx = np.unique(np.asarray(indices, dtype=np.int64))
        if idx.size and (idx[0] < 0 or idx[-1] >= self.n_balls):
            bad = int(idx[0] if idx[0] < 0 else idx[-1])
            raise InputError("ball index out of range", field="indices", value=bad,
                             allowed=f"0..{self.n_balls - 1}")
        keep = np.ones(self.n_balls, dtype=bool)
        keep[idx] = False
        new_index = np.cumsum(keep) - 1
        bond_kept = keep[self.bonds[:, 0]] & keep[self.bonds[:, 1]]
        pos = self.positions[keep]
        rad = self.radii[keep]
        meta = {**self.meta, "deleted": int(self.meta.get("deleted", 0)) + int(idx.size)}
        if "lattice_index" in meta:
            meta["lattice_index"] = np.asarray(meta["lattice_index"])[keep]
        return replace(
            self,
            positions=pos,
            radii=rad,
            bonds=new_index[self.bonds[bond_kept]],
            n_touching=int(_touching_pairs(pos, rad, _TOUCH_RTOL).shape[0]),
            meta=meta,
        )

    def plot(self, ax=None, *, color_by="coordination"):
        """Scatter the ball centres in 3-D, coloured by bonds per ball.

        Parameters
        ----------
        ax : matplotlib 3-D Axes, optional
            Created if not given.
        color_by : {"coordination", "z"}
            Colour by bond count or by height.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            ax = plt.figure().add_subplot(projection="3d")
        c = self.coordination if color_by == "coordination" else self.positions[:, 2]
        p = self.positions * 1e3
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=c, s=4, cmap="viridis")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.set_title(
            f"{self.n_balls} balls, {self.n_bonds} bonds, "
            f"HCP {self.orientation:g}° ({self.builder})"
        )
        return ax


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
    t = np.deg2rad(orientation_deg)
    c, s = np.cos(t), np.sin(t)
    if axis == "x":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rotate_about(points, center, orientation, axis):
    if orientation == 0.0:
        return points
    return (points - center) @ _rotation(orientation, axis).T + center


def _touching_pairs(positions, radii, rtol):
    if positions.shape[0] < 2:
        return np.zeros((0, 2), dtype=np.int64)
    tree = cKDTree(positions)
    cand = tree.query_pairs(2.0 * radii.max() * (1.0 + rtol), output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    d = np.linalg.norm(positions[cand[:, 1]] - positions[cand[:, 0]], axis=1)
    keep = d <= (radii[cand[:, 0]] + radii[cand[:, 1]]) * (1.0 + rtol)
    b = np.sort(cand[keep], axis=1)
    return b[np.lexsort((b[:, 1], b[:, 0]))]


def bond_pairs_yade(positions, radii, gamma_int=1.0) -> np.ndarray:
    """Bonds that YADE's JCFPM creates at the first step (Eq. IV.11, as YADE evaluates it).

    A pair bonds iff ``(γ_int (R_A + R_B))² − |x_B − x_A|² ≥ 0`` in float64, the test of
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
    sq = (n[:, 0] * n[:, 0] + n[:, 1] * n[:, 1]) + n[:, 2] * n[:, 2]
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
    if origin == "yade":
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
        meta={"gap": float(gap), "origin": origin, "lattice_index": index},
    )


def find_unsupported_balls(agglomerate: Agglomerate, min_contacts: int = 3) -> np.ndarray:
    """Balls that touch fewer than ``min_contacts`` other balls, peeled off repeatedly.

    Parameters
    ----------
    agglomerate : Agglomerate
    min_contacts : int
        Fewest touching neighbours (bonded or not) a ball needs to stay (default 3; 0 or 1
        keep every ball that touches anything, 0 keeps all).

    Returns
    -------
    ndarray of int
        Indices of the unsupported balls, sorted.

    Notes
    -----
    Bonds carry no moment (Eq. IV.12–IV.15), so a surface ball resting on fewer than three
    balls has a rolling mode: pressed by a frictionless platen it rolls off at almost no force
    (a ball on two supports, over a flaw, under the apex of a coarse 0° HCP sphere). Three
    touching neighbours make a pocket that takes a push into the body. The test uses
    geometric contacts, not bonds, so it removes the same balls whichever builder made the
    bonds, and it removes none from an intact carved HCP sphere (every ball there touches at
    least three others). Removing a ball can leave a neighbour with too few contacts, hence
    the repetition.
    """
    k = int(min_contacts)
    if k != min_contacts or k < 0 or k > 12:
        raise InputError("min_contacts must be an integer in 0..12", field="min_contacts", value=min_contacts,
                         allowed="0..12")
    n = agglomerate.n_balls
    if k == 0 or n == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = agglomerate.touching_pairs()
    count = np.bincount(pairs.ravel(), minlength=n)
    alive = np.ones(n, dtype=bool)
    while True:
        drop = alive & (count < k)
        if not drop.any():
            break
        alive &= ~drop
        # each removed ball takes one contact from each of its neighbours still alive
        gone = drop[pairs[:, 0]] | drop[pairs[:, 1]]
        for col, other in ((0, 1), (1, 0)):
            sel = gone & drop[pairs[:, col]]
            np.subtract.at(count, pairs[sel, other], 1)
        pairs = pairs[~gone]
    return np.flatnonzero(~alive)


def drop_unsupported_balls(agglomerate: Agglomerate, min_contacts: int = 3) -> Agglomerate:
    """The agglomerate without the balls of :func:`find_unsupported_balls`.

    The removed count is added to ``meta["unsupported_removed"]``.
    """
    idx = find_unsupported_balls(agglomerate, min_contacts)
    if idx.size == 0:
        return agglomerate
    out = agglomerate.without_balls(idx)
    meta = {**out.meta, "unsupported_removed": int(agglomerate.meta.get("unsupported_removed", 0)) + int(idx.size)}
    return replace(out, meta=meta)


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
