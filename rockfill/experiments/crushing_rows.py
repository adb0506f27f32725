"""Ensemble rows of a crushing study and the task that runs one row (SPEC C3).

Room: experiments, crushing studies (see :mod:`.crushing_studies`). Holds the reference
config (Table IV.3), :func:`study_rows` (one row per case and realisation, keyed by a hash of
the full config) and :func:`run_crushing_case`, the task :func:`rockfill.sweep.ensemble.run_ensemble`
runs (one :class:`~.single_crushing.SingleParticleCrushingTest`, summarised JSON-ready). May
touch :mod:`.crushing_registry`, :mod:`rockfill.config`, :mod:`rockfill.errors`, and
:mod:`.single_crushing` lazily.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rockfill.config import json_digest, validate_config, with_overrides
from rockfill.errors import InputError
from rockfill.experiments.crushing_registry import get_study

__all__ = ["DEFAULT_CONFIG", "QUICK_BALL_DIAMETER", "CURVE_POINTS", "load_default_config", "study_rows",
           "select_rows", "run_crushing_case", "summarise_crushing_result"]

#: The Table IV.3 config shipped with rockfill.
DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "data" / "configs" / "single_crushing.toml"
#: Ball diameter [m] of the reference agglomerate in quick mode (230 balls in the 7.76 mm carving sphere).
QUICK_BALL_DIAMETER = 1.0e-3

#: Points kept of each force–displacement curve in the study tables.
CURVE_POINTS = 300


def load_default_config():
    """The Table IV.3 crushing config (``rockfill/data/configs/single_crushing.toml``)."""
    from rockfill.config import load_config
    from rockfill.experiments.crushing_config import CrushingConfig

    return load_config(CrushingConfig, DEFAULT_CONFIG)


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
    from rockfill.experiments.crushing_config import CrushingConfig
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    cfg = with_overrides(validate_config(CrushingConfig, base, source="study base config"), overrides)
    return summarise_crushing_result(SingleParticleCrushingTest(cfg).run(progress=False), curve_points)


def _key(study: str, labels: dict, cfg_dump: dict) -> str:
    text = "_".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in labels.items())
    digest = json_digest(cfg_dump, 10, "sha1")
    return f"{study}_{text}_{digest}".replace(" ", "")


def study_rows(name: str, config=None, *, quick: bool = False, ball_diameter: float | None = None,
               realisations: int | None = None, seed: int = 0, max_strain: float | None = None) -> list[dict]:
    """Ensemble rows of a study: one per case and, for flawed (or offset) cases, per realisation.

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
        Seeds per flawed case, or lattice offsets per case of ``rev_offsets`` (default 6,
        quick 2; Weibull 30).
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
    for case, (labels, overrides, realise) in enumerate(study.cases(cfg, quick)):
        for r in range(int(realisations) if realise else 1):
            ov = dict(overrides)
            if callable(realise):  # e.g. a lattice offset drawn from the seed
                ov.update(realise(seed + r))
            elif realise:  # a flawed case: the flaws' seed
                ov["agglomerate.seed"] = seed + r
            full = with_overrides(cfg, ov).model_dump()
            lab = {**labels, "realisation": r} if realise else dict(labels)
            rows.append({"key": _key(name, lab, full), "base": base, "overrides": ov, "study": name,
                         "case": case, "realisation": r,
                         "diameter": full["agglomerate"]["diameter"], **labels})
    return rows


#: row entries that are not case values (``select_rows`` cannot filter on them)
_NOT_CASE_VALUES = ("key", "base", "overrides", "study")
# two-character operators first, so that ">=" is not read as ">"
_OPERATORS = (">=", "<=", "!=", "==", "=", ">", "<")


def _condition(text: str, names: list[str]):
    t = str(text).replace(" ", "")
    for op in _OPERATORS:
        name, sep, value = t.partition(op)
        if sep and name and value:
            break
    else:
        raise InputError("not a condition NAME OP VALUE", field="where", value=text,
                         allowed=f"operators {' '.join(_OPERATORS)}, e.g. diameter>=0.00675")
    if name not in names:
        raise InputError("no such case value", field="where", value=text, allowed=", ".join(names))
    try:
        return name, op, float(value)
    except ValueError:
        if op not in ("=", "==", "!="):
            raise InputError(f"'{op}' needs a number", field="where", value=text) from None
        return name, op, value


def _holds(x, op, v) -> bool:
    if isinstance(v, float) and isinstance(x, (int, float)) and not isinstance(x, bool):
        # the rows' values are rounded to 6 significant digits: equal means equal to those
        eq = bool(np.isclose(x, v, rtol=1e-9, atol=0.0))
        return {"=": eq, "==": eq, "!=": not eq, ">=": eq or x > v, "<=": eq or x < v,
                ">": not eq and x > v, "<": not eq and x < v}[op]
    if op in ("=", "==", "!="):
        return (str(x) == str(v)) == (op != "!=")
    return False  # an order between a number and a text


def select_rows(rows: list[dict], where) -> list[dict]:
    """The rows of :func:`study_rows` whose case values meet every condition of ``where``.

    Parameters
    ----------
    rows : list of dict
    where : str or list of str
        Conditions ``NAME OP VALUE`` with ``OP`` one of ``= == != >= <= > <``, on the
        rows' case values (``case``, ``realisation``, ``diameter`` [m] and the study's own,
        e.g. ``flaw_volume_ratio``), in the SI units of the study's ``_runs.csv``; all must
        hold. Numbers are equal within 1e-9 relative.

    Returns
    -------
    list of dict
        The rows kept, in their order. A finished row keeps its key, so a later full run
        of the study reuses it.

    Raises
    ------
    InputError
        A malformed condition, a name that is not a case value (the error lists them), or
        no row left.
    """
    conds = [where] if isinstance(where, str) else list(where)
    if not rows or not conds:
        return list(rows)
    names = sorted({k for r in rows for k in r if k not in _NOT_CASE_VALUES})
    parsed = [_condition(c, names) for c in conds]
    kept = [r for r in rows if all(n in r and _holds(r[n], op, v) for n, op, v in parsed)]
    if not kept:
        raise InputError(f"no case of study '{rows[0]['study']}' meets it", field="where",
                         value=" and ".join(conds))
    return kept
