"""Parametric studies of the virtual single-particle crushing test (SPEC C3, thesis Ch. IV §3).

A study is a table of rows, each a set of dotted overrides of one base
:class:`~rockfill.experiments.single_crushing.CrushingConfig` (Table IV.3 by default), run by
:func:`rockfill.sweep.ensemble.run_ensemble` (local Dask cluster, a Dask scheduler, or serial),
resumable row by row. The studies of the thesis:

========================  =================================================  ==============
name                      varies                                             thesis figure
========================  =================================================  ==============
``loading_rate``          platen speed 0.001–0.32 m/s                        Fig. IV.9
``ball_size``             d_e 1.90 → 0.36 mm (24 → 6433 balls, REV)          Fig. IV.10
``rev``                   the same + 0.33 mm, 0° and 90°, bonded share       Fig. IV.10
``orientation``           HCP tilt 0°, 30°, 60°, 90°                         Fig. IV.12
``agglomerate_size``      d and d_e together (π groups of Eq. IV.16 fixed)   Fig. IV.15
``size_flaws``            d at fixed d_e, intact and 10 % deleted balls      Fig. IV.16
``flaw_size``             1, 2, 3 balls per flaw × 4 flaw numbers            Fig. IV.17
``flaw_number``           flaw number at flaw sizes 1–8                      Fig. IV.18
``flaw_ratio``            flaw volume ratio at fixed flaw sizes              Fig. IV.19
``weibull``               30 seeded flawed agglomerates of ≈600 balls        (A2 on C2)
========================  =================================================  ==============

Flawed cases run ``realisations`` seeds (six by default, as the thesis) and are reported as
mean ± standard deviation. ``quick=True`` (or ``n_balls=``) runs every study on a coarser
reference agglomerate (≈230 balls instead of 6433: d_e = 1 mm) with two realisations, so a
study finishes in minutes on a laptop; flaw numbers are then scaled by the ball count so the
deleted fractions stay the thesis's. Each row's key carries a hash of its full config, so a
resumed study never reuses a result computed with other parameters.

Caveats measured with the default ``builder = "yade"`` (the thesis's calibration belongs to
YADE's rounding-made bond network, see :mod:`rockfill.breakage.agglomerates`): which touching
pairs bond depends on the absolute lengths, so (i) the Buckingham study scales by powers of two,
which keep every float comparison, and σ_f is then the same to the last bit, while a ×1.5
scaling changes the network (775 → 675 bonds at 230 balls) and σ_f by tens of per cent;
(ii) the coarse quick agglomerates bond 55–72 % of their touching pairs against 44 % for the
thesis's 6433 balls, so they are stronger and often do not split by 3 % strain
(``runs_without_failure`` in the findings counts runs whose σ_f is the end force). The
``rev`` study uses the config's builder and reports the bonded share (bonds / touching pairs)
per d_e: run it with the default config for the thesis's network and with
``single_crushing_lattice.toml`` for the ``lattice`` network (the same at every d_e) at its
calibrated strength (at Table IV.3 strengths the lattice network mostly does not fail by 3 %).

Pieces: every run reports the main pieces (≥ 10 % of the volume) both as components of the
intact bonds (``main_pieces``) and as pieces separated by open cracks
(``crack_main_pieces``, :func:`rockfill.breakage.fragments.find_crack_pieces`).

Weibull set: the platens are seated by ``seating.min_contacts`` (see
:class:`~rockfill.experiments.single_crushing.SeatingSection`); the fit uses the tests a lab
would keep (:func:`valid_tests`: seated, loaded, at least one bond broken — a test whose load
vanished without a broken bond is a particle that slipped out between the frictionless
platens). The findings give ``n_runs``, ``n_valid``, ``n_no_bond_broken``.

:func:`run_study` writes ``<study>_runs.csv`` (one row per simulation), ``<study>_summary.csv``
(per case: mean, std, n), ``<study>.json`` (tables, curves, findings), thesis-style figures as
PNG + SVG and ``<study>.html``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from rockfill.config import validate_config, with_overrides
from rockfill.errors import InputError

__all__ = ["STUDIES", "StudyDefinition", "StudyResult", "DEFAULT_CONFIG", "QUICK_BALL_DIAMETER",
           "load_default_config", "get_study", "valid_tests", "weibull_records", "study_rows", "run_crushing_case",
           "summarise_crushing_result", "tabulate_study", "assess_study", "plot_study", "run_study"]

#: The Table IV.3 config shipped with rockfill.
DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "data" / "configs" / "single_crushing.toml"
#: Ball diameter [m] of the reference agglomerate in quick mode (230 balls in the 7.76 mm carving sphere).
QUICK_BALL_DIAMETER = 1.0e-3
#: Ball count of the thesis's reference agglomerate (Table IV.3).
THESIS_BALLS = 6433
#: Thesis flaw numbers of §3.3.2 (in 6433 balls), used as fractions of the ball count.
THESIS_FLAW_NUMBERS = (129, 257, 515, 772)
#: Points kept of each force–displacement curve in the study tables.
CURVE_POINTS = 300


def load_default_config():
    """The Table IV.3 crushing config (``rockfill/data/configs/single_crushing.toml``)."""
    from rockfill.config import load_config
    from rockfill.experiments.single_crushing import CrushingConfig

    return load_config(CrushingConfig, DEFAULT_CONFIG)


# ----------------------------------------------------------------------------- one run


def _downsample(n: int, keep: int, points: int) -> np.ndarray:
    idx = np.unique(np.round(np.linspace(0, n - 1, min(n, points))).astype(int))
    return np.unique(np.append(idx, keep))


def summarise_crushing_result(res, curve_points: int = CURVE_POINTS) -> dict:
    """Scalars and thinned curves of one :class:`CrushingTestResult`, JSON-ready.

    The curves (``curve_displacement`` [m], ``curve_force`` [N], ``curve_broken``: broken
    bonds so far) keep ``curve_points`` evenly spaced records plus the peak.
    """
    out = res.summary()
    out.pop("largest_fragments", None)
    frag = res.fragments
    fr = frag.volume_fractions
    out.update(
        broken_at_peak=int(sum(res.broken_at_peak)),
        broken_end=int(len(res.breaks)),
        main_pieces=int(frag.main_pieces(0.1).size),
        largest_fraction=float(fr[0]) if fr.size else float("nan"),
        second_fraction=float(fr[1]) if fr.size > 1 else 0.0,
        third_fraction=float(fr[2]) if fr.size > 2 else 0.0,
    )
    h = res.history
    peak = int(np.argmin(np.abs(h["displacement"].to_numpy() - res.displacement_at_peak)))
    idx = _downsample(len(h), peak, curve_points)
    out["curve_displacement"] = h["displacement"].to_numpy()[idx].tolist()
    out["curve_force"] = h["force"].to_numpy()[idx].tolist()
    out["curve_broken"] = (h["tensile"] + h["shear"]).to_numpy()[idx].tolist()
    return out


def run_crushing_case(base: dict, overrides: dict, curve_points: int = CURVE_POINTS, **labels) -> dict:
    """Ensemble task: one crushing test of ``base`` with dotted ``overrides``.

    ``labels`` (study, case, realisation, the varied values) only describe the row.
    """
    from rockfill.experiments.single_crushing import CrushingConfig, SingleParticleCrushingTest

    cfg = with_overrides(validate_config(CrushingConfig, base, source="study base config"), overrides)
    return summarise_crushing_result(SingleParticleCrushingTest(cfg).run(progress=False), curve_points)


# ----------------------------------------------------------------------------- study definitions


@dataclass(frozen=True)
class StudyDefinition:
    """One parametric study: what varies, how it is plotted, which thesis figure it mirrors.

    ``cases(cfg, quick) -> list of (label dict, overrides dict, flawed?)`` builds the cases from
    the reference config; flawed cases get one row per realisation.
    """

    name: str
    title: str
    figure: str
    x: str
    group: str | None
    cases: Callable = field(repr=False)
    text: str = ""


def _count_balls(cfg) -> int:
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    clean = with_overrides(cfg, {"agglomerate.flaw_volume_ratio": 0.0, "agglomerate.n_flaws": 0})
    return SingleParticleCrushingTest(clean).build_agglomerate().n_balls


def _si(x: float) -> float:
    # 6 significant digits: 0.36*1e-3 and 0.36e-3 differ in the last bit, and YADE's
    # rounding-made bond network (builder "yade") depends on that bit
    return float(f"{x:.6g}")


def _cases_loading_rate(cfg, quick):
    rates = (0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32) if quick else \
        (0.001, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32)
    return [({"loading_rate": v}, {"run.loading_rate": v}, False) for v in rates]


def _cases_ball_size(cfg, quick):
    d = np.geomspace(1.90e-3, 0.36e-3, 12)
    if quick:
        d = d[d >= 0.7e-3]
    return [({"ball_diameter": _si(v)}, {"agglomerate.ball_diameter": _si(v)}, False) for v in d]


#: REV study (``rev``): the ball diameters of Fig. IV.10 plus a finer one [m] (≈8.3k balls), and
#: the 90° HCP as a second realisation from this ball diameter up [m] (the cheap cases, ≤ ≈1500 balls).
#: ``REV_EXTRA_BALL_DIAMETER = None`` leaves the finer case out (it costs 1.4 × the 6433-ball run).
REV_EXTRA_BALL_DIAMETER: float | None = 0.33e-3
REV_SECOND_ORIENTATION_FROM = 0.55e-3


def _cases_rev(cfg, quick):
    d = list(np.geomspace(1.90e-3, 0.36e-3, 12))
    if quick:
        d = [v for v in d if v >= 0.7e-3]
    elif REV_EXTRA_BALL_DIAMETER:
        d.append(REV_EXTRA_BALL_DIAMETER)
    out = []
    for o in (0.0, 90.0):
        for v in d:
            if o == 0.0 or v >= REV_SECOND_ORIENTATION_FROM:
                out.append(({"ball_diameter": _si(v), "orientation": o},
                            {"agglomerate.ball_diameter": _si(v), "agglomerate.orientation": o}, False))
    return out


def _cases_orientation(cfg, quick):
    return [({"orientation": v}, {"agglomerate.orientation": v}, False) for v in (0.0, 30.0, 60.0, 90.0)]


def _scaled_size(cfg, k):
    a = cfg.agglomerate
    ov = {"agglomerate.diameter": a.diameter * k, "agglomerate.ball_diameter": a.ball_diameter * k}
    if a.carve_diameter is not None:
        ov["agglomerate.carve_diameter"] = a.carve_diameter * k
    return ov


_EXACT_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)


def _cases_agglomerate_size(cfg, quick):
    # powers of two scale every coordinate exactly, so even YADE's rounding-made bond network is
    # the same at every size; 1.5 and 3 show what a non-exact scaling does to it
    ks = (0.25, 0.5, 1.0, 1.5, 2.0, 4.0) if not quick else (0.5, 1.0, 1.5, 2.0)
    return [({"diameter": cfg.agglomerate.diameter * k, "scale": k}, _scaled_size(cfg, k), False) for k in ks]


def _cases_size_flaws(cfg, quick):
    a = cfg.agglomerate
    ks = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.15, 1.3) if not quick else (0.5, 0.75, 1.0, 1.3)
    out = []
    for k in ks:
        ov = {"agglomerate.diameter": _si(a.diameter * k)}
        if a.carve_diameter is not None:
            ov["agglomerate.carve_diameter"] = _si(a.carve_diameter * k)
        for ratio in (0.0, 0.10):
            out.append(({"diameter": _si(a.diameter * k), "flaw_volume_ratio": ratio},
                        {**ov, "agglomerate.flaw_volume_ratio": ratio}, ratio > 0))
    return out


def _flaw_count(n_balls, fraction, size=1):
    return max(1, int(round(fraction * n_balls / size)))


def _cases_flaw_size(cfg, quick):
    n = _count_balls(cfg)
    out = []
    for thesis_n in THESIS_FLAW_NUMBERS:
        nf = _flaw_count(n, thesis_n / THESIS_BALLS)
        for size in (1, 2, 3):
            out.append(({"n_flaws": nf, "flaw_size": size, "thesis_n_flaws": thesis_n},
                        {"agglomerate.n_flaws": nf, "agglomerate.flaw_size": size}, True))
    return out


def _cases_flaw_number(cfg, quick):
    n = _count_balls(cfg)
    sizes = (1, 2, 4) if quick else tuple(range(1, 9))
    fractions = (0.005, 0.01, 0.02, 0.04, 0.08)  # flaws per ball, doubling (a semi-log axis)
    out = []
    for size in sizes:
        for nf in sorted({_flaw_count(n, f) for f in fractions}):
            if nf * size <= 0.4 * n:  # beyond ~40 % deleted the thesis's agglomerates lose all strength
                out.append(({"n_flaws": nf, "flaw_size": size},
                            {"agglomerate.n_flaws": nf, "agglomerate.flaw_size": size}, True))
    return out


def _cases_flaw_ratio(cfg, quick):
    n = _count_balls(cfg)
    ratios = (0.05, 0.10, 0.20, 0.30) if quick else (0.02, 0.05, 0.10, 0.15, 0.20, 0.30)
    sizes = (1, 3) if quick else (1, 2, 3)
    out = []
    for size in sizes:
        for r in ratios:
            nf = _flaw_count(n, r, size)
            out.append(({"flaw_volume_ratio": r, "flaw_size": size, "n_flaws": nf},
                        {"agglomerate.n_flaws": nf, "agglomerate.flaw_size": size}, True))
    return out


def _cases_weibull(cfg, quick):
    # one case, every realisation a different flawed agglomerate; ≈600 balls at full size
    ov = {"agglomerate.flaw_volume_ratio": 0.10}
    if not quick:
        ov["agglomerate.ball_diameter"] = 0.75e-3
    return [({"flaw_volume_ratio": 0.10}, ov, True)]


STUDIES: dict[str, StudyDefinition] = {s.name: s for s in (
    StudyDefinition("loading_rate", "Effect of loading rate", "Fig. IV.9", "loading_rate", None,
                    _cases_loading_rate, "Peak force and broken bonds against the platen speed."),
    StudyDefinition("ball_size", "Effect of elementary ball size (REV)", "Fig. IV.10", "ball_diameter", None,
                    _cases_ball_size, "σ_f and ball number N_e against d_e at fixed d."),
    StudyDefinition("rev", "REV: strength against the ball number", "Fig. IV.10", "n_balls",
                    "orientation", _cases_rev,
                    "σ_f against the ball number N_e at fixed d with the config's bond network ('yade': the "
                    "thesis's, bonded share varying with d_e; 'lattice': every touching pair, e.g. "
                    "single_crushing_lattice.toml), 0° and 90° HCP; does σ_f settle above ≈5000 balls?"),
    StudyDefinition("orientation", "Effect of HCP orientation", "Fig. IV.12", "orientation", None,
                    _cases_orientation, "Force–displacement curves for lattice tilts 0–90°."),
    StudyDefinition("agglomerate_size", "Buckingham π check (Eq. IV.16)", "Fig. IV.15", "diameter", None,
                    _cases_agglomerate_size, "d and d_e scaled together, E, t, c, ρ, v fixed: σ_f constant, F_f ∝ d²."),
    StudyDefinition("size_flaws", "Agglomerate size with and without 10 % flaws", "Fig. IV.16", "diameter",
                    "flaw_volume_ratio", _cases_size_flaws, "σ_f and N_e against d at fixed d_e."),
    StudyDefinition("flaw_size", "Effect of flaw size", "Fig. IV.17", "flaw_size", "thesis_n_flaws",
                    _cases_flaw_size, "σ_f against balls per flaw for four flaw numbers (fractions of 6433)."),
    StudyDefinition("flaw_number", "Effect of flaw number", "Fig. IV.18", "n_flaws", "flaw_size",
                    _cases_flaw_number, "σ_f against flaw number (semi-log) for several flaw sizes."),
    StudyDefinition("flaw_ratio", "Effect of flaw volume ratio", "Fig. IV.19", "flaw_volume_ratio", "flaw_size",
                    _cases_flaw_ratio, "σ_f against the deleted fraction for fixed flaw sizes."),
    StudyDefinition("weibull", "Weibull statistics of simulated strengths", "A2 on C2", "realisation", None,
                    _cases_weibull, "Strengths of seeded flawed agglomerates fitted like the lab's."),
)}


def get_study(name: str) -> StudyDefinition:
    """The study called ``name`` (InputError listing the known ones otherwise)."""
    if name not in STUDIES:
        raise InputError("unknown study", field="study", value=name, allowed=", ".join(STUDIES))
    return STUDIES[name]


def _key(study: str, labels: dict, cfg_dump: dict) -> str:
    text = "_".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in labels.items())
    digest = hashlib.sha1(json.dumps(cfg_dump, sort_keys=True).encode()).hexdigest()[:10]
    return f"{study}_{text}_{digest}".replace(" ", "")


def study_rows(name: str, config=None, *, quick: bool = False, ball_diameter: float | None = None,
               realisations: int | None = None, seed: int = 0, max_strain: float | None = None) -> list[dict]:
    """Ensemble rows of a study: one per case and, for flawed cases, per realisation.

    Parameters
    ----------
    name : str
        One of :data:`STUDIES`.
    config : CrushingConfig, optional
        Reference config (default: the shipped Table IV.3 file).
    quick : bool
        Coarse reference agglomerate (d_e = :data:`QUICK_BALL_DIAMETER`), fewer cases,
        2 realisations (the Weibull study keeps 30).
    ball_diameter : float, optional
        Reference ball diameter [m], overriding the config's (and quick's).
    realisations : int, optional
        Seeds per flawed case (default 6, quick 2; Weibull 30).
    seed : int
        First seed: realisation r uses ``seed + r`` in every case (common random numbers).
    max_strain : float, optional
        Override of ``run.max_strain`` (shortened runs for tests).

    Returns
    -------
    list of dict
        Each with ``key``, ``base`` (the reference config as a dict), ``overrides`` (dotted
        paths), ``study``, ``case``, ``realisation`` and the varied values.
    """
    study = get_study(name)
    cfg = load_default_config() if config is None else config
    ref = {}
    if quick:
        ref["agglomerate.ball_diameter"] = QUICK_BALL_DIAMETER
    if ball_diameter is not None:
        ref["agglomerate.ball_diameter"] = ball_diameter
    if max_strain is not None:
        ref["run.max_strain"] = max_strain
    cfg = with_overrides(cfg, ref)
    if realisations is None:
        realisations = 30 if name == "weibull" else (2 if quick else 6)
    if int(realisations) != realisations or realisations < 1 or (name == "weibull" and realisations < 3):
        raise InputError("must be a positive integer (>= 3 for weibull)", field="realisations", value=realisations)
    base = cfg.model_dump()
    rows = []
    for case, (labels, overrides, flawed) in enumerate(study.cases(cfg, quick)):
        for r in range(int(realisations) if flawed else 1):
            ov = dict(overrides)
            if flawed:
                ov["agglomerate.seed"] = seed + r
            full = with_overrides(cfg, ov).model_dump()
            lab = {**labels, "realisation": r} if flawed else dict(labels)
            rows.append({"key": _key(name, lab, full), "base": base, "overrides": ov, "study": name,
                         "case": case, "realisation": r,
                         "diameter": full["agglomerate"]["diameter"], **labels})
    return rows


# ----------------------------------------------------------------------------- tables


_CURVES = ("curve_displacement", "curve_force", "curve_broken")


def _split_curves(table: pd.DataFrame):
    curves = {row["key"]: {c: row[c] for c in _CURVES if c in table.columns} for _, row in table.iterrows()}
    runs = table.drop(columns=[c for c in (*_CURVES, "base", "overrides") if c in table.columns])
    return runs, curves


def tabulate_study(name: str, runs: pd.DataFrame) -> pd.DataFrame:
    """Per case of a study: mean, standard deviation and count of σ_f and F_f.

    ``runs`` is the per-simulation table (one row per realisation). Columns:
    the varied values, ``n``, ``strength_mean``, ``strength_std`` [Pa], ``peak_force_mean``,
    ``peak_force_std`` [N], ``n_balls``, ``n_bonds``, ``broken_at_peak``, ``main_pieces``.
    """
    get_study(name)
    label_cols = [c for c in runs.columns if c not in ("key", "study", "realisation")
                  and c in _label_columns(runs)]
    g = runs.groupby("case", sort=True)
    out = g[label_cols].first()
    out["n"] = g.size()
    for q in ("strength", "peak_force", "displacement_at_peak"):
        out[f"{q}_mean"] = g[q].mean()
        out[f"{q}_std"] = g[q].std(ddof=1).fillna(0.0)
    for q in ("n_balls", "n_bonds", "n_touching", "bonded_share", "broken_at_peak", "main_pieces",
              "crack_main_pieces"):
        if q in runs:
            out[q] = g[q].mean()
    return out.reset_index()


def _label_columns(runs):
    results = {"peak_force", "strength", "displacement_at_peak", "n_balls", "n_bonds", "n_touching", "bonded_share",
               "failed", "crack_axis_angle", "crack_axis_offset", "crack_thickness", "broken_tensile_at_peak",
               "broken_shear_at_peak", "broken_tensile_end", "broken_shear_end", "n_fragments", "steps", "dt",
               "wall_time", "rule", "seat", "seated", "removed_balls", "broken_at_peak", "broken_end",
               "main_pieces", "crack_main_pieces", "crack_largest_fraction", "largest_fraction",
               "second_fraction", "third_fraction", "case"}
    return [c for c in runs.columns if c not in results]


# ----------------------------------------------------------------------------- findings


def _fit_power(x, y):
    """``y = a x^b`` by least squares on logs; (a, b, R²)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = (x > 0) & (y > 0)
    if ok.sum() < 2:
        return float("nan"), float("nan"), float("nan")
    lx, ly = np.log(x[ok]), np.log(y[ok])
    b, la = np.polyfit(lx, ly, 1)
    res = ly - (la + b * lx)
    r2 = 1.0 - res.var() / ly.var() if ly.var() > 0 else 1.0
    return float(np.exp(la)), float(b), float(r2)


def _decreasing(y) -> bool:
    y = np.asarray(y, float)
    return bool(y.size > 1 and y[-1] < y[0])


def _pieces(runs) -> dict:
    counts = runs["main_pieces"].value_counts().sort_index()
    out = {"main_pieces_counts": {int(k): int(v) for k, v in counts.items()},
           "split_in_two_or_three": float(runs["main_pieces"].isin([2, 3]).mean())}
    if "crack_main_pieces" in runs:
        cc = runs["crack_main_pieces"].value_counts().sort_index()
        out["crack_main_pieces_counts"] = {int(k): int(v) for k, v in cc.items()}
        out["crack_split_in_two_or_three"] = float(runs["crack_main_pieces"].isin([2, 3]).mean())
    if "rule" in runs:
        # "global max": no main drop by max_strain, so σ_f is the end force, not a failure
        out["runs_without_failure"] = int((runs["rule"] == "global max").sum())
    if "peak_force" in runs and len(runs):
        # without the seating rule (seating.min_contacts = 0) an apex ball on two supports rolls
        # off the frictionless platen and the body sits a layer spacing lower: never loaded
        out["runs_not_loaded"] = int((runs["peak_force"] < 0.05 * runs["peak_force"].median()).sum())
    return out


def valid_tests(runs: pd.DataFrame) -> pd.Series:
    """Which simulated tests a lab would keep: seated, loaded, and at least one bond broken.

    A test in which no bond broke lost its load because the particle slipped out between
    the frictionless platens (loaded through two single balls not on one vertical), not
    because it failed; a lab discards such a test.
    """
    ok = (runs["broken_end"] > 0) & (runs["peak_force"] > 0)
    if "seated" in runs:
        ok &= runs["seated"].astype(bool)
    return ok


def weibull_records(runs: pd.DataFrame, curves: dict, size_class: str = "simulation"):
    """The simulated tests of a study as :class:`CrushingRecord` (thinned curves), for :mod:`rockfill.lab`."""
    from rockfill.records import CrushingRecord

    out = []
    for _, row in runs.iterrows():
        c = curves[row["key"]]
        out.append(CrushingRecord(particle_id=row["key"], diameter=float(row["diameter"]),
                                  displacement=c["curve_displacement"], force=c["curve_force"],
                                  size_class=size_class, origin="simulation", meta={"n_balls": int(row["n_balls"])}))
    return out


def assess_study(name: str, runs: pd.DataFrame, summary: pd.DataFrame, curves: dict | None = None) -> dict:
    """Numbers and the thesis's qualitative statements checked on a study's results.

    Returns a dict of numbers and ``check_*`` booleans (peak force rising with rate above
    0.02 m/s, σ_f settled at the largest ball numbers, 0° strongest, σ_f falling with flaw
    number and flaw volume ratio, two or three main pieces, ...).
    """
    s = summary
    f: dict = _pieces(runs)
    sm, pk = s["strength_mean"].to_numpy(), s["peak_force_mean"].to_numpy()
    if name == "loading_rate":
        v = s["loading_rate"].to_numpy()
        hi = v >= 0.02 - 1e-12
        lo = v <= 0.02 + 1e-12
        f["peak_force_by_rate"] = dict(zip(map(float, v), map(float, pk)))
        f["check_peak_rises_above_0.02"] = bool(np.all(np.diff(pk[hi]) > 0))
        f["peak_ratio_0.32_to_0.02"] = float(pk[hi][-1] / pk[hi][0]) if hi.sum() > 1 else float("nan")
        f["spread_below_0.02"] = float(np.ptp(pk[lo]) / pk[lo].mean()) if lo.sum() > 1 else float("nan")
    elif name == "ball_size":
        n = s["n_balls"].to_numpy()
        a, b, r2 = _fit_power(s["ball_diameter"], n)
        f.update(ne_power_a=a, ne_power_b=b, ne_power_r2=r2, max_balls=int(n.max()))
        f["quadratic_strength_fit"] = np.polyfit(s["ball_diameter"], sm, 2).tolist() if len(s) > 2 else []
        order = np.argsort(n)
        f["strength_change_last_two"] = float(abs(sm[order[-1]] - sm[order[-2]]) / sm[order[-1]])
        f["check_settled_at_5000"] = bool(n.max() >= 5000 and f["strength_change_last_two"] < 0.1)
    elif name == "rev":
        for o, t in s.groupby("orientation"):
            t = t.sort_values("n_balls")
            n, st = t["n_balls"].to_numpy(), t["strength_mean"].to_numpy()
            key = f"{o:g}deg"
            f[f"strength_by_n_balls_{key}"] = {int(a): float(b) for a, b in zip(n, st)}
            if "bonded_share" in t:
                # the "yade" network's share of bonded touching pairs comes from rounding and
                # varies with d_e; the "lattice" network's is 1
                f[f"bonded_share_by_n_balls_{key}"] = {int(a): float(b) for a, b in zip(n, t["bonded_share"])}
            for lo in (1000, 2000, 5000):
                sel = st[n >= lo]
                f[f"strength_spread_from_{lo}_{key}"] = (float(np.ptp(sel) / sel.mean()) if sel.size > 1
                                                        else float("nan"))
            if n.size > 1:
                f[f"strength_change_last_two_{key}"] = float(abs(st[-1] - st[-2]) / st[-1])
            if o == 0.0:
                f["max_balls"] = int(n.max())
                big = st[n >= 5000]
                f["check_settled_at_5000"] = bool(big.size > 1 and np.ptp(big) / big.mean() < 0.1)
    elif name == "orientation":
        o = s["orientation"].to_numpy()
        f["peak_force_by_orientation"] = dict(zip(map(float, o), map(float, pk)))
        f["strongest_orientation"] = float(o[np.argmax(pk)])
        f["check_0_strongest"] = bool(f["strongest_orientation"] == 0.0)
    elif name == "agglomerate_size":
        a, b, r2 = _fit_power(s["diameter"], pk)
        cv = float(np.std(sm, ddof=1) / np.mean(sm)) if len(s) > 1 else 0.0
        f.update(force_power_b=b, force_power_r2=r2, strength_cv=cv,
                 check_strength_constant=bool(cv < 0.10), check_force_square_law=bool(abs(b - 2.0) < 0.2))
        exact = np.isin(s["scale"].to_numpy(), _EXACT_SCALES)
        if exact.sum() > 1:
            f["strength_cv_power_of_two_scales"] = float(np.std(sm[exact], ddof=1) / np.mean(sm[exact]))
            f["force_power_b_power_of_two_scales"] = _fit_power(s["diameter"][exact], pk[exact])[1]
    elif name == "size_flaws":
        intact = s[s["flaw_volume_ratio"] == 0.0]
        flawed = s[s["flaw_volume_ratio"] > 0.0]
        a, b, r2 = _fit_power(intact["diameter"], intact["n_balls"])
        f.update(ne_power_b=b, ne_power_r2=r2,
                 strength_intact_largest=float(intact["strength_mean"].iloc[-1]),
                 strength_flawed_largest=float(flawed["strength_mean"].iloc[-1]))
        f["check_flaws_weaken"] = bool(f["strength_flawed_largest"] < f["strength_intact_largest"])
    elif name in ("flaw_size", "flaw_number", "flaw_ratio"):
        x = STUDIES[name].x
        grp = STUDIES[name].group
        slopes, falls = {}, []
        for gv, t in s.groupby(grp):
            t = t.sort_values(x)
            xs = np.log10(t[x].to_numpy(float)) if name == "flaw_number" else t[x].to_numpy(float)
            if len(t) > 1:
                slopes[float(gv)] = float(np.polyfit(xs, t["strength_mean"], 1)[0])
                falls.append(slopes[float(gv)] < 0)
        f[f"slope_by_{grp}"] = slopes
        f[f"check_strength_falls_with_{x}"] = bool(falls and all(falls))
        if name == "flaw_ratio":
            f["quadratic_fit"] = np.polyfit(s[x], sm, 2).tolist() if len(s) > 2 else []
    elif name == "weibull" and curves is not None:
        from rockfill.lab.crushing import crushing_strength, fit_weibull_by_class

        ok = valid_tests(runs)
        f["n_runs"], f["n_valid"] = int(len(runs)), int(ok.sum())
        f["n_no_bond_broken"] = int((runs["broken_end"] == 0).sum())
        f["n_not_seated"] = int((~runs["seated"].astype(bool)).sum()) if "seated" in runs else 0
        runs = runs[ok]
        table = crushing_strength(weibull_records(runs, curves))
        for method in ("lsq", "mle"):
            fit = fit_weibull_by_class(table, method)["simulation"]
            f[f"m_{method}"], f[f"sigma0_{method}"], f[f"r2_{method}"] = fit.m, fit.sigma0, fit.r2
            f[f"m_{method}_unbiased"] = fit.m_unbiased
        f["n"] = int(len(table))
        f["strength_mean"] = float(table["strength"].mean())
        f["max_lab_vs_test_strength"] = float(np.max(np.abs(table["strength"].to_numpy() / runs["strength"].to_numpy() - 1)))
    return f


# ----------------------------------------------------------------------------- running


def plot_study(name: str, runs: pd.DataFrame, summary: pd.DataFrame, curves: dict) -> dict:
    """Thesis-style figures of a study: ``{figure key: matplotlib Figure}`` (see :mod:`.crushing_figures`)."""
    from rockfill.experiments.crushing_figures import plot_study as _plot

    return _plot(name, runs, summary, curves)


@dataclass(frozen=True)
class StudyResult:
    """What one study computed and wrote.

    Attributes
    ----------
    name : str
    runs : DataFrame
        One row per simulation (varied values + results).
    summary : DataFrame
        One row per case: ``strength_mean``/``_std`` [Pa], ``peak_force_mean``/``_std`` [N], ...
    findings : dict
        Numbers and ``check_*`` booleans of :func:`assess_study`.
    files : tuple of Path
        Everything written.
    """

    name: str
    runs: pd.DataFrame = field(repr=False)
    summary: pd.DataFrame = field(repr=False)
    findings: dict = field(repr=False)
    curves: dict = field(repr=False, default_factory=dict)
    files: tuple = ()

    def plot(self, ax=None):
        """σ_f (mean ± std) against the study's varied quantity. Returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        st = STUDIES[self.name]
        if st.x in self.summary:
            from rockfill.experiments.crushing_figures import draw_errorbars

            draw_errorbars(ax, self.summary, st.x, st.group)
        else:  # one case (weibull): every realisation
            ax.plot(self.runs[st.x], self.runs["strength"] / 1e6, "o")
        ax.set(xlabel=st.x, ylabel="σ_f [MPa]", title=f"{st.title} ({st.figure})")
        return ax


def run_study(name: str, config=None, *, out_dir, quick: bool = False, ball_diameter: float | None = None,
              realisations: int | None = None, seed: int = 0, max_strain: float | None = None,
              scheduler: str | None = None, n_workers: int | None = None, progress: bool = True) -> StudyResult:
    """Run one study through :func:`run_ensemble` and write its tables, figures and report.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    config : CrushingConfig, optional
        Reference config (default: Table IV.3).
    out_dir : path
        Output folder; finished simulations are kept in ``<out_dir>/rows`` so a rerun resumes.
    quick, ball_diameter, realisations, seed, max_strain
        See :func:`study_rows`.
    scheduler, n_workers
        See :func:`run_ensemble`: ``None`` = local Dask cluster, ``"serial"``, or an address.
    progress : bool
        Progress bar over the simulations.

    Returns
    -------
    StudyResult
    """
    from rockfill.report.html import Section, write_html_report
    from rockfill.report.output import save_figure, write_csv, write_json
    from rockfill.sweep.ensemble import run_ensemble

    out = Path(out_dir)
    rows = study_rows(name, config, quick=quick, ball_diameter=ball_diameter, realisations=realisations,
                      seed=seed, max_strain=max_strain)
    table = run_ensemble(run_crushing_case, rows, out_dir=out, scheduler=scheduler, n_workers=n_workers,
                         progress=progress, description=f"study {name}")
    runs, curves = _split_curves(table)
    summary = tabulate_study(name, runs)
    findings = assess_study(name, runs, summary, curves)
    st = STUDIES[name]
    files = [write_csv(out / f"{name}_runs.csv", runs), write_csv(out / f"{name}_summary.csv", summary)]
    figs = []
    for key, fig in plot_study(name, runs, summary, curves).items():
        figs += save_figure(fig, out / f"{name}_{key}")
    files += figs
    meta = {"study": name, "title": st.title, "thesis_figure": st.figure, "quick": quick,
            "reference_ball_diameter": rows[0]["base"]["agglomerate"]["ball_diameter"],
            "n_simulations": len(rows), "scheduler": scheduler or "local"}
    files.append(write_json(out / f"{name}.json", {"meta": meta, "findings": findings, "summary": summary,
                                                   "runs": runs, "curves": curves}))
    show = [c for c in summary.columns if c not in ("case",)]
    text = (f"{st.text} {len(rows)} simulations; reference ball diameter "
            f"{meta['reference_ball_diameter'] * 1e3:g} mm{' (quick)' if quick else ''}.")
    fnd = pd.DataFrame({"finding": list(findings), "value": [json.dumps(v) if isinstance(v, (dict, list)) else v
                                                             for v in findings.values()]})
    files.append(write_html_report(out / f"{name}.html", f"{st.title} ({st.figure})", [
        Section("Summary", text, tables=[("per case", summary[show]), ("findings", fnd.astype(str))],
                figures=[p for p in figs if p.suffix == ".svg"]),
    ], note="rockfill crush study"))
    return StudyResult(name, runs, summary, findings, curves, tuple(files))
