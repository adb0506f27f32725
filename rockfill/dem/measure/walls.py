"""Total force on each wall from its sphere contacts.

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds :func:`sum_wall_forces` (walls encoded as ``j = −1 − k``). May touch :mod:`._validate`.
"""

from __future__ import annotations

import numpy as np

from rockfill.dem.measure._validate import _count_iv, _float_array, _index_array
from rockfill.errors import InputError

__all__ = ["sum_wall_forces"]


def sum_wall_forces(j, forces, n_walls) -> np.ndarray:
    """Total force ON each wall from its sphere contacts [N].

    Parameters
    ----------
    j : array_like (M,) int
        Second body of each contact; wall ``k`` is encoded as ``j = −1 − k``.
    forces : array_like (M, 3)
        Force on the sphere ``i`` [N]; the wall gets the opposite.
    n_walls : int
        Number of walls.

    Returns
    -------
    ndarray (n_walls, 3)
    """
    n_walls = _count_iv(n_walls)
    j = _index_array(j, "j", None, "sum_wall_forces")
    f = _float_array(forces, "forces", (3,), "sum_wall_forces")
    if f.shape[0] != j.shape[0]:
        raise InputError("forces must have one row per contact", field="forces",
                         value=f.shape[0], allowed=str(j.shape[0]))
    wall = j < 0
    k = -1 - j[wall]
    if (k >= n_walls).any():
        raise InputError("wall index out of range", field="j", value=int(j[wall][k >= n_walls][0]),
                         allowed=f"-1..-{n_walls}")
    out = np.zeros((n_walls, 3))
    np.add.at(out, k, -f[wall])
    return out
