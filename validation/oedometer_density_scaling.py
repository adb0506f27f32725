"""Density scaling does not change the oedometer's NCL or gradation (issue 5, Speed).

    python validation/oedometer_density_scaling.py              # 200 balls to 8 MPa, 12 seeds, scaled and unscaled (~1 h on 2 cores)
    python validation/oedometer_density_scaling.py --seeds 5 --balls 150 --final 6e6 --out /tmp/ds
    python validation/oedometer_density_scaling.py --quick      # 80 balls to 4 MPa, 1 seed (smoke run, ~1 min)
    python validation/oedometer_density_scaling.py --set breakage.expansion_time=None   # any override

Runs the d_n = 2.5 mm oedometer (``rockfill/data/configs/oedometer_dn2.5.toml``: Table
V.2–V.3, q_CN, 125 kPa steps, wall speed cap 5 mm/s, fragment expansion over a physical
time) on a smaller sample, for each of ``--seeds`` samples (seeds ``--seed``, ``--seed``+1,
…) twice from the same deposited sample: with density scaling (time step held at the
initial sample's ``target_dt``) and without (the smallest fragment sets the step). The
container diameter is scaled with the ball count, ``25 mm × (n/600)^(1/3)``, so the sample
keeps the shape of the 600-ball one.

A DEM run with breakage is chaotic (a 0.1 % change of the step moves e by up to 5 % at some
level on 200 balls), so one pair of runs cannot tell density scaling from noise; the check
is on the seed averages. Prints, PASS/FAIL against ``--tol`` (5 %), for the seed-averaged
scaled and unscaled runs (:func:`~rockfill.experiments.oedometer_studies.average_runs`):

* the largest relative difference of the mean void ratio at the same stress level,
  ``max |ē_s − ē_u| / ē_u`` over all levels;
* the largest relative difference of the mean final gradation by mass, ``|P̄_s − P̄_u| / P̄_u``,
  at ``d / d_n`` = 0.2 … 1.0 where ``P̄_u`` is at least ``--min-passing`` (10 %; below that
  a single fragment is a large relative change), and the largest absolute difference in
  percentage points;

and, not checks, the noise floor: the same numbers for every seed's own pair, the seed
spread (standard deviation over seeds over the mean, of e at each level and of the
final passing, scaled and unscaled runs), and the standard error of the averaged
difference (standard deviation over seeds of the per-seed signed difference / √N);
plus wall time, steps and breakages of every run (the speed-up). ``--noise`` adds the
first seed's scaled run repeated with a 0.1 % shorter step.

Measured (12 seeds, seeds 1–12): e within 1.98 % at worst (0.57 % on average, standard
error of the averaged difference 1.2 %), final gradation within 2.08 % relative and 0.42
points (standard error 1.35 points); speed-up 1.87x. With 3 or 6 seeds the gradation
difference was 8.1 % and 9.6 %, within two standard errors of the noise (3.5, 2.0 points).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from rockfill.config import load_config, parse_overrides, with_overrides
from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
from rockfill.experiments.oedometer_studies import average_runs, compare_runs

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"
SIZES = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)  # d / d_n where the gradations are compared


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=CONFIG)
    ap.add_argument("--balls", type=int, default=200)
    ap.add_argument("--final", type=float, default=8e6, help="final stress [Pa]")
    ap.add_argument("--quick", action="store_true", help="80 balls to 4 MPa, one seed")
    ap.add_argument("--tol", type=float, default=0.05)
    ap.add_argument("--min-passing", type=float, default=10.0, help="[%%] smallest passing compared relatively")
    ap.add_argument("--seed", type=int, default=1, help="first sample seed")
    ap.add_argument("--seeds", type=int, default=12,
                    help="number of samples (seeds) averaged (12: the standard error of the averaged passing "
                         "difference is ~1.4 points, under the 5 %% tolerance)")
    ap.add_argument("--out", type=Path, default=Path("oedometer_density_scaling"))
    ap.add_argument("--noise", action="store_true",
                    help="also run the first seed's scaled case with a 0.1 %% shorter step")
    ap.add_argument("--reuse", action="store_true", help="reuse runs already written under --out")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for all runs, e.g. breakage.expansion_every=1")
    a = ap.parse_args(argv)
    if a.quick:
        a.balls, a.final, a.seeds = 80, 4e6, 1
    if a.seeds < 1:
        ap.error("--seeds must be >= 1")
    base = load_config(OedometerConfig, a.config)
    d_n = base.sample.nominal_diameter
    container = base.sample.diameter() * (a.balls / 600.0) ** (1.0 / 3.0)
    container = max(container, 3.0 * base.sample.grading()[1])
    over = {"sample.n_balls": a.balls, "sample.container_diameter": container,
            "loading.final_stress": a.final, "output.vtk_every": 0}
    over.update(parse_overrides(a.set))
    seeds = [a.seed + k for k in range(a.seeds)]
    results, info = {}, {}
    runs = []
    for sd in seeds:
        runs += [(f"scaled_s{sd}", sd, {"breakage.density_scaling": True}),
                 (f"unscaled_s{sd}", sd, {"breakage.density_scaling": False})]
    if a.noise:
        runs.append((f"scaled_b_s{seeds[0]}", seeds[0], {"breakage.density_scaling": True}))
    t_all = time.perf_counter()
    for name, sd, o in runs:
        if name.startswith("scaled_b"):
            # the smallest perturbation that still changes the run: a 0.1 % shorter step
            o = o | {"breakage.target_dt": 0.999 * float(results[f"scaled_s{sd}"].curve["dt"].iloc[0])}
        cfg = with_overrides(base, over | o | {"sample.seed": sd, "name": name, "output.directory": str(a.out / name)})
        t0 = time.perf_counter()
        if a.reuse and (a.out / name / "curve.csv").exists():
            res = SimpleNamespace(curve=pd.read_csv(a.out / name / "curve.csv", comment="#"),
                                  gradation=pd.read_csv(a.out / name / "gradation.csv", comment="#"))
            wall = float(res.curve["wall_time"].sum())
        else:
            def show(r, name=name, t0=t0):
                print(f"{name:12s} {r['level']:3d} σ_v {r['sigma_v'] / 1e6:6.3f} MPa e {r['e']:.4f} "
                      f"N {r['n_particles']:5d} broken {r['broken']:4d} steps {r['steps']:7d} dt {r['dt']:.2e} s "
                      f"{time.perf_counter() - t0:7.1f} s  T {time.perf_counter() - t_all:7.0f} s", flush=True)

            res = OedometerTest(cfg).run(progress=show, deposit_cache=a.out / "deposit")
            res.write(a.out / name)
            wall = time.perf_counter() - t0
        results[name] = res
        c = res.curve
        info[name] = dict(seed=sd, wall=wall, steps=int(c["steps"].sum()), broken=int(c["broken_total"].iloc[-1]),
                          n_final=int(c["n_particles"].iloc[-1]), dt_final=float(c["dt"].iloc[-1]))
    sizes = np.asarray(SIZES) * d_n
    summary = dict(balls=a.balls, container=container, final_stress=a.final, tol=a.tol, seeds=seeds,
                   overrides={k: str(v) for k, v in over.items()}, runs=info)
    print()
    for name, r in info.items():
        print(f"{name:12s}: {r['wall']:7.1f} s wall, {r['steps']} steps, {r['broken']} breakages, "
              f"{r['n_final']} particles at the end, final dt {r['dt_final']:.3e} s")
    print("\nper seed (noise floor, not checks):")
    signed, signed_p = [], []
    for sd in seeds:
        ra, rb = results[f"scaled_s{sd}"], results[f"unscaled_s{sd}"]
        cmp = compare_runs(ra, rb, sizes=sizes, min_passing=a.min_passing)
        report(cmp, ra, rb, a, summary, f"scaled_s{sd} vs unscaled_s{sd}", check=False)
        n = cmp.levels
        signed.append((ra.curve["e"].to_numpy()[:n] - rb.curve["e"].to_numpy()[:n]) / rb.curve["e"].to_numpy()[:n])
        signed_p.append(cmp.passing_a - cmp.passing_b)
    avg_s = average_runs([results[f"scaled_s{sd}"] for sd in seeds])
    avg_u = average_runs([results[f"unscaled_s{sd}"] for sd in seeds])
    noise = seed_spread(avg_s, avg_u, signed, signed_p, sizes, a, summary)
    print(f"\nseed averages ({len(seeds)} seeds):")
    cmp = compare_runs(avg_s, avg_u, sizes=sizes, min_passing=a.min_passing)
    ok = report(cmp, avg_s, avg_u, a, summary, "scaled_mean vs unscaled_mean")
    print(f"  noise: seed spread of e {100 * noise['e_spread']:.2f} %, of the final passing "
          f"{100 * noise['passing_spread']:.2f} % (max over levels / compared sizes); standard error of the "
          f"averaged e difference {100 * noise['e_diff_se']:.2f} % (max over levels), of the averaged passing "
          f"difference {noise['passing_diff_se']:.2f} points (max over sizes)")
    if a.noise:
        print("noise floor (not a check): the same scaled run with a 0.1 % shorter step")
        rb0, ra0 = results[f"scaled_s{seeds[0]}"], results[f"scaled_b_s{seeds[0]}"]
        report(compare_runs(ra0, rb0, sizes=sizes, min_passing=a.min_passing), ra0, rb0, a, summary,
               "scaled_b vs scaled", check=False)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "comparison.json").write_text(json.dumps(summary, indent=1))
    ws = sum(v["wall"] for k, v in info.items() if k.startswith("scaled_s"))
    wu = sum(v["wall"] for k, v in info.items() if k.startswith("unscaled_s"))
    print(f"speed-up (wall, all seeds) {wu / ws:.2f}x")
    return 0 if ok else 1


def seed_spread(avg_s, avg_u, signed, signed_p, sizes, a, summary) -> dict:
    """Seed-to-seed noise of the averages: spread of e and final passing, error of the e difference."""
    out = {}
    spread_e = [float((av.curve["e_std"] / av.curve["e"]).max()) for av in (avg_s, avg_u)]
    sp = []
    for av in (avg_s, avg_u):
        g = av.gradation[av.gradation["level"] == av.gradation["level"].max()]
        x = np.log(g["size"].to_numpy())
        m = np.interp(np.log(sizes), x, g["passing_mass"].to_numpy())
        sd = np.interp(np.log(sizes), x, g["passing_mass_std"].to_numpy())
        ok = m >= a.min_passing
        sp.append(float((sd[ok] / m[ok]).max()) if ok.any() else float("nan"))
    n = min(len(x) for x in signed)
    d = np.array([x[:n] for x in signed])
    se = float((d.std(0, ddof=1) / math.sqrt(d.shape[0])).max()) if d.shape[0] > 1 else float("nan")
    dp = np.array(signed_p)
    se_p = float((dp.std(0, ddof=1) / math.sqrt(dp.shape[0])).max()) if dp.shape[0] > 1 else float("nan")
    out = dict(e_spread=max(spread_e), e_spread_scaled=spread_e[0], e_spread_unscaled=spread_e[1],
               passing_spread=max(sp), passing_spread_scaled=sp[0], passing_spread_unscaled=sp[1],
               e_diff_se=se, passing_diff_se=se_p,
               e_diff_mean_signed_max=float(np.abs(d.mean(0)).max()))
    summary["noise"] = out
    return out


def report(cmp, ra, rb, a, summary, label, *, check=True) -> bool:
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
    tag = (lambda ok: "PASS" if ok else "FAIL") if check else (lambda ok: "")
    print(f"{tag(ok_e):4s} e(σ_v): max relative difference {100 * cmp.e_max_rel:.2f} % "
          f"(σ_v = {cmp.sigma[k] / 1e6:.3f} MPa), mean {100 * cmp.e_rel.mean():.2f} %, final "
          f"{100 * cmp.e_rel[-1]:.2f} % (e = {e_a:.4f} vs {e_b:.4f}) over {cmp.levels} levels, "
          f"tolerance {100 * a.tol:.0f} %")
    print(f"{tag(ok_p):4s} gradation by mass at the end: max relative difference "
          f"{100 * cmp.passing_max_rel:.2f} % over {n_cmp} sizes with passing >= {a.min_passing:.0f} %; "
          f"max absolute difference {cmp.passing_max_abs:.2f} points")
    print("  d/d_n           " + " ".join(f"{x:6.2f}" for x in SIZES))
    print(f"  {label.split()[0]:13s} % " + " ".join(f"{x:6.2f}" for x in cmp.passing_a))
    print(f"  {label.split()[-1]:13s} % " + " ".join(f"{x:6.2f}" for x in cmp.passing_b))
    return ok_e and ok_p


if __name__ == "__main__":
    sys.exit(main())
