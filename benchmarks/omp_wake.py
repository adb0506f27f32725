"""Cost of starting a parallel kernel after a pause, under OpenMP's wait policies.

    python benchmarks/omp_wake.py                          # passive, ROCKFILL_OMP_SPIN=1, libgomp's default
    python benchmarks/omp_wake.py --spincount 1000,30000   # + other GOMP_SPINCOUNT values (policy ACTIVE)

A time step run on its own on several threads (``until`` runs, other force kernels; most steps
now run in bursts, one launch for many steps, ``rockfill.dem.kernels.step.slab_bursts``) is one
parallel launch after a serial part on the calling thread (the contacts joining two slabs, the
servo, the Python around the kernels). While the calling thread works alone, the other threads either sleep (rockfill's
default, ``OMP_WAIT_POLICY=PASSIVE``) and must be woken at the next launch, or spin for
``GOMP_SPINCOUNT`` rounds first and are still awake if the pause was shorter. This script times
an empty two-thread ``prange`` launched after a pause of ``--gaps`` µs of work on the calling
thread, each policy in its own process (libgomp reads its variables when it is loaded), and
prints the median launch time per pause [µs]: ~2 µs where the workers were awake, the wake-up
cost where they slept. A spin count pays off where it covers the serial part of a step; the
price is a core that any other job on the machine loses while the workers spin.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

POLICIES = {
    "passive (rockfill's default)": dict(OMP_WAIT_POLICY="PASSIVE"),
    "ROCKFILL_OMP_SPIN=1": dict(ROCKFILL_OMP_SPIN="1"),
    # rockfill leaves the wait policy alone when the threading layer is chosen
    "libgomp's default (YADE's)": dict(NUMBA_THREADING_LAYER="omp"),
}


def child(gaps, repeats):
    """Median launch time [µs] of an empty two-thread prange after each pause (in this process)."""
    import numba
    import numpy as np
    from numba import njit, prange

    # importing rockfill sets the threading layer and, unless given, the wait policy
    from rockfill.dem.kernels._jit import SET_HERE

    @njit(parallel=True, cache=False)
    def touch(a):
        for i in prange(a.shape[0]):
            a[i] += 1.0

    a = np.zeros(2)
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    touch(a)
    out = {}
    for gap in gaps:
        ts = []
        for _ in range(repeats):
            end = time.perf_counter() + gap * 1e-6
            while time.perf_counter() < end:  # the calling thread busy, as in a serial part
                pass
            t = time.perf_counter()
            touch(a)
            ts.append(time.perf_counter() - t)
        ts.sort()
        out[gap] = ts[len(ts) // 2] * 1e6
    return dict(layer=numba.threading_layer(), wait=os.environ.get("OMP_WAIT_POLICY"),
                spincount=os.environ.get("GOMP_SPINCOUNT"), set_by_rockfill=SET_HERE, median_us=out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gaps", default="20,50,100,200,400,800,1600", help="pauses before a launch [µs]")
    ap.add_argument("--spincount", default="", help="extra GOMP_SPINCOUNT values to try, comma-separated")
    ap.add_argument("--repeats", type=int, default=300)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    gaps = [int(g) for g in a.gaps.split(",") if g]
    if a.child:
        print("RESULT " + json.dumps(child(gaps, a.repeats)))
        return
    if (os.cpu_count() or 1) < 2:
        print("one CPU: nothing to wake")
        return
    policies = dict(POLICIES)
    for c in (x for x in a.spincount.split(",") if x):
        policies[f"ACTIVE, GOMP_SPINCOUNT={c}"] = dict(OMP_WAIT_POLICY="ACTIVE", GOMP_SPINCOUNT=c)
    print(f"median launch time of an empty two-thread kernel [µs] after a pause of the calling thread; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'policy':34} {'layer':6} " + " ".join(f"{str(g) + ' µs':>8}" for g in gaps))
    for name, env in policies.items():
        e = {k: v for k, v in os.environ.items()
             if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "ROCKFILL_OMP_SPIN", "NUMBA_THREADING_LAYER")}
        e.update(env)
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", "1", "--gaps", a.gaps,
                            "--repeats", str(a.repeats)], env=e, capture_output=True, text=True)
        line = [x for x in r.stdout.splitlines() if x.startswith("RESULT ")]
        if r.returncode or not line:
            print(f"{name:34} failed: {(r.stderr.strip().splitlines() or ['?'])[-1]}")
            continue
        x = json.loads(line[0][7:])
        print(f"{name:34} {x['layer']:6} " + " ".join(f"{x['median_us'][str(g)]:8.1f}" for g in gaps))


if __name__ == "__main__":
    main()
