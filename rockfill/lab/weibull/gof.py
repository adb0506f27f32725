"""Goodness of fit of a Weibull fit: the Anderson–Darling test with a Monte-Carlo p-value.

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds :func:`anderson_darling` and the recalled critical values of the modified A*
(Stephens 1977). May touch :mod:`.fits` and the modules below it.
"""

from __future__ import annotations

import warnings

import numpy as np

from rockfill.errors import InputError
from rockfill.lab.weibull.batch import _ad_statistic_batch
from rockfill.lab.weibull.fits import fit_weibull_mle
from rockfill.lab.weibull.pivotal import _pivotal_table
from rockfill.lab.weibull.results import AndersonDarlingResult, WeibullFit
from rockfill.lab.weibull.validate import SmallSampleWarning, _strengths_iv

__all__ = ["anderson_darling", "AD_CRITICAL_MODIFIED"]

#: Critical values of the modified Anderson–Darling statistic A*·= A²(1 + 0.2/√N) for the
#: Weibull (extreme-value) law with both parameters estimated, by significance level
#: (Stephens 1977; D'Agostino & Stephens 1986, Table 4.17) [recalled; the test suite
#: checks them against this module's Monte-Carlo null distribution].
AD_CRITICAL_MODIFIED: dict[float, float] = {0.25: 0.474, 0.10: 0.637, 0.05: 0.757, 0.025: 0.877, 0.01: 1.038}


def anderson_darling(strengths, fit: WeibullFit | None = None) -> AndersonDarlingResult:
    """Anderson–Darling test of a two-parameter Weibull law with estimated parameters.

    Parameters
    ----------
    strengths : array_like
        Strengths [Pa] of one class.
    fit : WeibullFit, optional
        The fit to test; by default :func:`fit_weibull_mle` of ``strengths``. Its estimator
        (MLE or LSQ) is also used on the Monte-Carlo sets behind the p-value.

    Returns
    -------
    AndersonDarlingResult

    Notes
    -----
    ``A² = −N − (1/N) Σ (2i−1) [ln F(σ_(i)) + ln(1 − F(σ_(N+1−i)))]``. With parameters
    estimated from the same data, tables for a known law do not apply; since both estimators
    are equivariant, the null distribution of A² depends on N only and is simulated once per
    N (seeded). Stephens' critical values for A*·= A²(1+0.2/√N) are given for reference.
    """
    if fit is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SmallSampleWarning)
            fit = fit_weibull_mle(strengths)
    if fit.method not in ("mle", "lsq"):
        raise InputError("the p-value needs a fitted estimator", field="fit.method", value=fit.method,
                         allowed="mle, lsq")
    s = _strengths_iv(strengths, fit.label, warn=False)
    if s.size != fit.n or not np.allclose(s, fit.strengths):
        raise InputError("fit was made on other strengths", field="fit",
                         allowed="the WeibullFit of these strengths")
    a2 = float(_ad_statistic_batch(s[None, :], np.array([fit.m]), np.array([np.log(fit.sigma0)]))[0])
    null = _pivotal_table(s.size, fit.method)[2]
    exceed = null.size - np.searchsorted(null, a2, side="left")
    p = (exceed + 1.0) / (null.size + 1.0)
    return AndersonDarlingResult(statistic=a2, statistic_modified=a2 * (1 + 0.2 / np.sqrt(s.size)),
                                 p_value=float(p), critical_values=dict(AD_CRITICAL_MODIFIED), fit=fit)
