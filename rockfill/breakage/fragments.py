"""Fragments of a crushed agglomerate (SPEC B6, C2): two ways of cutting it into pieces.

* :func:`find_fragments` — connected components of the intact bonds: the groups of balls
  still held together by bonds. A ball with no intact bond is a fragment of one ball. This
  is what would fall apart if the platens were removed and nothing else held the balls.
* :func:`find_crack_pieces` — pieces separated by the crack surface, what a researcher sees
  in the thesis's pictures (Fig. IV.14A, "the agglomerate splits into two main pieces", with
  the tensile cracks drawn as the balls with broken bonds, Fig. IV.14C). A crack that has
  not yet cut the last bonds by 3 % strain still separates the particle visually; the
  intact-bond components then remain one piece. A part held to the rest by a single intact
  bond is cut off too (``cut_hinges``): a JCFPM bond carries no moment, so it is a pivot.
* :func:`fit_crack_planes` — the plane of the broken bonds between two pieces (or of all of
  them): its angle to the loading axis says whether the split is the vertical, Brazilian-like
  plane through the platen contacts.

Opening threshold: a broken bond is part of an open crack when its balls no longer touch
(``gap = 0``). On the YADE-compatible Table IV.3 particles the pieces found do not change
between gap = 0 and gap = 0.05 d_e (median opening of the broken bonds 2–45 % of d_e by 3 %
strain), so the result does not hang on the threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from rockfill.errors import InputError


@dataclass(frozen=True)
class Fragments:
    """Pieces of an agglomerate, largest first.

    Attributes
    ----------
    labels : ndarray of int, shape (N,)
        Fragment of each ball; 0 is the largest fragment.
    ball_counts : ndarray of int, shape (F,)
        Balls per fragment, in fragment order.
    volumes : ndarray, shape (F,)
        Ball volume per fragment [m³].
    diameters : ndarray, shape (F,)
        Equivalent diameter ``(6V/π)^(1/3)`` [m].
    total_volume : float
        Volume of all balls [m³].
    """

    labels: np.ndarray
    ball_counts: np.ndarray
    volumes: np.ndarray
    diameters: np.ndarray
    total_volume: float

    @property
    def n_fragments(self) -> int:
        """Number of fragments (single balls included)."""
        return int(self.ball_counts.size)

    @property
    def volume_fractions(self) -> np.ndarray:
        """Fragment volume over total ball volume."""
        return self.volumes / self.total_volume

    def main_pieces(self, min_fraction: float = 0.1) -> np.ndarray:
        """Indices of the fragments holding at least ``min_fraction`` of the volume.

        Parameters
        ----------
        min_fraction : float
            Threshold on the volume fraction, in (0, 1] (default 0.1).
        """
        if not np.isfinite(min_fraction) or not 0 < min_fraction <= 1:
            raise InputError("main-piece threshold must be in (0, 1]", field="min_fraction",
                             value=min_fraction, allowed="0 < min_fraction <= 1")
        return np.nonzero(self.volume_fractions >= min_fraction)[0]

    def plot(self, ax=None, *, top: int = 20):
        """Bar chart of the volume fractions of the largest fragments."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        n = min(top, self.n_fragments)
        ax.bar(np.arange(1, n + 1), self.volume_fractions[:n])
        ax.set_xlabel("fragment rank")
        ax.set_ylabel("volume fraction")
        ax.set_title(f"{self.n_fragments} fragments")
        return ax


def find_fragments(radii, bonds, intact=None) -> Fragments:
    """Connected components of the intact bonds.

    Parameters
    ----------
    radii : array_like, shape (N,)
        Ball radii [m].
    bonds : array_like of int, shape (K, 2)
        Bonded pairs.
    intact : array_like of bool, shape (K,), optional
        Which bonds still hold (default: all).

    Returns
    -------
    Fragments
        Sorted by volume, largest first (ties: the fragment holding the lowest ball
        index first).

    Examples
    --------
    >>> f = find_fragments([1.0, 1.0, 1.0], [[0, 1], [1, 2]], intact=[True, False])
    >>> f.ball_counts.tolist(), f.labels.tolist()
    ([2, 1], [0, 0, 1])
    """
    r = np.asarray(radii, dtype=float)
    if r.ndim != 1 or r.size == 0:
        raise InputError("radii must be a non-empty 1-D array", field="radii", value=r.shape)
    if not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise InputError("radii must be positive and finite [m]", field="radii",
                         value=float(r[~(np.isfinite(r) & (r > 0))][0]), allowed="> 0")
    n = r.size
    b = np.asarray(bonds, dtype=np.int64).reshape(-1, 2)
    if b.size and (b.min() < 0 or b.max() >= n):
        raise InputError("bond refers to a missing ball", field="bonds",
                         value=int(b.min() if b.min() < 0 else b.max()), allowed=f"0..{n - 1}")
    if intact is not None:
        m = np.asarray(intact, dtype=bool).ravel()
        if m.size != b.shape[0]:
            raise InputError("intact mask must have one entry per bond", field="intact",
                             value=m.size, allowed=str(b.shape[0]))
        b = b[m]
    return _fragments_from_labels(_components(n, b), r)


def _components(n, pairs):
    g = coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def _fragments_from_labels(raw, r) -> Fragments:
    n = r.size
    vol_ball = 4.0 / 3.0 * np.pi * r**3
    counts = np.bincount(raw)
    vols = np.bincount(raw, weights=vol_ball)
    first = np.full(counts.size, n)
    np.minimum.at(first, raw, np.arange(n))
    order = np.lexsort((first, -vols))
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    vols = vols[order]
    return Fragments(
        labels=rank[raw],
        ball_counts=counts[order],
        volumes=vols,
        diameters=np.cbrt(6.0 * vols / np.pi),
        total_volume=float(vol_ball.sum()),
    )


def count_main_pieces(radii, bonds, intact=None, *, min_fraction: float = 0.1) -> int:
    """Number of fragments holding at least ``min_fraction`` of the ball volume."""
    return int(find_fragments(radii, bonds, intact).main_pieces(min_fraction).size)


def find_bridges(n: int, pairs) -> np.ndarray:
    """Which edges of an undirected graph are bridges (their removal disconnects it).

    Parameters
    ----------
    n : int
        Number of nodes.
    pairs : array_like of int, shape (K, 2)
        Edges; a repeated pair is two edges (neither is a bridge).

    Returns
    -------
    ndarray of bool, shape (K,)

    Notes
    -----
    Tarjan's low-link test, iterative (no recursion limit): edge (u, v) of the depth-first
    tree is a bridge when ``low[v] > order[u]``. O(n + K).
    """
    e = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    k = e.shape[0]
    out = np.zeros(k, dtype=bool)
    if k == 0:
        return out
    ends = np.concatenate([e[:, 0], e[:, 1]])
    other = np.concatenate([e[:, 1], e[:, 0]])
    eid = np.concatenate([np.arange(k), np.arange(k)])
    order_ = np.argsort(ends, kind="stable")
    nbr, ids = other[order_].tolist(), eid[order_].tolist()
    start = np.searchsorted(ends[order_], np.arange(n + 1)).tolist()
    disc = [-1] * n
    low = [0] * n
    t = 0
    for root in range(n):
        if disc[root] >= 0 or start[root] == start[root + 1]:
            continue
        disc[root] = low[root] = t
        t += 1
        stack = [(root, -1, start[root])]
        while stack:
            u, via, pos = stack[-1]
            if pos < start[u + 1]:
                stack[-1] = (u, via, pos + 1)
                v, ed = nbr[pos], ids[pos]
                if ed == via:
                    continue
                if disc[v] < 0:
                    disc[v] = low[v] = t
                    t += 1
                    stack.append((v, ed, start[v]))
                elif disc[v] < low[u]:
                    low[u] = disc[v]
            else:
                stack.pop()
                if stack:
                    w = stack[-1][0]
                    if low[u] < low[w]:
                        low[w] = low[u]
                    if low[u] > disc[w]:
                        out[via] = True
    return out


def find_crack_pieces(positions, radii, bonds, intact, *, gap: float = 0.0, cut_hinges: bool = True) -> Fragments:
    """Pieces of an agglomerate separated by its open cracks.

    Parameters
    ----------
    positions : array_like, shape (N, 3)
        Current ball centres [m].
    radii : array_like, shape (N,)
        Ball radii [m].
    bonds : array_like of int, shape (K, 2)
        All bonds of the agglomerate, broken or not.
    intact : array_like of bool, shape (K,)
        Which bonds still hold.
    gap : float
        Surface separation [m] beyond which a broken bond counts as an open crack
        (default 0: the two balls no longer touch).
    cut_hinges : bool
        A part joined to the rest by one intact bond only (a bridge of the intact-bond graph)
        is a piece of its own (default True): a JCFPM bond carries no moment, so one bond is
        a pivot about which the part turns away, not a joint (the 603-ball particle opens
        its split plane about a single bond at the bottom platen).

    Returns
    -------
    Fragments
        Largest first, as :func:`find_fragments`.

    Notes
    -----
    The crack surface is made of the broken bonds whose balls have separated by more than
    ``gap`` (a bond broken in shear whose balls are still pressed together is a closed
    crack and does not cut). The balls on the crack (at least one open broken bond: the
    "deep blue balls" of thesis Fig. IV.14C) are set aside; the intact-bond components of
    the remaining balls are the pieces' cores; each crack ball then joins the core it reaches
    first through intact bonds (fewest bonds; ties to the larger core). Crack balls that
    reach no core keep their own intact-bond components. So an uncracked ligament joins two
    halves, but a crack band one ball thick across the particle cuts it, bonds or not.
    Every piece of :func:`find_fragments` is the union of pieces found here.
    """
    r = np.asarray(radii, dtype=float)
    base = find_fragments(r, bonds, intact)  # validates radii, bonds, intact
    n = r.size
    p = np.asarray(positions, dtype=float)
    if p.shape != (n, 3) or not np.all(np.isfinite(p)):
        raise InputError("positions must be finite, one row of 3 per ball", field="positions", value=p.shape,
                         allowed=f"({n}, 3)")
    if not np.isfinite(gap) or gap < 0:
        raise InputError("crack opening gap must be >= 0 [m]", field="gap", value=gap, allowed=">= 0")
    b = np.asarray(bonds, dtype=np.int64).reshape(-1, 2)
    ok = np.asarray(intact, dtype=bool).ravel()
    sep = np.linalg.norm(p[b[:, 1]] - p[b[:, 0]], axis=1) - (r[b[:, 0]] + r[b[:, 1]])
    open_ = ~ok & (sep > gap)
    cracked = np.zeros(n, dtype=bool)
    cracked[b[open_].ravel()] = True
    if not cracked.any():
        return base
    held = b[ok]
    if cut_hinges:
        hinge = find_bridges(n, held)
        held = held[~hinge]
    core_pairs = held[~cracked[held[:, 0]] & ~cracked[held[:, 1]]]
    raw = _components(n, core_pairs)
    # cores ranked by size so that a tie goes to the larger one
    sizes = np.bincount(raw[~cracked], minlength=raw.max() + 1)
    rank = np.empty(sizes.size, dtype=np.int64)
    rank[np.lexsort((np.arange(sizes.size), -sizes))] = np.arange(sizes.size)
    big = np.iinfo(np.int64).max
    label = np.where(cracked, big, rank[raw])
    while True:
        # one bond further out from the cores per pass
        li, lj = label[held[:, 0]], label[held[:, 1]]
        new = label.copy()
        np.minimum.at(new, held[:, 0], np.where(li == big, lj, big))
        np.minimum.at(new, held[:, 1], np.where(lj == big, li, big))
        if np.array_equal(new, label):
            break
        label = new
    lost = label == big
    if lost.any():
        sub = held[lost[held[:, 0]] & lost[held[:, 1]]]
        own = _components(n, sub)
        label[lost] = sizes.size + own[lost]
    _, dense = np.unique(label, return_inverse=True)
    return _fragments_from_labels(dense.ravel(), r)


@dataclass(frozen=True)
class CrackPlane:
    """The crack surface between two pieces, fitted as a plane.

    Attributes
    ----------
    pieces : tuple of int
        The two pieces it separates (labels of the :class:`Fragments` it was fitted on).
    n_bonds : int
        Broken bonds joining the two pieces (the points fitted).
    point : ndarray, shape (3,)
        Centroid of the bond midpoints [m].
    normal : ndarray, shape (3,)
        Unit normal of the least-squares plane.
    axis_angle : float
        Angle between the plane and the loading axis [deg]: 0 = the plane contains the
        axis direction (a vertical split), 90 = the plane is normal to it.
    axis_offset : float
        Distance from the plane to the loading line through ``center`` [m], measured
        where the line crosses the plane's height, i.e. ``|n·(c − p)|`` projected off the axis.
    thickness : float
        RMS distance of the bond midpoints from the plane [m] (flatness of the crack).
    """

    pieces: tuple
    n_bonds: int
    point: np.ndarray
    normal: np.ndarray
    axis_angle: float
    axis_offset: float
    thickness: float


def fit_crack_planes(positions, bonds, intact, labels=None, *, pieces=None, axis=(0.0, 0.0, 1.0),
                     center=None, min_bonds: int = 3, bond_points=None) -> list:
    """Planes of the broken bonds between pairs of pieces (thesis Fig. IV.14A: the split plane).

    Parameters
    ----------
    positions : array_like, shape (N, 3)
        Ball centres [m] (where the bond midpoints are taken).
    bonds : array_like of int, shape (K, 2)
        All bonds, broken or not.
    intact : array_like of bool, shape (K,)
        Which bonds still hold.
    labels : array_like of int, shape (N,), optional
        Piece of each ball (``Fragments.labels``). None: every broken bond is one crack
        surface, fitted as one plane with ``pieces = (0, 0)`` (a crack that has not yet cut
        the particle in two).
    pieces : sequence of int, optional
        Pieces whose mutual interfaces are fitted (default: every piece).
    axis : array_like, shape (3,)
        Loading direction (default z).
    center : array_like, shape (3,), optional
        A point of the loading line [m] (default: mean ball position).
    min_bonds : int
        Interfaces with fewer broken bonds are skipped (default 3).
    bond_points : array_like, shape (K, 3), optional
        Where each bond sits [m] (e.g. the engine's break positions, which a ball thrown off
        after its break does not move); default: midpoints of ``positions``.

    Returns
    -------
    list of CrackPlane
        One per pair of pieces with at least ``min_bonds`` broken bonds between them,
        most bonds first.

    Notes
    -----
    A Brazilian-like split of a sphere between platens (thesis Ch. IV §3.3) shows as a plane
    with ``axis_angle`` near 0 and ``axis_offset`` small against the radius. The normal is the
    eigenvector of the smallest eigenvalue of the midpoints' covariance.
    """
    p = np.asarray(positions, dtype=float)
    b = np.asarray(bonds, dtype=np.int64).reshape(-1, 2)
    ok = np.asarray(intact, dtype=bool).ravel()
    lab = np.zeros(p.shape[0] if p.ndim == 2 else 0, np.int64) if labels is None else \
        np.asarray(labels, dtype=np.int64).ravel()
    if p.ndim != 2 or p.shape[1] != 3 or lab.size != p.shape[0]:
        raise InputError("positions (N, 3) and labels (N,) must describe the same balls", field="labels",
                         value=lab.size, allowed=str(p.shape[0]))
    if ok.size != b.shape[0]:
        raise InputError("intact mask must have one entry per bond", field="intact", value=ok.size,
                         allowed=str(b.shape[0]))
    ax = np.asarray(axis, dtype=float)
    if ax.shape != (3,) or not np.linalg.norm(ax) > 0:
        raise InputError("loading axis must be a non-zero 3-vector", field="axis", value=str(axis))
    ax = ax / np.linalg.norm(ax)
    c = p.mean(axis=0) if center is None else np.asarray(center, dtype=float)
    la, lb = lab[b[:, 0]], lab[b[:, 1]]
    cut = ~ok & ((la != lb) | (labels is None))
    if pieces is not None:
        keep = np.isin(la, list(pieces)) & np.isin(lb, list(pieces))
        cut &= keep
    lo, hi = np.minimum(la, lb)[cut], np.maximum(la, lb)[cut]
    if bond_points is None:
        mid = 0.5 * (p[b[cut, 0]] + p[b[cut, 1]])
    else:
        bp = np.asarray(bond_points, dtype=float)
        if bp.shape != (b.shape[0], 3):
            raise InputError("bond_points must be one row of 3 per bond", field="bond_points", value=bp.shape,
                             allowed=f"({b.shape[0]}, 3)")
        mid = bp[cut]
    out = []
    for u, v in {(int(x), int(y)) for x, y in zip(lo, hi)}:
        m = mid[(lo == u) & (hi == v)]
        if m.shape[0] < max(3, int(min_bonds)):
            continue
        pt = m.mean(axis=0)
        w, vec = np.linalg.eigh(np.cov((m - pt).T))
        n = vec[:, 0]
        ang = float(np.degrees(np.arcsin(min(1.0, abs(float(n @ ax))))))
        # the loading line c + s·ax meets the plane's height at the foot nearest pt
        foot = c + ((pt - c) @ ax) * ax
        out.append(CrackPlane(pieces=(u, v), n_bonds=int(m.shape[0]), point=pt, normal=n, axis_angle=ang,
                              axis_offset=float(abs((foot - pt) @ n)), thickness=float(np.sqrt(max(w[0], 0.0)))))
    out.sort(key=lambda cp: -cp.n_bonds)
    return out
