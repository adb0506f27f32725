"""Weibull statistics across size classes: mean modulus and normalised survival (Fig. IV.4B).

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds :func:`mean_weibull_modulus`, :func:`normalised_survival` and
:func:`plot_normalised_survival` (matplotlib imported inside). May touch :mod:`.fits`
and the modules below it.
"""

from __future__ import annotations

import warnings

import numpy as np

from rockfill.errors import InputError
from rockfill.lab.weibull.fits import fit_weibull_lsq
from rockfill.lab.weibull.law import survival_probability_mean_rank
from rockfill.lab.weibull.results import WeibullFit
from rockfill.lab.weibull.validate import SmallSampleWarning

__all__ = ["mean_weibull_modulus", "normalised_survival", "plot_normalised_survival"]


def mean_weibull_modulus(fits, *, unbiased: bool = False) -> float:
    """Arithmetic mean of the Weibull moduli of several size classes.

    The thesis adopts this mean (3.53, 3.89, 2.43 → "3.29", Ch. IV §2.2) as the material's m.
    ``unbiased=True`` averages the MLE's UF·m̂ instead.
    """
    fits = list(fits)
    if not fits:
        raise InputError("no fits to average", field="fits", allowed="one WeibullFit per size class")
    vals = [f.m_unbiased if unbiased else f.m for f in fits]
    return float(np.mean(vals))


def normalised_survival(fit: WeibullFit):
    """Mean-rank survival against normalised strength σ/σ0 of one class (Fig. IV.4B).

    Returns
    -------
    ratio : ndarray
        σ_f/σ0 sorted ascending [-].
    p_s : ndarray
        Mean-rank survival probability (Eq. IV.2).
    """
    s, ps = survival_probability_mean_rank(fit.strengths, _checked=True)
    return s / fit.sigma0, ps


def plot_normalised_survival(fits, sigma0=None, *, labels=None, m: float | None = None, ax=None):
    """Fig. IV.4B: survival P_s against σ_f/σ0 for several classes, with the Weibull curve
    ``exp[−(σ/σ0)^m]``.

    Parameters
    ----------
    fits : sequence of WeibullFit, or sequence of strength arrays [Pa]
        One entry per size class.
    sigma0 : sequence of float, optional
        Characteristic strengths [Pa], required when ``fits`` holds strength arrays.
    labels : sequence of str, optional
        Legend entries (default: the fits' labels).
    m : float, optional
        Modulus of the reference curve; default the mean modulus of the fits (thesis
        regression when strength arrays are given).
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    import matplotlib.pyplot as plt

    fits = list(fits)
    if fits and not isinstance(fits[0], WeibullFit):
        if sigma0 is None:
            raise InputError("sigma0 needed with strength arrays", field="sigma0",
                             allowed="one characteristic strength per class")
        sigma0 = list(sigma0)
        if len(sigma0) != len(fits):
            raise InputError("one sigma0 per class needed", field="sigma0",
                             value=f"{len(sigma0)} for {len(fits)} classes")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SmallSampleWarning)
            lsq = [fit_weibull_lsq(s) for s in fits]
        fits = [WeibullFit(m=f.m, sigma0=float(s0), method="given", strengths=f.strengths, r2=f.r2,
                           m_unbiased=f.m) for f, s0 in zip(lsq, sigma0)]
    labels = [f.label or f"N = {f.n}" for f in fits] if labels is None else list(labels)
    if ax is None:
        _, ax = plt.subplots()
    for f, name in zip(fits, labels):
        r, ps = normalised_survival(f)
        ax.plot(r, ps, "o", mfc="none", label=name)
    m = mean_weibull_modulus(fits) if m is None else m
    r = np.linspace(0.0, max(2.0, max(normalised_survival(f)[0].max() for f in fits)), 200)
    ax.plot(r, np.exp(-r**m), "k-", label=f"exp[−(σ/σ0)^{m:.2f}]")
    ax.set_xlabel("σ_f/σ0")
    ax.set_ylabel("survival probability P_s")
    ax.legend()
    return ax
