"""Cost of the flexible membrane's update against the steps between two updates.

    python benchmarks/membrane_hull.py                      # 500, 2000 and 8000 balls, slices d/4
    python benchmarks/membrane_hull.py --n 2000 --cells 0.125,0.25,1 --directions 8,32,128

A sample of about ``n`` balls of 10 mm is cut from an FCC lattice (spacing 0.999 d, so that
every neighbour touches) as a cylinder twice as high as wide, between two platens, with the
triaxial test's Hertz–Mindlin material: a dense sample, 12 contacts a ball inside. For each
slice height (over the ball diameter) and number of support directions it prints the slices,
the balls on the membrane, the time of one update (``FlexibleMembrane.apply``: every slice's
hull of discs and the forces; best of ``--repeat``) and its share of an update plus the
``--every`` steps between two (the engine's steps on the same scene, one thread).
The hull is the same for every number of directions; only the time to find it differs.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def build(n):
    from rockfill.dem import HertzMindlinLaw, Material, Scene, plane

    d = 10e-3
    a = 0.999 * d * math.sqrt(2.0)  # FCC cube edge: nearest neighbours 0.999 d apart
    width = (n * math.pi / 6 * d ** 3 / (0.74 * 2.0 * math.pi / 4.0)) ** (1.0 / 3.0) * 1.2
    k = int(math.ceil(2.0 * width / a)) + 2
    g = np.arange(-k, k + 1) * a
    x, y, z = (v.ravel() for v in np.meshgrid(g, g, np.arange(0, k + 1) * a, indexing="ij"))
    cube = np.c_[x, y, z]
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    pts = (cube[:, None, :] + basis[None]).reshape(-1, 3)
    while True:  # narrower until about n balls are left
        keep = (np.hypot(pts[:, 0], pts[:, 1]) <= 0.5 * width - 0.5 * d) & (pts[:, 2] <= 2.0 * width)
        if keep.sum() <= 1.05 * n:
            break
        width *= 0.98
    pos = pts[keep] + [0.0, 0.0, 0.5 * d]
    s = Scene([Material(1.1e9, 0.25, 2500.0, 0.35), Material(2e11, 0.3, 2500.0, 0.0, name="platen")],
              HertzMindlinLaw(), damping=0.5)
    s.add_spheres(pos, np.full(len(pos), 0.5 * d), 0)
    s.add_wall(plane((0, 0, 0), (0, 0, 1), material=1, name="bottom"))
    s.add_wall(plane((0, 0, float(pos[:, 2].max()) + 0.5 * d), (0, 0, -1), material=1, name="top"))
    s.dt = 0.3 * s.critical_timestep()
    return s, d


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="500,2000,8000", help="balls, comma-separated")
    ap.add_argument("--cells", default="0.25", help="slice heights over the ball diameter")
    ap.add_argument("--directions", default="32", help="support directions")
    ap.add_argument("--every", type=int, default=50, help="steps between two updates")
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args(argv)
    from rockfill.dem.membrane import FlexibleMembrane

    print(f"{'balls':>6} {'cell/d':>6} {'dirs':>5} {'slices':>6} {'on hull':>7} {'update [ms]':>11} "
          f"{'steps [ms]':>10} {'share':>6}")
    for n in (int(x) for x in a.n.split(",")):
        s, d = build(n)
        s.run(10)  # compiled, contacts found
        n = s.particles.n
        t0 = time.perf_counter()
        s.run(a.every)
        steps = time.perf_counter() - t0
        for cell in (float(x) for x in a.cells.split(",")):
            for dirs in (int(x) for x in a.directions.split(",")):
                m = FlexibleMembrane(1e5, 0, 1, cell=cell * d, directions=dirs)
                cells = m.apply(s)
                best = math.inf
                for _ in range(a.repeat):
                    t0 = time.perf_counter()
                    m.apply(s)
                    best = min(best, time.perf_counter() - t0)
                print(f"{n:6d} {cell:6.3g} {dirs:5d} {cells.slice_area.size:6d} {cells.rows.size:7d} "
                      f"{best * 1e3:11.3f} {steps * 1e3:10.2f} {best / (best + steps):6.1%}")


if __name__ == "__main__":
    main()
