"""The two-parameter Weibull law ``P_s = exp[-(σ/σ0)^m]`` (Eq. IV.1): mean-rank survival and mean strength.

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds the mean-rank survival probability ``P_s = 1 − i/(N+1)`` (Eq. IV.2) and its
regression ordinate, and the mean strength ``σ0 Γ(1 + 1/m)`` (Eq. V.20). May touch
:mod:`.validate` and scipy.special.
"""

from __future__ import annotations

import numpy as np
from scipy.special import gamma

from rockfill.errors import InputError
from rockfill.lab.weibull.validate import _strengths_iv

__all__ = ["survival_probability_mean_rank", "mean_strength"]


# mean ranks and the thesis's regression

def survival_probability_mean_rank(strengths, *, _checked: bool = False):
    """Mean-rank survival probability of each strength, ``P_s = 1 − i/(N+1)`` (Eq. IV.2).

    Parameters
    ----------
    strengths : array_like
        Strengths σ_f [Pa] of one size class, any order.

    Returns
    -------
    sigma : ndarray
        The strengths sorted ascending [Pa].
    p_s : ndarray
        Survival probability of each, i = 1 … N the rank in ascending order [-].

    Notes
    -----
    Eq. IV.2 (thesis Ch. IV §2.1, after Sullivan & Lauzon 1986). Ties keep consecutive ranks.
    """
    s = np.sort(np.asarray(strengths, dtype=float)) if _checked else _strengths_iv(strengths, warn=False)
    i = np.arange(1, s.size + 1)
    return s, 1.0 - i / (s.size + 1.0)


def _mean_rank_y(n: int) -> np.ndarray:
    i = np.arange(1, n + 1)
    return np.log(np.log(1.0 / (1.0 - i / (n + 1.0))))


# derived quantities across classes

def mean_strength(m, sigma0):
    """Mean strength of a Weibull law, ``σ_m = σ0 Γ(1 + 1/m)`` [Pa] (Eq. V.20).

    Parameters
    ----------
    m : float or array_like
        Weibull modulus [-], > 0.
    sigma0 : float or array_like
        Characteristic strength [Pa], > 0.

    Notes
    -----
    Eq. V.20 (after McDowell & de Bono 2013); for m = 3.24 the factor is 0.896, the
    thesis's "nearly 0.9 q0".
    """
    m_arr = np.asarray(m, dtype=float)
    s_arr = np.asarray(sigma0, dtype=float)
    if not np.all(np.isfinite(m_arr)) or np.any(m_arr <= 0):
        raise InputError("Weibull modulus must be a finite positive number", field="m", value=m, allowed="> 0")
    if not np.all(np.isfinite(s_arr)) or np.any(s_arr <= 0):
        raise InputError("characteristic strength must be a finite positive number", field="sigma0",
                         value=sigma0, allowed="> 0")
    out = s_arr * gamma(1.0 + 1.0 / m_arr)
    return float(out) if out.ndim == 0 else out
