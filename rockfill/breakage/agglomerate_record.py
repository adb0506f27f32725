"""The agglomerate record: balls and bonds of one bonded particle (SPEC C1, thesis Ch. IV §3).

Room: breakage, agglomerates (see :mod:`.agglomerates`). Holds the frozen
:class:`Agglomerate` (counts, coordination, solid fraction, ball deletion, ``plot(ax=None)``)
and the geometric touching-pair test that its ``n_touching`` counts. May touch numpy, scipy
and :mod:`rockfill.errors`; matplotlib only inside ``plot``. Built by
:mod:`.agglomerate_builders`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree

from rockfill.errors import InputError

__all__ = ["Agglomerate"]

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

    def pole_balls(self, tol: float = 0.02) -> tuple[int, int]:
        """Balls the top and the bottom platen touch first: ``(top, bottom)``.

        Balls whose top (bottom) lies within ``tol·d_e`` of the highest top (lowest bottom)
        along z, the loading axis. Where the carving sphere cuts the lattice just above a
        layer the platen meets a flat facet of many balls, else one or a few pole balls.
        That geometry sets σ_f more than the ball count does: on the 0° lattice particle of
        Table IV.3 (to 6 % strain), 1516 balls with 7/14 pole balls failed at 6.8 MPa and
        1509 balls carved from a lattice shifted by 0.2 d_e (22/33 pole balls) had not
        failed at 22.2 MPa; 557 balls (19/11) failed at 22.3 MPa, 561 shifted ones (5/23)
        reached 15.0 MPa without failing (``agglomerate.lattice_offset``).

        Parameters
        ----------
        tol : float
            Tolerance as a fraction of the ball diameter (default 0.02).
        """
        if not np.isfinite(tol) or tol < 0:
            raise InputError("tolerance must be >= 0", source="Agglomerate.pole_balls", field="tol", value=tol,
                             allowed=">= 0 (fraction of d_e)")
        if self.n_balls == 0:
            return 0, 0
        top = self.positions[:, 2] + self.radii
        bot = self.positions[:, 2] - self.radii
        h = tol * self.ball_diameter
        return int(np.count_nonzero(top >= top.max() - h)), int(np.count_nonzero(bot <= bot.min() + h))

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


# ----------------------------------------------------------------------------- touching test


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
