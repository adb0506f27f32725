"""The benchmark scene of ``engine_throughput.py`` in LAMMPS (GRANULAR package), for its speed.

    python benchmarks/engine_throughput.py --lammps     # adds a LAMMPS row on one thread (pip install -e .[bench])

Not a benchmark by itself: :func:`time_lammps` writes the spheres and the box of
``engine_throughput.build_scene`` to a LAMMPS data file and runs this file in a fresh Python
process (``python lammps_granular.py CFG.json``), which drives LAMMPS through its Python module
(``pip install lammps``; the PyPI wheel has the GRANULAR package and needs Debian's
``libmpich12``). One MPI rank, one thread: LAMMPS's own figure is per CPU-second.

The same spheres, box, time step, Verlet skin and friction as the rockfill and YADE runs:

* ``linear``: ``pair_style gran/hooke/history`` with ``k_n = E·R`` and ``k_t = ν·k_n``
  (YADE's and rockfill's ``2E R_A R_B/(R_A+R_B)`` for equal radii; LAMMPS takes one
  constant for all pairs, and the packs' radii spread by ±1.2 % (fcc) and ±20 % (random));
* ``hertz``: ``pair_style gran/hertz/history`` with ``k_n = 4/3·E*`` and ``k_t = 8·G*``
  (LAMMPS multiplies both by ``sqrt(δ R*)``, so normal force and tangential stiffness are
  those of Hertz–Mindlin, Eqs. II.7, II.13);
* no viscous damping (``γ_n = γ_t = 0``; ``γ_n = 1e-9`` 1/s on the walls, where LAMMPS 2025.7
  gives NaN forces with 0): LAMMPS has no local non-viscous damping (YADE's
  ``NewtonIntegrator.damping``, used in the other two runs); its cost is a few operations
  per sphere, not per contact;
* walls: five fixed planes (``fix wall/gran``) and the top one moving down at 0.05 m/s
  (``fix wall/gran/region`` on a moving plane region), all with the pair law.

Contacts counted as for the other codes: touching sphere pairs (``compute contact/atom``)
plus spheres touching a wall, at the end of the run.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def lammps_env() -> dict:
    """Environment of the LAMMPS child: one OpenMP thread, and MPICH found under its ABI name.

    The PyPI wheel links ``libmpi.so.12`` (the MPICH ABI name); Debian's ``libmpich12``
    installs it as ``libmpich.so.12`` only, so a private folder with that link goes first
    on ``LD_LIBRARY_PATH`` (nothing outside ``$TMPDIR`` is touched).
    """
    env = dict(os.environ, OMP_NUM_THREADS="1")
    for d in ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib"):
        src = os.path.join(d, "libmpich.so.12")
        if os.path.exists(src) and not os.path.exists(os.path.join(d, "libmpi.so.12")):
            link_dir = os.path.join(tempfile.gettempdir(), "rockfill-lammps-lib")
            os.makedirs(link_dir, exist_ok=True)
            link = os.path.join(link_dir, "libmpi.so.12")
            if not os.path.exists(link):
                os.symlink(src, link)
            env["LD_LIBRARY_PATH"] = os.pathsep.join(x for x in (link_dir, env.get("LD_LIBRARY_PATH")) if x)
            break
    return env


def lammps_available() -> bool:
    """Whether the ``lammps`` Python module loads its library with GRANULAR (in a child process)."""
    try:
        out = subprocess.run([sys.executable, "-c", "from lammps import lammps; l = lammps(cmdargs=['-log', "
                              "'none', '-screen', 'none']); assert l.has_package('GRANULAR'); l.close()"],
                             capture_output=True, timeout=120, env=lammps_env())
    except (OSError, subprocess.TimeoutExpired):
        return False
    return out.returncode == 0


def _coefficients(law, young, poisson, radius):
    if law == "linear":
        kn = young * radius
        return kn, poisson * kn
    e_star = young / (2.0 * (1.0 - poisson ** 2))
    g_star = young / (2.0 * (1.0 + poisson)) / (2.0 * (2.0 - poisson))
    return 4.0 / 3.0 * e_star, 8.0 * g_star


def write_data(path, pos, rad, density, lo, hi):
    """LAMMPS data file (``atom_style sphere``: id type diameter density x y z)."""
    pad = 4.0 * float(rad.max())
    rows = np.column_stack([np.arange(1, rad.shape[0] + 1), np.ones(rad.shape[0]), 2.0 * rad,
                            np.full(rad.shape[0], density), pos])
    with open(path, "w") as f:
        f.write(f"rockfill benchmark pack\n\n{rad.shape[0]} atoms\n1 atom types\n\n")
        for k, ax in enumerate("xyz"):
            f.write(f"{lo[k] - pad:.17g} {hi[k] + pad:.17g} {ax}lo {ax}hi\n")
        f.write("\nAtoms # sphere\n\n")
        np.savetxt(f, rows, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])


def time_lammps(law, pos, rad, lo, hi, *, steps, skin, dt, repeat=1, young=1e8, poisson=0.3, density=2600.0,
                friction_angle=math.radians(30), top_speed=0.05, timeout=1800):
    """Time ``steps`` LAMMPS steps of the pack (best of ``repeat``); ``None`` if LAMMPS is missing or fails.

    Returns ``steps_per_s``, ``contacts`` (sphere–sphere + sphere–wall at the end),
    ``sphere_contacts``, ``contact_updates`` (per wall-clock second), ``cpu_contact_updates``.
    """
    kn, kt = _coefficients(law, young, poisson, float(np.mean(rad)))
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "pack.data")
        write_data(data, pos, rad, density, lo, hi)
        cfg = os.path.join(tmp, "cfg.json")
        json.dump(dict(data=data, law=law, kn=kn, kt=kt, xmu=math.tan(friction_angle), steps=int(steps),
                       skin=float(skin), dt=float(dt), repeat=int(repeat), lo=[float(x) for x in lo],
                       hi=[float(x) for x in hi], top_speed=float(top_speed)), open(cfg, "w"))
        env = lammps_env()
        try:
            out = subprocess.run([sys.executable, os.path.abspath(__file__), cfg], capture_output=True, text=True,
                                 timeout=timeout, env=env)
        except (OSError, subprocess.TimeoutExpired):
            return None
    for line in out.stdout.splitlines():
        if line.startswith("LAMMPS_RESULT "):
            return json.loads(line[len("LAMMPS_RESULT "):])
    print("LAMMPS failed:", (out.stderr or out.stdout)[-800:], file=sys.stderr)
    return None


def _run(cfg):
    from lammps import lammps

    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    style = "gran/hooke/history" if cfg["law"] == "linear" else "gran/hertz/history"
    wstyle = style.split("/", 1)[1]  # fix wall/gran names the model without "gran/"
    coeffs = f"{cfg['kn']:.17g} {cfg['kt']:.17g} 0.0 0.0 {cfg['xmu']:.17g} 0"
    # fix wall/gran (LAMMPS 2025.7) turns gamma_n = 0 into NaN forces at the first wall
    # contact; 1e-9 1/s damps nothing measurable
    wcoeffs = f"{cfg['kn']:.17g} {cfg['kt']:.17g} 1e-9 0.0 {cfg['xmu']:.17g} 0"
    lo, hi = cfg["lo"], cfg["hi"]
    cmds = [
        "units si", "atom_style sphere", "atom_modify map array", "boundary f f f", "newton off",
        "comm_modify vel yes",
        f"read_data {cfg['data']}",
        f"pair_style {style} {coeffs}", "pair_coeff * *",
        f"neighbor {cfg['skin']:.17g} bin", "neigh_modify delay 0 every 1 check yes",
        "fix integrate all nve/sphere",
        f"fix wx all wall/gran {wstyle} {wcoeffs} xplane {lo[0]:.17g} {hi[0]:.17g}",
        f"fix wy all wall/gran {wstyle} {wcoeffs} yplane {lo[1]:.17g} {hi[1]:.17g}",
        f"fix wz all wall/gran {wstyle} {wcoeffs} zplane {lo[2]:.17g} NULL",
        f"variable ztop equal -{cfg['top_speed']:.17g}*time",
        f"region top plane 0 0 {hi[2]:.17g} 0 0 -1 side in move NULL NULL v_ztop units box",
        f"fix wtop all wall/gran/region {wstyle} {wcoeffs} region top",
        f"timestep {cfg['dt']:.17g}",
        "compute nc all contact/atom", "compute ncsum all reduce sum c_nc",
        "thermo_style custom step time c_ncsum", "thermo 1000000000",
        "run 20",
    ]
    for c in cmds:
        lmp.command(c)
    wall = cpu = math.inf
    for _ in range(cfg["repeat"]):
        t0, c0 = time.perf_counter(), time.process_time()
        lmp.command(f"run {cfg['steps']} pre no post no")
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    lmp.command("run 0 post no")  # evaluates the contact count on the final positions
    n_pair = int(round(lmp.extract_compute("ncsum", 0, 0) / 2.0))
    x = np.array(lmp.numpy.extract_atom("x"))[:, :3]
    r = np.array(lmp.numpy.extract_atom("radius"))
    t = float(lmp.get_thermo("time"))
    top = hi[2] - cfg["top_speed"] * t
    n_wall = 0
    for k in range(3):
        n_wall += int(np.count_nonzero(x[:, k] - r < lo[k]))
        n_wall += int(np.count_nonzero(x[:, k] + r > (top if k == 2 else hi[k])))
    lmp.close()
    nc = n_pair + n_wall
    steps = cfg["steps"]
    print("LAMMPS_RESULT " + json.dumps(dict(steps_per_s=steps / wall, contacts=nc, sphere_contacts=n_pair,
                                             contact_updates=nc * steps / wall,
                                             cpu_contact_updates=nc * steps / cpu)), flush=True)


if __name__ == "__main__":
    _run(json.load(open(sys.argv[1])))
