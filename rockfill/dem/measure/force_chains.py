"""Contact-force measures: normal forces, strong contacts (NSF) and σ_Fm = F_max/d² (Eq. V.2).

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds :func:`normal_force_magnitudes`, :class:`StrongContacts`, :func:`count_strong_contacts`
and :func:`compute_max_force_stress`. May touch :mod:`rockfill.dem.kernels.measure`,
:mod:`._validate`, :mod:`.coordination` (which contacts count).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rockfill.dem.kernels import measure as _k
from rockfill.dem.measure._validate import _bodies_iv, _contacts_iv, _float_array, _tolerance_iv
from rockfill.dem.measure.coordination import _active
from rockfill.errors import InputError

__all__ = ["normal_force_magnitudes", "StrongContacts", "count_strong_contacts", "compute_max_force_stress"]


def normal_force_magnitudes(positions, i, contact_points, forces) -> np.ndarray:
    """Normal component of each contact force, compression positive.

    Parameters
    ----------
    positions : array_like (N, 3)
        Particle centres [m].
    i, contact_points, forces
        Contact list (module docstring).

    Returns
    -------
    ndarray (M,)
        ``F_n = −F · (x_c − x_i)/|x_c − x_i|`` [N]: positive when ``i`` is pushed, negative
        for a bond in tension. The normal is the branch vector of ``i``, which lies on the
        line of centres for sphere–sphere contacts and along the wall normal for walls.
    """
    positions = _float_array(positions, "positions", (3,), "normal_force_magnitudes")
    i, _j, cp, f = _contacts_iv(positions.shape[0], i, np.full(len(np.asarray(i)), -1),
                                contact_points, forces, "normal_force_magnitudes")
    fn = _k.normal_forces_kernel(positions, i, cp, f)
    bad = np.isnan(fn)
    if bad.any():
        row = int(np.argmax(bad))
        raise InputError("contact point coincides with the centre of body i",
                         source="normal_force_magnitudes", field="contact_points",
                         row=row + 1, value=cp[row].tolist())
    return fn


@dataclass(frozen=True)
class StrongContacts:
    """Strong force-chain contacts: normal force above the mean normal force.

    Attributes
    ----------
    mask : ndarray (M,) of bool
        Strong contacts.
    count : int
        Number of strong contacts.
    mean_normal_force : float
        Threshold ``<F_n>`` [N] over the counted contacts.
    per_particle : ndarray (N,) of int
        ``NSF``: strong contacts on each particle (Ch. V §2.1), ``NSF ≤ CN``.
    """

    mask: np.ndarray
    count: int
    mean_normal_force: float
    per_particle: np.ndarray


def count_strong_contacts(positions, i, j, contact_points, forces, *, include_walls=False,
                          force_tol=0.0) -> StrongContacts:
    """Contacts in the strong force-chain network and ``NSF`` per particle.

    Parameters
    ----------
    positions : array_like (N, 3)
        Particle centres [m].
    i, j, contact_points, forces
        Contact list (module docstring).
    include_walls : bool
        Whether wall contacts enter the mean and the counts (default False).
    force_tol : float
        Contacts with ``|F| <= force_tol`` [N] are not contacts (as in :func:`count_contacts`).

    Returns
    -------
    StrongContacts

    Notes
    -----
    The thesis (Ch. V §2.1, Figs. V.2–V.3) counts as ``NSF`` the contact points of a
    particle that take part in the strong force chains, without a numeric threshold; the
    usual definition (Radjai et al. 1998) taken here is ``F_n > <F_n>``, the mean over
    all counted contacts of the packing.
    """
    positions = _float_array(positions, "positions", (3,), "count_strong_contacts")
    n = positions.shape[0]
    i, j, cp, f = _contacts_iv(n, i, j, contact_points, forces, "count_strong_contacts")
    fn = normal_force_magnitudes(positions, i, cp, f)
    counted = _active(f, _tolerance_iv(force_tol))
    if not include_walls:
        counted &= j >= 0
    if not counted.any():
        mask = np.zeros(i.shape[0], dtype=bool)
        return StrongContacts(mask, 0, float("nan"), np.zeros(n, dtype=np.int64))
    mean = float(fn[counted].mean())
    mask = counted & (fn > mean)
    per = _k.contact_counts_kernel(n, i, j, mask, bool(include_walls))
    return StrongContacts(mask=mask, count=int(mask.sum()), mean_normal_force=mean,
                          per_particle=per)


def compute_max_force_stress(positions, radii, i, j, contact_points, forces, *,
                             include_walls=True) -> np.ndarray:
    """``σ_Fm = F_max / d²`` of every particle (Eq. V.2).

    Parameters
    ----------
    positions : array_like (N, 3)
        Particle centres [m].
    radii : array_like (N,)
        Radii [m]; ``d = 2R``.
    i, j, contact_points, forces
        Contact list (module docstring).
    include_walls : bool
        Whether wall (platen) contacts count; default True, since a platen loads a particle.

    Returns
    -------
    ndarray (N,)
        ``max_c |F_n,c| / d²`` [Pa]; 0 for a particle without contacts.

    Notes
    -----
    ``F_max`` is the largest magnitude of the normal component (a bond in tension counts by
    its magnitude; non-cohesive contacts are compressive anyway).
    """
    positions, radii = _bodies_iv(positions, radii, "compute_max_force_stress")
    n = positions.shape[0]
    i, j, cp, f = _contacts_iv(n, i, j, contact_points, forces, "compute_max_force_stress")
    fn = np.abs(normal_force_magnitudes(positions, i, cp, f))
    fmax = _k.max_per_body_kernel(n, i, j, fn, bool(include_walls))
    return fmax / (2.0 * radii) ** 2
