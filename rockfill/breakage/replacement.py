"""Geometry of breakage by replacement: a broken sphere becomes two (SPEC C5, thesis Ch. V §3.2).

Fig. V.7: the parent (a) is replaced by two equally sized fragments (b), rotated so that
the line joining their centres lies along the parent's minor principal stress, then
expanded "in a few steps" to the size that holds the parent's mass (expanding-fragment
method, Ben-Nun & Einav 2008; Zhou et al. 2020). This module computes where the fragments
go and how their radius grows; moving them, updating mass and inertia and the reduced
timestep belong to the engine.

Choices where the thesis gives no number:

* initial placement: radius ``R/2`` at ``c ± (R/2) n``: the two largest equal spheres that
  fit inside the parent side by side (they touch each other and the parent's surface);
  ``initial_fraction`` changes it, and ``initial_fraction = 2^(−1/3)`` is the overlap
  method of McDowell & de Bono (2013) (centres at ``± 0.206 R``);
* expansion: radius linear in the step number from the initial to the final radius
  ``R·2^(−1/3)`` over ``n_steps`` steps (or linear in volume).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.dem.portable import cbrt, cube, eigh_sym3
from rockfill.errors import InputError

#: fragment/parent radius ratio of a binary split with mass conserved, 2^(−1/3) ≈ 0.794
FRAGMENT_RATIO = 2.0 ** (-1.0 / 3.0)

#: comminution limit over d50 of the initial sample (Ch. V §4)
D_LIMIT_FACTOR = 0.015


def comminution_limit(d50: float, factor: float = D_LIMIT_FACTOR) -> float:
    """Smallest particle size of the PBM, ``d_limit = 0.015·d50`` [m].

    Parameters
    ----------
    d50 : float
        Median diameter of the *initial* sample [m].
    factor : float
        0.015 in the thesis (Zhou et al. 2020 used 0.015·d_M; McDowell & de Bono
        0.04·d_M; Ciantia et al. 0.25·d50).
    """
    for name, v in (("d50", d50), ("factor", factor)):
        if not np.isfinite(v) or v <= 0:
            raise InputError("must be positive and finite", field=name, value=v, allowed="> 0")
    return float(factor * d50)


def minor_principal_axis(stress, *, tension_positive: bool = True) -> np.ndarray:
    """Unit direction of the minor (least compressive) principal stress.

    Parameters
    ----------
    stress : array_like, shape (3, 3) or (N, 3, 3)
        Average stress tensor(s) [Pa] (Eq. V.1); its symmetric part is used.
    tension_positive : bool
        True if compression is negative (Eq. V.1 with the force on the particle).

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
        Unit vectors (sign arbitrary; for a repeated minor eigenvalue any vector of the
        eigenspace that :func:`~rockfill.dem.portable.eigh_sym3` returns).
    """
    s = np.asarray(stress, dtype=float)
    single = s.ndim == 2
    s = s.reshape(-1, 3, 3)
    if not np.all(np.isfinite(s)):
        raise InputError("stress tensor is not finite", field="stress", allowed="finite")
    _, vec = eigh_sym3(0.5 * (s + np.swapaxes(s, 1, 2)))
    # eigh sorts ascending; the least compressive is the algebraically largest when
    # tension is positive, the smallest when compression is positive
    axis = vec[:, :, 2] if tension_positive else vec[:, :, 0]
    return axis[0] if single else axis


@dataclass(frozen=True)
class Split:
    """Two fragments per broken parent.

    Attributes
    ----------
    parent_centers : ndarray, shape (B, 3)
        [m].
    parent_radii : ndarray, shape (B,)
        [m].
    axes : ndarray, shape (B, 3)
        Unit vectors joining the fragment centres (minor principal stress).
    centers : ndarray, shape (B, 2, 3)
        Fragment centres at insertion [m].
    initial_radii : ndarray, shape (B,)
        Fragment radius at insertion [m].
    final_radii : ndarray, shape (B,)
        Fragment radius once expanded, ``R·2^(−1/3)`` [m]: two of them hold the parent's
        volume.
    """

    parent_centers: np.ndarray
    parent_radii: np.ndarray
    axes: np.ndarray
    centers: np.ndarray
    initial_radii: np.ndarray
    final_radii: np.ndarray

    @property
    def n_parents(self) -> int:
        """Number of broken parents."""
        return int(self.parent_radii.size)

    def radius_schedule(self, n_steps: int, law: str = "radius") -> np.ndarray:
        """Fragment radii after each expansion step, shape (n_steps, B) [m].

        See :func:`expansion_radii`.
        """
        return expansion_radii(self.initial_radii, self.final_radii, n_steps, law)

    def plot(self, ax=None, *, index: int = 0):
        """Draw parent ``index`` and its fragments (initial and final) in the plane
        containing the split axis and ``z`` (or ``x`` if the axis is vertical)."""
        import matplotlib.pyplot as plt
        from matplotlib.patches import Circle

        if ax is None:
            _, ax = plt.subplots()
        n = self.axes[index]
        up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e2 = up - n * np.dot(up, n)
        e2 /= np.linalg.norm(e2)
        c0 = self.parent_centers[index]

        def uv(x):
            return np.dot(x - c0, n) * 1e3, np.dot(x - c0, e2) * 1e3

        ax.add_patch(Circle((0, 0), self.parent_radii[index] * 1e3, fill=False, lw=2,
                            label="parent"))
        for k in range(2):
            xy = uv(self.centers[index, k])
            ax.add_patch(Circle(xy, self.initial_radii[index] * 1e3, fill=False, ls="-",
                                color="C0", label="initial" if k == 0 else None))
            ax.add_patch(Circle(xy, self.final_radii[index] * 1e3, fill=False, ls="--",
                                color="C1", label="expanded" if k == 0 else None))
        lim = 1.6 * self.parent_radii[index] * 1e3
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("along minor principal axis [mm]")
        ax.legend()
        return ax


def split_particles(centers, radii, axes, *, initial_fraction: float = 0.5) -> Split:
    """Place two equal fragments for each broken sphere (Fig. V.7).

    Parameters
    ----------
    centers : array_like, shape (3,) or (B, 3)
        Parent centres [m].
    radii : float or array_like, shape (B,)
        Parent radii ``R`` [m].
    axes : array_like, shape (3,) or (B, 3)
        Minor principal stress directions (any length > 0; normalised here), e.g. from
        :func:`minor_principal_axis`.
    initial_fraction : float
        Initial fragment radius over ``R``, in (0, 2^(−1/3)]; centres at
        ``c ± (R − r_0) n`` so the fragments lie inside the parent.

    Returns
    -------
    Split

    Notes
    -----
    Mass: ``2·(4/3)π (R 2^(−1/3))³ = (4/3)π R³`` (Ch. V §3.2: "expanded ... to guarantee the
    mass conservation").

    Examples
    --------
    >>> s = split_particles([0, 0, 0], 1e-3, [1, 0, 0])
    >>> s.centers[0].tolist(), float(s.initial_radii[0])
    ([[-0.0005, 0.0, 0.0], [0.0005, 0.0, 0.0]], 0.0005)
    """
    c = np.atleast_2d(np.asarray(centers, dtype=float))
    r = np.atleast_1d(np.asarray(radii, dtype=float))
    n = np.atleast_2d(np.asarray(axes, dtype=float))
    if c.shape[1:] != (3,) or n.shape[1:] != (3,):
        raise InputError("centers and axes need 3 coordinates", field="centers",
                         value=(c.shape, n.shape))
    if not (c.shape[0] == r.size == n.shape[0]):
        raise InputError("one centre, radius and axis per parent", field="radii",
                         value=(c.shape[0], r.size, n.shape[0]))
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(n))):
        raise InputError("centers and axes must be finite", field="centers", allowed="finite")
    if not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise InputError("parent radius must be > 0 [m]", field="radii",
                         value=float(r[~(np.isfinite(r) & (r > 0))][0]), allowed="> 0")
    if not np.isfinite(initial_fraction) or not 0 < initial_fraction <= FRAGMENT_RATIO:
        raise InputError("initial fragment radius fraction out of range",
                         field="initial_fraction", value=initial_fraction,
                         allowed=f"0 < f <= 2^(-1/3) = {FRAGMENT_RATIO:.4f}")
    length = np.linalg.norm(n, axis=1)
    if np.any(length == 0):
        raise InputError("split axis has zero length", field="axes", value=0.0, allowed="!= 0")
    n = n / length[:, None]
    r0 = initial_fraction * r
    off = (r - r0)[:, None] * n
    return Split(
        parent_centers=c,
        parent_radii=r,
        axes=n,
        centers=np.stack([c - off, c + off], axis=1),
        initial_radii=r0,
        final_radii=r * FRAGMENT_RATIO,
    )


def expansion_radii(initial, final, n_steps: int, law: str = "radius") -> np.ndarray:
    """Radii of expanding fragments after each of ``n_steps`` steps [m].

    Parameters
    ----------
    initial, final : float or array_like
        Radii at insertion and at full size [m], ``initial ≤ final``.
    n_steps : int
        Expansion steps (≥ 1); the last step reaches ``final`` exactly.
    law : {"radius", "volume"}
        Grow the radius, or the volume ``r³``, linearly with the step number.

    Returns
    -------
    ndarray, shape (n_steps,) + shape of the radii

    Notes
    -----
    The thesis says "expanded in a few steps" (Ch. V §3.2) and gives no schedule.
    """
    r0 = np.asarray(initial, dtype=float)
    r1 = np.asarray(final, dtype=float)
    if int(n_steps) != n_steps or n_steps < 1:
        raise InputError("n_steps must be a positive integer", field="n_steps", value=n_steps,
                         allowed=">= 1")
    if np.any(~np.isfinite(r0)) or np.any(r0 <= 0) or np.any(r1 < r0):
        raise InputError("need 0 < initial <= final radius", field="initial", value=initial)
    t = (np.arange(1, int(n_steps) + 1) / int(n_steps)).reshape((-1,) + (1,) * r0.ndim)
    if law == "radius":
        out = r0 + (r1 - r0) * t
    elif law == "volume":
        out = cbrt(cube(r0) + (cube(r1) - cube(r0)) * t)
    else:
        raise InputError("unknown expansion law", field="law", value=law,
                         allowed="'radius' or 'volume'")
    out[-1] = r1
    return out
