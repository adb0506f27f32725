"""Fragments of a crushed agglomerate (SPEC B6, C2): two ways of cutting it into pieces.

* :func:`find_fragments` — connected components of the intact bonds: the groups of balls
  still held together by bonds. A ball with no intact bond is a fragment of one ball. This
  is what would fall apart if the platens were removed and nothing else held the balls.
* :func:`find_crack_pieces` — pieces separated by the crack surface, what a researcher sees
  in the thesis's pictures (Fig. IV.14A, "the agglomerate splits into two main pieces", with
  the tensile cracks drawn as the balls with broken bonds, Fig. IV.14C). A crack that has
  not yet cut the last bonds by 3 % strain still separates the particle visually; the
  intact-bond components then remain one piece.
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


def find_crack_pieces(positions, radii, bonds, intact, *, gap: float = 0.0) -> Fragments:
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
