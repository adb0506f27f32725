"""Speed of the virtual oedometer: time per stress level, particles, breakages, time step, profile.

    python benchmarks/oedometer_speed.py --quick            # 80 balls to 4 MPa (~15 s)
    python benchmarks/oedometer_speed.py                    # d_n = 2.5 mm, 600 balls to 16 MPa
    python benchmarks/oedometer_speed.py --quick --profile  # + where the time goes (cProfile, by kernel)
    python benchmarks/oedometer_speed.py --out /tmp/x       # + tables, checkpoint (resumable with --resume)

The run is ``rockfill/data/configs/oedometer_dn2.5.toml`` (density scaling on) unless
``--config`` names another. Every level prints σ_v, particles, breakages, waves, the steps
and wall time of each phase (loading; Fig. V.8's expansion, dynamic and critical states),
the time step and the smallest diameter; the end prints totals per phase and a summary of
the time per level. ``--profile`` groups cProfile's own time by kernel (numba functions
of ``rockfill/dem/kernels``), engine Python, breakage processor and measurements.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from pathlib import Path

import numpy as np

from rockfill.config import load_config, parse_overrides, with_overrides
from rockfill.experiments.oedometer import OedometerConfig, OedometerTest
from rockfill.experiments.oedometer_studies import QUICK

CONFIG = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs" / "oedometer_dn2.5.toml"
PHASES = ("load", "expansion", "dynamic", "critical")


def profile_groups(prof: cProfile.Profile) -> dict:
    """Own time [s] of the profiled functions, grouped by where they live."""
    st = pstats.Stats(prof)
    groups = {}
    for (fname, _line, func), (_cc, _nc, tt, _ct, _callers) in st.stats.items():
        f = fname.replace("\\", "/")
        if "/rockfill/dem/kernels/" in f:
            key = f"kernel {Path(f).stem}.{func}"
        elif "/rockfill/dem/" in f:
            key = "engine Python (rockfill/dem)"
        elif "/rockfill/breakage/" in f:
            key = "breakage Python (rockfill/breakage)"
        elif "/rockfill/experiments/" in f or "/rockfill/lab/" in f:
            key = "oedometer + measures (experiments, lab)"
        elif "numpy" in f or fname.startswith("~"):
            key = "numpy / builtins"
        elif "numba" in f or "llvmlite" in f:
            key = "numba dispatch / compilation"
        else:
            key = "other"
        groups[key] = groups.get(key, 0.0) + tt
    return dict(sorted(groups.items(), key=lambda kv: -kv[1]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=CONFIG)
    ap.add_argument("--quick", action="store_true", help="80 balls to 4 MPa (oedometer_studies.QUICK)")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--no-scaling", action="store_true", help="without density scaling")
    ap.add_argument("--final", type=float, default=None, help="final stress [Pa]")
    ap.add_argument("--balls", type=int, default=None, help="number of balls")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="any config override, e.g. breakage.expansion_every=1 (value as Python literal)")
    ap.add_argument("--out", type=Path, default=None, help="write tables and a checkpoint there")
    ap.add_argument("--resume", action="store_true", help="resume from OUT/checkpoint")
    ap.add_argument("--deposit-cache", type=Path, default=None, help="folder of cached pre-compressed samples")
    a = ap.parse_args(argv)
    cfg = load_config(OedometerConfig, a.config)
    over = dict(QUICK) if a.quick else {}
    over["breakage.density_scaling"] = not a.no_scaling
    if a.final:
        over["loading.final_stress"] = a.final
    if a.balls:
        over["sample.n_balls"] = a.balls
    if a.out:
        over["output.directory"] = str(a.out)
    else:
        over["output.vtk_every"] = 0  # no stray VTK folder in the working directory
    over.update(parse_overrides(a.set))
    cfg = with_overrides(cfg, over)
    b = cfg.breakage
    print(f"{cfg.name}: {cfg.sample.n_balls} balls, {cfg.loading.precompression / 1e3:.0f} kPa -> "
          f"{cfg.loading.final_stress / 1e6:.2f} MPa in {cfg.levels().size} levels, criterion {b.criterion}, "
          f"density scaling {b.density_scaling} (target dt {b.target_dt or 'initial step'}), "
          f"fragment expansion " + (f"over {b.expansion_time:.3g} s" if b.expansion_time else
                                    f"over {b.expansion_steps} reduced steps") +
          f" in {-(-b.expansion_steps // b.expansion_every)} radius updates", flush=True)

    def show(r):
        ph = "  ".join(f"{p[:4]} {int(r.get('steps_' + p, 0)):7d}/{r.get('wall_' + p, 0.0):5.1f}s" for p in PHASES)
        print(f"{r['level']:4d} σ_v {r['sigma_v'] / 1e6:7.3f} MPa  e {r['e']:.4f}  N {r['n_particles']:5d}  "
              f"broken {r['broken']:4d} waves {r['waves']:3d}  {ph}  dt {r['dt']:.2e} s  "
              f"d_min {r['d_min'] * 1e3:.3f} mm  {r['wall_time']:6.1f} s  T {time.perf_counter() - t0:7.0f} s",
              flush=True)

    t0 = time.perf_counter()
    c0 = time.process_time()
    prof = cProfile.Profile() if a.profile else None
    if prof:
        prof.enable()
    test = OedometerTest(cfg)
    res = test.run(progress=show, checkpoint=a.out / "checkpoint" if a.out else None, resume=a.resume,
                   deposit_cache=a.deposit_cache)
    if prof:
        prof.disable()
    tot, cpu = time.perf_counter() - t0, time.process_time() - c0
    if a.out:
        res.write(a.out)
    c = res.curve
    lv = c.iloc[1:]
    wt = lv["wall_time"].to_numpy()
    print(f"\ntotal {tot:.1f} s wall, {cpu:.1f} s CPU (build {tot - c['wall_time'].sum():.1f} s + "
          f"{c['wall_time'].sum():.1f} s loading), {len(lv)} levels")
    print(f"time per level: mean {wt.mean():.2f} s, median {np.median(wt):.2f} s, max {wt.max():.2f} s "
          f"(level {int(lv['level'].iloc[int(wt.argmax())])}); levels with breakage: {int((lv['broken'] > 0).sum())}, "
          f"{lv.loc[lv['broken'] > 0, 'wall_time'].sum():.1f} s")
    steps = int(c["steps"].sum())
    print(f"steps {steps} ({steps / max(c['wall_time'].sum(), 1e-9):.0f}/s), breakages "
          f"{int(c['broken_total'].iloc[-1])}, waves {int(c['waves'].sum())}, particles "
          f"{int(c['n_particles'].iloc[0])} -> {int(c['n_particles'].iloc[-1])}, e {c['e'].iloc[0]:.4f} -> "
          f"{c['e'].iloc[-1]:.4f}, dt {c['dt'].iloc[0]:.3e} -> {c['dt'].iloc[-1]:.3e} s, "
          f"d_min {c['d_min'].iloc[-1] * 1e3:.3f} mm, mass drift {abs(c['mass'].iloc[-1] / c['mass'].iloc[0] - 1):.1e}")
    for p in PHASES:
        if "steps_" + p in c:
            s_, w_ = float(c["steps_" + p].sum()), float(c["wall_" + p].sum())
            print(f"  {p:9s} {int(s_):9d} steps  {w_:8.1f} s  {1e6 * w_ / max(s_, 1):7.1f} µs/step")
    if prof:
        print("\nown time by group [s]:")
        for k, v in profile_groups(prof).items():
            if v >= 0.005 * tot:
                print(f"  {v:8.2f}  {k}")
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    return 0


if __name__ == "__main__":
    main()
