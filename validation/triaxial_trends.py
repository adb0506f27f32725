"""Check the virtual triaxial tests with breakage against what crushing does to a drained test.

    python validation/triaxial_trends.py --quick                           # 250 balls to 4 %, minutes
    python validation/triaxial_trends.py --balls 500 --workers 2           # d_n 2.5/5/10 mm, σ_3 300/1000 kPa
    python validation/triaxial_trends.py --balls 500 --seeds 3 --workers 2 # three realisations: the checks on means
    python validation/triaxial_trends.py --balls 500 --shape cylinder      # the same in cylinders (radius servo)
    python validation/triaxial_trends.py --balls 500 --shape membrane      # sheared in a flexible membrane
    python validation/triaxial_trends.py --out DIR                         # a study finished in DIR: checks only
                                                                           # (with the --seeds it was run with)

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
    """The checks of the module docstring on the study's indexes table (``triaxial_indexes.csv``).

    With several seeds, the trends are checked on the seed means (of the indexes, and of the
    pairs' ratios), the two per-sample checks on every pair of tests on one deposit.
    """
    from rockfill.experiments.triaxial_study import CASE, SEED_COLUMNS, paired_breakage_effect, seed_statistics

    t = table.copy()
    if "seed" not in t.columns:
        t["seed"] = 1
    means = seed_statistics(t, [*CASE, "breakage"], SEED_COLUMNS).rename(
        columns={"nominal_diameter [mm]": "d", "confining_stress [kPa]": "s3"})
    crush = means[means["breakage"].astype(bool)].set_index(["d", "s3"]).sort_index()
    pairs = paired_breakage_effect(t).rename(columns={"nominal_diameter [mm]": "d", "confining_stress [kPa]": "s3"})
    ns = int(t["seed"].nunique())
    out = []
    if len(pairs):
        pr = pairs.set_index(["d", "s3", "seed"]).sort_index()
        loss = pr["friction_angle_loss [deg]"]
        out.append((f"breakage weakens: φ_f crushable <= rigid ({len(pr)} pairs on one deposit)",
                    bool(np.all(loss >= -1e-9)),
                    ", ".join(f"{d:g} mm/{s:g} kPa/seed {k} {0.0 - x:+.1f}°" for (d, s, k), x in loss.items())))
        # where something broke: a sample that breaks nothing runs exactly as the rigid one
        broke = pr[pr["relative_breakage_hardin"] > 0]["volumetric_strain_gain [%]"]
        out.append(("breakage adds contraction: ε_v at the end crushable > rigid (where something broke)",
                    bool(len(broke)) and bool(np.all(broke > 0)),
                    ", ".join(f"{d:g} mm/{s:g} kPa/seed {k} {x:+.2f} %" for (d, s, k), x in broke.items())))
    sizes = sorted(crush.index.get_level_values(0).unique())
    levels = sorted(crush.index.get_level_values(1).unique())
    # the strength lost to breakage: crushable against rigid on the same deposit, consolidated the
    # same way, so that the scatter of one 500-ball sample to another cancels
    ratio = pd.Series(dtype=float)
    if len(pairs):
        ratio = seed_statistics(pairs, ["d", "s3"], ["stress_ratio_ratio [-]"]).set_index(["d", "s3"]).sort_index()
        ratio = ratio["stress_ratio_ratio [-] mean"]
    of = f" (means of {ns} seeds)" if ns > 1 else ""
    col = "failure_stress_ratio [-] mean"
    br = "relative_breakage_hardin mean"
    if len(levels) >= 2:
        ok, txt = True, []
        for d in sizes:
            m = crush.loc[d, col].to_numpy()
            ok &= bool(np.all(np.diff(m) < 0))
            txt.append(f"{d:g} mm: " + ", ".join(f"{x:.3f}" for x in m))
        out.append(("M_f of the crushable samples falls as σ_3 rises" + of, ok, "; ".join(txt)))
        if len(ratio):
            ok = all(np.all(np.diff(ratio.loc[d].to_numpy()) < 0) for d in sizes if d in ratio.index)
            out.append(("M_f crushable / M_f rigid falls as σ_3 rises" + of, bool(ok), "; ".join(
                f"{d:g} mm: " + ", ".join(f"{x:.3f}" for x in ratio.loc[d]) for d in sizes if d in ratio.index)))
        ok = all(np.all(np.diff(crush.loc[d, br].to_numpy()) > 0) for d in sizes)
        out.append(("B_r rises with σ_3" + of, bool(ok), "; ".join(
            f"{d:g} mm: " + " < ".join(f"{x:.4f}" for x in crush.loc[d, br]) for d in sizes)))
    if len(sizes) >= 2:
        ok, txt = True, []
        for s in levels:
            v = crush.xs(s, level=1).sort_index()[br].to_numpy()
            ok &= bool(np.all(np.diff(v) > 0))
            txt.append(f"{s:g} kPa: " + " < ".join(f"{x:.4f}" for x in v))
        out.append(("B_r rises with d_n (larger particles weaker, Eq. V.12)" + of, ok, "; ".join(txt)))
        if len(ratio):
            ok, txt = True, []
            for s in levels:
                v = ratio.xs(s, level=1).sort_index().to_numpy()
                ok &= bool(np.all(np.diff(v) <= 0)) and v[-1] < v[0]
                txt.append(f"{s:g} kPa: " + ", ".join(f"{x:.3f}" for x in v))
            out.append(("M_f crushable / M_f rigid falls as d_n rises" + of, ok, "; ".join(txt)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2.5,5,10", help="nominal sizes [mm]")
    ap.add_argument("--confining", default="300,1000", help="σ_3 [kPa]")
    ap.add_argument("--balls", type=int, default=500)
    ap.add_argument("--seeds", type=int, default=1,
                    help="realisations per case: seeds 1, 2, ..., N (the CLI's --seeds N from the default sample.seed)")
    ap.add_argument("--quick", action="store_true", help="250 balls to 4 %% axial strain")
    ap.add_argument("--shape", choices=("box", "cylinder", "membrane"), default="box",
                    help="sample.shape: six servo walls round a box, a cylinder whose radius a servo drives, "
                         "or that cylinder's sample sheared in a flexible membrane")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("rockfill-out/validation-triaxial"))
    a = ap.parse_args(argv)

    from rockfill.config import with_overrides
    from rockfill.experiments.triaxial_config import TriaxialConfig
    from rockfill.experiments.triaxial_study import run_triaxial_study

    cfg = with_overrides(TriaxialConfig(), {"sample.n_balls": a.balls, "sample.shape": a.shape})
    res = run_triaxial_study(cfg, out_dir=a.out, sizes=[float(x) * 1e-3 for x in a.sizes.split(",")],
                             confining=[float(x) * 1e3 for x in a.confining.split(",")], quick=a.quick,
                             seeds=range(1, a.seeds + 1), n_workers=a.workers)
    t = res.indexes
    show = t[["test_id", "nominal_diameter [mm]", "confining_stress [kPa]", "breakage", "seed",
              "failure_deviator [kPa]", "friction_angle [deg]", "failure_stress_ratio [-]", "relative_breakage_hardin",
              "n_final", "volumetric_strain_end [%]"]]
    with pd.option_context("display.width", 220, "display.max_columns", 20):
        print(show.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        if a.seeds > 1:
            print(res.seed_means.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
            print(res.breakage_effect.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    cs = checks(t)
    for name, passed, detail in cs:
        print(f"{'PASS' if passed else 'FAIL'}  {name}: {detail}")
    m = res.seed_means
    for flag in (True, False):
        for s in sorted(m["confining_stress [kPa]"].unique()):
            sel = m[(m["confining_stress [kPa]"] == s) & (m["breakage"] == flag)].sort_values("nominal_diameter [mm]")
            if sel.empty:
                continue
            sd = sel["friction_angle [deg] std"].fillna(0.0)
            print(f"INFO  φ_f against d_n, {'crushable' if flag else 'rigid'}, {s:g} kPa (the lab's rises with d_M, "
                  "Fig. III.10b): " + ", ".join(
                      f"{d:g} mm {f:.1f}°" + (f" ± {e:.1f}" if a.seeds > 1 else "")
                      for d, f, e in zip(sel["nominal_diameter [mm]"], sel["friction_angle [deg] mean"], sd)))
    return 0 if all(p for _, p, _ in cs) else 1


if __name__ == "__main__":
    sys.exit(main())
