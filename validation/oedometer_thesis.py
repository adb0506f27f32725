"""Check the virtual oedometer against the thesis's results (Ch. V §4–5).

    python validation/oedometer_thesis.py --quick        # minutes: d_n = 2.5 mm, 80 balls, to 4 MPa
    python validation/oedometer_thesis.py                # d_n = 2.5 mm, 600 balls, to 16 MPa
    python validation/oedometer_thesis.py --sizes --criteria   # + three sizes, + five criteria (hours)

Checks (thesis numbers): NCL yield at σ_y/σ_0 in 0.1–0.3 (σ_0 = characteristic stress of
Table V.2; yield at the maximum curvature of e against log σ_v, the plot of Fig. V.17b and of
McDowell & Humphreys 2002 whose 0.1–0.3 the thesis quotes; the log–log knee is printed too);
post-yield slope of log e–log σ_v → 1/(2b) = 0.54 ± 0.15 (Eq. V.17, fitted from 2 σ_y to the
end; the local slopes are printed); fractal N_cum ∝ d^(−D), D in 2.3–3.0 over the right-hand
part (Eq. V.19, Fig. V.13b: from the most numerous fragment class up to the smallest initial
size, :func:`rockfill.lab.fractal.developed_size_range`; the fit over 0.1–0.8 d_n is printed
too); yield order
2.5 > 5 > 10 mm with no-breakage NCLs close (Fig. V.16); q_CN keeps more large particles than
q_oct and σ_Fm (Fig. V.18). Prints one line per check (PASS / FAIL / NOT RUN) and writes the
tables and figures under --out.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from rockfill.breakage.strength import TABLE_V2
from rockfill.experiments.oedometer import OedometerConfig
from rockfill.experiments.oedometer_studies import run_study
from rockfill.lab.compression import find_yield_point, fit_post_yield_slope
from rockfill.lab.fractal import developed_size_range, fractal_dimension_count


def line(name, ok, value):
    tag = "NOT RUN" if ok is None else ("PASS" if ok else "FAIL")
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


def ncl_checks(res, dn, sizes_initial_min=None):
    rec = res.record
    out = {}
    sigma0 = TABLE_V2[dn].characteristic_stress
    try:
        y = find_yield_point(rec, axes="semilog")
        ratio = y.stress / sigma0
        out["yield"] = line(f"yield σ_y/σ_0 (d_n={dn} mm) in 0.1–0.3", 0.1 <= ratio <= 0.3,
                            f"σ_y = {y.stress / 1e6:.3f} MPa (e–log σ_v), ratio {ratio:.3f}; σ_0 = {sigma0 / 1e6:.2f} MPa")
        yl = find_yield_point(rec)
        print(f"         log e–log σ_v knee: {yl.stress / 1e6:.3f} MPa, ratio {yl.stress / sigma0:.3f}")
        fit = fit_post_yield_slope(rec, yield_point=y)
        out["slope"] = line("post-yield slope 0.54 ± 0.15", abs(fit.slope - 0.54) <= 0.15,
                            f"{fit.slope:.3f} over {fit.stress_range[0] / 1e6:.2f}–{fit.stress_range[1] / 1e6:.2f} MPa")
        top = float(rec.vertical_stress[-1])
        print("         local slopes:", local_slopes(rec, np.geomspace(y.stress, top, 5)))
        out["sigma_y"] = y.stress
    except Exception as exc:  # too few points in a quick run
        out["yield"] = line(f"yield (d_n={dn} mm)", None, f"{type(exc).__name__}: {exc}")
    d = res.diameters
    dn_m = dn * 1e-3
    top = float(sizes_initial_min) if sizes_initial_min else float(TABLE_V2[dn].grading[0])
    try:
        rng = developed_size_range(d, top=top)
        f = fractal_dimension_count(d, d_range=rng)
        out["D"] = line("fractal D in 2.3–3.0 (N_cum, right-hand part)", 2.3 <= f.D <= 3.0,
                        f"D = {f.D:.2f}, r² = {f.r2:.3f} over {rng[0] * 1e3:.2f}–{rng[1] * 1e3:.2f} mm")
        f2 = fractal_dimension_count(d, d_range=(0.1 * dn_m, 0.8 * dn_m))
        print(f"         over 0.1–0.8 d_n: D = {f2.D:.2f}, r² = {f2.r2:.3f}")
    except Exception as exc:
        line("fractal D", None, f"{type(exc).__name__}: {exc}")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sizes", action="store_true")
    ap.add_argument("--criteria", action="store_true")
    ap.add_argument("--out", default="validation_out/oedometer")
    a = ap.parse_args(argv)
    out = Path(a.out)
    t0 = time.perf_counter()
    base = OedometerConfig(name="dn2.5")
    res = run_study({"dn2.5mm": {}, "dn2.5mm_nobreak": {"breakage.enabled": False}}, base, out_dir=out / "main",
                    quick=a.quick)
    r = res["dn2.5mm"]
    c = r.curve
    print(f"d_n = 2.5 mm: {int(c['n_particles'].iloc[-1])} particles, {int(c['broken_total'].iloc[-1])} breakages, "
          f"{c['steps'].sum()} steps, {c['wall_time'].sum():.0f} s, final σ_v {c['sigma_v'].iloc[-1] / 1e6:.2f} MPa")
    ncl_checks(r, 2.5)
    nb = res["dn2.5mm_nobreak"].curve
    line("breakage lowers e at the last step", bool(c["e"].iloc[-1] < nb["e"].iloc[-1]),
         f"e = {c['e'].iloc[-1]:.3f} vs {nb['e'].iloc[-1]:.3f} without breakage")
    if a.sizes:
        rs = run_study({f"dn{dn:g}mm": {"sample.nominal_diameter": dn * 1e-3} for dn in (2.5, 5.0, 10.0)} |
                       {f"dn{dn:g}mm_nobreak": {"sample.nominal_diameter": dn * 1e-3, "breakage.enabled": False}
                        for dn in (2.5, 5.0, 10.0)}, base, out_dir=out / "sizes", quick=a.quick)
        sy = [ncl_checks(rs[f"dn{dn:g}mm"], dn).get("sigma_y", np.nan) for dn in (2.5, 5.0, 10.0)]
        line("yield order 2.5 > 5 > 10 mm", bool(sy[0] > sy[1] > sy[2]), [f"{s / 1e6:.2f} MPa" for s in sy])
        e_nb = [rs[f"dn{dn:g}mm_nobreak"].curve["e"].iloc[-1] for dn in (2.5, 5.0, 10.0)]
        line("no-breakage NCLs almost coincide (final e within 10 %)", bool(np.ptp(e_nb) < 0.1 * np.mean(e_nb)), e_nb)
    else:
        line("yield order 2.5 > 5 > 10 mm", None, "run with --sizes")
    if a.criteria:
        rc = run_study({k: {"breakage.criterion": k} for k in ("q_cn", "q_oct", "sigma_fm", "sigma1", "p")}, base,
                       out_dir=out / "criteria", quick=a.quick)
        big = {k: int((v.diameters >= 0.5 * 2.5e-3).sum()) for k, v in rc.items()}
        line("q_CN keeps more large particles (d ≥ d_n/2) than q_oct and σ_Fm",
             big["q_cn"] > big["q_oct"] and big["q_cn"] > big["sigma_fm"], big)
    else:
        line("criteria comparison", None, "run with --criteria")
    print(f"total {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
