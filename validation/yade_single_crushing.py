"""rockfill against YADE 2023.02a on the thesis's single-particle crushing test (issue 4, C2).

    python validation/yade_single_crushing.py                        # d_e = 0.75 mm (603 balls), both full
    python validation/yade_single_crushing.py --ball-diameter 0.36e-3 --yade-steps 3000
    python validation/yade_single_crushing.py --ball-diameter 0.36e-3 --diameter 9.75e-3 --yade-steps 170000

The same agglomerate is built in both (``pack.regularHexa`` in ``inSphere`` of 7.76 mm,
JCFPM bonds made at the first step with γ_int = 1, Table IV.3 parameters, rigid
frictionless plane platens, damping 0.8, 0.02 m/s, dt = 0.5 × P-wave step, 3 % of
d = 7.5 mm). ``--diameter`` gives another particle size d at the same d_e, carved as the
``size_flaws`` study (Fig. IV.16) carves it: a sphere of 7.76 mm × d / 7.5 mm. YADE runs
``validation/yade_crushing_script.py``. Checks (issue 4):

* initial bond count equal within 1 %;
* force–displacement before failure within 5 % (YADE points with F > 10 % and travel
  < 90 % of the peak travel);
* peak force within 10 %; bonds broken at the peak within 20 %.

Beside the checks it compares the bond networks pair by pair (YADE's balls matched to
rockfill's by position, both centred on their carving) and, when YADE ran the whole test,
the pieces each code leaves at the end, counted by the same functions
(:func:`~rockfill.breakage.fragments.find_fragments` on the intact bonds,
:func:`~rockfill.breakage.fragments.find_crack_pieces` on the open cracks; main pieces hold
>= 10 % of the volume).

``--yade-result out/de0.36mm/yade_out.json`` takes a finished YADE run instead of running
it again. With ``--yade-steps`` YADE runs only the first iterations (a full YADE run of the 6.4k-ball
particle takes 30 min on a fast machine, 2 h on a 2.0 GHz Xeon): the curve is compared on that part, the speed is
extrapolated, and the peak and broken bonds are compared with YADE's full result on that
scene quoted in issue 4 (641 N at 0.151 mm, ~250 bonds broken at the peak, 872 at the end,
all tensile). A partial YADE run that went on past its main drop (the failure rule of
:func:`~rockfill.lab.crushing.find_failure`: the force fell more than 30 % below the load carried,
and it did not climb back to the peak before YADE stopped) has its own peak and broken bonds
compared instead. Writes ``<out>/summary.json`` and the two histories; exit status 1 if a
check fails.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
YADE_SCRIPT = HERE / "yade_crushing_script.py"
QUOTED_036 = dict(peak_force=641.0, displacement_at_peak=0.151e-3, broken_at_peak=250, broken_end=872)


THESIS_DIAMETER = 7.5e-3
THESIS_CARVE = 7.76e-3


def make_config(ball_diameter, threads, diameter=THESIS_DIAMETER):
    from rockfill.experiments.single_crushing import CrushingConfig

    # 6 significant digits, as the size_flaws study's cases: YADE's rounding-made bond
    # network depends on the last bit of the carving radius
    carve = float(f"{THESIS_CARVE * diameter / THESIS_DIAMETER:.6g}")
    return CrushingConfig.from_dict({"agglomerate": {"ball_diameter": ball_diameter, "builder": "yade",
                                                     "diameter": diameter, "carve_diameter": carve},
                                     "platen": {"shape": "plane"}, "run": {"threads": threads}})


def yade_input(cfg, steps):
    a, m, p, r = cfg.agglomerate, cfg.material, cfg.platen, cfg.run
    return dict(gamma_int=a.gamma_int, loading_rate=r.loading_rate, young=m.young, poisson=m.poisson,
                friction_angle=m.friction_angle, tensile_strength=m.tensile_strength, cohesion=m.cohesion,
                density=m.density, platen_young=p.young, platen_poisson=p.poisson,
                carve_diameter=a.carve_diameter, ball_diameter=a.ball_diameter, damping=r.damping,
                dt_safety=r.dt_safety, record_every=r.record_every, steps=int(steps))


def run_yade(cfg, steps, threads, out: Path):
    exe = shutil.which("yade")
    if exe is None:
        raise SystemExit("YADE not found (apt-get install -y yade)")
    inp, res = out / "yade_in.json", out / "yade_out.json"
    inp.write_text(json.dumps(yade_input(cfg, steps)))
    from rockfill.dem.kernels._jit import child_env

    # YADE's own OpenMP defaults, not the wait policy rockfill set for its workers
    subprocess.run([exe, "-n", f"-j{threads}", "-x", str(YADE_SCRIPT), str(inp), str(res)], check=True,
                   capture_output=True, timeout=6 * 3600, env=child_env())
    return json.loads(res.read_text())


def yade_peak(hist, diameter=THESIS_DIAMETER):
    """YADE's failure point through the same lab function as rockfill's record."""
    from rockfill.lab.crushing import find_failure
    from rockfill.records import CrushingRecord

    h = np.asarray(hist, float)
    rec = CrushingRecord("yade", diameter, h[:, 2], h[:, 3], origin="simulation")
    f = find_failure(rec)
    tens = int(h[f.index, 5])
    shear = int(h[f.index, 6])
    return f, tens, shear


def went_past_main_drop(hist, failure) -> bool:
    """Whether a partial YADE run went on past its main drop, so that it has a peak of its own.

    ``failure`` is :func:`yade_peak`'s: the lab rule found a drop of more than 30 % of the load
    carried (its recovery window of 1 % of d may be cut short by the stop), and the force did
    not come back to the peak by the run's last point.
    """
    f = np.asarray(hist, float)[:, 3]
    return failure.rule == "main drop" and float(f[failure.index + 1:].max(initial=-np.inf)) < failure.force


def curve_error(rf_hist, y_hist, disp_peak, f_peak):
    """Max relative difference of the forces on YADE's pre-failure points."""
    h = np.asarray(y_hist, float)
    sel = (h[:, 3] > 0.1 * f_peak) & (h[:, 2] < 0.9 * disp_peak)
    if not sel.any():
        return float("nan")
    f_rf = np.interp(h[sel, 2], rf_hist["displacement"].to_numpy(), rf_hist["force"].to_numpy())
    return float(np.max(np.abs(f_rf - h[sel, 3]) / h[sel, 3]))


def _yade_bonds(y):
    """YADE's ball ids and its bonded pairs as rows of its ball list, ``(ids, pairs)``."""
    ids = np.asarray(y["ball_ids"], np.int64)
    row = np.full(ids.max() + 1, -1, np.int64)
    row[ids] = np.arange(ids.size)
    return ids, row[np.asarray(y["bonds"], np.int64).reshape(-1, 2)]


def bond_networks(y, agg, broken=None) -> dict:
    """YADE's bonded pairs against rockfill's, with YADE's balls matched to rockfill's by position.

    With ``broken`` (rockfill's broken pairs, rows of ``agg``) and YADE's end state, the
    bonds broken at the end are compared pair by pair too.
    """
    from scipy.spatial import cKDTree

    ids, yb = _yade_bonds(y)
    ys = np.asarray(y["start"], float)
    rs = np.asarray(agg.positions, float)
    # both carvings are spheres of the same lattice: their centroids coincide if the balls do
    dist, match = cKDTree(rs - rs.mean(0)).query(ys - ys.mean(0))
    tol = 1e-3 * agg.ball_diameter
    mapped = np.sort(match[yb], axis=1)
    ours = {tuple(b) for b in np.asarray(agg.bonds).tolist()}
    theirs = {tuple(b) for b in mapped.tolist()}
    out = dict(balls_matched=int((dist <= tol).sum()), balls=int(ids.size), max_offset=float(dist.max()),
               bonds_both=len(ours & theirs), bonds_only_yade=len(theirs - ours), bonds_only_rockfill=len(ours - theirs))
    if broken is not None and "intact_end" in y:
        yk = {tuple(b) for b in mapped[~np.asarray(y["intact_end"], bool)].tolist()}
        rk = {tuple(b) for b in np.sort(np.asarray(broken, np.int64).reshape(-1, 2), axis=1).tolist()}
        out.update(broken_both=len(yk & rk), broken_only_yade=len(yk - rk), broken_only_rockfill=len(rk - yk))
    return out


def yade_pieces(y) -> dict:
    """Pieces of YADE's particle at the end of its run, by rockfill's piece functions."""
    from rockfill.breakage.fragments import find_crack_pieces, find_fragments

    ids, pairs = _yade_bonds(y)
    intact = np.asarray(y["intact_end"], bool)
    radii = np.full(ids.size, float(y["radius"]))
    pos = np.asarray(y["end"], float)
    fb = find_fragments(radii, pairs, intact)
    fc = find_crack_pieces(pos, radii, pairs, intact)
    return dict(broken=int((~intact).sum()), main_pieces=int(fb.main_pieces(0.1).size),
                crack_main_pieces=int(fc.main_pieces(0.1).size),
                largest_fraction=float(fb.volume_fractions[0]), crack_largest=[float(v) for v in fc.volume_fractions[:3]])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ball-diameter", type=float, default=0.75e-3, help="d_e [m]")
    ap.add_argument("--diameter", type=float, default=THESIS_DIAMETER,
                    help="particle diameter d [m] (Table IV.3: 7.5 mm); carved at 7.76 mm × d / 7.5 mm")
    ap.add_argument("--yade-steps", type=int, default=None, help="run YADE only this many iterations")
    ap.add_argument("--threads", type=int, default=1, help="threads for both codes")
    ap.add_argument("--yade-result", type=Path, default=None,
                    help="a finished YADE run (its yade_out.json) instead of running YADE again")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    thesis_d = abs(args.diameter - THESIS_DIAMETER) < 1e-12
    out = args.out / (f"de{args.ball_diameter * 1e3:g}mm" + ("" if thesis_d else f"_d{args.diameter * 1e3:g}mm"))
    out.mkdir(parents=True, exist_ok=True)
    cfg = make_config(args.ball_diameter, args.threads, args.diameter)
    test = SingleParticleCrushingTest(cfg)
    scene, _, _ = test.build_scene()
    full = test.n_steps(scene.dt)
    ysteps = full if args.yade_steps is None else min(full, args.yade_steps)
    print(f"d = {args.diameter * 1e3:g} mm, d_e = {args.ball_diameter * 1e3:g} mm: {scene.particles.n} balls, {scene.bonds.list.k} bonds, "
          f"dt = {scene.dt:.4g} s, {full} steps; YADE runs {ysteps}")
    if args.yade_result is not None:
        y = json.loads(args.yade_result.read_text())
        ysteps = int(y["steps"])
    else:
        y = run_yade(cfg, ysteps, args.threads, out)
    print(f"YADE: {y['n_balls']} balls, {y['n_bonds']} bonds, {y['it_per_s']:.1f} it/s ({y['threads']} thread(s))")
    t0 = time.perf_counter()
    res = test.run()
    print(f"rockfill: {res.steps} steps in {res.wall_time:.1f} s = {res.steps_per_second:.0f} it/s "
          f"(total {time.perf_counter() - t0:.1f} s with set-up)")
    res.history.to_csv(out / "rockfill_history.csv", index=False)
    np.savetxt(out / "yade_history.csv", np.asarray(y["history"], float), delimiter=",",
               header="step,time,displacement,force,force_bottom,tensile,shear", comments="")
    checks = {}
    checks["bonds"] = (res.n_bonds, y["n_bonds"], abs(res.n_bonds - y["n_bonds"]) / y["n_bonds"], 0.01)
    rf_end = int((res.breaks["mode"] == "tensile").sum()), int((res.breaks["mode"] == "shear").sum())
    summary = dict(diameter=args.diameter, ball_diameter=args.ball_diameter, n_balls=res.n_balls, steps_full=full, yade_steps=ysteps,
                   rockfill=dict(res.summary(), it_per_s=res.steps_per_second),
                   yade=dict(n_bonds=y["n_bonds"], it_per_s=y["it_per_s"], threads=y["threads"],
                             wall_time=y["wall_time"]),
                   speed_ratio=res.steps_per_second / y["it_per_s"])
    if "bonds" in y:
        # the crushing scene keeps the agglomerate's ball order: break rows are agglomerate rows
        net = bond_networks(y, test.build_agglomerate(),
                            res.breaks[["i", "j"]].to_numpy() if ysteps == full else None)
        summary["bond_networks"] = net
        print(f"bond networks: {net['balls_matched']} of {net['balls']} balls matched (max offset "
              f"{net['max_offset']:.2e} m); bonds in both {net['bonds_both']}, only YADE {net['bonds_only_yade']}, "
              f"only rockfill {net['bonds_only_rockfill']}")
        if "broken_both" in net:
            print(f"broken at the end: in both {net['broken_both']}, only YADE {net['broken_only_yade']}, "
                  f"only rockfill {net['broken_only_rockfill']}")
    if ysteps == full:
        if "bonds" in y:
            yp = yade_pieces(y)
            cp = res.crack_pieces
            rp = dict(broken=int(len(res.breaks)), main_pieces=res.main_pieces[0], crack_main_pieces=res.main_pieces[1],
                      largest_fraction=float(res.fragments.volume_fractions[0]),
                      crack_largest=[float(v) for v in cp.volume_fractions[:3]])
            summary["pieces_end"] = dict(yade=yp, rockfill=rp)
            for name, v in (("YADE", yp), ("rockfill", rp)):
                print(f"pieces at the end, {name:8s}: {v['broken']} broken bonds; main pieces by intact bonds "
                      f"{v['main_pieces']} (largest {v['largest_fraction']:.1%}), by open cracks "
                      f"{v['crack_main_pieces']} ({', '.join(f'{x:.1%}' for x in v['crack_largest'])})")
    h = np.asarray(y["history"], float)
    f, tens, shear = yade_peak(y["history"], args.diameter)
    past_drop = ysteps < full and went_past_main_drop(h, f)
    if ysteps < full:
        summary["yade"]["extrapolated_full_run_s"] = full / y["it_per_s"]
        summary["yade"]["last_point"] = h[-1].tolist()
        summary["yade"]["past_main_drop"] = bool(past_drop)
    if ysteps == full or past_drop:
        summary["yade"].update(peak_force=f.force, displacement_at_peak=f.displacement, broken_at_peak=[tens, shear],
                               **{"broken_end" if ysteps == full else "broken_at_stop": [y["tensile"], y["shear"]]})
        err = curve_error(res.history, y["history"], f.displacement, f.force)
        checks["curve"] = (err, 0.0, err, 0.05)
        checks["peak_force"] = (res.peak_force, f.force, abs(res.peak_force - f.force) / f.force, 0.10)
        ref_b = max(1, tens + shear)
        got_b = sum(res.broken_at_peak)
        checks["broken_at_peak"] = (got_b, tens + shear, abs(got_b - (tens + shear)) / ref_b, 0.20)
        print(f"YADE peak {f.force:.1f} N at {f.displacement * 1e3:.4f} mm (sigma_f {f.force / args.diameter ** 2 / 1e6:.2f}"
              f" MPa), broken at peak {[tens, shear]}" + ("" if ysteps == full else
                                                          f"; run stopped at {h[-1, 2] * 1e3:.4f} mm"))
    else:
        # the part YADE ran is the start of the elastic branch: compare above 10 % of its last force
        err = curve_error(res.history, y["history"], np.inf, float(h[:, 3].max()))
        checks["curve (YADE part)"] = (err, 0.0, err, 0.05)
        if abs(args.ball_diameter - 0.36e-3) < 1e-12 and thesis_d:
            q = QUOTED_036
            summary["yade_quoted"] = q
            checks["peak_force (quoted)"] = (res.peak_force, q["peak_force"],
                                             abs(res.peak_force - q["peak_force"]) / q["peak_force"], 0.10)
            got_b = sum(res.broken_at_peak)
            checks["broken_at_peak (quoted)"] = (got_b, q["broken_at_peak"],
                                                 abs(got_b - q["broken_at_peak"]) / q["broken_at_peak"], 0.20)
    summary["checks"] = {k: dict(rockfill=v[0], yade=v[1], rel_diff=v[2], tol=v[3], ok=bool(v[2] <= v[3]))
                         for k, v in checks.items()}
    summary["rockfill"]["broken_end"] = list(rf_end)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    print(f"{'check':28s} {'rockfill':>12s} {'yade':>12s} {'rel.diff':>9s} {'tol':>5s}")
    ok = True
    for k, v in checks.items():
        good = bool(v[2] <= v[3])
        ok &= good
        print(f"{k:28s} {v[0]:12.5g} {v[1]:12.5g} {v[2]:9.3%} {v[3]:5.0%} {'ok' if good else 'FAIL'}")
    print(f"rockfill peak {res.peak_force:.1f} N at {res.displacement_at_peak * 1e3:.4f} mm "
          f"(sigma_f {res.peak_force / args.diameter ** 2 / 1e6:.2f} MPa), broken at peak "
          f"{res.broken_at_peak}, at the end {rf_end}, fragments {res.fragments.ball_counts[:4].tolist()}")
    print(f"speed: rockfill {res.steps_per_second:.0f} it/s, YADE {y['it_per_s']:.0f} it/s, "
          f"ratio {summary['speed_ratio']:.1f}x ({args.threads} thread(s))"
          + (" - YADE's figure is the reused run's, timed at another time" if args.yade_result else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
