"""The crushing studies and how each builds its cases (thesis Ch. IV §3, Figs. IV.9–IV.19).

Room: experiments, crushing studies (see :mod:`.crushing_studies`). Holds
:class:`StudyDefinition`, one ``_cases_<study>(cfg, quick)`` builder per study and the
:data:`STUDIES` registry. May touch :mod:`rockfill.config` and :mod:`rockfill.errors`, and
:mod:`.single_crushing` lazily (to count the balls of the reference agglomerate); nothing runs here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rockfill.config import with_overrides
from rockfill.errors import InputError

__all__ = ["STUDIES", "StudyDefinition", "get_study", "THESIS_BALLS", "THESIS_FLAW_NUMBERS",
           "REV_EXTRA_BALL_DIAMETER", "REV_SECOND_ORIENTATION_FROM", "lattice_offset_for"]

#: Ball count of the thesis's reference agglomerate (Table IV.3).
THESIS_BALLS = 6433
#: Thesis flaw numbers of §3.3.2 (in 6433 balls), used as fractions of the ball count.
THESIS_FLAW_NUMBERS = (129, 257, 515, 772)


@dataclass(frozen=True)
class StudyDefinition:
    """One parametric study: what varies, how it is plotted, which thesis figure it mirrors.

    ``cases(cfg, quick) -> list of (label dict, overrides dict, realise)`` builds the cases from
    the reference config. ``realise`` is False (one row), True (a flawed case: one row per
    realisation, the flaws seeded ``seed + r``) or a function ``seed -> overrides`` (one row
    per realisation with those overrides, e.g. a lattice offset).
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


#: REV studies (``rev``, ``rev_offsets``): the ball diameters of Fig. IV.10 plus a finer one [m] (≈8.3k balls), and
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


def lattice_offset_for(seed: int) -> dict:
    """Override of a seeded lattice offset, uniform in one ball diameter along each axis."""
    off = np.random.default_rng(seed).uniform(0.0, 1.0, 3)
    return {"agglomerate.lattice_offset": tuple(round(float(x), 6) for x in off)}


def _cases_rev_offsets(cfg, quick):
    # the REV ball diameters on the lattice builder at 0°, each carved from `realisations`
    # lattices shifted at random against the sphere: σ_f is set by the facets the platens meet
    # (Agglomerate.pole_balls), so one carving per d_e cannot show whether σ_f settles
    # Fig. IV.10's d_e for d = 7.5 mm, scaled with the config's d (the same ball counts)
    k = cfg.agglomerate.diameter / 7.5e-3
    d = [k * v for v in np.geomspace(1.90e-3, 0.36e-3, 12)]
    if quick:
        d = [v for v in d if v >= 0.7e-3 * k]
    elif REV_EXTRA_BALL_DIAMETER:
        # a finer carving (≈8.3k balls), so that the thesis's "settles from ≈5000 balls" has a
        # point beyond 6433
        d.append(k * REV_EXTRA_BALL_DIAMETER)
    base = {"agglomerate.builder": "lattice", "agglomerate.orientation": 0.0}
    return [({"ball_diameter": _si(v)}, {**base, "agglomerate.ball_diameter": _si(v)}, lattice_offset_for)
            for v in d]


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
    StudyDefinition("rev_offsets", "REV over lattice offsets", "Fig. IV.10", "n_balls", None, _cases_rev_offsets,
                    "σ_f (mean ± sd over `realisations` lattice offsets) against the ball number, lattice "
                    "builder at 0°: the carving's pole facets, not the ball count, set a single particle's σ_f."),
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
