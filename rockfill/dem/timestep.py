"""Critical time step estimates."""

from __future__ import annotations

import math

import numpy as np

from rockfill.dem.portable import cube


def p_wave_timestep(radius: np.ndarray, mass: np.ndarray, young: np.ndarray) -> float:
    """YADE's ``PWaveTimeStep``: ``min_i R_i / sqrt(E_i/ρ_i)`` [s].

    ``ρ_i`` is recomputed from each sphere's mass and volume, as YADE does, so a density
    scaling of the mass shows up here.
    """
    if radius.shape[0] == 0:
        return math.inf
    rho = mass / (4.0 / 3.0 * math.pi * cube(radius))
    return float(np.min(radius / np.sqrt(young / rho)))
