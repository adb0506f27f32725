"""Check the virtual triaxial tests with breakage against what crushing does to a drained test.

    python validation/triaxial_trends.py --quick                           # 250 balls to 4 %, minutes
    python validation/triaxial_trends.py --balls 500 --workers 2           # d_n 2.5/5/10 mm, σ_3 300/1000 kPa
    python validation/triaxial_trends.py --out DIR                         # a study finished in DIR: checks only

Runs (or reads back: finished tests under ``--out`` are kept) ``rockfill triaxial study`` with
crushable and rigid particles and prints one line per check (PASS / FAIL). The thesis runs no
triaxial simulation (Ch. V §6 names it as the next step), so the checks are the effects of crushing
that its laboratory tests show (Ch. III §5.3–5.6) and that the population balance model must give:

- breakage weakens the sample: φ_f of the crushable sample at most that of the rigid one, for
  every size and σ_3;
- the stress ratio at failure falls as σ_3 rises (Fig. III.10a, (σ1−σ3)_f/σ3 falls with σ3; here
  for the crushable samples, whose strength envelope curves because they break more), checked
  twice: M_f itself, and M_f of the crushable sample over that of the rigid one on the same
  deposit (the part of the strength breakage takes, free of the scatter from one sample to
  another, which for 500 balls is of the size of the effect where little breaks);
- the strength breakage takes grows with the particle size at each σ_3 (the same ratio);
- more breakage under a higher σ_3 (Fig. III.14: the grading curves shift with σ3), by Hardin's B_r;
- more breakage in the larger particles at the same σ_3 (size hardening, Eq. V.12: the larger the
  particle the weaker);
- breakage adds contraction: ε_v at the end of the crushable sample above the rigid one's, where
  anything broke (a crushable sample that breaks nothing runs exactly as the rigid one).

Printed beside them, not checked: the lab's rise of φ_f with d_M (Fig. III.10b) belongs to graded
samples compacted to one relative density, whose density rises with d_M (Table III.1); uniform
samples of one density show what breakage alone does to the size effect.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd


def checks(table: pd.DataFrame) -> list[tuple[str, bool, str]]:
    """The checks of the module docstring on the study's indexes table (``triaxial_indexes.csv``)."""
    t = table.copy()
    t["s3"] = t["confining_stress [kPa]"]
    t["d"] = t["nominal_diameter [mm]"]
    crush = t[t["breakage"]].set_index(["d", "s3"]).sort_index()
    rigid = t[~t["breakage"]].set_index(["d", "s3"]).sort_index()
    out = []
    both = crush.index.intersection(rigid.index)
    if len(both):
        a, b = crush.loc[both, "friction_angle [deg]"], rigid.loc[both, "friction_angle [deg]"]
        out.append(("breakage weakens: φ_f crushable <= rigid", bool(np.all(a <= b + 1e-9)),
                    ", ".join(f"{d:g} mm/{s:g} kPa {x:.1f}° vs {y:.1f}°" for (d, s), x, y in zip(both, a, b))))
        # where something broke: a sample that breaks nothing runs exactly as the rigid one
        broke = [k for k in both if crush.loc[k, "relative_breakage_hardin"] > 0]
        ea, eb = crush.loc[broke, "volumetric_strain_end [%]"], rigid.loc[broke, "volumetric_strain_end [%]"]
        out.append(("breakage adds contraction: ε_v at the end crushable > rigid (where something broke)",
                    bool(len(broke)) and bool(np.all(ea.to_numpy() > eb.to_numpy())),
                    ", ".join(f"{d:g} mm/{s:g} kPa {x:+.2f} % vs {y:+.2f} %" for (d, s), x, y in zip(broke, ea, eb))))
    sizes = sorted(crush.index.get_level_values(0).unique())
    levels = sorted(crush.index.get_level_values(1).unique())
    # the strength lost to breakage: crushable against rigid on the same deposit, consolidated the
    # same way, so that the scatter of one 500-ball sample to another cancels
    loss = (crush["failure_stress_ratio [-]"] / rigid["failure_stress_ratio [-]"]).dropna()
    if len(levels) >= 2:
        ok, txt = True, []
        for d in sizes:
            m = crush.loc[d, "failure_stress_ratio [-]"].to_numpy()
            ok &= bool(np.all(np.diff(m) < 0))
            txt.append(f"{d:g} mm: " + ", ".join(f"{x:.3f}" for x in m))
        out.append(("M_f of the crushable samples falls as σ_3 rises", ok, "; ".join(txt)))
        if len(loss):
            ok = all(np.all(np.diff(loss.loc[d].sort_index().to_numpy()) < 0) for d in sizes if d in loss.index)
            out.append(("M_f crushable / M_f rigid falls as σ_3 rises", bool(ok), "; ".join(
                f"{d:g} mm: " + ", ".join(f"{x:.3f}" for x in loss.loc[d].sort_index()) for d in sizes
                if d in loss.index)))
        ok = all(np.all(np.diff(crush.loc[d, "relative_breakage_hardin"].to_numpy()) > 0) for d in sizes)
        out.append(("B_r rises with σ_3", bool(ok), "; ".join(
            f"{d:g} mm: " + " < ".join(f"{x:.4f}" for x in crush.loc[d, "relative_breakage_hardin"]) for d in sizes)))
    if len(sizes) >= 2:
        ok, txt = True, []
        for s in levels:
            sel = crush.xs(s, level=1).sort_index()
            br = sel["relative_breakage_hardin"].to_numpy()
            ok &= bool(np.all(np.diff(br) > 0))
            txt.append(f"{s:g} kPa: " + " < ".join(f"{x:.4f}" for x in br))
        out.append(("B_r rises with d_n (larger particles weaker, Eq. V.12)", ok, "; ".join(txt)))
        if len(loss):
            ok, txt = True, []
            for s in levels:
                v = loss.xs(s, level=1).sort_index().to_numpy()
                ok &= bool(np.all(np.diff(v) <= 0)) and v[-1] < v[0]
                txt.append(f"{s:g} kPa: " + ", ".join(f"{x:.3f}" for x in v))
            out.append(("M_f crushable / M_f rigid falls as d_n rises", ok, "; ".join(txt)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2.5,5,10", help="nominal sizes [mm]")
    ap.add_argument("--confining", default="300,1000", help="σ_3 [kPa]")
    ap.add_argument("--balls", type=int, default=500)
    ap.add_argument("--quick", action="store_true", help="250 balls to 4 %% axial strain")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("rockfill-out/validation-triaxial"))
    a = ap.parse_args(argv)

    from rockfill.config import with_overrides
    from rockfill.experiments.triaxial_config import TriaxialConfig
    from rockfill.experiments.triaxial_study import run_triaxial_study

    cfg = with_overrides(TriaxialConfig(), {"sample.n_balls": a.balls})
    res = run_triaxial_study(cfg, out_dir=a.out, sizes=[float(x) * 1e-3 for x in a.sizes.split(",")],
                             confining=[float(x) * 1e3 for x in a.confining.split(",")], quick=a.quick,
                             n_workers=a.workers)
    t = res.indexes
    show = t[["test_id", "nominal_diameter [mm]", "confining_stress [kPa]", "breakage", "failure_deviator [kPa]",
              "friction_angle [deg]", "failure_stress_ratio [-]", "relative_breakage_hardin", "n_final", "volumetric_strain_end [%]"]]
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(show.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    cs = checks(t)
    for name, passed, detail in cs:
        print(f"{'PASS' if passed else 'FAIL'}  {name}: {detail}")
    crush = t[t["breakage"]]
    for s in sorted(crush["confining_stress [kPa]"].unique()):
        sel = crush[crush["confining_stress [kPa]"] == s].sort_values("nominal_diameter [mm]")
        print(f"INFO  φ_f against d_n at {s:g} kPa (the lab's rises with d_M, Fig. III.10b): "
              + ", ".join(f"{d:g} mm {f:.1f}°" for d, f in
                          zip(sel["nominal_diameter [mm]"], sel["friction_angle [deg]"])))
    return 0 if all(p for _, p, _ in cs) else 1


if __name__ == "__main__":
    sys.exit(main())
