"""What a virtual oedometer run or study gives a reader: its figures, the lab's analysis, an HTML page.

Room: experiments, the virtual oedometer (see :mod:`.oedometer`). Reads finished
:class:`~rockfill.experiments.oedometer_result.OedometerResult` objects only (in memory or read
back from their folders); the NCL and the gradation go through the same functions as a
measured test (:mod:`rockfill.lab.compression`, :mod:`rockfill.lab.fractal`, by way of
:func:`ncl_fits` and :func:`count_fractal_fit`). May touch :mod:`.oedometer_config`,
:mod:`rockfill.lab`, :mod:`rockfill.report` and pandas; matplotlib only inside the plotting
functions. Nothing here runs the engine.

* :func:`run_summary` — one row per run: yield σ_y/σ_0, post-yield slope against 1/(2b)
  (Eq. V.17), fractal dimension of N_cum (Eq. V.19), the mass left in the initial sizes;
* :func:`realisation_table` — yield, slope and D of seeded realisations of one setup;
* :func:`plot_study` — the joint figure of a study's runs (Figs. V.16, V.18), and
  :func:`plot_parameter_groups` the parametric study's one per parameter (Figs. V.9–V.11);
* :func:`plot_compression`, :func:`plot_gradations`, :func:`plot_cn`, :func:`plot_cn_by_size`,
  :func:`plot_particle_stress` — Figs. V.12, V.13, V.19, V.20 and V.21 of one run;
* :func:`write_run_report` and :func:`write_study_report` — those figures, the summary
  table and an HTML page into a run's or a study's folder.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.errors import InputError

__all__ = ["characteristic_stress", "count_fractal_fit", "criterion_index", "mass_in_initial_sizes", "ncl_fits",
           "ncl_table", "plot_against_lab", "plot_cn", "plot_cn_by_size", "plot_compression", "plot_gradations",
           "plot_parameter_groups", "plot_particle_stress", "plot_study", "plot_study_cn", "realisation_table",
           "report_levels", "run_summary", "write_run_report", "write_study_report"]

#: the reference line of Figs. V.13b and V.18b: N_cum ∝ d^(−2.7), the ultimate gradation of Ch. III §6.1
REFERENCE_FRACTAL_DIMENSION = 2.7


def characteristic_stress(config) -> float:
    """σ_0 of a run's sample [Pa]: ``(π/6) q_0`` at its nominal size (Eq. V.11 turned round).

    ``q_0`` is the characteristic strength of the run's strength law at ``d_n``
    (``breakage.q_s``, or Table V.2's row), so a run of the parametric study with
    ``q_s = 5 MPa`` is normalised by its own σ_0, as the thesis normalises each size.
    """
    return math.pi / 6.0 * strength_at_nominal_size(config)


def strength_at_nominal_size(config) -> float:
    """``q_0`` of a run's strength law at its nominal size ``d_n`` [Pa]: ``breakage.q_s`` itself (to
    the bit: (d_n/d_n)^b is 1) where the law is anchored at d_n, as it is unless
    ``breakage.strength_diameter`` is set elsewhere."""
    return float(config.strength_law().characteristic(config.sample.nominal_diameter))


def predicted_slope(config) -> float:
    """The post-yield slope 1/(2b) that a run's strength law predicts (Eq. V.17): ``m/6`` with
    Eq. V.12's ``b = 3/m``, or ``−1/(2 b)`` with a measured ``breakage.size_exponent`` b (NaN for
    b = 0: without size hardening Eq. V.17 predicts no slope)."""
    from rockfill.lab.compression import post_yield_slope_prediction

    b = config.breakage
    if b.size_exponent is None:
        return post_yield_slope_prediction(b.weibull_modulus)
    if b.size_exponent == 0:
        return float("nan")
    return post_yield_slope_prediction(exponent=b.size_exponent)


def mass_in_initial_sizes(diameters, d_min: float) -> float:
    """Share of the solid volume (mass) in spheres of ``d ≥ d_min`` [-].

    With ``d_min`` the smallest initial diameter this is the "large particles" of Fig. V.18a:
    the mass still in the initial size range.
    """
    d = np.asarray(diameters, float)
    if d.size == 0:
        raise InputError("no particles", field="diameters")
    v = d * d * d
    return float(v[d >= d_min].sum() / v.sum())


def criterion_index(config) -> tuple[str, float, str]:
    """The particle stress a run's criterion compares with the strength, and its scale.

    Returns ``(column of the particle_stress table, factor, label)``: a particle of
    strength ``q_s`` breaks when the column reaches ``factor · q_s`` (for ``q_cn`` while
    ``p ≤ p_s``), as :mod:`rockfill.breakage.criteria` states for each criterion; a
    criterion registered by a user is shown by ``q``.
    """
    b = config.breakage
    table = {"q_cn": ("q", 1.0, "q"), "q": ("q", 1.0, "q"), "q_oct": ("q_oct", math.sqrt(2.0) / 3.0, "q_oct"),
             "sigma_fm": ("sigma_fm", math.pi / 6.0, r"$F_{max}/d^2$"), "sigma1": ("sigma1", 1.0, r"$\sigma_1$"),
             "p": ("p", 1.0 / b.m_s, "p")}
    return table.get(b.criterion, ("q", 1.0, "q"))


def run_summary(results: dict) -> pd.DataFrame:
    """The thesis's figures of each run, through the lab's analysis of a measured test.

    Parameters
    ----------
    results : dict
        ``{name: OedometerResult}``.

    Returns
    -------
    DataFrame
        One row per run: ``run, nominal_diameter`` [m], ``breakage`` (the criterion, or
        ``"none"``), ``q_s`` [Pa] (q_0 at d_n), ``sigma_0`` [Pa] (:func:`characteristic_stress`),
        ``particles_initial``, ``particles``, ``broken``, ``sigma_v_end`` [Pa], the columns of
        :func:`realisation_table` (``yield_stress``,
        ``yield_ratio``, ``slope``, ``D``, ``D_r2``, ``d_lo``, ``d_hi``), ``slope_predicted``
        (1/(2b) = m/6, Eq. V.17), ``mass_initial_sizes`` (:func:`mass_in_initial_sizes` at the
        smallest initial size), ``cn_mean`` (at the last level, by number) and ``wall_time`` [s].
        The yield of a run without breakage is the bend of its NCL, not crushing.
    """
    rows = []
    for name, r in results.items():
        cfg = r.config
        s0 = characteristic_stress(cfg)
        d_min = float(cfg.sample.grading()[0])
        tab = realisation_table({name: r}, s0, d_min).reset_index()
        c = r.curve
        last = r.cn[r.cn["level"] == r.cn["level"].max()]
        lead = dict(run=name, nominal_diameter=cfg.sample.nominal_diameter,
                    breakage=cfg.breakage.criterion if cfg.breakage.enabled else "none",
                    q_s=strength_at_nominal_size(cfg), sigma_0=s0, particles_initial=int(c["n_particles"].iloc[0]))
        row = lead | {k: v for k, v in tab.iloc[0].items() if k != "run"}
        row.update(broken=int(c["broken_total"].iloc[-1]),
                   slope_predicted=predicted_slope(cfg),
                   mass_initial_sizes=mass_in_initial_sizes(r.diameters, d_min),
                   cn_mean=float((last["cn"] * last["fraction_number"]).sum()),
                   wall_time=float(c["wall_time"].sum()))
        rows.append(row)
    order = ["run", "nominal_diameter", "breakage", "q_s", "sigma_0", "particles_initial", "particles", "broken",
             "sigma_v_end", "yield_stress", "yield_ratio", "slope", "slope_predicted", "D", "D_r2", "d_lo", "d_hi",
             "mass_initial_sizes", "cn_mean", "wall_time"]
    return pd.DataFrame(rows, columns=order)


def ncl_fits(record):
    """Yield point and post-yield line of an NCL, as the lab finds them on a measured one.

    The yield is where e against log σ_v bends most (``find_yield_point(..., axes="semilog")``,
    the plot of Fig. V.17b), the line ``fit_post_yield_slope`` from there on (Eq. V.17).
    Returns ``(YieldPoint or None, PostYieldFit or None)``: None where a run has too few load
    steps or no bend yet.
    """
    from rockfill.lab.compression import find_yield_point, fit_post_yield_slope

    try:
        y = find_yield_point(record, axes="semilog")
    except InputError:
        return None, None
    try:
        return y, fit_post_yield_slope(record, yield_point=y)
    except InputError:
        return y, None


def count_fractal_fit(diameters, top: float):
    """N_cum ∝ d^(−D) (Eq. V.19) over the right-hand part of the gradation.

    The right-hand part runs from the most numerous fragment class up to ``top``, the
    smallest initial size (:func:`rockfill.lab.fractal.developed_size_range`). Returns
    ``(FractalFit, (d_lo, d_hi))``, or ``(None, None)`` where nothing was crushed below ``top``.
    """
    from rockfill.lab.fractal import developed_size_range, fractal_dimension_count

    try:
        rng = developed_size_range(diameters, top=top)
        return fractal_dimension_count(diameters, d_range=rng), rng
    except InputError:
        return None, None


def realisation_table(results: dict, characteristic_stress: float, top: float) -> pd.DataFrame:
    """Yield, post-yield slope and fractal dimension of each run of one setup (seeded realisations).

    Parameters
    ----------
    results : dict
        ``{name: OedometerResult}`` (anything with ``record``, a
        :class:`~rockfill.records.CompressionRecord`, and ``diameters`` [m]).
    characteristic_stress : float
        σ_0 of the sample [Pa] (Table V.2), for the yield ratio σ_y/σ_0.
    top : float
        Smallest initial diameter [m]: the top of the right-hand part of N_cum
        (:func:`rockfill.lab.fractal.developed_size_range`).

    Returns
    -------
    DataFrame
        One row per run: ``particles``, ``sigma_v_end`` [Pa], ``yield_stress`` [Pa] (maximum
        curvature of e against log σ_v), ``yield_ratio``, ``slope`` (−d log e / d log σ_v from
        2 σ_y on, Eq. V.17), ``D`` and ``D_r2`` (N_cum ∝ d^(−D), Eq. V.19) over ``d_lo``–``d_hi``
        [m]. A figure that cannot be had from a run (too few load steps, no developed range) is NaN.
        ``DataFrame.agg(["mean", "std"])`` gives the seed average.
    """
    rows = []
    nan = float("nan")
    for name, r in results.items():
        d = np.asarray(r.diameters, float)
        row = dict(run=name, particles=int(d.size), sigma_v_end=float(r.record.vertical_stress[-1]),
                   yield_stress=nan, yield_ratio=nan, slope=nan, D=nan, D_r2=nan, d_lo=nan, d_hi=nan)
        y, line = ncl_fits(r.record)
        if y is not None:
            row.update(yield_stress=y.stress, yield_ratio=y.stress / characteristic_stress)
        if line is not None:
            row["slope"] = line.slope
        f, rng = count_fractal_fit(d, top)
        if f is not None:
            row.update(D=f.D, D_r2=f.r2, d_lo=rng[0], d_hi=rng[1])
        rows.append(row)
    return pd.DataFrame(rows).set_index("run")


def _plain_minor_ticks(*axes):
    """Label the minor ticks 2, 3, 5 of log axes plainly.

    Log axes spanning about a decade (e, d) get no major tick or one; matplotlib then labels
    every minor tick in 10^x notation and the labels overlap.
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator

    for axis in axes:
        axis.set_minor_locator(LogLocator(subs=(2.0, 3.0, 5.0)))
        axis.set_minor_formatter(FormatStrFormatter("%g"))


def _twin_colours(names):
    """``colour(name)``: one colour per run name less its ``_nobreak`` (so the twins share one);
    a name not met before (a lab test's ``test_id``) takes the next colour."""
    import matplotlib.pyplot as plt

    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    colours = {}

    def colour(name):
        return colours.setdefault(str(name).removesuffix("_nobreak"), cycle[len(colours) % len(cycle)])

    for n in names:
        colour(n)
    return colour


#: where oedometer NCLs of weak grains bend most, σ_v/σ_0 ≈ 0.1–0.3 (McDowell & Humphreys 2002), and
#: where the thesis's five criteria yield, 0.2 (Fig. V.17b)
YIELD_RATIO_BAND = (0.1, 0.3)
THESIS_YIELD_RATIO = 0.2


def plot_normalised_ncl(results: dict, axes=None):
    """Fig. V.17: (a) log e – log σ_v with Eq. V.17's line, (b) e against σ_v/σ_0 with each run's yield.

    σ_0 is each run's own (:func:`characteristic_stress`), as the thesis normalises "the
    vertical stress σ_V/σ_0" (Ch. V §5.1; the caption's "normalized average particle stress").
    (a) draws the slope 1/(2b) of Eq. V.17 (:func:`predicted_slope`) dashed through the yield
    point of the first run with breakage that has one; (b) the yield of every run (open
    squares, :func:`ncl_fits`), the thesis's 0.2 dashed and McDowell & Humphreys' 0.1–0.3 band.
    Returns the two Axes.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    a, b = axes
    colour = _twin_colours(results)
    b.axvspan(*YIELD_RATIO_BAND, color="0.92", label="0.1–0.3 (McDowell & Humphreys 2002)")
    b.axvline(THESIS_YIELD_RATIO, color="k", ls="--", lw=1, label="0.2 (Fig. V.17b)")
    line_drawn = False
    for name, r in results.items():
        style = dict(color=colour(name), ls="-" if r.config.breakage.enabled else "--")
        c = r.curve
        s0 = characteristic_stress(r.config)
        a.loglog(c["sigma_v"] / 1e6, c["e"], label=name, **style)
        b.semilogx(c["sigma_v"] / s0, c["e"], label=name, **style)
        y, _ = ncl_fits(r.record)
        if y is None:
            continue
        b.plot(y.stress / s0, y.void_ratio, "s", ms=7, mfc="none", color=style["color"])
        if r.config.breakage.enabled and not line_drawn:
            k = predicted_slope(r.config)
            if np.isfinite(k):
                xx = np.geomspace(y.stress, float(c["sigma_v"].max()), 20)
                a.loglog(xx / 1e6, y.void_ratio * (xx / y.stress) ** -k, "k--", lw=1,
                         label=f"Eq. V.17: slope 1/(2b) = {k:.2f}")
                line_drawn = True
    a.set(xlabel=r"$\sigma_v$ [MPa]", ylabel="e [-]", title="(a) NCL, log–log")
    b.set(xlabel=r"$\sigma_v/\sigma_0$ [-]", ylabel="e [-]", title=r"(b) e against $\sigma_v/\sigma_0$, yield □")
    _plain_minor_ticks(a.yaxis)
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    return axes


def plot_study(results: dict, out: Path) -> list[Path]:
    """σ_v–ε_v, NCL (log–log), final gradation by mass and N_cum–d (Figs. V.9, V.13, V.16, V.18),
    and the NCLs against σ_v/σ_0 (Fig. V.17, :func:`plot_normalised_ncl`: ``study_ncl_normalised``).

    A run without breakage is dashed, in the colour of the run of the same name with it
    (``dn5mm_nobreak`` beside ``dn5mm``), as Fig. V.16 pairs them.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.report.output import save_figure

    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    colour = _twin_colours(results)
    for name, r in results.items():
        style = dict(label=name, color=colour(name), ls="-" if r.config.breakage.enabled else "--")
        c = r.curve
        ax[0, 0].plot(c["eps_v"] * 100, c["sigma_v"] / 1e6, **style)
        ax[0, 1].loglog(c["sigma_v"] / 1e6, c["e"], **style)
        g = r.gradation[r.gradation["level"] == r.gradation["level"].max()]
        ax[1, 0].semilogx(g["size"] * 1e3, g["passing_mass"], **style)
        d = np.sort(r.diameters)[::-1]
        ax[1, 1].loglog(d * 1e3, np.arange(1, d.size + 1), **style)
    ax[0, 0].set(xlabel=r"$\varepsilon_v$ [%]", ylabel=r"$\sigma_v$ [MPa]")
    ax[0, 1].set(xlabel=r"$\sigma_v$ [MPa]", ylabel="e [-]")
    ax[1, 0].set(xlabel="d [mm]", ylabel="percent finer by mass [%]")
    ax[1, 1].set(xlabel="d [mm]", ylabel=r"$N_{cum}$ (≥ d)")
    from matplotlib.ticker import NullFormatter

    _plain_minor_ticks(ax[0, 1].yaxis, ax[1, 1].xaxis, ax[1, 0].xaxis)
    ax[0, 1].xaxis.set_minor_formatter(NullFormatter())
    ax[0, 1].legend(fontsize=7)
    fig.tight_layout()
    files = save_figure(fig, out / "study")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_normalised_ncl(results, ax)
    fig.tight_layout()
    return files + save_figure(fig, out / "study_ncl_normalised")


#: the groups of Table V.4 and their figures: (name part, parameter, figure, σ_v [Pa] of the gradation)
TABLE_V4_FIGURES = (("qs", "q_s", "V.9", 4e6), ("Ms", "M_s", "V.10", 9e6), ("Mt", "M_t", "V.11", 10e6))


def plot_parameter_groups(results: dict, out: Path) -> list[Path]:
    """Figs. V.9–V.11 of the parametric study: one figure per parameter of Table V.4.

    Each draws the reference case and the cases that vary one parameter (names holding
    ``_qs``, ``_Ms``, ``_Mt``, as :data:`~rockfill.experiments.oedometer_studies.TABLE_V4`):
    (a) σ_v–ε_v, (b) log e–log σ_v, (c) the gradation by mass at the thesis's stress (4, 9 and
    10 MPa; a run that ended below it at its last level). Returns the files (none for a group
    without cases).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.report.output import save_figure

    ref = {k: v for k, v in results.items() if "reference" in k}
    files = []
    for part, label, figure, stress in TABLE_V4_FIGURES:
        cases = {k: v for k, v in results.items() if f"_{part}" in k}
        if not cases:
            continue
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
        for name, r in (ref | cases).items():
            c = r.curve
            ax[0].plot(c["eps_v"] * 100, c["sigma_v"] / 1e6, label=name)
            ax[1].loglog(c["sigma_v"] / 1e6, c["e"], label=name)
            g = r.gradation
            lv = int(c["level"].iloc[int(np.argmin(np.abs(c["sigma_v"].to_numpy() - stress)))])
            t = g[g["level"] == lv]
            ax[2].semilogx(t["size"] * 1e3, t["passing_mass"], label=f"{name} ({_label(float(t['sigma_v'].iloc[0]))})")
        ax[0].set(xlabel=r"$\varepsilon_v$ [%]", ylabel=r"$\sigma_v$ [MPa]", title="(a)")
        ax[1].set(xlabel=r"$\sigma_v$ [MPa]", ylabel="e [-]", title="(b)")
        ax[2].set(xlabel="d [mm]", ylabel="percent finer by mass [%]", title=f"(c) at {stress / 1e6:g} MPa")
        _plain_minor_ticks(ax[1].yaxis, ax[2].xaxis)
        ax[0].legend(fontsize=7)
        ax[2].legend(fontsize=6)
        fig.suptitle(f"Effect of {label} (Fig. {figure})")
        files += save_figure(fig, out / f"fig_{figure.replace('.', '')}_{part}")
    return files


def report_levels(curve: pd.DataFrame, n: int = 6) -> np.ndarray:
    """Up to ``n`` load levels spread evenly in log σ_v, the first and the last among them."""
    lv = curve["level"].to_numpy()
    s = curve["sigma_v"].to_numpy()
    if lv.size <= n:
        return lv
    targets = np.geomspace(max(s[0], 1.0), s[-1], n)
    pick = {int(lv[np.argmin(np.abs(np.log(s / t)))]) for t in targets} | {int(lv[0]), int(lv[-1])}
    return np.array(sorted(pick))


def _label(sigma):
    return f"{sigma / 1e6:.3g} MPa"


def plot_compression(result, axes=None):
    """σ_v–ε_v and log e–log σ_v with the yield point and the post-yield line (Fig. V.12).

    The yield and the line are those of :func:`ncl_fits`, the line drawn over the load steps
    it was fitted to; its slope is set against 1/(2b) of the run's strength law (:func:`predicted_slope`).
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    a1, a2 = axes
    c = result.curve
    a1.plot(c["eps_v"] * 100, c["sigma_v"] / 1e6, "o-", ms=2.5)
    a1.set(xlabel=r"$\varepsilon_v$ [%]", ylabel=r"$\sigma_v$ [MPa]", title="(a) vertical stress and strain")
    a2.loglog(c["sigma_v"] / 1e6, c["e"], "o-", ms=2.5, label="NCL")
    y, line = ncl_fits(result.record)
    if y is not None:
        a2.plot(y.stress / 1e6, y.void_ratio, "s", ms=7, mfc="none", label=f"yield {y.stress / 1e6:.3g} MPa")
    if line is not None:
        xx = np.geomspace(*line.stress_range, 20)
        pred = predicted_slope(result.config)
        a2.loglog(xx / 1e6, line.yield_void_ratio * (xx / line.yield_stress) ** -line.slope, "--", lw=2,
                  label=f"slope {line.slope:.2f} (1/(2b) = {pred:.2f})")
    a2.set(xlabel=r"$\sigma_v$ [MPa]", ylabel="e [-]", title="(b) void ratio, log–log")
    _plain_minor_ticks(a2.yaxis)
    a2.legend(fontsize=8)
    return axes


def plot_gradations(result, axes=None, *, levels=None):
    """Gradation by mass (semi-log) and cumulative number N_cum(≥ d) (log–log) at some levels (Fig. V.13).

    The N_cum of a level comes from its gradation by number on the run's sieves; the last
    level's from the final diameters, with the line of :func:`count_fractal_fit` (Eq. V.19)
    and the D = 2.7 reference.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    a1, a2 = axes
    c, g = result.curve, result.gradation
    levels = report_levels(c) if levels is None else levels
    n_of = dict(zip(c["level"], c["n_particles"]))
    last = int(c["level"].iloc[-1])
    for lv in levels:
        t = g[g["level"] == lv]
        if t.empty:
            continue
        lab = _label(float(t["sigma_v"].iloc[0]))
        a1.semilogx(t["size"] * 1e3, t["passing_mass"], label=lab)
        if lv != last:
            n = n_of.get(lv, np.nan) * (100.0 - t["passing_count"].to_numpy()) / 100.0
            ok = n >= 1.0
            a2.loglog(t["size"].to_numpy()[ok] * 1e3, n[ok], label=lab)
    d = np.sort(np.asarray(result.diameters, float))[::-1]
    a2.loglog(d * 1e3, np.arange(1, d.size + 1), "k-", lw=1.5, label=_label(float(c["sigma_v"].iloc[-1])))
    f, rng = count_fractal_fit(d, float(result.config.sample.grading()[0]))
    if f is not None:
        xx = np.geomspace(*rng, 20)
        fit = np.exp(f.intercept) * xx ** f.slope
        a2.loglog(xx * 1e3, fit, "r--", lw=2, label=f"D = {f.D:.2f} (fit)")
        D0 = REFERENCE_FRACTAL_DIMENSION
        a2.loglog(xx * 1e3, 1.5 * fit[-1] * (xx / rng[1]) ** -D0, ":", color="grey", label=f"D = {D0:g}")
    # the sieves reach down to the comminution limit: show the sizes the sample holds
    for ax in axes:
        ax.set_xlim(d[-1] * 1e3 / 1.3, d[0] * 1e3 * 1.1)
    _plain_minor_ticks(a1.xaxis, a2.xaxis)
    a1.set(xlabel="d [mm]", ylabel="percent finer by mass [%]", title="(a) mass distribution")
    a2.set(xlabel="d [mm]", ylabel=r"$N_{cum}$ (≥ d)", title="(b) number distribution")
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    return axes


def plot_cn(result, axes=None, *, levels=None):
    """Proportion of each coordination number by number and by mass at some levels (Fig. V.19)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    cn = result.cn
    all_levels = np.sort(cn["level"].unique())
    if levels is None:
        levels = [all_levels[0], all_levels[-1]] if all_levels.size > 1 else list(all_levels)
    groups = []
    for lv in levels:
        t = cn[cn["level"] == lv]
        groups.append((_label(float(t["sigma_v"].iloc[0])) if not t.empty else str(lv), t))
    return _cn_bars(axes, groups, "")


def _cn_bars(axes, groups, when: str):
    """Side-by-side bars of the CN shares by number and by mass, one group ``(label, cn rows)`` each."""
    width = 0.8 / max(len(groups), 1)
    for k, (label, t) in enumerate(groups):
        for ax, col in zip(axes, ("fraction_number", "fraction_mass")):
            ax.bar(t["cn"] + (k - (len(groups) - 1) / 2) * width, 100 * t[col], width=width, label=label)
    axes[0].set(xlabel="CN", ylabel="proportion by number [%]", title="(a) by number" + when)
    axes[1].set(xlabel="CN", ylabel="proportion by mass [%]", title="(b) by mass" + when)
    axes[0].legend(fontsize=7)
    return axes


def plot_cn_by_size(result, ax=None, *, levels=None):
    """Mean coordination number per size class at some levels (Fig. V.20).

    The mean is over all spheres of a class, rattlers too (the ``cn`` column of the
    particle-stress table; runs written before it existed have none, and draw nothing).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4.5))
    ps = result.particle_stress
    if "cn" in ps.columns:
        for lv in report_levels(result.curve) if levels is None else levels:
            t = ps[ps["level"] == lv]
            if not t.empty:
                ax.semilogx(t["d_mid"] * 1e3, t["cn"], "o-", ms=3, label=_label(float(t["sigma_v"].iloc[0])))
        ax.legend(fontsize=7)
    ax.set(xlabel="d [mm]", ylabel="mean CN", title="coordination number by size")
    _plain_minor_ticks(ax.xaxis)
    return ax


def plot_particle_stress(result, ax=None, *, levels=None):
    """Mean stress index of the run's criterion per size class against the mean strength (Fig. V.21).

    The strength line is the size-hardened mean strength (Eq. V.12) times the criterion's
    factor (:func:`criterion_index`); spheres with CN ≤ 1 carry no load and are left out.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4.5))
    ps = result.particle_stress
    col, factor, label = criterion_index(result.config)
    levels = report_levels(result.curve) if levels is None else levels
    for lv in levels:
        t = ps[ps["level"] == lv]
        if t.empty:
            continue
        ax.loglog(t["d_mid"] * 1e3, t[col] / 1e6, "o-", ms=3, label=_label(float(t["sigma_v"].iloc[0])))
    if not ps.empty:
        t = ps.drop_duplicates("d_mid").sort_values("d_mid")
        ax.loglog(t["d_mid"] * 1e3, factor * t["q_m"] / 1e6, "k--", lw=2, label="mean strength")
    ax.set(xlabel="d [mm]", ylabel=f"mean {label} [MPa]", title=f"particle stress ({result.config.breakage.criterion})")
    _plain_minor_ticks(ax.xaxis)
    ax.legend(fontsize=7)
    return ax


def _summary_text(row: dict) -> str:
    def ok(key):
        v = row.get(key)
        return v is not None and not (isinstance(v, float) and not np.isfinite(v))

    parts = [f"d_n = {row['nominal_diameter'] * 1e3:g} mm, breakage: {row['breakage']}; "
             f"{row['particles_initial']} → {row['particles']} particles ({row['broken']} breakages) at "
             f"σ_v = {row['sigma_v_end'] / 1e6:.3g} MPa."]
    if ok("yield_stress"):
        parts.append(f"Yield σ_y = {row['yield_stress'] / 1e6:.3g} MPa, σ_y/σ_0 = {row['yield_ratio']:.3g} "
                     f"(σ_0 = {row['sigma_0'] / 1e6:.3g} MPa).")
    else:
        parts.append("No yield point (too few load steps, or no bend of e against log σ_v).")
    if ok("slope"):
        parts.append(f"Post-yield slope {row['slope']:.3f} against 1/(2b) = {row['slope_predicted']:.3f} (Eq. V.17).")
    if ok("D"):
        parts.append(f"Fractal D = {row['D']:.2f} (r² {row['D_r2']:.3f}) over {row['d_lo'] * 1e3:.3g}–"
                     f"{row['d_hi'] * 1e3:.3g} mm (Eq. V.19).")
    else:
        parts.append("No fractal fit (nothing crushed below the initial sizes).")
    parts.append(f"{100 * row['mass_initial_sizes']:.1f} % of the mass is still in the initial sizes.")
    return " ".join(parts)


def strength_law_text(config) -> str:
    """One sentence on a run's strength law: q_0 at d_n, where it comes from, m and the hardening."""
    b = config.breakage
    law = config.strength_law()
    source = ("Table V.2" if b.q_s is None else "breakage.q_s" if b.strength_diameter is None
              else f"breakage.q_s at {b.strength_diameter * 1e3:.4g} mm")
    hardening = "−3/m, Eq. V.12" if b.size_exponent is None else "breakage.size_exponent, Eq. IV.5"
    return (f"Particle strengths (Eq. V.16): q_0 = {strength_at_nominal_size(config) / 1e6:.4g} MPa at d_n "
            f"({source}), Weibull m = {law.m:.3g}, q_0 ∝ d^{law.exponent:.3f} ({hardening}).")


def _table_for_page(summary: pd.DataFrame) -> pd.DataFrame:
    """The summary in the units of the thesis's text (mm, MPa) for the HTML page."""
    t = summary.copy()
    for k in ("nominal_diameter", "d_lo", "d_hi"):
        t[k] = t[k] * 1e3
    for k in ("q_s", "sigma_0", "sigma_v_end", "yield_stress"):
        t[k] = t[k] / 1e6
    return t.rename(columns={"nominal_diameter": "d_n [mm]", "q_s": "q_s [MPa]", "sigma_0": "σ_0 [MPa]",
                             "sigma_v_end": "σ_v end [MPa]", "yield_stress": "σ_y [MPa]", "yield_ratio": "σ_y/σ_0",
                             "slope_predicted": "1/(2b)", "d_lo": "D from [mm]", "d_hi": "D to [mm]",
                             "mass_initial_sizes": "mass in initial sizes", "wall_time": "wall time [s]"})


def write_run_report(result, directory, *, name: str = "oedometer", lab=None) -> list[Path]:
    """Figures (PNG, SVG), ``analysis.csv`` (the :func:`run_summary` row) and ``<name>.html`` of one run.

    ``lab``: measured compression records to set beside the run, as :func:`write_study_report`
    does (``ncl_lab.csv``, the figure ``vs_lab``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.report.html import Section, write_html_report
    from rockfill.report.lab_strength import lab_strength_section
    from rockfill.report.output import save_figure, write_csv

    out = Path(directory)
    summary = run_summary({result.config.name: result})
    row = summary.iloc[0].to_dict()
    files = [write_csv(out / "analysis.csv", summary, float_format="%.6g")]
    figs = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_compression(result, ax)
    figs += save_figure(fig, out / "fig_compression")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_gradations(result, ax)
    figs += save_figure(fig, out / "fig_gradation")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_cn(result, ax)
    figs += save_figure(fig, out / "fig_cn")
    if not result.particle_stress.empty:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        plot_particle_stress(result, ax)
        figs += save_figure(fig, out / "fig_particle_stress")
        if "cn" in result.particle_stress.columns:
            fig, ax = plt.subplots(figsize=(6.5, 4.5))
            plot_cn_by_size(result, ax)
            figs += save_figure(fig, out / "fig_cn_size")
    files += figs
    sections = [Section("Result", _summary_text(row) + " " + strength_law_text(result.config),
                        tables=[("analysis", _table_for_page(summary))],
                        figures=[p for p in figs if p.suffix == ".svg"])]
    if lab:
        section, lab_files = _lab_section({result.config.name: result}, lab, out, "vs_lab")
        sections.append(section)
        files += lab_files
    strength = lab_strength_section(out)
    if strength is not None:
        sections.append(strength)
    note = ("rockfill oedometer run; the NCL and gradation go through rockfill.lab as a measured test's would "
            "(yield at the maximum curvature of e against log σ_v, N_cum over the right-hand part).")
    files.append(write_html_report(out / f"{name}.html", f"Virtual oedometer test: {result.config.name}", sections,
                                   note=note))
    return files


def plot_study_cn(results: dict, axes=None):
    """Final proportion of each CN by number and by mass, one bar group per run (Fig. V.19)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    return _cn_bars(axes, [(name, r.cn[r.cn["level"] == r.cn["level"].max()]) for name, r in results.items()],
                    ", last level")


def ncl_table(records) -> pd.DataFrame:
    """Yield and post-yield slope of compression records, simulated or measured alike (:func:`ncl_fits`).

    One row per record: ``test_id, origin`` (``"simulation"`` or ``"lab"``), ``sigma_v_end``,
    ``yield_stress`` [Pa], ``yield_void_ratio``, ``slope`` (NaN where it cannot be had).
    """
    rows = []
    nan = float("nan")
    for rec in records:
        y, line = ncl_fits(rec)
        rows.append(dict(test_id=rec.test_id, origin=rec.origin, sigma_v_end=float(rec.vertical_stress[-1]),
                         yield_stress=y.stress if y else nan, yield_void_ratio=y.void_ratio if y else nan,
                         slope=line.slope if line else nan))
    return pd.DataFrame(rows, columns=["test_id", "origin", "sigma_v_end", "yield_stress", "yield_void_ratio",
                                       "slope"])


def plot_against_lab(results: dict, lab, axes=None):
    """The study's NCLs (lines) beside measured ones (markers): e–log σ_v and log e–log σ_v (Fig. V.16b).

    A lab test whose ``test_id`` is a run's name (``dn2.5mm``) is drawn in that run's colour.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    colour = _twin_colours(results)
    for ax, scale in zip(axes, ("semilog", "loglog")):
        for name, r in results.items():
            ax.plot(r.record.vertical_stress / 1e6, r.record.void_ratio, color=colour(name),
                    ls="-" if r.config.breakage.enabled else "--", label=f"{name} (DEM)")
        for rec in lab:
            ax.plot(rec.vertical_stress / 1e6, rec.void_ratio, "o", ms=3, mfc="none", color=colour(rec.test_id),
                    label=f"{rec.test_id} (lab)")
        ax.set_xscale("log")
        if scale == "loglog":
            ax.set_yscale("log")
            _plain_minor_ticks(ax.yaxis)
        ax.set(xlabel=r"$\sigma_v$ [MPa]", ylabel="e [-]")
    axes[0].set_title("(a) e against log σ_v")
    axes[1].set_title("(b) log e against log σ_v")
    axes[1].legend(fontsize=7)
    return axes


def _lab_section(results: dict, lab, out: Path, stem: str):
    """``ncl_lab.csv``, the figure ``<stem>`` and the page section that set measured NCLs beside runs."""
    import matplotlib.pyplot as plt

    from rockfill.report.html import Section
    from rockfill.report.output import save_figure, write_csv

    ncl = ncl_table([r.record for r in results.values()] + list(lab))
    files = [write_csv(out / "ncl_lab.csv", ncl, float_format="%.6g")]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_against_lab(results, lab, ax)
    figs = save_figure(fig, out / stem)
    page = ncl.assign(sigma_v_end=ncl["sigma_v_end"] / 1e6, yield_stress=ncl["yield_stress"] / 1e6).rename(
        columns={"sigma_v_end": "σ_v end [MPa]", "yield_stress": "σ_y [MPa]", "yield_void_ratio": "e_y"})
    section = Section("Against the laboratory", "The measured NCLs through the same fits as the runs' (yield at "
                      "the bend of e against log σ_v, the post-yield slope from there on).",
                      tables=[("NCLs", page)], figures=[p for p in figs if p.suffix == ".svg"])
    return section, files + figs


def write_study_report(results: dict, out, *, title: str = "Virtual oedometer study",
                       figures: list | None = None, lab=None) -> list[Path]:
    """``summary.csv`` (:func:`run_summary`), the final CN figure and ``oedometer_study.html`` of a study.

    ``figures``: more figure files (the study's curves) to show on the page; their SVGs are linked.
    ``lab``: measured compression records (:func:`rockfill.lab.compression.read_compression_records`)
    to set beside the runs: ``ncl_lab.csv`` (:func:`ncl_table` of the runs and of them, the same
    fits) and the figure ``study_vs_lab`` (:func:`plot_against_lab`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rockfill.report.html import Section, write_html_report
    from rockfill.report.lab_strength import lab_strength_section
    from rockfill.report.output import save_figure, write_csv

    out = Path(out)
    summary = run_summary(results)
    files = [write_csv(out / "summary.csv", summary, float_format="%.6g")]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_study_cn(results, ax)
    cn_figs = save_figure(fig, out / "study_cn")
    files += cn_figs
    figs = list(figures or []) + cn_figs
    text = ("One row per run: the lab's analysis of its NCL (yield at the bend of e against log σ_v, the "
            "post-yield slope against 1/(2b) of Eq. V.17) and of its final gradation (fractal D of N_cum over "
            "the right-hand part, Eq. V.19), as on each run's own page.")
    sections = [Section("Runs", text, tables=[("summary", _table_for_page(summary))],
                        figures=[Path(p) for p in figs if Path(p).suffix == ".svg"])]
    if lab:
        section, lab_files = _lab_section(results, lab, out, "study_vs_lab")
        sections.append(section)
        files += lab_files
    strength = lab_strength_section(out)
    if strength is not None:
        sections.append(strength)
    files.append(write_html_report(out / "oedometer_study.html", title, sections,
                                   note="Each run's own figures and page are in its folder (<run>/oedometer.html)."))
    return files
