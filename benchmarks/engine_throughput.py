"""Throughput of the DEM engine on a dense pack under compression (and YADE's, if installed).

    python benchmarks/engine_throughput.py            # 10 000 spheres, linear + Hertz, 1 and 2 threads
    python benchmarks/engine_throughput.py --big      # 100 000 spheres
    python benchmarks/engine_throughput.py --no-yade
    python benchmarks/engine_throughput.py --spin     # OpenMP workers spin (ROCKFILL_OMP_SPIN=1): a machine given over to it
    python benchmarks/engine_throughput.py --lammps   # + LAMMPS on one thread (pip install -e .[bench]; apt libmpich12)

Prints steps/s, particle-steps/s and contact updates/s (touching contacts × steps / s, wall
clock) and contact updates per CPU-second (process CPU time of all threads, LAMMPS's
measure; far less sensitive than wall clock to other jobs on a shared machine). With
``--repeat k`` each figure is the best of ``k`` runs of ``--steps`` steps, YADE's too; with
``--rounds r`` the codes take turns ``r`` times and each keeps its best (on a machine whose
speed drifts over minutes, one code could otherwise run in a slow spell and the other not).
Two scenes (``--scenes``), each in a box of planes whose top plane moves down:

* ``fcc``: a jittered face-centred cubic lattice with radii overlapping their 12
  neighbours by about 1 % (≈3.6 contacts per sphere after the warm-up, ≈6 per sphere
  as it is compressed);
* ``random``: the issue's scene, 10 000 spheres with radii uniform in ±20 %, placed at
  random and compressed by rockfill itself (strain-controlled walls, friction 0.2 during
  compaction) to porosity 0.38, ≈2.9 contacts per sphere; built once per seed and cached
  in ``$TMPDIR/rockfill-bench/`` so that rockfill and YADE load the same spheres.

``Scene.run`` runs the steps in bursts, one kernel call each, up to the energy check every 100
steps; ``--max-burst 1`` gives one call a step (the engine before bursts) for a comparison.

Rows are sorted by ``Scene.sort_spatially`` before the run, for both codes: in layers of
cells one diameter wide by default, ``--order morton`` along a Morton curve, ``--order none``
(or ``--no-sort``) in the packs' order (the FCC pack's is its lattice order, the random
pack's is random).

With YADE (``yade`` on PATH) the same spheres, walls, law and time step run in
``yade -n -x`` and the ratios are printed (contact updates per wall-clock second and per
CPU-second; with ``-j 1`` YADE's process CPU time is its one thread's). With ``--lammps`` the
same spheres, box, time step and skin run in LAMMPS's GRANULAR package on one thread
(``gran/hooke/history`` or ``gran/hertz/history``; see ``benchmarks/lammps_granular.py`` for
how the laws and walls are matched); LAMMPS quotes contact updates per CPU-second. Contacts are
sphere–sphere plus sphere–wall for both codes (YADE's count of real interactions).
On a machine shared with other jobs, compare the CPU-second figures, and give the load
average printed with them. YADE runs with its own OpenMP defaults (its workers spin),
not with the passive wait policy rockfill sets for itself; ``--spin`` gives rockfill's
workers the same treatment (see ``rockfill/dem/kernels/_jit.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np


def fcc_pack(n_target, seed=0, a=0.002):
    """Jittered FCC lattice of about ``n_target`` spheres (nearest distance ``a`` [m])."""
    rng = np.random.default_rng(seed)
    c = a * math.sqrt(2.0)  # cubic cell
    m = max(2, int(round((n_target / 4) ** (1 / 3))))
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    g = np.arange(m)
    cells = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    pos = ((cells[:, None, :] + base[None]) * c).reshape(-1, 3) + 0.5 * a
    pos += rng.normal(0, 0.004 * a, pos.shape)
    rad = 0.5 * a * (1.0 + 0.012 * rng.uniform(-1, 1, pos.shape[0]))
    return pos, rad, m * c + 0.5 * a


def _rsa(n, box, rmin, rmax, rng):
    """Random sequential addition of ``n`` non-overlapping spheres in ``[0, box]³`` (KD-tree, batched)."""
    from scipy.spatial import cKDTree

    pos = np.zeros((0, 3))
    rad = np.zeros(0)
    while rad.shape[0] < n:
        k = 4 * (n - rad.shape[0]) + 16
        r = rng.uniform(rmin, rmax, k)
        x = rng.uniform(0.0, 1.0, (k, 3)) * (box - 2 * r[:, None]) + r[:, None]
        ok = np.ones(k, bool)
        if rad.shape[0]:
            near = cKDTree(pos).query_ball_point(x, 2 * rmax)
            for a, js in enumerate(near):
                if js and np.any(np.linalg.norm(pos[js] - x[a], axis=1) < rad[js] + r[a]):
                    ok[a] = False
        x, r = x[ok], r[ok]
        # greedy among the batch itself, in order
        keep = []
        t = cKDTree(x)
        taken = np.zeros(x.shape[0], bool)
        for a in range(x.shape[0]):
            js = [b for b in t.query_ball_point(x[a], 2 * rmax) if taken[b]]
            if js and np.any(np.linalg.norm(x[js] - x[a], axis=1) < r[js] + r[a]):
                continue
            taken[a] = True
            keep.append(a)
            if rad.shape[0] + len(keep) >= n:
                break
        pos = np.concatenate([pos, x[keep]])
        rad = np.concatenate([rad, r[keep]])
    return pos, rad


def random_pack(n_target, seed=0, r_mean=0.001, spread=0.2, porosity=0.38, friction=0.2, cache_dir=None):
    """Random polydisperse pack compressed by rockfill itself, cached to an ``.npz``.

    Radii uniform in ``r_mean·(1 ± spread)``, placed at random (solid fraction 0.25) in a
    cube of planes; the three upper planes move in at a constant strain rate, with friction
    ``tan φ = friction`` during compaction, until the porosity of the box reaches
    ``porosity``; the walls then stop and the pack relaxes. Returns ``pos, rad, lo, hi``
    (the planes' final positions). Deterministic for a seed (thread-count independent).
    """
    cache_dir = cache_dir or os.path.join(tempfile.gettempdir(), "rockfill-bench")
    os.makedirs(cache_dir, exist_ok=True)
    f = os.path.join(cache_dir, f"random_pack_{n_target}_s{seed}_p{porosity:g}_f{friction:g}_v2.npz")
    if os.path.exists(f):
        d = np.load(f)
        return d["pos"], d["rad"], d["lo"], d["hi"]
    from rockfill.dem import LinearLaw, Material, Scene, plane

    rng = np.random.default_rng(seed)
    rmin, rmax = r_mean * (1 - spread), r_mean * (1 + spread)
    vs = n_target * 4.0 / 3.0 * math.pi * r_mean ** 3 * (1 + spread ** 2)  # E[r³] of the uniform law
    box = (vs / 0.25) ** (1 / 3)
    pos, rad = _rsa(n_target, box, rmin, rmax, rng)
    vs = float((4.0 / 3.0 * math.pi * rad ** 3).sum())
    mat = Material(1e8, 0.3, 2600.0, friction_angle=math.atan(friction))
    s = Scene([mat], LinearLaw(), damping=0.5, dt_safety=0.3, threads=1)
    s.add_spheres(pos, rad)
    for k in range(3):
        e = np.eye(3)[k]
        s.add_wall(plane(np.zeros(3), e))
        s.add_wall(plane(box * e, -e))
    rate = 0.5 / box  # [1/s]: the walls start at 0.5 m/s, far below the P-wave speed (196 m/s)

    def phi(sc):
        pt = sc.wall_arrays.point
        v = np.prod([pt[2 * k + 1, k] - pt[2 * k, k] for k in range(3)])
        return 1.0 - vs / v

    for k in range(3):
        s.set_wall_velocity(2 * k + 1, -rate * box * np.eye(3)[k])
    while phi(s) > porosity:
        s.run(200)
        if s.step_count % 5000 == 0:
            print(f"  compaction step {s.step_count}: porosity {phi(s):.3f}", flush=True)
        pt = s.wall_arrays.point
        for k in range(3):  # constant strain rate
            s.set_wall_velocity(2 * k + 1, -rate * (pt[2 * k + 1, k] - pt[2 * k, k]) * np.eye(3)[k])
    for k in range(3):
        s.set_wall_velocity(2 * k + 1, (0.0, 0.0, 0.0))
    s.run(3000)
    pt = s.wall_arrays.point
    lo = np.array([pt[2 * k, k] for k in range(3)])
    hi = np.array([pt[2 * k + 1, k] for k in range(3)])
    pos, rad = s.particles.pos.copy(), s.particles.radius.copy()
    print(f"random pack: {rad.shape[0]} spheres, porosity {phi(s):.3f}, "
          f"{int(s.pairs.real.sum()) / rad.shape[0]:.2f} contacts per sphere, {s.step_count} steps", flush=True)
    np.savez(f + ".tmp.npz", pos=pos, rad=rad, lo=lo, hi=hi)
    os.replace(f + ".tmp.npz", f)
    return pos, rad, lo, hi


#: Verlet skin / smallest radius per scene (scene.py's default is 0.3)
SKIN_FACTOR = dict(fcc=0.3, random=0.3)


def build_scene(law_name, n, threads, scene="fcc", skin_factor=None, sort="layers"):
    """Benchmark scene, its rows sorted by ``Scene.sort_spatially(sort)`` unless ``sort`` is false.

    Returns ``scene, pos, rad, lo, hi`` with ``pos``, ``rad`` in the scene's row order, so
    that YADE gets its bodies in the same order.
    """
    from rockfill.dem import HertzMindlinLaw, LinearLaw, Material, Scene, plane

    if scene == "random":
        pos, rad, lo, hi = random_pack(n)
    else:
        pos, rad, box = fcc_pack(n)
        lo = (pos - rad[:, None]).min(0)
        hi = (pos + rad[:, None]).max(0)
    law = LinearLaw() if law_name == "linear" else HertzMindlinLaw()
    mat = Material(1e8, 0.3, 2600.0, friction_angle=math.radians(30))
    s = Scene([mat], law, damping=0.3, dt_safety=0.3, threads=threads,
              skin_factor=skin_factor or SKIN_FACTOR[scene])
    s.add_spheres(pos, rad)
    if sort:
        perm = s.sort_spatially(sort if isinstance(sort, str) else "layers")
        pos, rad = pos[perm], rad[perm]
    for k in range(3):
        e = np.eye(3)[k]
        s.add_wall(plane(lo, e))
        s.add_wall(plane(hi, -e, velocity=-0.05 * e if k == 2 else (0, 0, 0)))
    return s, pos, rad, lo, hi


def time_rockfill(law_name, n, threads, steps, repeat=1, scene="fcc", sort="layers", max_burst=None):
    s, *_ = build_scene(law_name, n, threads, scene, sort=sort)
    if max_burst is not None:
        s.max_burst = max_burst
    s.run(20)  # compile / warm up, first list build
    b0 = s.detector.builds
    wall = cpu = math.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        s.run(steps)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    # sphere-sphere + sphere-wall, as YADE's count of real interactions
    nc = int(s.pairs.real.sum()) + int(s.wall_pairs.real.sum())
    return dict(steps_per_s=steps / wall, particle_steps=s.particles.n * steps / wall, spheres=s.particles.n,
                contacts=nc, sphere_contacts=int(s.pairs.real.sum()), contact_updates=nc * steps / wall,
                cpu_contact_updates=nc * steps / cpu, rebuilds=s.detector.builds - b0, dt=s.dt)


YADE_SCRIPT = r"""
import json, math, time, sys
import numpy as np
cfg = json.load(open(CFG))
d = np.load(cfg["npz"])
pos, rad, lo, hi = d["pos"], d["rad"], d["lo"], d["hi"]
O.materials.append(FrictMat(young=1e8, poisson=0.3, density=2600, frictionAngle=math.radians(30)))
wallmat = O.materials.append(FrictMat(young=1e8, poisson=0.3, density=2600, frictionAngle=math.radians(30)))
for p, r in zip(pos, rad):
    O.bodies.append(sphere(tuple(p), float(r), material=0))
c = 0.5 * (lo + hi)
ext = hi - lo
for k in range(3):
    for side in (0, 1):
        e = [0, 0, 0]; e[k] = 1
        center = list(c); center[k] = lo[k] if side == 0 else hi[k]
        size = [ext[0] * 2, ext[1] * 2, ext[2] * 2]; size[k] = 0
        b = box(center=center, extents=[0.5 * s for s in size], fixed=True, wire=True, material=wallmat)
        if k == 2 and side == 1:
            b.state.vel = (0, 0, -0.05)
        O.bodies.append(b)
if cfg["law"] == "linear":
    ip2, law2 = Ip2_FrictMat_FrictMat_FrictPhys(), Law2_ScGeom_FrictPhys_CundallStrack()
else:
    ip2, law2 = Ip2_FrictMat_FrictMat_MindlinPhys(), Law2_ScGeom_MindlinPhys_Mindlin()
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], verletDist=cfg["skin"]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [ip2], [law2]),
    NewtonIntegrator(damping=0.3),
]
O.dt = cfg["dt"]
O.run(20, True)
wall = cpu = float("inf")
for _ in range(cfg["repeat"]):
    t0, c0 = time.time(), time.process_time()
    O.run(cfg["steps"], True)
    wall = min(wall, time.time() - t0)
    cpu = min(cpu, time.process_time() - c0)
nc = sum(1 for i in O.interactions if i.isReal and i.id1 < len(rad) and i.id2 < len(rad))
ncw = sum(1 for i in O.interactions if i.isReal)
print("YADE_RESULT " + json.dumps(dict(steps_per_s=cfg["steps"] / wall, contacts=ncw, sphere_contacts=nc,
                                       contact_updates=ncw * cfg["steps"] / wall,
                                       cpu_contact_updates=ncw * cfg["steps"] / cpu)))
sys.stdout.flush()
"""


def time_yade(law_name, n, threads, steps, skin, dt, repeat=1, scene="fcc", sort="layers"):
    exe = shutil.which("yade")
    if exe is None:
        return None
    _, pos, rad, lo, hi = build_scene(law_name, n, threads, scene, sort=sort)
    with tempfile.TemporaryDirectory() as tmp:
        npz = os.path.join(tmp, "pack.npz")
        np.savez(npz, pos=pos, rad=rad, lo=lo, hi=hi)
        cfg = os.path.join(tmp, "cfg.json")
        json.dump(dict(npz=npz, law=law_name, steps=steps, skin=skin, dt=dt, repeat=repeat), open(cfg, "w"))
        script = os.path.join(tmp, "bench.py")
        open(script, "w").write(f"CFG = {cfg!r}\n" + YADE_SCRIPT)
        try:
            from rockfill.dem.kernels._jit import child_env

            # YADE's own OpenMP defaults (it spins), not the wait policy rockfill set for its workers
            out = subprocess.run([exe, "-j", str(threads), "-n", "-x", script], capture_output=True, text=True,
                                 timeout=1800, env=child_env())
        except subprocess.TimeoutExpired:
            return None
        for line in out.stdout.splitlines():
            if line.startswith("YADE_RESULT "):
                return json.loads(line[len("YADE_RESULT "):])
        print("YADE failed:", out.stderr[-800:], file=sys.stderr)
        return None


def measure_round(a, law, n, thr, steps, scene):
    """One round: rockfill, then YADE (unless ``--no-yade``), then LAMMPS (``--lammps``, one thread)."""
    out = {"rockfill": time_rockfill(law, n, thr, steps, a.repeat, scene, a.sort, a.max_burst)}
    r = out["rockfill"]
    use_lammps = a.lammps and thr == 1
    if a.no_yade and not use_lammps:
        return out
    # the skin and the spheres in the scene's row order, for the other codes
    s, pos, rad, lo, hi = build_scene(law, n, thr, scene, sort=a.sort)
    if not a.no_yade:
        out["yade"] = time_yade(law, n, thr, max(50, steps // 5), s.skin, r["dt"], a.repeat, scene, a.sort)
    if use_lammps:
        from lammps_granular import time_lammps

        out["lammps"] = time_lammps(law, pos, rad, lo, hi, steps=steps, skin=s.skin, dt=r["dt"], repeat=a.repeat)
    return out


def _better(a, b):
    """The faster of two results of one code (by wall clock; the CPU figure is the best of both)."""
    if a is None or b is None:
        return a or b
    best = dict(b if b["contact_updates"] > a["contact_updates"] else a)
    best["cpu_contact_updates"] = max(a.get("cpu_contact_updates", math.nan), b.get("cpu_contact_updates", math.nan))
    return best


def _row(scene, engine, law, thr, x, ref, rebuilds=None):
    cpu = x.get("cpu_contact_updates", math.nan)
    line = (f"{scene:6} {engine:8} {law:7} {thr:3d} {x['contacts']:9d} {x['steps_per_s']:9.1f} "
            f"{x['steps_per_s'] * ref['spheres'] / 1e6:10.2f} {x['contact_updates'] / 1e6:7.2f} "
            f"{cpu / 1e6:8.2f} {rebuilds if rebuilds is not None else '-':>8}")
    if engine != "rockfill":
        line += (f"  ratio rockfill/{engine} = {ref['contact_updates'] / x['contact_updates']:.1f} wall, "
                 f"{ref['cpu_contact_updates'] / cpu:.1f} CPU")
    return line


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--big", action="store_true", help="100 000 spheres instead of 10 000")
    ap.add_argument("--n", type=int, default=None)
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--laws", default="linear,hertz")
    ap.add_argument("--no-yade", action="store_true")
    ap.add_argument("--lammps", action="store_true",
                    help="also run the scene in LAMMPS (pip install -e .[bench]; Debian's libmpich12), one thread")
    ap.add_argument("--spin", action="store_true",
                    help="rockfill's OpenMP workers spin before they sleep (ROCKFILL_OMP_SPIN=1, for a machine "
                         "given over to the run; YADE's OpenMP spins by default)")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many timed runs")
    ap.add_argument("--rounds", type=int, default=1,
                    help="run the codes one after the other this many times, keeping each one's best (on a "
                         "machine whose speed drifts, so that every code meets its fast spells)")
    ap.add_argument("--scenes", default="fcc,random", help="fcc (jittered lattice), random (porosity 0.38)")
    ap.add_argument("--random-big", action="store_true", help="build the random pack for N > 50 000 too")
    ap.add_argument("--order", choices=("layers", "morton", "none"), default="layers",
                    help="row order of the spheres, for both codes (Scene.sort_spatially; none: the packs' order)")
    ap.add_argument("--no-sort", action="store_true", help="the same as --order none")
    ap.add_argument("--max-burst", type=int, default=None,
                    help="most steps per kernel call (Scene.max_burst; 1: one call a step, as before bursts)")
    a = ap.parse_args(argv)
    a.sort = False if (a.no_sort or a.order == "none") else a.order
    if a.lammps:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from lammps_granular import lammps_available

        if not lammps_available():
            raise SystemExit("--lammps: the lammps module does not load (pip install -e .[bench]; apt-get install -y "
                             "libmpich12)")
    if a.spin:
        if "rockfill" in sys.modules:
            raise SystemExit("--spin must be set before rockfill is imported")
        os.environ["ROCKFILL_OMP_SPIN"] = "1"
    n = a.n or (100_000 if a.big else 10_000)
    steps = a.steps or (200 if n > 50_000 else 1000)
    import numba

    print(f"rockfill DEM throughput: N≈{n}, {steps} steps, numba {numba.__version__}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}, rows {'as built' if not a.sort else f'in {a.sort} order'}, "
          + ("one kernel call a step" if a.max_burst == 1 else
             f"bursts of up to {a.max_burst or 'Scene.max_burst'} steps"))
    print("contacts: sphere-sphere + sphere-wall (YADE's real interactions); M/s: million contact updates per "
          "wall-clock second; M/CPU-s: per process CPU second")
    head = (f"{'scene':6} {'engine':8} {'law':7} {'thr':>3} {'contacts':>9} {'steps/s':>9} {'Mpart-st/s':>10} "
            f"{'M/s':>7} {'M/CPU-s':>8} {'rebuilds':>8}")
    for scene in a.scenes.split(","):
        if scene == "random" and n > 50_000 and not a.random_big:
            print(f"(random scene skipped for N={n}: building it takes minutes; --random-big to force)")
            continue
        print(head)
        for law in a.laws.split(","):
            for thr in (int(t) for t in a.threads.split(",")):
                best = {}
                for _ in range(a.rounds):
                    for name, x in measure_round(a, law, n, thr, steps, scene).items():
                        best[name] = _better(best.get(name), x)
                r = best["rockfill"]
                print(_row(scene, "rockfill", law, thr, r, r, rebuilds=r["rebuilds"]), flush=True)
                for name in ("yade", "lammps"):
                    if best.get(name) is not None:
                        print(_row(scene, name, law, thr, best[name], r), flush=True)
    wait = ", ".join(f"{k}={os.environ[k]}" for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT") if k in os.environ)
    print(f"numba threading layer: {numba.threading_layer()} ({wait or 'library defaults'}); YADE with its own "
          f"OpenMP defaults; load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
