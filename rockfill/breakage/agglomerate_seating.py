"""Seating rule of an agglomerate: balls touching fewer than three others are peeled off (SPEC C2).

Room: breakage, agglomerates (see :mod:`.agglomerates`). After flaws, a surface ball on two
supports rolls off a frictionless platen; the crushing test removes such balls first, by
geometric contacts, so the same for both builders and a no-op on every intact carved sphere.
May touch :mod:`.agglomerate_record`, numpy and :mod:`rockfill.errors`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rockfill.breakage.agglomerate_record import Agglomerate
from rockfill.errors import InputError

__all__ = ["drop_unsupported_balls", "find_unsupported_balls"]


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
