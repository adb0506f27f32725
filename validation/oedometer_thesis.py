"""Check the virtual oedometer against the thesis's results (Ch. V §4–5).

    python validation/oedometer_thesis.py --quick        # minutes: d_n = 2.5 mm, 80 balls, to 4 MPa
    python validation/oedometer_thesis.py                # d_n = 2.5 mm, 600 balls, to 16 MPa
    python validation/oedometer_thesis.py --sizes --criteria   # + three sizes, + five criteria (hours)
    python validation/oedometer_thesis.py --params --reuse dn2.5mm=DIR   # Table V.4 cases 2-12 (hours)
    python validation/oedometer_thesis.py --stiffness    # + 2.5 mm at the 10 mm's σ_0/E, and 10 mm at the 2.5 mm's
    python validation/oedometer_thesis.py --seeds 2,3,4 --workers 2   # + three more realisations, mean checks
    python validation/oedometer_thesis.py --sizes --seeds 2,3 --workers 2   # + every size over three seeds
    python validation/oedometer_thesis.py --reuse dn2.5mm=/tmp/full --reuse dn2.5mm_nobreak=/tmp/nb
                                         # checks of finished runs (folders written by
                                         # OedometerResult.write: benchmark --out, studies)

Runs are named ``dn2.5mm``, ``dn2.5mm_nobreak``, ``dn5mm``, ``dn5mm_nobreak``, ``dn10mm``,
``dn10mm_nobreak`` and, with --criteria, ``q_cn``, ``q_oct``, ``sigma_fm``, ``sigma1``, ``p``;
``--reuse NAME=DIR`` takes run NAME from the finished run in DIR instead of running it (its
own config, whatever it was: the script prints it); the others are run. A run that already
finished under --out with the same config is read back, and one that was killed is carried on
from its checkpoint (``oedometer_studies.run_in_folder``); delete its folder to run it afresh.

Checks (thesis numbers): NCL yield at σ_y/σ_0 in 0.1–0.3 (σ_0 = characteristic stress of
Table V.2; yield at the maximum curvature of e against log σ_v, the plot of Fig. V.17b and of
McDowell & Humphreys 2002 whose 0.1–0.3 the thesis quotes; the log–log knee is printed too);
post-yield slope of log e–log σ_v → 1/(2b) = 0.54 ± 0.15 (Eq. V.17, fitted from 2 σ_y to the
end; the local slopes are printed); fractal N_cum ∝ d^(−D), D in 2.3–3.0 over the right-hand
part (Eq. V.19, Fig. V.13b: from the most numerous fragment class up to the smallest initial
size, :func:`rockfill.lab.fractal.developed_size_range`; the fit over 0.1–0.8 d_n is printed
too); yield order
2.5 > 5 > 10 mm with no-breakage NCLs close (Fig. V.16); q_CN keeps more large particles (by mass, in the initial size range) than
q_oct and σ_Fm (Fig. V.18a); with --seeds, yield, slope and D averaged over the realisations
(of every size with --sizes: runs ``dn5mm_seed2``, ``dn10mm_seed3``, …; yield order on the means).
Prints one line per check (PASS / FAIL / NOT RUN) and writes the
tables and figures under --out.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
import time
from pathlib import Path

import numpy as np

from rockfill.breakage.strength import TABLE_V2
from rockfill.config import load_config
from rockfill.experiments.oedometer import OedometerConfig
from rockfill.experiments.oedometer_report import mass_in_initial_sizes
from rockfill.experiments.oedometer_studies import QUICK, run_study
from rockfill.lab.compression import find_yield_point, fit_post_yield_slope
from rockfill.lab.fractal import developed_size_range, fractal_dimension_count


def line(name, ok, value, info=False):
    """One check line; ``info``: a diagnostic run's figure, printed as INFO (it checks nothing)."""
    tag = "INFO" if info else ("NOT RUN" if ok is None else ("PASS" if ok else "FAIL"))
    print(f"{tag:8s} {name}: {value}")
    return ok


def local_slopes(rec, edges):
    """−Δ log e / Δ log σ_v between the steps nearest to consecutive ``edges`` [Pa]."""
    s, e = rec.vertical_stress, rec.void_ratio
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        i, j = int(np.argmin(abs(s - a))), int(np.argmin(abs(s - b)))
        if j > i:
            out.append(f"{s[i] / 1e6:.1f}–{s[j] / 1e6:.1f} MPa: {-np.log(e[j] / e[i]) / np.log(s[j] / s[i]):.2f}")
    return ", ".join(out)


def ncl_checks(res, dn, sizes_initial_min=None, info=False):
    rec = res.record
    say = functools.partial(line, info=info)
    out = {}
    sigma0 = TABLE_V2[dn].characteristic_stress
    try:
        y = find_yield_point(rec, axes="semilog")
        ratio = y.stress / sigma0
        out["yield"] = say(f"yield σ_y/σ_0 (d_n={dn} mm) in 0.1–0.3", 0.1 <= ratio <= 0.3,
                           f"σ_y = {y.stress / 1e6:.3f} MPa (e–log σ_v), ratio {ratio:.3f}; σ_0 = {sigma0 / 1e6:.2f} MPa")
        yl = find_yield_point(rec)
        print(f"         log e–log σ_v knee: {yl.stress / 1e6:.3f} MPa, ratio {yl.stress / sigma0:.3f}")
        fit = fit_post_yield_slope(rec, yield_point=y)
        out["slope"] = say("post-yield slope 0.54 ± 0.15", abs(fit.slope - 0.54) <= 0.15,
                           f"{fit.slope:.3f} over {fit.stress_range[0] / 1e6:.2f}–{fit.stress_range[1] / 1e6:.2f} MPa")
        top = float(rec.vertical_stress[-1])
        print("         local slopes:", local_slopes(rec, np.geomspace(y.stress, top, 5)))
        out["sigma_y"] = y.stress
    except Exception as exc:  # too few points in a quick run
        out["yield"] = say(f"yield (d_n={dn} mm)", None, f"{type(exc).__name__}: {exc}")
    d = res.diameters
    dn_m = dn * 1e-3
    top = float(sizes_initial_min) if sizes_initial_min else float(TABLE_V2[dn].grading[0])
    try:
        rng = developed_size_range(d, top=top)
        f = fractal_dimension_count(d, d_range=rng)
        out["D"] = say("fractal D in 2.3–3.0 (N_cum, right-hand part)", 2.3 <= f.D <= 3.0,
                       f"D = {f.D:.2f}, r² = {f.r2:.3f} over {rng[0] * 1e3:.2f}–{rng[1] * 1e3:.2f} mm")
        f2 = fractal_dimension_count(d, d_range=(0.1 * dn_m, 0.8 * dn_m))
        print(f"         over 0.1–0.8 d_n: D = {f2.D:.2f}, r² = {f2.r2:.3f}")
    except Exception as exc:
        say("fractal D", None, f"{type(exc).__name__}: {exc}")
    return out


CONFIGS = Path(__file__).resolve().parents[1] / "rockfill" / "data" / "configs"


def size_config(dn):
    """The shipped config of one sample size (Tables V.2–V.3, density scaling on)."""
    return load_config(OedometerConfig, CONFIGS / f"oedometer_dn{dn:g}.toml")


def final_stress_for(dn, final_2p5):
    """The same normalised final stress σ_v/σ_0 for every size (σ_0 of Table V.2)."""
    return final_2p5 * TABLE_V2[dn].characteristic_stress / TABLE_V2[2.5].characteristic_stress


def nobreak_spread(curves, stresses):
    """Largest relative spread of e between the no-breakage curves at the given σ_v [Pa]."""
    worst = 0.0
    for s in stresses:
        es = [float(np.interp(np.log(s), np.log(c["sigma_v"][c["level"] > 0]), c["e"][c["level"] > 0]))
              for c in curves]
        worst = max(worst, float(np.ptp(es) / np.mean(es)))
    return worst


def stiffness_scaled(base, dn=2.5, dn_like=10.0):
    """Overrides of the ``dn`` sample's run that give it the σ_0/E of the ``dn_like`` sample.

    Table V.2 scales q_s and σ_0 with size while Table V.3 keeps one E = 1.1 GPa, so at the
    same σ_v/σ_0 a Hertz contact of the small sample overlaps more (δ/d ∝ (σ/E)^(2/3)). E is
    multiplied by σ_0(dn)/σ_0(dn_like) and the expansion time divided by the root of that
    factor (the same growth over a ball's P-wave transit); both rounded to 3 digits, so the
    2.5 mm run at the 10 mm's σ_0/E has E = 3.94 GPa, expansion 2.63 µs, and the 10 mm run at
    the 2.5 mm's E = 0.307 GPa, expansion 41.4 µs.
    """
    k = TABLE_V2[dn].characteristic_stress / TABLE_V2[dn_like].characteristic_stress
    young = float(f"{base.material.young * k:.3g}")
    t_exp = float(f"{base.breakage.expansion_time / math.sqrt(k):.3g}")
    return {"material.young": young, "breakage.expansion_time": t_exp}


def normalised_e_gap(a, b, dn_a, dn_b):
    """Largest |e_a − e_b| / e_a over the σ_v/σ_0 range both runs' loaded steps cover (σ_0 of Table V.2)."""
    x = [np.log(c["sigma_v"][c["level"] > 0] / TABLE_V2[d].characteristic_stress) for c, d in ((a, dn_a), (b, dn_b))]
    e = [c["e"][c["level"] > 0] for c in (a, b)]
    grid = np.linspace(max(x[0].iloc[0], x[1].iloc[0]), min(x[0].iloc[-1], x[1].iloc[-1]), 50)
    ea, eb = (np.interp(grid, xi, ei) for xi, ei in zip(x, e))
    return float(np.max(np.abs(ea - eb) / ea))


def run_or_reuse(variants, base, *, out_dir, quick, reuse, workers=1):
    """``run_study`` for the variants not in ``reuse`` ({name: folder}); the others are read back.

    ``workers`` > 1: the runs go side by side, one per local process.
    """
    from rockfill.experiments.oedometer import read_result

    res = {}
    todo = {k: v for k, v in variants.items() if k not in reuse}
    for k in variants:
        if k in reuse:
            res[k] = read_result(reuse[k])
            c, b = res[k].curve, res[k].config.breakage
            crit = b.criterion if b.enabled else "none"
            print(f"reused {k} from {reuse[k]}: {res[k].config.name}, criterion {crit}, "
                  f"expansion_time {b.expansion_time}, {int(c['n_particles'].iloc[-1])} particles at "
                  f"{c['sigma_v'].iloc[-1] / 1e6:.2f} MPa")
    if todo:
        res.update(run_study(todo, base, out_dir=out_dir, quick=quick, workers=workers))
    return {k: res[k] for k in variants}


def parse_reuse(items) -> dict:
    out = {}
    for it in items:
        name, sep, folder = it.partition("=")
        if not sep or not name or not folder:
            raise SystemExit(f"--reuse wants NAME=DIR, got {it!r}")
        out[name] = Path(folder)
    return out


def seed_checks(reference, base, dn, a, out, reuse, overrides):
    """One sample size over several seeds: each realisation's figures, and checks of their mean.

    One realisation's yield or slope may lie near its bound (2.5 mm: yield 0.22-0.33 over five
    seeds and two CPUs; 10 mm: slope 0.377 in seed 1), so a single run passes or fails it by
    chance; the thesis shows one run per case. ``overrides``: the reference run's, which every
    realisation shares but for the seed. Returns the mean yield stress [Pa] (NaN if a run
    has none), for the order of the sizes.
    """
    from rockfill.experiments.oedometer_report import realisation_table

    seed0 = base.sample.seed
    extra = [k for k in dict.fromkeys(a.seeds) if k != seed0]
    tag = f"dn{dn:g}mm"
    runs = run_or_reuse({f"{tag}_seed{k}": overrides | {"sample.seed": k} for k in extra},
                        base, out_dir=out / "seeds", quick=a.quick, reuse=reuse, workers=a.workers)
    runs = {f"{tag} (seed {seed0})": reference} | runs
    tab = realisation_table(runs, TABLE_V2[dn].characteristic_stress, float(TABLE_V2[dn].grading[0]))
    print(f"--- d_n = {dn:g} mm, {len(tab)} realisations")
    print(tab.to_string(float_format=lambda v: f"{v:.4g}"))
    out.mkdir(parents=True, exist_ok=True)
    # the 2.5 mm table keeps the name it had before the sizes got seeds
    tab.to_csv(out / ("realisations.csv" if dn == 2.5 else f"realisations_{tag}.csv"))
    n = len(tab)
    for col, label, ok in (("yield_ratio", "yield σ_y/σ_0 in 0.1–0.3", lambda v: 0.1 <= v <= 0.3),
                           ("slope", "post-yield slope 0.54 ± 0.15", lambda v: abs(v - 0.54) <= 0.15),
                           ("D", "fractal D in 2.3–3.0", lambda v: 2.3 <= v <= 3.0)):
        v = tab[col].to_numpy(float)
        good = v[np.isfinite(v)]
        if good.size < n:
            line(f"{label} (d_n={dn:g} mm), mean of {n} realisations", None, f"missing in {n - good.size} run(s)")
            continue
        line(f"{label} (d_n={dn:g} mm), mean of {n} realisations", ok(good.mean()),
             f"{good.mean():.3f} ± {good.std(ddof=1) if n > 1 else 0.0:.3f} (range {good.min():.3f}–{good.max():.3f}; "
             f"{sum(ok(x) for x in good)} of {n} pass alone)")
    return float(tab["yield_stress"].mean(skipna=False))


def params_checks(reference, base, a, out, reuse):
    """Table V.4 (Figs. V.9-V.11): the thesis's statements on q_s, M_s and M_t, checked.

    Yield and breakage against q_s (Fig. V.9), the NCL and breakage against M_s (Fig. V.10),
    yield and breakage against M_t (Fig. V.11). Runs stop at ``--params-particles``
    particles, so comparisons are made at stresses every run of a series reached.
    """
    from rockfill.experiments.oedometer_studies import TABLE_V4

    cap = {} if a.quick else {"loading.max_particles": a.params_particles}
    cases = {k: v | {"loading.final_stress": a.final} | cap for k, v in TABLE_V4.items() if k != "case01_reference"}
    rp = run_or_reuse(cases, base, out_dir=out / "params", quick=a.quick, reuse=reuse, workers=a.workers)
    rp = {"case01_reference": reference, **rp}
    sy = {}
    print("case               yield [MPa]  σ_v end [MPa]  e end   particles")
    for k, v in rp.items():
        try:
            sy[k] = find_yield_point(v.record, axes="semilog").stress
        except Exception:  # too few levels
            sy[k] = float("nan")
        c = v.curve
        print(f"{k:18s} {sy[k] / 1e6:11.2f}  {c['sigma_v'].iloc[-1] / 1e6:13.2f}  {c['e'].iloc[-1]:.3f}  "
              f"{int(c['n_particles'].iloc[-1]):9d}")
    ref = "case01_reference"

    def at(k, stress, col):
        c = rp[k].curve
        c = c[c["level"] > 0]
        if stress > float(c["sigma_v"].iloc[-1]) * (1 + 1e-9):
            return float("nan")  # the run stopped earlier (particle cap)
        return float(np.interp(np.log(stress), np.log(c["sigma_v"]), c[col]))

    def monotone(values, label, sign=1, strict=True):
        d = sign * np.diff(values)
        ok = None if np.isnan(values).any() else bool(np.all(d > 0) if strict else np.all(d >= 0))
        line(label, ok, " → ".join(f"{v:.4g}" for v in values))

    qs = ["case02_qs5", "case03_qs10", ref, "case04_qs30"]
    mss = ["case05_Ms0.5", "case06_Ms1.5", ref, "case07_Ms4.5", "case08_Ms6"]
    mts = ["case09_Mt0", ref, "case10_Mt0.6", "case11_Mt1.0", "case12_Mt1.5"]
    # Fig. V.9: "when the initial strength q_s increases, the yield point appears at higher
    # level of stress"; "samples with small q_s suffer more breakage under the same stress"
    monotone([sy[k] / 1e6 for k in qs], "yield [MPa] rises with q_s (5, 10, 15.37, 30 MPa)")
    s_q = min(float(rp[k].curve["sigma_v"].iloc[-1]) for k in qs)
    monotone([at(k, s_q, "n_particles") for k in qs],
             f"particles at {s_q / 1e6:.2f} MPa fall with q_s", sign=-1)
    # Fig. V.10: M_s has "no pronounced effect" on the NCL, but small M_s breaks more
    s_m = min(9e6, *(float(rp[k].curve["sigma_v"].iloc[-1]) for k in mss))
    grid = np.geomspace(1e6, s_m, 6)
    spread = max(float(np.ptp([at(k, g, "e") for k in mss]) / np.mean([at(k, g, "e") for k in mss])) for g in grid)
    line("M_s (0.5-6) barely moves the NCL (e within 10 % from 1 MPa on)", bool(spread < 0.10), f"max spread {spread:.1%}")
    monotone([at(k, s_m, "n_particles") for k in mss], f"particles at {s_m / 1e6:.2f} MPa do not rise with M_s",
             sign=-1, strict=False)
    # Fig. V.11: M_t raises the stiffness and the post-yield NCL, and restrains breakage
    monotone([sy[k] / 1e6 for k in mts], "yield [MPa] rises with M_t (0, 0.3, 0.6, 1.0, 1.5)")
    s_t = min(10e6, *(float(rp[k].curve["sigma_v"].iloc[-1]) for k in mts))
    monotone([at(k, s_t, "n_particles") for k in mts], f"particles at {s_t / 1e6:.2f} MPa fall with M_t", sign=-1)
    try:
        from rockfill.experiments.oedometer_report import plot_parameter_groups, plot_study

        plot_study(rp, out / "params")
        plot_parameter_groups(rp, out / "params")  # Figs. V.9-V.11
    except Exception as exc:  # a figure is not a check
        print(f"         figure not written: {type(exc).__name__}: {exc}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sizes", action="store_true")
    ap.add_argument("--criteria", action="store_true")
    ap.add_argument("--params", action="store_true",
                    help="Table V.4: q_s, M_s, M_t varied (cases 2-12; case 1 is dn2.5mm), runs capped at "
                         "--params-particles")
    ap.add_argument("--params-particles", type=int, default=3000,
                    help="--params: stop each case at this particle count (or at --final)")
    ap.add_argument("--final", type=float, default=None,
                    help="final σ_v of the d_n = 2.5 mm run [Pa] (16e6; --quick: 4e6); the 5 and 10 mm runs "
                         "stop at the same σ_v/σ_0")
    # the thesis ends each criterion's run "when there is a large number of particles covering
    # a wide range of sizes": at 2500 particles σ_1's fragments span only 1.1-2.2 mm (its
    # N_cum looks fractal over that factor of 2); by ~5000 every criterion's developed
    # range reaches 0.7-0.9 mm, or the run has reached --final (q_CN: 2797 at 16 MPa)
    ap.add_argument("--criteria-particles", type=int, default=5000,
                    help="--criteria: stop each criterion's run at this particle count (or at --final)")
    ap.add_argument("--stiffness", action="store_true",
                    help="diagnostics: d_n = 2.5 mm again with E x σ_0(2.5)/σ_0(10) = 3.94 GPa, the σ/E of the "
                         "10 mm sample, to the reference run's particle count, and d_n = 10 mm with E x "
                         "σ_0(10)/σ_0(2.5) = 0.307 GPa to the reference's σ_v/σ_0 (minutes: few particles break); "
                         "prints their yield, slope and D, and the 10 mm's e against σ_v/σ_0 beside the reference's, "
                         "as INFO lines")
    ap.add_argument("--seeds", type=lambda t: [int(x) for x in t.split(",") if x.strip()], default=[],
                    help="more realisations of the d_n = 2.5 mm run, e.g. 2,3,4 (the reference is the config's "
                         "seed, 1): prints each one's yield, slope and D and checks their mean; with --sizes "
                         "the 5 and 10 mm runs get the same seeds, and the yield order is checked on the means")
    ap.add_argument("--workers", type=int, default=1,
                    help="runs side by side, one per local process (each on one thread)")
    ap.add_argument("--out", default="validation_out/oedometer")
    ap.add_argument("--reuse", action="append", default=[], metavar="NAME=DIR",
                    help="take run NAME from the finished run in DIR (repeatable)")
    a = ap.parse_args(argv)
    reuse = parse_reuse(a.reuse)
    out = Path(a.out)
    t0 = time.perf_counter()
    a.final = a.final or (QUICK["loading.final_stress"] if a.quick else 16e6)
    base = size_config(2.5)
    res = run_or_reuse({"dn2.5mm": {"loading.final_stress": a.final},
                        "dn2.5mm_nobreak": {"breakage.enabled": False, "loading.final_stress": a.final}},
                       base, out_dir=out / "main", quick=a.quick, reuse=reuse, workers=a.workers)
    r = res["dn2.5mm"]
    c = r.curve
    print(f"d_n = 2.5 mm: {int(c['n_particles'].iloc[-1])} particles, {int(c['broken_total'].iloc[-1])} breakages, "
          f"{c['steps'].sum()} steps, {c['wall_time'].sum():.0f} s, final σ_v {c['sigma_v'].iloc[-1] / 1e6:.2f} MPa")
    main_checks = ncl_checks(r, 2.5)
    nb = res["dn2.5mm_nobreak"].curve
    # at the last stress both runs reached (a reused no-breakage run may stop earlier)
    s_end = min(float(c["sigma_v"].iloc[-1]), float(nb["sigma_v"].iloc[-1]))
    e_b, e_nb = (float(np.interp(np.log(s_end), np.log(x["sigma_v"]), x["e"])) for x in (c, nb))
    line("breakage lowers e at the last common stress", bool(e_b < e_nb),
         f"e = {e_b:.3f} vs {e_nb:.3f} without breakage at {s_end / 1e6:.2f} MPa")
    if a.seeds:
        sy_mean = [seed_checks(r, base, 2.5, a, out, reuse, {"loading.final_stress": a.final})]
    else:
        line("mean over realisations (d_n = 2.5 mm)", None, "run with --seeds 2,3,4")
    if a.sizes:
        sy, nbc = [], []
        for dn in (2.5, 5.0, 10.0):
            if dn == 2.5:
                nbd, checks = nb, main_checks
            else:
                fin = final_stress_for(dn, a.final)
                # the same number of load steps up to the same σ_v/σ_0 in a quick run
                inc = {"loading.increment": final_stress_for(dn, QUICK["loading.increment"])} if a.quick else {}
                nobreak = {"breakage.enabled": False, "loading.final_stress": a.final}
                rs = run_or_reuse({f"dn{dn:g}mm": {"loading.final_stress": fin} | inc, f"dn{dn:g}mm_nobreak": nobreak},
                                  size_config(dn), out_dir=out / "sizes", quick=a.quick, reuse=reuse,
                                  workers=a.workers)
                nbd = rs[f"dn{dn:g}mm_nobreak"].curve
                print(f"--- d_n = {dn:g} mm (to {fin / 1e6:.2f} MPa)")
                checks = ncl_checks(rs[f"dn{dn:g}mm"], dn)
                if a.seeds:
                    sy_mean.append(seed_checks(rs[f"dn{dn:g}mm"], size_config(dn), dn, a, out / "sizes", reuse,
                                               {"loading.final_stress": fin} | inc))
            nbc.append(nbd)
            sy.append(checks.get("sigma_y", float("nan")))
        ok = None if np.isnan(sy).any() else bool(sy[0] > sy[1] > sy[2])
        line("yield order 2.5 > 5 > 10 mm", ok, [f"{s / 1e6:.2f} MPa" for s in sy])
        if a.seeds:
            ok = None if np.isnan(sy_mean).any() else bool(sy_mean[0] > sy_mean[1] > sy_mean[2])
            line(f"yield order 2.5 > 5 > 10 mm, means of {len(set(a.seeds) | {base.sample.seed})} realisations", ok,
                 [f"{s / 1e6:.2f} MPa" for s in sy_mean])
        top = min(float(cc["sigma_v"].iloc[-1]) for cc in nbc)
        spread = nobreak_spread(nbc, np.geomspace(1e6, top, 4))
        line("no-breakage NCLs almost coincide (e within 5 % from 1 MPa on)", spread < 0.05, f"max spread {spread:.1%}")
    else:
        line("yield order 2.5 > 5 > 10 mm", None, "run with --sizes")
    if a.criteria:
        # as the thesis (Ch. V §5.1): each criterion's run ends once the sample holds many
        # particles over a wide range of sizes, at whatever stress that happens
        cap = {} if a.quick else {"loading.max_particles": a.criteria_particles}
        rc = run_or_reuse({k: {"breakage.criterion": k, "loading.final_stress": a.final} | cap
                           for k in ("q_cn", "q_oct", "sigma_fm", "sigma1", "p")}, base,
                          out_dir=out / "criteria", quick=a.quick, reuse=reuse, workers=a.workers)
        big = {k: int((v.diameters >= 0.5 * 2.5e-3).sum()) for k, v in rc.items()}
        top = float(TABLE_V2[2.5].grading[0])
        # "large particles" as Fig. V.18a shows them: the mass still in the initial size
        # range (d at or above the smallest initial size). A count of d >= d_n/2 mixes in
        # first- to third-generation fragments (0.79, 0.63, 0.50 d_n) and ranks the
        # criteria the other way round.
        kept = {k: mass_in_initial_sizes(v.diameters, top) for k, v in rc.items()}
        print("criterion  particles  σ_v end [MPa]  breakages  d >= d_n/2  mass d >= d_init,min  "
              "D (right-hand part)  over [mm]")
        for k, v in rc.items():
            d, cc = v.diameters, v.curve
            try:
                rng = developed_size_range(d, top=top)
                f = fractal_dimension_count(d, d_range=rng)
                fd = f"{f.D:5.2f} (r² {f.r2:.3f})      {rng[0] * 1e3:.2f}–{rng[1] * 1e3:.2f}"
            except Exception as exc:  # no developed range (too little crushing)
                fd = f"{type(exc).__name__}"
            s_end, n_broken = cc["sigma_v"].iloc[-1] / 1e6, int(cc["broken_total"].iloc[-1])
            print(f"{k:9s}  {d.size:9d}  {s_end:13.2f}  {n_broken:9d}  {big[k]:10d}  {kept[k]:19.1%}  {fd}")
        line("q_CN keeps more large particles (mass at d ≥ smallest initial size) than q_oct and σ_Fm",
             kept["q_cn"] > kept["q_oct"] and kept["q_cn"] > kept["sigma_fm"],
             ", ".join(f"{k} {v:.1%}" for k, v in kept.items()))
        for k in ("sigma1", "p"):
            d = rc[k].diameters
            f = fractal_dimension_count(d, d_range=developed_size_range(d, top=top))
            line(f"{k}: no fractal gradation (D outside 2.3–3.0 or r² < 0.98)", not (2.3 <= f.D <= 3.0 and f.r2 >= 0.98),
                 f"D = {f.D:.2f}, r² = {f.r2:.3f}")
    else:
        line("criteria comparison", None, "run with --criteria")
    if a.stiffness:
        # diagnostics, not thesis checks: are the small sample's low D and the large sample's
        # low slope the single Young's modulus of Table V.3? (1) d_n = 2.5 mm at the 10 mm
        # sample's σ_0/E, stopped at the reference run's particle count, so that both
        # gradations hold the same number of particles (the stiffer sample gets there at a
        # lower stress); (2) d_n = 10 mm at the 2.5 mm sample's σ_0/E, to the reference's
        # σ_v/σ_0: if σ_0/E is all that tells the sizes apart, it repeats the reference's
        # curve against σ_v/σ_0, particle count, slope and D
        over = stiffness_scaled(base) | {"loading.final_stress": a.final,
                                         "loading.max_particles": int(c["n_particles"].iloc[-1])}
        rs = run_or_reuse({"dn2.5mm_Escaled": over}, base, out_dir=out / "stiffness", quick=a.quick, reuse=reuse,
                          workers=a.workers)
        rs = rs["dn2.5mm_Escaled"]
        cs = rs.curve
        print(f"--- d_n = 2.5 mm with E = {rs.config.material.young / 1e9:.3g} GPa (σ_0/E of d_n = 10 mm): "
              f"{int(cs['n_particles'].iloc[-1])} particles, {int(cs['broken_total'].iloc[-1])} breakages at "
              f"{cs['sigma_v'].iloc[-1] / 1e6:.2f} MPa")
        ncl_checks(rs, 2.5, info=True)
        big = size_config(10.0)
        inc = {"loading.increment": final_stress_for(10.0, QUICK["loading.increment"])} if a.quick else {}
        over = stiffness_scaled(big, 10.0, 2.5) | {"loading.final_stress": final_stress_for(10.0, a.final)} | inc
        rs = run_or_reuse({"dn10mm_Escaled": over}, big, out_dir=out / "stiffness", quick=a.quick, reuse=reuse,
                          workers=a.workers)["dn10mm_Escaled"]
        cs = rs.curve
        print(f"--- d_n = 10 mm with E = {rs.config.material.young / 1e9:.3g} GPa (σ_0/E of d_n = 2.5 mm): "
              f"{int(cs['n_particles'].iloc[-1])} particles (2.5 mm: {int(c['n_particles'].iloc[-1])}), "
              f"{int(cs['broken_total'].iloc[-1])} breakages at {cs['sigma_v'].iloc[-1] / 1e6:.2f} MPa")
        ncl_checks(rs, 10.0, info=True)
        line("e against σ_v/σ_0, 10 mm at the 2.5 mm's σ_0/E vs the 2.5 mm reference", True,
             f"largest gap {normalised_e_gap(c, cs, 2.5, 10.0):.1%}", info=True)
    if a.params:
        params_checks(r, base, a, out, reuse)
    else:
        line("parametric study (Table V.4)", None, "run with --params")
    print(f"total {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
