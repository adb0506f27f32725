"""Weibull statistics of particle strengths: the thesis's regression and the ASTM C1239 MLE.

Two estimators of the two-parameter Weibull law ``P_s = exp[-(σ/σ0)^m]`` (Eq. IV.1):

* :func:`fit_weibull_lsq` — exactly as the thesis (Ch. IV §2.1): mean-rank survival
  ``P_s = 1 − i/(N+1)`` (Eq. IV.2), least squares of ``ln ln(1/P_s)`` on ``ln σ``
  (Eq. IV.3), ``m`` the slope, ``σ0`` where the line crosses zero, ``R²`` of the line.
* :func:`fit_weibull_mle` — ASTM C1239 / ISO 20501 (clauses 6.4, 6.5): maximum likelihood,
  location fixed at zero, the small-sample unbiasing factor of ``m`` and pivotal
  confidence bounds on ``m`` and ``σ0``.

plus :func:`anderson_darling` (goodness of fit with a Monte-Carlo p-value),
:func:`mean_strength` (Eq. V.20), :func:`mean_weibull_modulus` and
:func:`normalised_survival` / :func:`plot_normalised_survival` (Fig. IV.4B).

All strengths are SI [Pa]; any consistent unit works because both fits are scale-equivariant.

Pivotal quantities (the method behind the standard's tables of ``q`` and ``t``): for the
MLE of a two-parameter Weibull sample, ``q = m̂/m`` and ``t = m̂ ln(σ̂0/σ0)`` have
distributions that depend on ``N`` only (Thoman, Bain & Antle 1969). They are computed
here once per ``N`` by Monte Carlo on standard samples (``m = σ0 = 1``) with a fixed seed
(:data:`PIVOTAL_SEED`, ``PIVOTAL_SAMPLES`` sets), cached, and give the same bounds on
every call. With 20 000 sets the 5 %/95 % percentiles carry a Monte-Carlo error of about
0.003 in ``q`` at N = 30, below the rounding of the standard's printed tables. The
thesis's regression is equivariant too, so the same construction gives it bounds, an
unbiasing factor (it underestimates m by ~9 % at N = 30) and an A² null distribution.
Above N = 120 large-sample forms replace the simulation.

Modules (the lab room, Weibull statistics; each imports only those above it):

- :mod:`.validate`: sample-size limits, :class:`SmallSampleWarning`, input checks;
- :mod:`.law`: mean-rank survival (Eq. IV.2), mean strength (Eq. V.20);
- :mod:`.results`: :class:`WeibullFit`, :class:`AndersonDarlingResult`;
- :mod:`.batch`: the estimators over many sets at once;
- :mod:`.pivotal`: pivotal tables, confidence quantiles, unbiasing factors;
- :mod:`.fits`: :func:`fit_weibull_lsq`, :func:`fit_weibull_mle`;
- :mod:`.gof`: :func:`anderson_darling`;
- :mod:`.classes`: :func:`mean_weibull_modulus`, normalised survival;
- this module: every name above re-exported.
"""

from __future__ import annotations

# re-exported: every name below was defined here before the split
from rockfill.lab.weibull.batch import _ad_statistic_batch, fit_weibull_lsq_batch, fit_weibull_mle_batch
from rockfill.lab.weibull.classes import mean_weibull_modulus, normalised_survival, plot_normalised_survival
from rockfill.lab.weibull.fits import _regression_r2, fit_weibull_lsq, fit_weibull_mle
from rockfill.lab.weibull.gof import AD_CRITICAL_MODIFIED, anderson_darling
from rockfill.lab.weibull.law import _mean_rank_y, mean_strength, survival_probability_mean_rank
from rockfill.lab.weibull.pivotal import (
    PIVOTAL_MAX_N, PIVOTAL_SAMPLES, PIVOTAL_SEED, UNBIASING_FACTORS, _asymptotic_table, _pivotal_table,
    pivotal_quantiles, unbiasing_factor)
from rockfill.lab.weibull.results import AndersonDarlingResult, WeibullFit
from rockfill.lab.weibull.validate import (
    MIN_PARTICLES, RECOMMENDED_PARTICLES, SmallSampleWarning, _confidence_iv, _strengths_iv)

__all__ = [
    "SmallSampleWarning", "WeibullFit", "AndersonDarlingResult",
    "survival_probability_mean_rank", "fit_weibull_lsq", "fit_weibull_mle",
    "fit_weibull_mle_batch", "fit_weibull_lsq_batch", "unbiasing_factor",
    "pivotal_quantiles", "anderson_darling", "mean_strength", "mean_weibull_modulus",
    "normalised_survival", "plot_normalised_survival",
    "MIN_PARTICLES", "RECOMMENDED_PARTICLES", "PIVOTAL_SEED", "PIVOTAL_SAMPLES", "PIVOTAL_MAX_N",
]
