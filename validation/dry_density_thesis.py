"""Check the virtual dry density test against the thesis's results (Ch. III §5.1, Fig. III.6).

    python validation/dry_density_thesis.py --quick                 # H10, H20, 1 s of vibration (~10 min)
    python validation/dry_density_thesis.py --gradations H10,H20,H40 --duration 3 --workers 2   # ~1 h
    python validation/dry_density_thesis.py --out DIR               # a study finished in DIR: checks only

Runs (or reads back: rows finished under ``--out`` are kept) ``rockfill density study`` and
prints one line per check (PASS / FAIL):

- the maximum dry density rises with d_M (thesis: "In the numerical samples, the ρ_dM increases
  with increasing d_M", and fastest for d_M <= 20 mm);
- vibration densifies every sample (ρ_dM above the density under the plate before it);
- Z_m (Eq. III.3) rises with d_M ("The increased Z_m with d_M confirm again the rise of dry
  density");
- the simulated ρ_dM lies below the measured one of Table III.1 for every d_M (the thesis's DEM
  does too: 1.804 g/cm³ at d_M = 600 mm against 2.164 from its fit of the measurements; its
  rise with d_M is slower than the laboratory's, "related to the neglect of particle breakage").

The measured densities are printed beside the simulated ones; the thesis gives its DEM
densities only as the points of Fig. III.6 (and 1.804 g/cm³ for d_M = 600 mm).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gradations", default="H10,H20", help="comma-separated built-in gradations")
    ap.add_argument("--duration", type=float, default=None, help="vibration time [s] (default: the thesis's 60)")
    ap.add_argument("--quick", action="store_true", help="1 s of vibration")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("rockfill-out/validation-dry-density"))
    a = ap.parse_args(argv)

    from rockfill.config import with_overrides
    from rockfill.experiments.dry_density_config import DryDensityConfig
    from rockfill.experiments.dry_density_study import _lab_table, run_density_study

    cfg = DryDensityConfig()
    if a.duration is not None:
        cfg = with_overrides(cfg, {"vibration.duration": a.duration})
    res = run_density_study(cfg, out_dir=a.out, gradations=[g.strip() for g in a.gradations.split(",")],
                            seeds=range(a.seeds), quick=a.quick, n_workers=a.workers)
    t = res.table
    lab = _lab_table().set_index("test_id")
    show = t[["test_id", "d_max [mm]", "n_particles", "rho_dmin [g/cm3]", "rho_dmax [g/cm3]", "z_m"]].copy()
    show["lab rho_dmax [g/cm3]"] = [lab["rho_dmax [g/cm3]"].get(g, np.nan) for g in t["test_id"]]
    with pd.option_context("display.width", 160):
        print(show.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    checks = []
    rho, zm, d = t["rho_dmax [g/cm3]"].to_numpy(), t["z_m"].to_numpy(), t["d_max [mm]"].to_numpy()
    if d.size >= 2:
        checks.append(("ρ_dM rises with d_M", bool(np.all(np.diff(rho) > 0)), ", ".join(f"{x:.3f}" for x in rho)))
        checks.append(("Z_m rises with d_M", bool(np.all(np.diff(zm) > 0)), ", ".join(f"{x:.2f}" for x in zm)))
    checks.append(("vibration densifies every sample", bool(np.all(rho > t["rho_dmin [g/cm3]"].to_numpy())),
                   ", ".join(f"+{100 * (x / y - 1):.1f} %" for x, y in zip(rho, t["rho_dmin [g/cm3]"]))))
    meas = show["lab rho_dmax [g/cm3]"].to_numpy()
    ok = np.isfinite(meas)
    checks.append(("simulated ρ_dM below the measured (Table III.1)", bool(np.all(rho[ok] < meas[ok])),
                   ", ".join(f"{x:.3f} < {y:.3f}" for x, y in zip(rho[ok], meas[ok]))))
    for name, passed, detail in checks:
        print(f"{'PASS' if passed else 'FAIL'}  {name}: {detail}")
    return 0 if all(p for _, p, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
