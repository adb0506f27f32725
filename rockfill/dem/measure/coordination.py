"""Contact counts per particle and the coordination numbers CN and mechanical CN_m.

Room: dem, measurements on a packing (see :mod:`rockfill.dem.measure`, whose docstring gives the
contact convention): pure functions of arrays, independent of the engine's state objects.
Holds :func:`count_contacts`, :func:`mean_coordination_number` and
:func:`mechanical_coordination_number`. May touch :mod:`rockfill.dem.kernels.measure`,
:mod:`._validate`, :mod:`rockfill.errors`.
"""

from __future__ import annotations

import numpy as np

from rockfill.dem.kernels import measure as _k
from rockfill.dem.measure._validate import _contacts_iv, _count_iv, _tolerance_iv
from rockfill.errors import InputError

__all__ = ["count_contacts", "mean_coordination_number", "mechanical_coordination_number"]


def _active(forces, force_tol):
    return np.linalg.norm(forces, axis=1) > force_tol


def count_contacts(n, i, j, forces, *, include_walls=False, force_tol=0.0) -> np.ndarray:
    """Coordination number ``CN`` of every particle: its contacts that carry force.

    Parameters
    ----------
    n : int
        Number of particles ``N``.
    i, j, forces
        Contact list (module docstring).
    include_walls : bool
        Count sphere–wall contacts too (for the particle only). Default False, as for the
        packing measures ``Z`` and ``Z_m``.
    force_tol : float
        A contact counts when ``|F| > force_tol`` [N]; the default 0 drops the zero-force
        pairs a neighbour list keeps.

    Returns
    -------
    ndarray (N,) of int
    """
    n = _count_iv(n)
    i, j, f = _contacts_iv(n, i, j, None, forces, "count_contacts")
    return _k.contact_counts_kernel(n, i, j, _active(f, _tolerance_iv(force_tol)),
                                    bool(include_walls))


def _coordination_iv(cn, particle_mask):
    cn = np.asarray(cn)
    if cn.ndim != 1 or cn.size == 0 or not np.issubdtype(cn.dtype, np.integer) or (cn < 0).any():
        raise InputError("coordination numbers must be a non-empty 1-D array of ints >= 0",
                         field="cn", value=f"{cn.dtype}{cn.shape}")
    if particle_mask is not None:
        mask = np.asarray(particle_mask, dtype=bool)
        if mask.shape != cn.shape:
            raise InputError("particle_mask must have one entry per particle",
                             field="particle_mask", value=mask.shape, allowed=str(cn.shape))
        cn = cn[mask]
        if cn.size == 0:
            raise InputError("particle_mask selects no particle", field="particle_mask")
    return cn


def mean_coordination_number(cn, *, particle_mask=None) -> float:
    """Average coordination number ``Z = 2 N_c / N_p`` (Eq. II.23).

    Parameters
    ----------
    cn : array_like (N,) of int
        Per-particle counts from :func:`count_contacts`.
    particle_mask : array_like (N,) of bool, optional
        Particles to average over (e.g. the centre region, away from the walls).

    Returns
    -------
    float
        ``Σ CN / N_p``, equal to ``2 N_c / N_p`` when walls are not counted.
    """
    cn = _coordination_iv(cn, particle_mask)
    return float(cn.sum() / cn.size)


def mechanical_coordination_number(cn, *, particle_mask=None) -> float:
    """Thornton's mechanical coordination number without rattlers (Eq. II.24 = Eq. III.3).

    ``Z_m = (2 N_c − N_p¹) / (N_p − N_p⁰ − N_p¹)``, with ``N_p⁰``, ``N_p¹`` the particles with
    0 and 1 contact. ``2 N_c`` is taken as ``Σ CN`` over the particles.

    Parameters
    ----------
    cn : array_like (N,) of int
        Per-particle counts from :func:`count_contacts`.
    particle_mask : array_like (N,) of bool, optional
        Particles to include.

    Returns
    -------
    float
        ``Z_m``; NaN when every particle is a rattler.
    """
    cn = _coordination_iv(cn, particle_mask)
    n0 = int((cn == 0).sum())
    n1 = int((cn == 1).sum())
    den = cn.size - n0 - n1
    return float("nan") if den == 0 else float((cn.sum() - n1) / den)
