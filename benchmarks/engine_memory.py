"""Memory of the DEM engine on a dense pack: peak resident size for N spheres (default 1 million).

    python benchmarks/engine_memory.py                    # 1 000 000 spheres, linear and Hertz-Mindlin
    python benchmarks/engine_memory.py --n 200000 --laws linear

Each law runs in its own process (the peak resident size, ``ru_maxrss``, only grows): it
compiles the kernels on a 1000-sphere scene first, notes the resident size, then builds the
scene of ``benchmarks/engine_throughput.py`` (a jittered FCC lattice in a box of planes whose
top plane moves down, rows sorted in layers) and runs ``--steps`` steps. Prints the peak
resident size of the process, the part above the compiled warm-up (the scene's own arrays:
spheres, contact list and its tangential history, cell grid) and that part per sphere and per
contact. The issue's target: 1 million spheres in a dense pack fit in 2 GB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time


def _rss_mb():
    """Current resident size [MB] (Linux /proc; elsewhere the peak so far)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(law, n, steps, threads):
    """Run in a child process: returns a dict of resident sizes [MB] and counts."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from engine_throughput import build_scene

    warm, *_ = build_scene(law, 1000, threads)
    warm.run(20)
    del warm
    base = _rss_mb()
    t0 = time.perf_counter()
    s, *_ = build_scene(law, n, threads)
    s.run(steps)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
    contacts = int(s.pairs.real.sum()) + int(s.wall_pairs.real.sum())
    return dict(law=law, spheres=s.particles.n, contacts=contacts, candidates=int(s.pairs.m),
                base_mb=base, peak_mb=peak, seconds=wall)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--laws", default="linear,hertz")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        print("MEMORY_RESULT " + json.dumps(measure(a.child, a.n, a.steps, a.threads)), flush=True)
        return
    print(f"rockfill DEM memory: N≈{a.n}, {a.steps} steps, {a.threads} thread(s); MB = 2^20 bytes")
    print(f"{'law':7} {'spheres':>9} {'contacts':>9} {'candid.':>9} {'peak MB':>8} {'warm-up MB':>10} "
          f"{'scene MB':>8} {'B/sphere':>8} {'B/contact':>9} {'s':>6}")
    for law in a.laws.split(","):
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", law, "--n", str(a.n),
                              "--steps", str(a.steps), "--threads", str(a.threads)],
                             capture_output=True, text=True)
        line = [x for x in out.stdout.splitlines() if x.startswith("MEMORY_RESULT ")]
        if out.returncode or not line:
            print(f"{law}: failed (rc {out.returncode}): {out.stderr.strip()[-400:]}")
            continue
        r = json.loads(line[0].split(" ", 1)[1])
        scene = r["peak_mb"] - r["base_mb"]
        print(f"{law:7} {r['spheres']:9d} {r['contacts']:9d} {r['candidates']:9d} {r['peak_mb']:8.0f} "
              f"{r['base_mb']:10.0f} {scene:8.0f} {scene * 2 ** 20 / r['spheres']:8.0f} "
              f"{scene * 2 ** 20 / max(r['contacts'], 1):9.0f} {r['seconds']:6.1f}", flush=True)


if __name__ == "__main__":
    main()
