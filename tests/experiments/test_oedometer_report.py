"""What a virtual oedometer run gives a reader: the lab's analysis per run (yield, slope, D, mass left
in the initial sizes), the stress index each criterion's figure shows, the levels the figures draw."""

import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from rockfill.breakage.criteria import CRITERIA, CriterionParams, StressState, detect_breakage
from rockfill.breakage.strength import TABLE_V2
from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.oedometer import OedometerConfig
from rockfill.experiments.oedometer_report import (characteristic_stress, criterion_index, mass_in_initial_sizes,
                                                   report_levels, run_summary)
from rockfill.records import CompressionRecord

TOP = 2.2e-3  # smallest initial diameter of Table V.2, d_n = 2.5 mm [m]


def _result(config, *, sigma_y=2e6, lam=0.5, D=2.6, n=3000, steps=60):
    """A finished run: NCL bending at ``sigma_y`` into e ∝ σ^(−lam), N_cum(d) ∝ d^(−D) below TOP."""
    s = np.geomspace(30e3, 16e6, steps)
    e_y = 0.8 - 0.01 * np.log(sigma_y / 30e3)
    e = np.where(s < sigma_y, 0.8 - 0.01 * np.log(s / 30e3), e_y * (s / sigma_y) ** (-lam))
    d = TOP * np.arange(1, n + 1) ** (-1.0 / D)
    levels = np.arange(steps)
    curve = pd.DataFrame(dict(level=levels, sigma_v=s, e=e, n_particles=np.linspace(600, n, steps).astype(int),
                              broken_total=np.linspace(0, n - 600, steps).astype(int), wall_time=np.full(steps, 2.0)))
    # last level: CN 3 for a quarter of the spheres, 5 for the rest
    cn = pd.DataFrame(dict(level=[steps - 1] * 2 + [0], sigma_v=[s[-1]] * 2 + [s[0]], cn=[3, 5, 4],
                           fraction_number=[0.25, 0.75, 1.0], fraction_mass=[0.1, 0.9, 1.0]))
    return SimpleNamespace(record=CompressionRecord("x", s, e, origin="simulation"), diameters=d, curve=curve,
                           cn=cn, config=config)


def test_the_summary_of_a_run_is_the_lab_analysis_of_its_ncl_and_gradation():
    runs = {"ref": _result(OedometerConfig()),
            "weak": _result(with_overrides(OedometerConfig(), {"breakage.q_s": 5e6}), sigma_y=1e6, lam=0.4, D=2.4),
            "rigid": _result(with_overrides(OedometerConfig(), {"breakage.enabled": False}))}
    t = run_summary(runs).set_index("run")
    assert list(t.index) == ["ref", "weak", "rigid"]
    # σ_0 of Table V.2 back from its q_s = (6/π) σ_0; a run with its own q_s is normalised by its own
    assert t.loc["ref", "sigma_0"] == pytest.approx(TABLE_V2[2.5].characteristic_stress, rel=1e-12)
    assert t.loc["weak", "sigma_0"] == pytest.approx(math.pi / 6 * 5e6, rel=1e-12)
    assert t.loc["weak", "yield_ratio"] == pytest.approx(t.loc["weak", "yield_stress"] / (math.pi / 6 * 5e6))
    # the exact power laws are recovered through the lab's fits
    assert t.loc["ref", "slope"] == pytest.approx(0.5, rel=1e-9) and t.loc["weak", "slope"] == pytest.approx(0.4, rel=1e-9)
    assert t.loc["ref", "D"] == pytest.approx(2.6, rel=1e-9) and t.loc["weak", "D"] == pytest.approx(2.4, rel=1e-9)
    assert t.loc["ref", "yield_stress"] == pytest.approx(2e6, rel=0.25)
    assert t.loc["weak", "yield_stress"] < t.loc["ref", "yield_stress"]
    assert t.loc["ref", "slope_predicted"] == pytest.approx(3.24 / 6)  # 1/(2b), b = 3/m (Eq. V.17)
    assert list(t["breakage"]) == ["q_cn", "q_cn", "none"]
    assert t.loc["ref", "cn_mean"] == pytest.approx(0.25 * 3 + 0.75 * 5)  # the last level's, by number
    assert t.loc["ref", "particles_initial"] == 600 and t.loc["ref", "particles"] == 3000
    assert t.loc["ref", "broken"] == 2400 and t.loc["ref", "wall_time"] == pytest.approx(120.0)
    # only the largest sphere (d = TOP) is in the initial sizes
    d = runs["ref"].diameters
    assert t.loc["ref", "mass_initial_sizes"] == pytest.approx(TOP ** 3 / (d ** 3).sum(), rel=1e-12)


def test_mass_in_initial_sizes_is_the_share_of_solid_volume():
    assert mass_in_initial_sizes([2.0, 1.0, 1.0], 1.5) == pytest.approx(0.8)
    assert mass_in_initial_sizes([2.0, 1.0, 1.0], 0.5) == 1.0
    assert mass_in_initial_sizes([2.0, 1.0, 1.0], 3.0) == 0.0
    with pytest.raises(InputError):
        mass_in_initial_sizes([], 1.0)


@pytest.mark.parametrize("criterion", sorted(CRITERIA))
def test_the_index_each_criterion_figure_shows_breaks_a_particle_at_its_strength_line(criterion):
    # the particle-stress figure draws factor · mean strength as the line a size class breaks at:
    # a particle whose index is just above factor · q_s breaks by that criterion, just below it does not
    cfg = with_overrides(OedometerConfig(), {"breakage.criterion": criterion, "breakage.m_s": 2.5})
    col, factor, _ = criterion_index(cfg)
    field = {"sigma_fm": "fmax_d2"}.get(col, col)
    q_s = 10e6
    params = CriterionParams(m_s=2.5, m_t=0.3)
    for k, expect in ((1 + 1e-9, True), (1 - 1e-9, False)):
        values = dict(p=0.0, q=0.0, q_oct=0.0, sigma1=0.0, fmax_d2=0.0) | {field: factor * q_s * k}
        st = StressState(**values, cn=[4], diameter=[2e-3])
        assert detect_breakage(criterion, st, [q_s], params).tolist() == [expect]


def test_report_levels_spread_in_log_stress_with_the_first_and_the_last():
    curve = pd.DataFrame(dict(level=np.arange(129), sigma_v=np.r_[30e3, 125e3 * np.arange(1, 129)]))
    lv = report_levels(curve, n=6)
    assert lv[0] == 0 and lv[-1] == 128 and np.all(np.diff(lv) > 0) and lv.size <= 8
    s = curve["sigma_v"].to_numpy()[lv]
    assert np.all(np.diff(np.log(s)[1:]) > 0.5)  # about a sixth of the log range apart, not bunched at the top
    short = curve.iloc[:4]
    assert list(report_levels(short, n=6)) == [0, 1, 2, 3]


def test_characteristic_stress_follows_the_run_sample_size():
    for dn in (2.5, 5.0, 10.0):
        cfg = with_overrides(OedometerConfig(), {"sample.nominal_diameter": dn * 1e-3})
        assert characteristic_stress(cfg) == pytest.approx(TABLE_V2[dn].characteristic_stress, rel=1e-12)


def test_particle_stress_rows_give_each_class_its_mean_cn_rattlers_included():
    from rockfill.breakage.strength import WeibullStrength
    from rockfill.experiments.oedometer_result import stress_rows

    # class [1, 2) mm: CN 0, 3, 5; class [2, 4) mm: CN 1, 4
    d = np.array([1.2, 1.5, 1.8, 2.5, 3.0]) * 1e-3
    cn = np.array([0, 3, 5, 1, 4])
    z = np.zeros(5)
    st = StressState(p=z + 1e6, q=np.arange(5) * 1e6, q_oct=z, sigma1=z, fmax_d2=z, cn=cn, diameter=d)
    rows = stress_rows(3, 5e6, st, np.full(5, 10e6), WeibullStrength(10e6, 2.5e-3), np.array([1, 2, 4]) * 1e-3)
    assert [r["cn"] for r in rows] == [pytest.approx(8 / 3), pytest.approx(2.5)]
    assert [r["n"] for r in rows] == [2, 1]  # the stresses are over the spheres with CN > 1
    assert [r["q"] for r in rows] == [pytest.approx(1.5e6), pytest.approx(4e6)]


def test_ncl_table_puts_measured_and_simulated_records_through_the_same_fits():
    from rockfill.experiments.oedometer_report import ncl_fits, ncl_table

    sim = _result(OedometerConfig(), sigma_y=2e6, lam=0.5).record
    r = _result(OedometerConfig(), sigma_y=3e6, lam=0.4).record
    lab = CompressionRecord("dn2.5mm", r.vertical_stress, r.void_ratio, origin="lab")
    short = CompressionRecord("short", r.vertical_stress[:4], r.void_ratio[:4], origin="lab")
    t = ncl_table([sim, lab, short])
    assert list(t["origin"]) == ["simulation", "lab", "lab"] and list(t["test_id"]) == ["x", "dn2.5mm", "short"]
    assert t["slope"].iloc[0] == pytest.approx(0.5, rel=1e-9) and t["slope"].iloc[1] == pytest.approx(0.4, rel=1e-9)
    assert t["yield_stress"].iloc[1] == ncl_fits(lab)[0].stress
    assert np.isnan(t.loc[2, ["yield_stress", "yield_void_ratio", "slope"]].astype(float)).all()
