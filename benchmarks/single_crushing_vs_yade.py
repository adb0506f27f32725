"""Speed of the single-particle crushing test (Table IV.3), rockfill against YADE 2023.02a.

    python benchmarks/single_crushing_vs_yade.py                   # d_e = 0.36 mm, 3000 steps, 1 thread
    python benchmarks/single_crushing_vs_yade.py --threads 2 --steps 5000
    python benchmarks/single_crushing_vs_yade.py --full            # also time rockfill's whole run
    python benchmarks/single_crushing_vs_yade.py --no-yade         # rockfill only (it/s wall and per CPU-s)
    python benchmarks/single_crushing_vs_yade.py --threads 2 --spin   # OpenMP workers spin, as YADE's do

Both codes run the same scene (6433 balls, 15,728 JCFPM bonds, plane platens, dt =
0.5 × P-wave step) for the same number of iterations from the start of loading, with the
same thread count, one after the other, ``--repeat`` times (the machine may be shared:
the best of the repeats is kept for each). Prints iterations per second of both and the
ratio (goal of issue 4: ≥ 10×). A full YADE run (187,034 iterations) is extrapolated from
the measured speed, not run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "validation"))


def rockfill_speed(cfg, steps):
    """``(it/s wall, it/s of CPU time)`` of ``steps`` steps after 100 warm-up steps."""
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    scene, _, _ = SingleParticleCrushingTest(cfg).build_scene()
    scene.run(100)  # compile, bond, first contacts
    t0, c0 = time.perf_counter(), time.process_time()
    scene.run(steps)
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def yade_speed(cfg, steps, threads):
    from yade_single_crushing import yade_input

    with tempfile.TemporaryDirectory() as d:
        inp, out = Path(d) / "in.json", Path(d) / "out.json"
        inp.write_text(json.dumps(yade_input(cfg, steps)))
        subprocess.run([shutil.which("yade"), "-n", f"-j{threads}", "-x",
                        str(ROOT / "validation" / "yade_crushing_script.py"), str(inp), str(out)],
                       check=True, capture_output=True, timeout=3600, env=child_env())
        return json.loads(out.read_text())["it_per_s"]


def child_env():
    # YADE's own OpenMP defaults (it spins), not the wait policy rockfill set for its workers
    from rockfill.dem.kernels._jit import child_env as env

    return env()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ball-diameter", type=float, default=0.36e-3)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--full", action="store_true", help="also time rockfill's complete run")
    ap.add_argument("--no-yade", action="store_true", help="time rockfill only")
    ap.add_argument("--spin", action="store_true",
                    help="rockfill's OpenMP workers spin before they sleep (ROCKFILL_OMP_SPIN=1, for a machine "
                         "given over to the run; YADE's OpenMP spins by default)")
    args = ap.parse_args(argv)
    if args.spin:
        if "rockfill" in sys.modules:
            raise SystemExit("--spin must be set before rockfill is imported")
        os.environ["ROCKFILL_OMP_SPIN"] = "1"
    from yade_single_crushing import make_config

    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    cfg = make_config(args.ball_diameter, args.threads)
    test = SingleParticleCrushingTest(cfg)
    scene, _, _ = test.build_scene()
    full = test.n_steps(scene.dt)
    print(f"scene: {scene.particles.n} balls, {scene.bonds.list.k} bonds, dt = {scene.dt:.4g} s, "
          f"{full} iterations to 3 % strain; {args.steps} timed, {args.threads} thread(s)")
    rf, yd = [], []
    for _ in range(args.repeat):
        rf.append(rockfill_speed(cfg, args.steps))
        if shutil.which("yade") and not args.no_yade:
            yd.append(yade_speed(cfg, args.steps, args.threads))
    r = max(x[0] for x in rf)
    print(f"rockfill : {r:8.1f} it/s  (runs: {', '.join(f'{x:.0f}' for x, _ in rf)}; per CPU-s: "
          f"{', '.join(f'{c:.0f}' for _, c in rf)}; load {os.getloadavg()[0]:.2f}) -> full run {full / r / 60:.1f} min")
    if yd:
        y = max(yd)
        print(f"YADE     : {y:8.1f} it/s  (runs: {', '.join(f'{x:.0f}' for x in yd)}) -> full run "
              f"{full / y / 60:.1f} min (extrapolated)")
        print(f"ratio    : {r / y:8.1f} x  (goal >= 10)")
    else:
        print("YADE skipped (--no-yade): no ratio" if args.no_yade else "YADE not installed: no ratio")
    if args.full:
        res = test.run()
        print(f"rockfill full run: {res.steps} steps in {res.wall_time:.1f} s = {res.steps_per_second:.0f} it/s; "
              f"peak {res.peak_force:.1f} N at {res.displacement_at_peak * 1e3:.4f} mm, broken at peak "
              f"{res.broken_at_peak}")


if __name__ == "__main__":
    main()
