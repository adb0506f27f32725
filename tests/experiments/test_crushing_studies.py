"""Crushing studies (SPEC C3): rows of the thesis's cases, a real tiny study end to end, resume."""

import json

import numpy as np
import pandas as pd
import pytest

import rockfill.experiments.crushing_studies as CS
from rockfill.breakage.agglomerates import build_agglomerate_yade
from rockfill.config import with_overrides
from rockfill.errors import InputError
from rockfill.experiments.single_crushing import CrushingConfig


@pytest.fixture(autouse=True)
def _agg(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")


def tiny(**extra):
    """45 balls (d = 3 mm, d_e = 0.6 mm) at 0.16 m/s: ~5600 steps, under a second a run."""
    ov = {"agglomerate.diameter": 3.0e-3, "agglomerate.carve_diameter": 3.0e-3,
          "agglomerate.ball_diameter": 0.6e-3, "run.loading_rate": 0.16, "run.record_every": 20}
    ov.update(extra)
    return with_overrides(CrushingConfig(), ov)


def overrides(rows, field):
    return [r["overrides"][field] for r in rows]


def test_default_config_file_is_table_IV_3():
    cfg = CS.load_default_config()
    assert cfg == CrushingConfig()
    m = cfg.material
    assert (m.young, m.poisson, m.friction_angle, m.tensile_strength, m.cohesion) == (6.0e9, 0.3, 0.5, 20.6e6, 206e6)
    assert (cfg.platen.young, cfg.platen.poisson, cfg.run.damping, cfg.run.loading_rate) == (60e9, 0.45, 0.8, 0.02)


def test_rows_of_table_IV_2():
    rates = overrides(CS.study_rows("loading_rate"), "run.loading_rate")
    assert len(rates) == 8 and rates[0] == 0.001 and rates[-1] == 0.32 and 0.02 in rates
    de = overrides(CS.study_rows("ball_size"), "agglomerate.ball_diameter")
    assert len(de) == 12 and de[0] == 1.9e-3 and de[-1] == 0.36e-3  # cases 10-21
    counts = [build_agglomerate_yade(7.76e-3, d).n_balls for d in (de[0], de[-1])]
    assert counts == [24, 6433]  # "ranging from 24 to 6433"
    assert overrides(CS.study_rows("orientation"), "agglomerate.orientation") == [0.0, 30.0, 60.0, 90.0]


def test_flaw_rows_use_the_thesis_numbers_and_six_seeds():
    rows = CS.study_rows("flaw_size")
    assert len(rows) == 4 * 3 * 6
    nf = sorted({r["overrides"]["agglomerate.n_flaws"] for r in rows})
    assert nf == [129, 257, 515, 772]
    seeds = [r["overrides"]["agglomerate.seed"] for r in rows if r["case"] == 0]
    assert seeds == [0, 1, 2, 3, 4, 5]
    worst = [r for r in rows if r["n_flaws"] == 772 and r["flaw_size"] == 3][0]
    assert 772 * 3 / 6433 == pytest.approx(0.36, abs=0.005)  # the thesis's "36 % deleted"
    assert len({r["key"] for r in rows}) == len(rows)
    # quick: same deleted fractions of a 230-ball agglomerate, two seeds
    q = CS.study_rows("flaw_size", quick=True)
    assert len(q) == 4 * 3 * 2
    assert sorted({r["n_flaws"] for r in q}) == [round(f / 6433 * 230) for f in (129, 257, 515, 772)]
    assert worst["overrides"]["agglomerate.flaw_size"] == 3


def test_flaw_ratio_rows_delete_the_requested_fraction():
    for r in CS.study_rows("flaw_ratio"):
        frac = r["n_flaws"] * r["flaw_size"] / 6433
        assert frac == pytest.approx(r["flaw_volume_ratio"], abs=r["flaw_size"] / 6433)


def test_agglomerate_size_rows_keep_the_pi_groups():
    for r in CS.study_rows("agglomerate_size"):
        o = r["overrides"]
        assert o["agglomerate.diameter"] / o["agglomerate.ball_diameter"] == pytest.approx(7.5 / 0.36)
        assert o["agglomerate.carve_diameter"] / o["agglomerate.diameter"] == pytest.approx(7.76 / 7.5)
        assert set(o) == {"agglomerate.diameter", "agglomerate.ball_diameter", "agglomerate.carve_diameter"}


def test_weibull_rows_are_thirty_seeded_600_ball_agglomerates():
    rows = CS.study_rows("weibull")
    assert [r["overrides"]["agglomerate.seed"] for r in rows] == list(range(30))
    de = rows[0]["overrides"]["agglomerate.ball_diameter"]
    assert 550 <= build_agglomerate_yade(7.76e-3, de).n_balls <= 650
    with pytest.raises(InputError, match="realisations"):
        CS.study_rows("weibull", realisations=2)


def test_keys_change_with_the_base_config():
    a = CS.study_rows("orientation", tiny())
    b = CS.study_rows("orientation", tiny(**{"material.tensile_strength": 10e6}))
    assert {r["key"] for r in a}.isdisjoint({r["key"] for r in b})
    with pytest.raises(InputError, match="unknown study"):
        CS.study_rows("nonsense")


def test_assess_loading_rate_checks_can_fail():
    runs = pd.DataFrame({"main_pieces": [2, 2, 3]})
    summary = pd.DataFrame({"loading_rate": [0.01, 0.02, 0.32], "strength_mean": [1.0, 1.0, 1.0],
                            "peak_force_mean": [100.0, 101.0, 150.0]})
    assert CS.assess_study("loading_rate", runs, summary)["check_peak_rises_above_0.02"]
    summary["peak_force_mean"] = [100.0, 101.0, 90.0]
    f = CS.assess_study("loading_rate", runs, summary)
    assert not f["check_peak_rises_above_0.02"]
    assert f["split_in_two_or_three"] == 1.0


def test_buckingham_study_end_to_end(tmp_path):
    """Eq. IV.16: d and d_e ×2^k with E, t, c, ρ, v fixed is an exact similarity: same σ_f, F ∝ d²."""
    res = CS.run_study("agglomerate_size", tiny(), out_dir=tmp_path, scheduler="serial", progress=False)
    s = res.summary.set_index("scale")
    assert list(s.index) == [0.25, 0.5, 1.0, 1.5, 2.0, 4.0]
    exact = s.loc[[0.25, 0.5, 1.0, 2.0, 4.0]]
    assert (exact["n_bonds"] == exact["n_bonds"].iloc[0]).all()
    assert np.allclose(exact["strength_mean"], exact["strength_mean"].iloc[0], rtol=1e-6)
    assert res.findings["force_power_b_power_of_two_scales"] == pytest.approx(2.0, abs=1e-6)
    for f in ("agglomerate_size_runs.csv", "agglomerate_size_summary.csv", "agglomerate_size.json",
              "agglomerate_size_scaling.png", "agglomerate_size_scaling.svg", "agglomerate_size.html"):
        assert (tmp_path / f).stat().st_size > 0, f
    saved = json.loads((tmp_path / "agglomerate_size.json").read_text())
    assert saved["findings"]["strength_cv"] == pytest.approx(res.findings["strength_cv"])


def test_study_resume_skips_finished_rows(tmp_path, monkeypatch):
    calls = []
    real = CS.run_crushing_case

    def counting(**kw):
        calls.append(kw["orientation"])
        return real(**kw)

    monkeypatch.setattr(CS, "run_crushing_case", counting)
    first = CS.run_study("orientation", tiny(), out_dir=tmp_path, scheduler="serial", progress=False)
    assert calls == [0.0, 30.0, 60.0, 90.0]
    victim = next((tmp_path / "rows").glob("orientation_orientation=60_*.json"))
    victim.unlink()  # a study killed before this row finished
    calls.clear()
    again = CS.run_study("orientation", tiny(), out_dir=tmp_path, scheduler="serial", progress=False)
    assert calls == [60.0]
    assert np.array_equal(first.summary["peak_force_mean"], again.summary["peak_force_mean"])
    assert (tmp_path / "orientation_curves.svg").exists()


@pytest.mark.filterwarnings("ignore::rockfill.lab.weibull.SmallSampleWarning")
def test_weibull_study_uses_the_lab_functions(tmp_path):
    from rockfill.lab.weibull import fit_weibull_lsq

    res = CS.run_study("weibull", tiny(), out_dir=tmp_path, realisations=5, scheduler="serial", progress=False)
    # same flawed size class: balls kept + unsupported balls removed is the same in every run
    assert len(res.runs) == 5 and (res.runs["n_balls"] + res.runs["removed_balls"]).nunique() == 1
    f = res.findings
    assert f["max_lab_vs_test_strength"] < 1e-9  # thinned curves keep the peak
    ok = CS.valid_tests(res.runs)
    assert f["n_valid"] == ok.sum() >= 3 and f["n_runs"] == 5
    direct = fit_weibull_lsq(res.runs["strength"][ok].to_numpy())
    assert f["m_lsq"] == pytest.approx(direct.m) and f["sigma0_lsq"] == pytest.approx(direct.sigma0)
    assert (tmp_path / "weibull_weibull.png").exists()


def test_rev_rows_use_the_configs_network_from_24_to_8000_balls():
    from rockfill.experiments.single_crushing import SingleParticleCrushingTest

    rows = CS.study_rows("rev")
    assert all("agglomerate.builder" not in r["overrides"] for r in rows)
    assert {r["base"]["agglomerate"]["builder"] for r in rows} == {"yade"}
    lattice = CS.study_rows("rev", CS.load_default_config().model_copy(
        update={"agglomerate": CS.load_default_config().agglomerate.model_copy(update={"builder": "lattice"})}))
    assert {r["base"]["agglomerate"]["builder"] for r in lattice} == {"lattice"}
    zero = [r for r in rows if r["orientation"] == 0.0]
    ninety = [r for r in rows if r["orientation"] == 90.0]
    assert len(zero) == 13 and 5 <= len(ninety) < len(zero)
    assert min(r["ball_diameter"] for r in ninety) >= CS.REV_SECOND_ORIENTATION_FROM
    cfg = CS.load_default_config()
    counts = [SingleParticleCrushingTest(with_overrides(cfg, r["overrides"])).build_agglomerate().n_balls
              for r in (zero[0], zero[-2], zero[-1])]
    assert counts[0] == 24 and counts[1] == 6433 and counts[2] > 8000


def test_assess_rev_settling_check_can_fail():
    runs = pd.DataFrame({"main_pieces": [1] * 4})
    n = [500, 2000, 6433, 8449]
    summary = pd.DataFrame({"orientation": [0.0] * 4, "n_balls": n, "ball_diameter": [1e-3, 0.6e-3, 0.36e-3, 0.33e-3],
                            "strength_mean": [15e6, 12e6, 11.4e6, 11.2e6], "peak_force_mean": [1.0] * 4})
    summary["bonded_share"] = [0.66, 0.55, 0.44, 0.47]
    f = CS.assess_study("rev", runs, summary)
    assert f["check_settled_at_5000"] and f["max_balls"] == 8449
    assert f["bonded_share_by_n_balls_0deg"] == {500: 0.66, 2000: 0.55, 6433: 0.44, 8449: 0.47}
    assert f["strength_spread_from_5000_0deg"] == pytest.approx(0.2 / 11.3)
    summary["strength_mean"] = [15e6, 12e6, 11.4e6, 9.0e6]
    assert not CS.assess_study("rev", runs, summary)["check_settled_at_5000"]
    figs = CS.plot_study("rev", runs, summary, {})
    assert set(figs) == {"strength"}


def test_assess_size_flaws_checks_constant_strength_above_5000_balls():
    # Fig. IV.16: σ_f constant from 5000 balls on; the flawed cases are judged at the diameters
    # whose intact carving holds >= 5000 balls, whatever their own (10 % smaller) ball count
    d = [6.75e-3, 7.5e-3, 8.625e-3, 9.75e-3]
    summary = pd.DataFrame({
        "diameter": d * 2, "flaw_volume_ratio": [0.0] * 4 + [0.1] * 4,
        "n_balls": [4611, 6433, 9997, 14593, 4150, 5790, 8997, 13134],
        "strength_mean": [14e6, 11.4e6, 11.0e6, 11.6e6, 9e6, 8e6, 6e6, 8.1e6], "peak_force_mean": 1.0})
    runs = pd.DataFrame({"main_pieces": [1] * 8})
    f = CS.assess_study("size_flaws", runs, summary)
    assert f["check_settled_at_5000_intact"]
    assert f["strength_spread_from_5000_intact"] == pytest.approx(0.6 / (34.0 / 3))
    assert not f["check_settled_at_5000_flawed"]
    assert f["strength_spread_from_5000_flawed"] == pytest.approx(2.1e6 / (22.1e6 / 3))
    assert f["strength_intact_largest"] == 11.6e6 and f["check_flaws_weaken"]
    assert f["strength_flawed_by_diameter"][9.75e-3] == 8.1e6
    assert "check_settled_at_5000_flawed_crushed" not in f  # no failure flags in these runs
    # over the tests that crushed: the flawed 8.625 mm case's 6 MPa came from a slipped realisation
    summary["strength_mean_crushed"] = [14e6, 11.4e6, 11.0e6, 11.6e6, 9e6, 8e6, 7.9e6, 8.1e6]
    f = CS.assess_study("size_flaws", runs, summary)
    assert f["check_settled_at_5000_flawed_crushed"] and not f["check_settled_at_5000_flawed"]
    assert f["strength_spread_from_5000_flawed_crushed"] == pytest.approx(0.2e6 / 8e6)
    summary = summary.drop(columns="strength_mean_crushed")
    assert "strength_change_largest_flawed" not in f  # no realisations in these runs
    # six realisations per flawed size: the largest 19 % weaker than the one before, far beyond
    # the seeds' scatter (Welch's t-test); the same seeds shifted to the same mean: no change
    before = np.array([6.9, 6.8, 6.8, 6.4, 6.7, 6.6]) * 1e6
    largest = np.array([6.0, 5.4, 5.2, 5.4, 5.5, 5.3]) * 1e6
    runs6 = pd.DataFrame({"main_pieces": 1, "diameter": [8.625e-3] * 6 + [9.75e-3] * 6, "flaw_volume_ratio": 0.1,
                          "strength": np.r_[before, largest]})
    f6 = CS.assess_study("size_flaws", runs6, summary)
    assert f6["strength_change_largest_flawed"] == pytest.approx(largest.mean() / before.mean() - 1)
    assert f6["strength_change_largest_flawed"] < -0.18 and f6["strength_change_largest_flawed_welch_p"] < 1e-4
    runs6["strength"] = np.r_[before, largest - largest.mean() + before.mean()]
    f6 = CS.assess_study("size_flaws", runs6, summary)
    assert abs(f6["strength_change_largest_flawed"]) < 1e-12 and f6["strength_change_largest_flawed_welch_p"] > 0.99
    # only one size above 5000 balls: nothing to compare, the check fails
    one = summary[summary["diameter"] <= 7.5e-3]
    g = CS.assess_study("size_flaws", runs, one)
    assert not g["check_settled_at_5000_intact"] and np.isnan(g["strength_spread_from_5000_intact"])


def test_rev_offsets_rows_are_seeded_lattice_offsets_on_the_lattice_builder():
    rows = CS.study_rows("rev_offsets", realisations=3, seed=5)
    assert len(rows) == 13 * 3  # Fig. IV.10's 12 ball diameters and the finer REV_EXTRA_BALL_DIAMETER
    sizes = sorted({r["overrides"]["agglomerate.ball_diameter"] for r in rows})
    assert sizes[0] == pytest.approx(CS.REV_EXTRA_BALL_DIAMETER) and sizes[-1] == pytest.approx(1.90e-3)
    assert {r["overrides"]["agglomerate.builder"] for r in rows} == {"lattice"}
    offs = [r["overrides"]["agglomerate.lattice_offset"] for r in rows]
    assert all(len(o) == 3 and all(0.0 <= x < 1.0 for x in o) for o in offs)
    # common random numbers: realisation r has the same offset at every ball size
    by_r = {}
    for r, o in zip(rows, offs):
        by_r.setdefault(r["realisation"], set()).add(o)
    assert all(len(v) == 1 for v in by_r.values()) and len({next(iter(v)) for v in by_r.values()}) == 3
    assert len({r["key"] for r in rows}) == len(rows)


def test_rev_offsets_study_end_to_end(tmp_path):
    cfg = tiny(**{"agglomerate.builder": "lattice"})
    res = CS.run_study("rev_offsets", cfg, out_dir=tmp_path, scheduler="serial", progress=False, quick=True,
                       realisations=2, max_strain=0.01)
    s = res.summary
    assert (s["n"] == 2).all() and "top_layer_balls" in res.runs
    assert res.findings["max_balls"] == int(s["n_balls"].max())
    assert (tmp_path / "rev_offsets_strength.png").stat().st_size > 0


def test_crushed_strength_leaves_out_slipped_and_unfailed_runs():
    # per case: two crushing failures, one "peak" with no bond broken (the particle moved), one
    # run that did not fail by the end of its travel (its σ_f is a lower bound)
    runs = pd.DataFrame({
        "key": list("abcdefgh"), "study": "rev_offsets", "case": [0] * 4 + [1] * 4, "realisation": [0, 1, 2, 3] * 2,
        "ball_diameter": [0.36e-3] * 4 + [0.33e-3] * 4, "n_balls": [6433] * 4 + [8300] * 4,
        "strength": [13e6, 12e6, 2.5e6, 5.5e6, 12.6e6, 12.2e6, 12.4e6, 4.0e6],
        "peak_force": 1.0, "displacement_at_peak": 1e-4,
        "failed": [True, True, True, False, True, True, True, False],
        "broken_at_peak": [4000, 4800, 0, 14, 5000, 5100, 4900, 20], "main_pieces": 1})
    s = CS.tabulate_study("rev_offsets", runs)
    assert list(s["n_crushed"]) == [2, 3]
    assert s["strength_mean_crushed"].tolist() == pytest.approx([12.5e6, 12.4e6])
    assert s["strength_mean"].tolist() == pytest.approx([8.25e6, 10.3e6])
    assert s["strength_std_crushed"].iloc[1] == pytest.approx(0.2e6)
    f = CS.assess_study("rev_offsets", runs, s)
    # all runs: 8.25 against 10.3 MPa is not settled; the crushed ones (12.5, 12.4) are
    assert not f["check_settled_at_5000"] and f["check_settled_at_5000_crushed"]
    assert f["n_crushed_by_n_balls"] == {6433: 2, 8300: 3}
    assert set(CS.plot_study("rev_offsets", runs, s, {})) == {"strength"}


def _yade_validation_module():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "validation" / "yade_single_crushing.py"
    spec = importlib.util.spec_from_file_location("yade_single_crushing", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_yade_validation_carves_each_size_as_the_size_flaws_study():
    # validation/yade_single_crushing.py --diameter compares rockfill and YADE on the
    # size_flaws study's own particle (Fig. IV.16): same d, carving sphere and network
    mod = _yade_validation_module()
    rows = CS.study_rows("size_flaws", realisations=1)
    intact = [r for r in rows if r["flaw_volume_ratio"] == 0]
    assert len(intact) == 10
    for r in intact:
        study = with_overrides(CrushingConfig(), r["overrides"]).agglomerate
        val = mod.make_config(0.36e-3, 1, r["diameter"]).agglomerate
        assert (val.diameter, val.carve_diameter, val.ball_diameter, val.builder, val.gamma_int) == \
            (study.diameter, study.carve_diameter, study.ball_diameter, study.builder, study.gamma_int)
    thesis = mod.make_config(0.36e-3, 1).agglomerate
    assert (thesis.diameter, thesis.carve_diameter) == (7.5e-3, 7.76e-3)


def test_select_rows_keeps_the_cases_that_meet_every_condition():
    rows = CS.study_rows("size_flaws", realisations=2)
    big = CS.select_rows(rows, "diameter>=0.00675")
    assert sorted({r["diameter"] for r in big}) == [0.00675, 0.0075, 0.008625, 0.00975]
    assert len(big) == 4 * 3 and [r["key"] for r in big] == [r["key"] for r in rows if r["diameter"] >= 0.00675]
    # = is equality within round-off, > leaves the bound out, conditions are ANDed
    assert [r["diameter"] for r in CS.select_rows(rows, ["diameter = 7.5e-3", "flaw_volume_ratio=0"])] == [0.0075]
    assert 0.00975 not in {r["diameter"] for r in CS.select_rows(rows, "diameter<0.00975")}
    assert {r["realisation"] for r in CS.select_rows(rows, ["flaw_volume_ratio>0", "realisation!=1"])} == {0}
    assert CS.select_rows(rows, []) == rows
    for bad, text in (("diam>=1", "allowed: case, diameter, flaw_volume_ratio, realisation"),
                      ("diameter~1", "not a condition"), ("diameter>=1", "no case of study 'size_flaws'"),
                      ("realisation>x", "'>' needs a number")):
        with pytest.raises(InputError, match=text):
            CS.select_rows(rows, bad)


def test_partial_yade_run_has_its_own_peak_only_past_an_unrecovered_main_drop():
    # YADE's history rows: step, time, platen travel, force, bottom force, tensile, shear breaks
    mod = _yade_validation_module()
    d = 9.75e-3
    u = np.linspace(0.0, 0.3e-3, 301)

    def hist(force):
        return np.column_stack([np.arange(u.size), u, u, force, force, np.zeros(u.size), np.zeros(u.size)])

    rise = 5e6 * u  # 5 N per µm up to the peak at 0.18 mm (900 N)
    k = 180
    drop30 = np.where(np.arange(u.size) <= k, rise, 0.69 * rise[k])  # the 9.75 mm run: 884 N -> 0.70 of it
    f, _, _ = mod.yade_peak(hist(drop30), d)
    assert f.rule == "main drop" and f.index == k and mod.went_past_main_drop(hist(drop30), f)
    drop20 = np.where(np.arange(u.size) <= k, rise, 0.8 * rise[k])  # not a main drop of the lab rule
    f, _, _ = mod.yade_peak(hist(drop20), d)
    assert not mod.went_past_main_drop(hist(drop20), f)
    # a drop the force climbs back from, after the lab rule's recovery window (1 % of d = 97.5 µm)
    back = drop30.copy()
    back[-10:] = 1.05 * rise[k]
    f, _, _ = mod.yade_peak(hist(back), d)
    assert f.rule == "main drop" and not mod.went_past_main_drop(hist(back), f)
    f, _, _ = mod.yade_peak(hist(rise), d)  # still on the elastic branch
    assert not mod.went_past_main_drop(hist(rise), f)
