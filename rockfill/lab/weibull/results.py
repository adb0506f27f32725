"""Result types of the Weibull statistics: :class:`WeibullFit` and :class:`AndersonDarlingResult`.

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Frozen dataclasses with ``plot(ax=None)`` (matplotlib imported inside). May touch
:mod:`.law` only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rockfill.lab.weibull.law import mean_strength, survival_probability_mean_rank

__all__ = ["WeibullFit", "AndersonDarlingResult"]


# result types

@dataclass(frozen=True)
class WeibullFit:
    """A fitted two-parameter Weibull law of particle strength, ``P_s = exp[-(σ/σ0)^m]``.

    Attributes
    ----------
    m : float
        Weibull modulus [-] as estimated (for the MLE: the biased m̂ of ASTM C1239).
    sigma0 : float
        Characteristic strength σ0 [Pa], 37 % survival.
    method : str
        ``"lsq"`` (thesis, Eq. IV.3) or ``"mle"`` (ASTM C1239 / ISO 20501).
    strengths : ndarray
        The strengths, sorted ascending [Pa].
    r2 : float
        R² of the regression line of Eq. IV.3 on mean ranks (computed for both methods:
        for the MLE it is the R² of the data about the MLE line on that plot).
    m_unbiased : float
        MLE: UF(N)·m̂ (ASTM C1239). LSQ: m̂/E[m̂/m] of the regression (Monte Carlo).
    m_bounds, sigma0_bounds : tuple of float
        Two-sided confidence bounds from the pivotal quantities of the estimator used.
    confidence : float
        Confidence level of the bounds.
    label : str
        Size-class label, e.g. ``"5-10 mm"``.
    """

    m: float
    sigma0: float
    method: str
    strengths: np.ndarray = field(repr=False)
    r2: float = float("nan")
    m_unbiased: float = float("nan")
    m_bounds: tuple = (float("nan"), float("nan"))
    sigma0_bounds: tuple = (float("nan"), float("nan"))
    confidence: float = float("nan")
    label: str = ""

    @property
    def n(self) -> int:
        """Number of particles."""
        return int(self.strengths.size)

    @property
    def mean_strength(self) -> float:
        """Mean strength σ0·Γ(1 + 1/m) [Pa] (Eq. V.20), with the modulus as estimated."""
        return mean_strength(self.m, self.sigma0)

    def survival(self, sigma):
        """Survival probability ``exp[-(σ/σ0)^m]`` at stress ``sigma`` [Pa] (Eq. IV.1)."""
        s = np.asarray(sigma, dtype=float)
        return np.exp(-(s / self.sigma0) ** self.m)

    def plot(self, ax=None, *, label: str | None = None, unit: str = "MPa"):
        """Weibull plot: ``ln ln(1/P_s)`` (mean ranks) against ``ln σ`` with the fitted line.

        ``label`` overrides the class label in the legend; ``unit`` only changes the axis
        (σ shown in ``unit``). Returns the Axes.
        """
        import matplotlib.pyplot as plt

        from rockfill.units import factor

        if ax is None:
            _, ax = plt.subplots()
        f = factor("stress", unit)
        s, ps = survival_probability_mean_rank(self.strengths, _checked=True)
        x = np.log(s / f)
        y = np.log(np.log(1.0 / ps))
        name = self.label if label is None else label
        ax.plot(x, y, "o", mfc="none", label=f"{name or 'data'} (N = {self.n})")
        xl = np.array([x.min(), x.max()])
        yl = self.m * (xl - np.log(self.sigma0 / f))
        ax.plot(xl, yl, "-", label=f"{self.method.upper()}: m = {self.m:.2f}, "
                                    f"σ0 = {self.sigma0 / f:.2f} {unit}")
        ax.set_xlabel(f"ln σ  (σ in {unit})")
        ax.set_ylabel("ln ln(1/P_s)")
        ax.legend()
        return ax


@dataclass(frozen=True)
class AndersonDarlingResult:
    """Anderson–Darling goodness of fit of a Weibull law with estimated parameters.

    Attributes
    ----------
    statistic : float
        A² of the sample against the fitted law.
    statistic_modified : float
        A*·= A²(1 + 0.2/√N), the form tabulated by Stephens for the Weibull law.
    p_value : float
        Monte-Carlo p-value: the fraction of Weibull samples of the same N, re-fitted with the
        same estimator, whose A² is at least this one (pivotal, so exact up to MC error).
    critical_values : dict
        Critical A* by significance level (Stephens; see :data:`AD_CRITICAL_MODIFIED`).
    fit : WeibullFit
        The fit tested.
    """

    statistic: float
    statistic_modified: float
    p_value: float
    critical_values: dict
    fit: WeibullFit = field(repr=False)

    def rejects(self, alpha: float = 0.05) -> bool:
        """True when the Weibull law is rejected at significance level ``alpha``."""
        return bool(self.p_value < alpha)

    def plot(self, ax=None):
        """Probability (P–P) plot: fitted failure probability against mean-rank failure
        probability, with the 1:1 line and A², p in the title. Returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        s, ps = survival_probability_mean_rank(self.fit.strengths, _checked=True)
        ax.plot(1.0 - ps, 1.0 - self.fit.survival(s), "o", mfc="none", label=self.fit.label or "data")
        ax.plot([0, 1], [0, 1], "k--", lw=0.8)
        ax.set_xlabel("empirical P_f = i/(N+1)")
        ax.set_ylabel("fitted P_f = 1 − exp[−(σ/σ0)^m]")
        ax.set_title(f"A² = {self.statistic:.3f}, p = {self.p_value:.3f}")
        ax.set_aspect("equal")
        return ax
