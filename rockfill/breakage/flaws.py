"""Internal flaws of an agglomerate: deleted balls (SPEC C1, thesis Ch. IV §3.3).

Two recipes of the thesis:

* random deletion of a *flaw volume ratio* — "the percentage of deleted balls" (§3.3.4;
  10 % in §3.3.1);
* ``n_flaws`` flaws of ``n`` balls — "a random distribution of flaw centroids is
  generated. Then the flaws are created by deleting (n − 1) balls in contact with each
  centroid ball" (§3.3.2–3.3.3).

Flaws never share a ball, so ``n_flaws·n`` balls are deleted (the thesis's 772 flaws of
3 balls delete 2316 of 6433 balls, its "36 %").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.breakage.agglomerates import Agglomerate
from rockfill.dem.portable import cube
from rockfill.errors import InputError


@dataclass(frozen=True)
class FlawResult:
    """An agglomerate with flaws and where they were.

    Attributes
    ----------
    agglomerate : Agglomerate
        The flawed agglomerate (deleted balls and their bonds removed, indices remapped).
    deleted : ndarray of int
        Deleted balls, as indices into the *intact* agglomerate, sorted.
    clusters : ndarray of int, shape (n_flaws, n)
        For cluster flaws: each row is one flaw, centre ball first (intact indices).
        For random deletion: shape (n_deleted, 1).
    requested_ratio : float
        Flaw volume ratio asked for (deleted ball volume / intact ball volume).
    ratio : float
        Flaw volume ratio obtained.
    seed : object
        The seed or generator state description used.
    """

    agglomerate: Agglomerate
    deleted: np.ndarray
    clusters: np.ndarray
    requested_ratio: float
    ratio: float
    seed: object = None

    @property
    def n_deleted(self) -> int:
        """Number of deleted balls."""
        return int(self.deleted.size)


def _rng(seed):
    if isinstance(seed, np.random.Generator):
        return seed, "Generator"
    return np.random.default_rng(seed), seed


def delete_volume_fraction(agglomerate: Agglomerate, ratio: float, *, seed=None) -> FlawResult:
    """Delete balls at random until their volume is ``ratio`` of the solid volume.

    Parameters
    ----------
    agglomerate : Agglomerate
        The intact agglomerate.
    ratio : float
        Flaw volume ratio in [0, 1) (0.10 in thesis §3.3.1).
    seed : int or numpy.random.Generator, optional
        Seed of the random choice.

    Returns
    -------
    FlawResult

    Notes
    -----
    Balls are taken in a random order and the prefix whose volume is closest to the
    request is deleted; for equal balls that is ``round(ratio·N)`` balls, so the deleted
    volume matches the request to within half a ball.

    Examples
    --------
    >>> from rockfill.breakage.agglomerates import build_agglomerate
    >>> res = delete_volume_fraction(build_agglomerate(7.76e-3, 0.75e-3), 0.10, seed=1)
    >>> res.n_deleted, res.agglomerate.n_balls
    (60, 543)
    """
    if not np.isfinite(ratio) or ratio < 0 or ratio >= 1:
        raise InputError("flaw volume ratio must be in [0, 1)", field="ratio", value=ratio,
                         allowed="0 <= ratio < 1")
    rng, label = _rng(seed)
    vol = 4.0 / 3.0 * np.pi * cube(agglomerate.radii)
    total = vol.sum()
    order = rng.permutation(agglomerate.n_balls)
    cum = np.concatenate([[0.0], np.cumsum(vol[order])])
    n_del = int(np.argmin(np.abs(cum - ratio * total)))
    deleted = np.sort(order[:n_del])
    return FlawResult(
        agglomerate=agglomerate.without_balls(deleted),
        deleted=deleted,
        clusters=deleted.reshape(-1, 1),
        requested_ratio=float(ratio),
        ratio=float(cum[n_del] / total),
        seed=label,
    )


def insert_flaws(agglomerate: Agglomerate, n_flaws: int, flaw_size: int, *, seed=None,
                 max_tries: int = 100) -> FlawResult:
    """Delete ``n_flaws`` flaws of ``flaw_size`` touching balls each.

    Parameters
    ----------
    agglomerate : Agglomerate
        The intact agglomerate.
    n_flaws : int
        Number of flaws (129, 257, 515, 772 in thesis §3.3.2).
    flaw_size : int
        Balls per flaw ``n`` (1 to 8 in thesis §3.3.3).
    seed : int or numpy.random.Generator, optional
        Seed of the random choice.
    max_tries : int
        Rounds of re-drawing centres that have too few free neighbours before giving up.

    Returns
    -------
    FlawResult

    Notes
    -----
    First ``n_flaws`` distinct centroid balls are drawn at random; then, centroid by
    centroid, ``n − 1`` of its touching neighbours (all at the nearest-neighbour distance
    of the lattice, so chosen at random among them) that are neither deleted nor another
    centroid are deleted with it. A centroid with too few free neighbours (surface, or
    crowded by earlier flaws) is replaced by a fresh random ball. Each flaw is thus the
    centre plus ``n − 1`` balls touching it: a contiguous cluster of ``n`` balls.

    Examples
    --------
    >>> from rockfill.breakage.agglomerates import build_agglomerate
    >>> res = insert_flaws(build_agglomerate(7.76e-3, 0.75e-3), 20, 3, seed=2)
    >>> res.clusters.shape, res.agglomerate.n_balls
    ((20, 3), 543)
    """
    n_balls = agglomerate.n_balls
    for name, v in (("n_flaws", n_flaws), ("flaw_size", flaw_size)):
        if int(v) != v or v < 1:
            raise InputError("must be a positive integer", field=name, value=v, allowed=">= 1")
    n_flaws, flaw_size = int(n_flaws), int(flaw_size)
    if n_flaws * flaw_size > n_balls:
        raise InputError("flaws would delete more balls than the agglomerate has",
                         field="n_flaws", value=n_flaws,
                         allowed=f"n_flaws*flaw_size <= {n_balls}")
    rng, label = _rng(seed)
    pairs = agglomerate.touching_pairs()
    # neighbour lists in CSR form
    both = np.concatenate([pairs, pairs[:, ::-1]])
    both = both[np.argsort(both[:, 0], kind="stable")]
    start = np.searchsorted(both[:, 0], np.arange(n_balls + 1))
    neigh = both[:, 1]

    taken = np.zeros(n_balls, dtype=bool)
    centres = rng.choice(n_balls, size=n_flaws, replace=False)
    taken[centres] = True
    clusters = []
    pending = list(centres)
    tries = 0
    while pending:
        retry = []
        for c in pending:
            nb = neigh[start[c]:start[c + 1]]
            free = nb[~taken[nb]]
            if free.size < flaw_size - 1:
                retry.append(c)
                continue
            pick = rng.choice(free, size=flaw_size - 1, replace=False)
            taken[pick] = True
            clusters.append(np.concatenate([[c], pick]))
        if not retry:
            break
        tries += 1
        # release the failed centres and draw replacements among the untouched balls
        taken[np.array(retry)] = False
        pool = np.nonzero(~taken)[0]
        if tries > max_tries or pool.size < len(retry):
            raise InputError(
                f"cannot place {n_flaws} flaws of {flaw_size} touching balls "
                f"({len(clusters)} placed)",
                field="n_flaws", value=n_flaws, allowed="fewer or smaller flaws",
            )
        pending = list(rng.choice(pool, size=len(retry), replace=False))
        taken[pending] = True
    clusters = np.array(clusters, dtype=np.int64).reshape(-1, flaw_size)
    deleted = np.sort(clusters.ravel())
    vol = 4.0 / 3.0 * np.pi * cube(agglomerate.radii)
    ratio = float(vol[deleted].sum() / vol.sum())
    return FlawResult(
        agglomerate=agglomerate.without_balls(deleted),
        deleted=deleted,
        clusters=clusters,
        requested_ratio=ratio,
        ratio=ratio,
        seed=label,
    )
