"""Density scaling does not change the oedometer's NCL or gradation (issue 5, Speed).

    python validation/oedometer_density_scaling.py              # 200 balls to 8 MPa, scaled and unscaled
    python validation/oedometer_density_scaling.py --balls 150 --final 6e6 --out /tmp/ds
    python validation/oedometer_density_scaling.py --quick      # 80 balls to 4 MPa (smoke run, ~1 min)
    python validation/oedometer_density_scaling.py --set breakage.expansion_time=4.97e-6   # any override

Runs the d_n = 2.5 mm oedometer (``rockfill/data/configs/oedometer_dn2.5.toml``: Table
V.2–V.3, q_CN, 125 kPa steps, wall speed cap 5 mm/s) on a smaller sample twice from the
same deposited sample: with density scaling (time step held at the initial sample's
``target_dt``) and without (the smallest fragment sets the step). The container diameter
is scaled with the ball count, ``25 mm × (n/600)^(1/3)``, so the sample keeps the shape of
the 600-ball one.

Prints, PASS/FAIL against ``--tol`` (5 %):

* the largest relative difference of the void ratio at the same stress level,
  ``max |e_s − e_u| / e_u`` over all levels;
* the largest relative difference of the final gradation by mass, ``|P_s − P_u| / P_u``, at
  ``d / d_n`` = 0.2 … 1.0 where the unscaled passing ``P_u`` is at least ``--min-passing``
  (10 %; below that a single fragment is a large relative change), and the largest
  absolute difference in percentage points over all of them;
* wall time, steps and breakages of both runs (the speed-up);
* with ``--noise``, the same numbers between the scaled run and a copy of it with a 0.1 %
  shorter step: a DEM run with breakage is chaotic, so this is the floor below which a
  difference says nothing about density scaling.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from rockfill.config import load_config, parse_overrides, with_overrides
from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
from rockfill.experiments.oedometer_studies import compare_runs

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"
SIZES = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)  # d / d_n where the gradations are compared


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=CONFIG)
    ap.add_argument("--balls", type=int, default=200)
    ap.add_argument("--final", type=float, default=8e6, help="final stress [Pa]")
    ap.add_argument("--quick", action="store_true", help="80 balls to 4 MPa")
    ap.add_argument("--tol", type=float, default=0.05)
    ap.add_argument("--min-passing", type=float, default=10.0, help="[%%] smallest passing compared relatively")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("oedometer_density_scaling"))
    ap.add_argument("--noise", action="store_true",
                    help="also run the scaled case with a 0.1 %% shorter step: the chaotic noise floor")
    ap.add_argument("--reuse", action="store_true", help="reuse runs already written under --out")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for both runs, e.g. breakage.expansion_time=4.97e-6")
    a = ap.parse_args(argv)
    if a.quick:
        a.balls, a.final = 80, 4e6
    base = load_config(OedometerConfig, a.config)
    d_n = base.sample.nominal_diameter
    container = base.sample.diameter() * (a.balls / 600.0) ** (1.0 / 3.0)
    container = max(container, 3.0 * base.sample.grading()[1])
    over = {"sample.n_balls": a.balls, "sample.container_diameter": container, "sample.seed": a.seed,
            "loading.final_stress": a.final, "output.vtk_every": 0}
    over.update(parse_overrides(a.set))
    results, info = {}, {}
    runs = [("scaled", {"breakage.density_scaling": True}), ("unscaled", {"breakage.density_scaling": False})]
    if a.noise:
        runs.append(("scaled_b", {"breakage.density_scaling": True}))
    for name, o in runs:
        if name == "scaled_b":
            # the smallest perturbation that still changes the run: a 0.1 % shorter step
            o = o | {"breakage.target_dt": 0.999 * float(results["scaled"].curve["dt"].iloc[0])}
        cfg = with_overrides(base, over | o | {"name": name, "output.directory": str(a.out / name)})
        t0 = time.perf_counter()
        if a.reuse and (a.out / name / "curve.csv").exists():
            res = SimpleNamespace(curve=pd.read_csv(a.out / name / "curve.csv"),
                                  gradation=pd.read_csv(a.out / name / "gradation.csv"))
            wall = float(res.curve["wall_time"].sum())
        else:
            def show(r, name=name, t0=t0):
                print(f"{name:8s} {r['level']:3d} σ_v {r['sigma_v'] / 1e6:6.3f} MPa e {r['e']:.4f} "
                      f"N {r['n_particles']:5d} broken {r['broken']:4d} steps {r['steps']:7d} dt {r['dt']:.2e} s "
                      f"{time.perf_counter() - t0:7.1f} s", flush=True)

            res = OedometerTest(cfg).run(progress=show, deposit_cache=a.out / "deposit")
            res.write(a.out / name)
            wall = time.perf_counter() - t0
        results[name] = res
        c = res.curve
        info[name] = dict(wall=wall, steps=int(c["steps"].sum()), broken=int(c["broken_total"].iloc[-1]),
                          n_final=int(c["n_particles"].iloc[-1]), dt_final=float(c["dt"].iloc[-1]))
    sizes = np.asarray(SIZES) * d_n
    cmp = compare_runs(results["scaled"], results["unscaled"], sizes=sizes, min_passing=a.min_passing)
    noise = (compare_runs(results["scaled_b"], results["scaled"], sizes=sizes, min_passing=a.min_passing)
             if a.noise else None)
    summary = dict(balls=a.balls, container=container, final_stress=a.final, tol=a.tol, runs=info)
    print()
    for name, r in info.items():
        print(f"{name:8s}: {r['wall']:7.1f} s wall, {r['steps']} steps, {r['broken']} breakages, "
              f"{r['n_final']} particles at the end, final dt {r['dt_final']:.3e} s")
    ok = report(cmp, results["scaled"], results["unscaled"], a, summary, "scaled vs unscaled")
    if noise is not None:
        print("noise floor (not a check): the same scaled run with a 0.1 % shorter step")
        report(noise, results["scaled_b"], results["scaled"], a, summary, "scaled_b vs scaled")
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "comparison.json").write_text(json.dumps(summary, indent=1))
    print(f"speed-up (wall) {info['unscaled']['wall'] / info['scaled']['wall']:.2f}x")
    return 0 if ok else 1


def report(cmp, ra, rb, a, summary, label) -> bool:
    """Print (and add to ``summary``) the e and gradation differences of run a against run b."""
    k = int(np.argmax(cmp.e_rel))
    n_cmp = int((cmp.passing_b >= a.min_passing).sum())
    last = cmp.levels - 1
    e_a, e_b = ra.curve["e"].iloc[last], rb.curve["e"].iloc[last]
    summary[label] = dict(levels=cmp.levels, e_max_rel=cmp.e_max_rel, e_mean_rel=float(cmp.e_rel.mean()),
                          e_worst_sigma=float(cmp.sigma[k]), e_final_rel=float(cmp.e_rel[-1]),
                          passing_sizes=list(SIZES), passing_a=cmp.passing_a.tolist(), passing_b=cmp.passing_b.tolist(),
                          passing_max_rel=cmp.passing_max_rel, passing_max_abs=cmp.passing_max_abs,
                          passing_compared=n_cmp)
    ok_e = cmp.e_max_rel <= a.tol
    ok_p = n_cmp > 0 and cmp.passing_max_rel <= a.tol
    print(f"[{label}]")
    print(f"{'PASS' if ok_e else 'FAIL':4s} e(σ_v): max relative difference {100 * cmp.e_max_rel:.2f} % "
          f"(σ_v = {cmp.sigma[k] / 1e6:.3f} MPa), mean {100 * cmp.e_rel.mean():.2f} %, final "
          f"{100 * cmp.e_rel[-1]:.2f} % (e = {e_a:.4f} vs {e_b:.4f}) over {cmp.levels} levels, "
          f"tolerance {100 * a.tol:.0f} %")
    print(f"{'PASS' if ok_p else 'FAIL':4s} gradation by mass at the end: max relative difference "
          f"{100 * cmp.passing_max_rel:.2f} % over {n_cmp} sizes with passing >= {a.min_passing:.0f} %; "
          f"max absolute difference {cmp.passing_max_abs:.2f} points")
    print("  d/d_n      " + " ".join(f"{x:6.2f}" for x in SIZES))
    print(f"  {label.split()[0]:8s} % " + " ".join(f"{x:6.2f}" for x in cmp.passing_a))
    print(f"  {label.split()[-1]:8s} % " + " ".join(f"{x:6.2f}" for x in cmp.passing_b))
    return ok_e and ok_p


if __name__ == "__main__":
    sys.exit(main())
