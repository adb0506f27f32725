"""A strength law from crushing tests, written beside the run that uses it, and its page section.

``rockfill … --strength-from FILE`` writes ``lab_strength.json`` (what the law is and what it
was made from), ``lab_strength_classes.csv`` (the Weibull fit of each size class) and the
figure ``fig_lab_strength`` into the run's or study's folder before anything runs; the run's or
study's page shows them (:func:`lab_strength_section`).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from rockfill.report.output import save_figure, write_csv, write_json

__all__ = ["lab_strength_section", "write_lab_strength"]

_JSON = "lab_strength.json"
_FIGURE = "fig_lab_strength"


def write_lab_strength(law, out_dir) -> list[Path]:
    """``lab_strength.json`` (:meth:`~rockfill.breakage.lab_strength.LabStrength.summary`),
    ``lab_strength_classes.csv`` and ``fig_lab_strength`` (its :meth:`plot`) into ``out_dir``."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [write_json(out / _JSON, law.summary()), write_csv(out / "lab_strength_classes.csv", law.classes)]
    ax = law.plot()
    files += save_figure(ax.figure, out / _FIGURE)
    plt.close(ax.figure)
    return files


def lab_strength_section(folder):
    """The page section of a law :func:`write_lab_strength` left in ``folder``, or None."""
    from rockfill.report.html import Section

    folder = Path(folder)
    if not (folder / _JSON).exists():
        return None
    s = json.loads((folder / _JSON).read_text())
    lab_b = "" if s["lab_exponent"] is None else f"; the tests' own size effect b = {s['lab_exponent']:.3f} (Eq. IV.5)"
    lo, hi = s["class_sizes"]
    text = (f"The particles' strengths come from the crushing tests {s['source']} "
            f"({len(s['classes'])} size classes, d_av {lo * 1e3:.3g}–{hi * 1e3:.3g} mm, {s['method'].upper()} fits), "
            f"not from Table V.2: at d_n = {s['nominal_diameter'] * 1e3:g} mm σ_0 = {s['sigma0_nominal'] / 1e6:.4g} MPa"
            f"{' (extrapolated)' if s['extrapolated'] else ''}, q_0 = (6/π)σ_0 = {s['q0_nominal'] / 1e6:.4g} MPa "
            f"(Eq. V.11), m = {s['m']:.3f}; the law hardens as d^{s['exponent']:.3f} ({s['hardening']}; −3/m = "
            f"{s['minus_3_over_m']:.3f}){lab_b}.")
    figures = [p for p in (folder / f"{_FIGURE}.svg",) if p.exists()]
    classes = pd.DataFrame(s["classes"]).assign(d_av=lambda t: t["d_av"] * 1e3, sigma0=lambda t: t["sigma0"] / 1e6)
    return Section("Strength law from crushing tests", text,
                   tables=[("classes", classes.rename(columns={"d_av": "d_av [mm]", "sigma0": "σ_0 [MPa]"}))],
                   figures=figures)
