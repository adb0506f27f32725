"""Stress state in triaxial compression: mobilised friction angle and stress ratio q/p.

Room: lab, drained triaxial tests (see :mod:`.triaxial`; numpy/pandas only, never dem).
Holds :func:`friction_angle` (Ch. III §5.3) and :func:`stress_ratio` (§5.5), scalar or
array. May touch numpy only.
"""

from __future__ import annotations

import numpy as np

__all__ = ["friction_angle", "stress_ratio"]


# stress-state helpers

def friction_angle(deviator, confining_stress):
    """Mobilised friction angle φ [rad] from sin φ = (σ1 − σ3)/(σ1 + σ3), c = 0.

    Parameters
    ----------
    deviator : float or array_like
        σ1 − σ3 [Pa].
    confining_stress : float or array_like
        σ3 [Pa], > 0.

    Notes
    -----
    Thesis Ch. III §5.3 (after Marsal, 1967). With σ1 = σ3 + q this is
    sin φ = q / (q + 2σ3).
    """
    q = np.asarray(deviator, dtype=float)
    s3 = np.asarray(confining_stress, dtype=float)
    out = np.arcsin(q / (q + 2.0 * s3))
    return float(out) if out.ndim == 0 else out


def stress_ratio(deviator, confining_stress):
    """Stress ratio M = q/p [-] in triaxial compression.

    Notes
    -----
    Thesis Ch. III §5.5: p = (σ1 + 2σ3)/3 = σ3 + q/3 and q = σ1 − σ3.
    """
    q = np.asarray(deviator, dtype=float)
    s3 = np.asarray(confining_stress, dtype=float)
    out = q / (s3 + q / 3.0)
    return float(out) if out.ndim == 0 else out
