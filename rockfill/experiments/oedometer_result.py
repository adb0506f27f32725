"""Result of the virtual oedometer test: the NCL record and the per-step tables (Ch. V §4–5).

Room: experiments, the virtual oedometer (see :mod:`.oedometer`). Holds the frozen
:class:`OedometerResult` (``plot(ax=None)``, ``write``), :func:`read_result` that reads a
written one back, and the row builders of its per-step tables (:func:`gradation_rows`,
:func:`cn_rows`, :func:`stress_rows`). May touch :mod:`.oedometer_config`,
:mod:`rockfill.records`, :mod:`rockfill.lab.gradation`, :mod:`rockfill.breakage.strength` and
pandas; :mod:`rockfill.report.output`, :mod:`rockfill.atomic` and
:mod:`rockfill.breakage.processor` only inside ``write``; matplotlib only inside ``plot``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rockfill.breakage.strength import WeibullStrength
from rockfill.errors import InputError
from rockfill.experiments.oedometer_config import OedometerConfig
from rockfill.records import CompressionRecord

__all__ = ["OedometerResult", "cn_rows", "gradation_rows", "read_result", "stress_rows"]


@dataclass(frozen=True)
class OedometerResult:
    """Result of :meth:`~rockfill.experiments.oedometer.OedometerTest.run`.

    Attributes
    ----------
    record : CompressionRecord
        σ_v [Pa], e [-], ε_v [-] after every step (origin ``"simulation"``).
    curve : DataFrame
        One row per step: ``sigma_v`` (measured on the platen), ``target``, ``eps_v``, ``e``,
        ``height`` [m], ``n_particles``, ``mass`` [kg], ``solid_volume`` [m³],
        ``broken`` (at that step), ``broken_total``, ``waves``, ``steps``, ``sim_time`` [s],
        ``wall_time`` [s], ``dt`` [s], ``d_min`` [m], ``unbalanced``, ``settled`` (False where the
        step ran out of ``loading.max_level_time`` before reaching its stress and balance).
    gradation : DataFrame
        ``level, sigma_v, size, passing_mass, passing_count`` [%].
    cn : DataFrame
        ``level, sigma_v, cn, fraction_number, fraction_mass``.
    particle_stress : DataFrame
        ``level, sigma_v, d_lo, d_hi, d_mid, n, cn, p, q, q_oct, sigma1, sigma_fm, q_s, q_m``
        (means over the ``n`` spheres with CN > 1 in each size class [Pa]; ``cn`` the mean
        coordination number of all the class's spheres, Fig. V.20).
    diameters : ndarray
        Final sphere diameters [m].
    config : OedometerConfig
    """

    record: CompressionRecord
    curve: pd.DataFrame
    gradation: pd.DataFrame
    cn: pd.DataFrame
    particle_stress: pd.DataFrame
    diameters: np.ndarray
    config: OedometerConfig
    events: list = field(default_factory=list)

    def plot(self, ax=None, *, scale: str = "loglog"):
        """The NCL, log e against log σ_v (Fig. V.12b)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        c = self.curve
        ax.plot(c["sigma_v"] / 1e6, c["e"], "o-", ms=3, label=self.config.name)
        if scale == "loglog":
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_xlabel(r"$\sigma_v$ [MPa]")
        ax.set_ylabel("e [-]")
        ax.legend()
        return ax

    def write(self, directory) -> list[Path]:
        """CSV tables, the final diameters, the NCL as a lab table (``compression_record.csv``, which
        ``rockfill lab compression`` reads) and a JSON summary into ``directory`` (see :func:`read_result`)."""
        from rockfill.atomic import atomic_write_text
        from rockfill.lab.compression import compression_records_table
        from rockfill.report.output import write_csv, write_json

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        out = [write_csv(d / f"{k}.csv", getattr(self, k)) for k in ("curve", "gradation", "cn", "particle_stress")]
        # the NCL in the layout `rockfill lab compression` reads, in full precision
        out.append(write_csv(d / "compression_record.csv", compression_records_table([self.record]),
                             float_format="%.17g"))
        # full precision: the fractal fits and size counts of a finished run are redone from it
        out.append(atomic_write_text(d / "diameters.csv", pd.DataFrame(dict(diameter=self.diameters)).to_csv(
            index=False, float_format="%.17g")))
        if self.events:
            from rockfill.breakage.processor import events_table

            out.append(write_csv(d / "events.csv", events_table(self.events)))
        out.append(write_json(d / "summary.json", dict(config=self.config.model_dump(), curve=self.curve,
                                                       n_events=len(self.events))))
        return out


# --------------------------------------------------------------------------- per-step tables
def gradation_rows(level, sigma, d, mass, sieves) -> list[dict]:
    from rockfill.lab.gradation import Gradation

    gm = Gradation.from_particles(d, mass, sizes=sieves, by="mass")
    gc = Gradation.from_particles(d, sizes=sieves, by="count")
    return [dict(level=level, sigma_v=sigma, size=float(s), passing_mass=float(a), passing_count=float(b))
            for s, a, b in zip(sieves, gm.passing, gc.passing)]


def cn_rows(level, sigma, cn, mass) -> list[dict]:
    out = []
    for k in range(int(cn.max()) + 1 if cn.size else 0):
        sel = cn == k
        out.append(dict(level=level, sigma_v=sigma, cn=k, fraction_number=float(sel.mean()),
                        fraction_mass=float(mass[sel].sum() / mass.sum())))
    return out


def stress_rows(level, sigma, st, q_s, law: WeibullStrength, edges) -> list[dict]:
    d = st.diameter
    ok = st.cn > 1
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (d >= lo) & (d < hi)
        sel = ok & inside
        if not sel.any():
            continue
        mid = math.sqrt(lo * hi)
        # the class's mean CN over all its spheres, rattlers too (Fig. V.20)
        out.append(dict(level=level, sigma_v=sigma, d_lo=lo, d_hi=hi, d_mid=mid, n=int(sel.sum()),
                        cn=float(st.cn[inside].mean()),
                        p=float(st.p[sel].mean()), q=float(st.q[sel].mean()), q_oct=float(st.q_oct[sel].mean()),
                        sigma1=float(st.sigma1[sel].mean()), sigma_fm=float(st.fmax_d2[sel].mean()),
                        q_s=float(q_s[sel].mean()), q_m=float(law.mean(mid))))
    return out


# --------------------------------------------------------------------------- reading back
def read_result(directory) -> OedometerResult:
    """An :class:`OedometerResult` from the folder :meth:`OedometerResult.write` filled.

    The NCL record comes from ``compression_record.csv`` (full precision) where it is there,
    else from ``curve.csv``. The final diameters come from ``diameters.csv``, or for runs
    written before it existed from the checkpoint's ``scene.npz`` (``checkpoint/`` beside the
    tables, as the studies and the benchmark write it). The event log is not read back
    (``events`` is empty).
    """
    d = Path(directory)
    need = [d / f"{k}.csv" for k in ("curve", "gradation", "cn", "particle_stress")] + [d / "summary.json"]
    for f in need:
        if not f.exists():
            raise InputError("not a finished oedometer run", source=str(d), field=f.name, value="missing")
    cfg = OedometerConfig.model_validate(json.loads((d / "summary.json").read_text())["config"])
    tab = {f.stem: pd.read_csv(f, comment="#") for f in need[:4]}
    if (d / "diameters.csv").exists():
        diam = pd.read_csv(d / "diameters.csv")["diameter"].to_numpy()
    elif (d / "checkpoint" / "scene.npz").exists():
        with np.load(d / "checkpoint" / "scene.npz") as z:
            diam = 2.0 * z["p_radius"]
    else:
        raise InputError("no final diameters", source=str(d), field="diameters.csv", value="missing",
                         allowed="diameters.csv or checkpoint/scene.npz")
    c = tab["curve"]
    sigma, e, eps = c["sigma_v"].to_numpy(), c["e"].to_numpy(), c["eps_v"].to_numpy()
    full = d / "compression_record.csv"
    if full.exists():
        # the NCL at full precision (curve.csv has 6 digits): the analysis of a run read back is
        # then the analysis of the run itself, to the last digit
        ncl = pd.read_csv(full)
        if len(ncl) == len(c):
            sigma, e, eps = (ncl[k].to_numpy(float) for k in ("vertical_stress [Pa]", "void_ratio",
                                                               "vertical_strain [-]"))
    rec = CompressionRecord(cfg.name, sigma, e, eps,
                            origin="simulation", meta=dict(nominal_diameter=cfg.sample.nominal_diameter,
                                                           criterion=cfg.breakage.criterion if cfg.breakage.enabled
                                                           else "none"))
    return OedometerResult(rec, c, tab["gradation"], tab["cn"], tab["particle_stress"], np.asarray(diam, float), cfg)
