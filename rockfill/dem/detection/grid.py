"""Verlet candidate lists from a multi-registration grid, rebuilt by a displacement criterion."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rockfill.dem.kernels import detect as K
from rockfill.dem.state import ContactList

_FACTORS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0)
# cost of one registration relative to one pair test. Measured with the staged pair test
# of detect.find_pairs (~1.5 ns a test, ~25-40 ns a registration with its sort and staging)
# on six packs (10k random and FCC, 20k with size ratios 3, 10, 60, a PBM-like mix of 600
# parents and 6000 fragments): 16 picks the fastest of the seven cell sizes in five and is
# within 11 % in the sixth; 2 (right for the older, slower test) was up to 48 % off.
_KAPPA = 16.0


def choose_cell_size(pos: np.ndarray, radius: np.ndarray, skin: float) -> float:
    """Cell size ``h`` [m] minimising ``tests + κ·registrations`` over ``h = f·(2 e_min)``.

    ``e_i = R_i + skin/2`` is the half size of a sphere's box (dem_algorithms.md §8.3).
    """
    ext = radius + 0.5 * skin
    wmin = 2.0 * float(ext.min())
    lo0 = (pos - ext[:, None]).min(axis=0)
    span = (pos + ext[:, None]).max(axis=0) - lo0
    best, best_h = math.inf, None
    for f in _FACTORS:
        h = f * wmin
        lo = lo0 - h
        dims = np.floor((span + 2 * h) / h).astype(np.int64) + 2
        if float(np.prod(dims.astype(float))) > 2.0 ** 60:
            continue
        bits = max(10, int(math.ceil(math.log2(8 * radius.shape[0] + 16))))
        regs, tests = K.grid_cost(pos, ext, lo, h, dims, bits)
        if regs < 0:
            continue
        cost = tests + _KAPPA * regs
        if cost < best:
            best, best_h = cost, h
        if h > span.max():
            break
    if best_h is None:
        best_h = 2.0 * float(ext.max())
    return best_h


def carry_history(old: ContactList, old_nj: int, new: ContactList, new_nj: int) -> None:
    """Copy the history of pairs present in both lists (matched by the key ``i·n_j + j``)."""
    if old.m == 0 or new.m == 0:
        return
    # the fields of ContactList.history_fields(), in one compiled merge pass
    K.carry_contact_history(old.i, old.j, old_nj, new.i, new.j, new_nj, old.real, old.params, old.normal, old.fs_el,
                            new.real, new.params, new.normal, new.fs_el)


def remap_contacts(c: ContactList, old_to_new: np.ndarray, map_j: bool) -> ContactList:
    """Rename bodies after spheres were removed/reordered; pairs with a removed body go."""
    i = old_to_new[c.i]
    j = old_to_new[c.j] if map_j else c.j
    keep = (i >= 0) & (j >= 0)
    a = np.minimum(i, j) if map_j else i
    b = np.maximum(i, j) if map_j else j
    a, b = a[keep], b[keep]
    swapped = (i > j)[keep] if map_j else np.zeros(a.shape[0], bool)
    out = ContactList.allocate(a, b)
    for name in out.all_fields():
        getattr(out, name)[:] = getattr(c, name)[keep]
    if swapped.any():
        # i and j exchanged: vectors that point from i to j or act on j change sign
        for name in ("normal", "fs_el", "force"):
            getattr(out, name)[swapped] *= -1.0
    key = out.i * max(1, int(old_to_new.max()) + 1) + out.j
    order = np.argsort(key, kind="stable")
    return ContactList(**{k: np.ascontiguousarray(v[order]) for k, v in out.arrays().items()})


@dataclass
class GridDetector:
    """Sphere–sphere and sphere–wall candidate lists with a Verlet skin.

    Parameters
    ----------
    skin : float
        Extra gap [m] within which pairs are kept in the list. A rebuild runs when a sphere
        has moved more than ``skin/2`` (or a wall and a sphere together more than ``skin``)
        since the last one, and after spheres are added or removed.
    cell_size : float or None
        Fixed grid cell [m]; ``None`` picks it from the size distribution.
    """

    skin: float
    cell_size: float | None = None
    retune_every: int = 50
    h: float = 0.0
    builds: int = 0
    _n_at_tune: int = -1

    def pairs(self, pos, radius):
        if self.cell_size is not None:
            self.h = self.cell_size
        elif self.h == 0.0 or self._n_at_tune != pos.shape[0] or self.builds % self.retune_every == 0:
            self.h = choose_cell_size(pos, radius, self.skin)
            self._n_at_tune = pos.shape[0]
        self.builds += 1
        return K.find_pairs(pos, radius, self.skin, self.h)

    def state(self) -> dict:
        return dict(skin=self.skin, h=self.h, builds=self.builds, n_at_tune=self._n_at_tune,
                    cell_size=-1.0 if self.cell_size is None else self.cell_size, retune_every=self.retune_every)

    @classmethod
    def from_state(cls, d: dict) -> "GridDetector":
        cs = float(d["cell_size"])
        g = cls(float(d["skin"]), None if cs < 0 else cs, int(d["retune_every"]))
        g.h = float(d["h"])
        g.builds = int(d["builds"])
        g._n_at_tune = int(d["n_at_tune"])
        return g
