"""Result of one virtual crushing test: the record, F_f, σ_f = F_f/d² (Eq. IV.4), bonds and pieces.

Room: experiments, single-particle crushing (see :mod:`.single_crushing`). Holds the frozen
:class:`CrushingTestResult` with its ``summary()`` and ``plot(ax=None)``. May touch
:mod:`rockfill.records` and pandas; matplotlib only inside ``plot``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from rockfill.records import CrushingRecord

__all__ = ["CrushingTestResult"]


@dataclass(frozen=True)
class CrushingTestResult:
    """Outcome of one simulated crushing test.

    Attributes
    ----------
    record : CrushingRecord
        Top-platen force [N] against platen travel [m], ``origin="simulation"``.
    peak_force : float
        Failure force ``F_f`` [N] (``find_failure`` on the record).
    strength : float
        ``σ_f = F_f/d²`` [Pa] (Eq. IV.4, ``d`` = agglomerate.diameter).
    displacement_at_peak : float
        Platen travel at the peak [m].
    n_balls, n_bonds : int
        Balls and initial bonds.
    breaks : DataFrame
        One row per broken bond: ``step, time, mode, x, y, z`` (+ ``bond, i, j``).
    broken_at_peak : tuple of int
        ``(tensile, shear)`` bonds broken up to the peak.
    fragments : Fragments
        Connected components of the intact bonds at the end.
    crack_pieces : Fragments
        Pieces separated by the open cracks at the end
        (:func:`~rockfill.breakage.fragments.find_crack_pieces`).
    pieces_history : DataFrame
        ``step, travel, displacement, bond_pieces, crack_pieces, bond_largest, crack_largest``
        every ``run.pieces_every`` steps: main pieces (≥ 10 % of the volume) by both
        definitions and the largest piece's volume fraction.
    wall_time : float
        Seconds spent stepping (all sessions of a resumed run).
    steps : int
        Steps done.
    history : DataFrame
        ``step, time, travel, displacement, force, force_bottom, tensile, shear`` every
        ``record_every`` steps; ``travel`` [m] from the start position, ``displacement`` [m]
        from the seat (negative before it).
    dt : float
        Time step [s].
    rule : str
        Rule of ``find_failure`` that picked the peak.
    seat : float
        Platen travel at the seating load [m] (0 without one); the record starts there.
    seated : bool
        False if the seating load was not reached within ``seating.max_approach·d``.
    removed_balls : int
        Unsupported balls removed before the test (``seating.min_contacts``).
    n_touching : int
        Geometrically touching ball pairs of the agglomerate (``bonded_share = n_bonds/n_touching``).
    pole_balls : tuple
        ``(top, bottom)``: balls the platens touch first
        (:meth:`~rockfill.breakage.agglomerates.Agglomerate.pole_balls`), a flat facet or a
        single pole ball depending on where the carving sphere cuts the lattice.
    crack_plane : CrackPlane or None
        Plane of all broken bonds at the end (:func:`~rockfill.breakage.fragments.fit_crack_planes`
        with no pieces): ``axis_angle`` 0° is a vertical split along the loading axis (the
        Brazilian-like failure of thesis Fig. IV.14); None with fewer than 3 broken bonds.
    """

    record: CrushingRecord
    peak_force: float
    strength: float
    displacement_at_peak: float
    n_balls: int
    n_bonds: int
    breaks: pd.DataFrame
    broken_at_peak: tuple
    fragments: object
    wall_time: float
    steps: int
    history: pd.DataFrame = field(default=None, repr=False)
    dt: float = float("nan")
    rule: str = ""
    seat: float = 0.0
    seated: bool = True
    removed_balls: int = 0
    crack_pieces: object = field(default=None, repr=False)
    pieces_history: pd.DataFrame = field(default=None, repr=False)
    n_touching: int = 0
    crack_plane: object = field(default=None, repr=False)
    pole_balls: tuple = (0, 0)

    @property
    def bonded_share(self) -> float:
        """Initial bonds over geometrically touching pairs (1 for ``builder = "lattice"``; the
        ``"yade"`` network's share comes from YADE's rounding and varies with d_e)."""
        return self.n_bonds / self.n_touching if self.n_touching > 0 else float("nan")

    @property
    def failed(self) -> bool:
        """True if ``find_failure`` found a failure drop (not the end force of a run that never split)."""
        return self.rule != "global max"

    @property
    def main_pieces(self) -> tuple:
        """``(intact-bond pieces, crack pieces)`` holding ≥ 10 % of the ball volume each."""
        cp = self.crack_pieces
        return (int(self.fragments.main_pieces(0.1).size), int(cp.main_pieces(0.1).size) if cp is not None else -1)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall_time if self.wall_time > 0 else float("nan")

    def summary(self) -> dict:
        """Scalars of the result, JSON-ready."""
        return dict(peak_force=self.peak_force, strength=self.strength, displacement_at_peak=self.displacement_at_peak,
                    n_balls=self.n_balls, n_bonds=self.n_bonds, n_touching=self.n_touching,
                    top_layer_balls=int(self.pole_balls[0]), bottom_layer_balls=int(self.pole_balls[1]),
                    bonded_share=self.bonded_share, failed=self.failed, broken_tensile_at_peak=self.broken_at_peak[0],
                    broken_shear_at_peak=self.broken_at_peak[1],
                    broken_tensile_end=int((self.breaks["mode"] == "tensile").sum()),
                    broken_shear_end=int((self.breaks["mode"] == "shear").sum()),
                    n_fragments=self.fragments.n_fragments,
                    largest_fragments=[int(x) for x in self.fragments.ball_counts[:5]],
                    steps=self.steps, dt=self.dt, wall_time=self.wall_time, rule=self.rule, seat=self.seat,
                    seated=self.seated, removed_balls=self.removed_balls, main_pieces=self.main_pieces[0],
                    crack_main_pieces=self.main_pieces[1],
                    crack_axis_angle=self.crack_plane.axis_angle if self.crack_plane else float("nan"),
                    crack_axis_offset=self.crack_plane.axis_offset if self.crack_plane else float("nan"),
                    crack_thickness=self.crack_plane.thickness if self.crack_plane else float("nan"),
                    crack_largest_fraction=float(self.crack_pieces.volume_fractions[0])
                    if self.crack_pieces is not None else float("nan"))

    def plot(self, ax=None):
        """Force–displacement curve with the broken-bond counts on a second axis (Fig. IV.13)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        h = self.history
        ax.plot(h["displacement"] * 1e3, h["force"], "k-", label="force")
        ax.plot([self.displacement_at_peak * 1e3], [self.peak_force], "ro")
        ax.set_xlabel("displacement [mm]")
        ax.set_ylabel("force [N]")
        ax2 = ax.twinx()
        ax2.plot(h["displacement"] * 1e3, h["tensile"], "b--", label="tensile")
        ax2.plot(h["displacement"] * 1e3, h["shear"], "g:", label="shear")
        ax2.set_ylabel("broken bonds")
        ax2.legend(loc="upper left")
        ax.set_title(f"F_f = {self.peak_force:.0f} N, σ_f = {self.strength / 1e6:.2f} MPa "
                     f"({self.n_balls} balls, {self.n_bonds} bonds)")
        return ax
