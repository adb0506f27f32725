"""Virtual oedometer (SPEC C5) on a tiny sample: records, mass, resume, no-breakage run, config.

All runs share one deposition (``deposit_cache``); the resume test restarts from the
checkpoint the straight run wrote after its first level.
"""

import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest

from rockfill.config import load_config
from rockfill.errors import InputError
from rockfill.experiments.oedometer import (BreakageConfig, LoadingConfig, OedometerConfig, OedometerTest,
                                            SampleConfig)


def tiny(breakage=True, q_s=8e6, **b):
    # q_s = 8 MPa: a few waves of breakage at the second level, not a burst of hundreds
    return OedometerConfig(
        name="tiny",
        sample=SampleConfig(n_balls=30, container_diameter=9e-3, seed=5),
        loading=LoadingConfig(increment=1.5e6, final_stress=3e6, deposit_gravity=2000.0, max_wall_speed=0.05,
                              max_level_time=0.03),
        breakage=BreakageConfig(enabled=breakage, density_scaling=True, q_s=q_s, quiet_time=2e-4,
                                max_dynamic_time=2e-4, expansion_steps=30, detect_every=100, **b))


@pytest.fixture(scope="module")
def deposit(tmp_path_factory):
    return tmp_path_factory.mktemp("deposit")


@pytest.fixture(scope="module")
def straight(tmp_path_factory, deposit):
    d = tmp_path_factory.mktemp("straight")

    def keep_first(row):
        if row["level"] == 1:
            shutil.copytree(d / "ck", d / "ck1")

    return OedometerTest(tiny()).run(checkpoint=d / "ck", deposit_cache=deposit, progress=keep_first), d


def test_records_every_step_and_mass_conserved(straight):
    res, _ = straight
    c = res.curve
    assert list(c["level"]) == [0, 1, 2]
    assert c["broken_total"].iloc[-1] > 0  # it did crush
    assert c["n_particles"].iloc[-1] == 30 + c["broken_total"].iloc[-1]
    v = c["solid_volume"].to_numpy()
    assert np.all(np.abs(v / v[0] - 1) <= 1e-12)
    assert np.all(np.abs(c["mass"] / c["mass"].iloc[0] - 1) <= 1e-12)
    assert res.record.origin == "simulation"
    assert np.all(np.diff(res.record.void_ratio) < 0) and np.all(np.diff(c["eps_v"]) > 0)
    for k, row in c.iloc[1:].iterrows():
        assert row["sigma_v"] == pytest.approx(row["target"], rel=0.011)
    # gradations: 100 % passing at the top sieve, by mass and by number, every step
    top = res.gradation.groupby("level").last()
    assert np.allclose(top[["passing_mass", "passing_count"]], 100.0)
    cn = res.cn.groupby("level")[["fraction_number", "fraction_mass"]].sum()
    assert np.allclose(cn, 1.0)
    assert {"p", "q", "q_oct", "sigma1", "sigma_fm", "q_m", "cn"} <= set(res.particle_stress.columns)


def test_no_fragment_below_comminution_limit(straight):
    res, _ = straight
    d0_max = 2.8e-3
    assert res.diameters.min() >= 0.015 * 2.2e-3  # d_limit = 0.015 d50 and d50 >= 2.2 mm
    assert res.diameters.max() <= d0_max


def test_resume_is_exact(straight):
    res, d = straight
    again = OedometerTest(tiny()).run(checkpoint=d / "ck1", resume=True)
    assert len(again.curve) == 3
    cols = ["sigma_v", "e", "n_particles", "broken_total", "height", "steps"]
    assert np.array_equal(again.curve[cols].to_numpy(), res.curve[cols].to_numpy())
    # the breakage log survives the checkpoint: every event since the start, as in the straight run
    assert len(res.events) > 0 and again.events == res.events
    written = again.write(d / "again")
    ev = pd.read_csv(d / "again" / "events.csv")
    assert d / "again" / "events.csv" in written
    assert len(ev) == res.curve["broken_total"].iloc[-1]
    assert ev["parent_diameter"].min() > 0 and (ev["cn"] >= 2).all()


def test_a_finished_run_carried_on_to_a_higher_stress_is_the_straight_run(straight, deposit, tmp_path):
    res, _ = straight
    short = tiny()
    short = short.model_copy(update={"loading": short.loading.model_copy(update={"final_stress": 1.5e6})})
    first = OedometerTest(short).run(checkpoint=tmp_path / "ck", deposit_cache=deposit)
    assert len(first.curve) == 2
    carried = OedometerTest(tiny()).run(checkpoint=tmp_path / "ck", resume=True)
    cols = ["sigma_v", "e", "n_particles", "broken_total", "height", "steps"]
    assert np.array_equal(carried.curve[cols].to_numpy(), res.curve[cols].to_numpy())
    # anything else changed is refused, naming the field
    other = tiny(q_s=9e6)
    with pytest.raises(InputError, match="breakage.q_s"):
        OedometerTest(other).run(checkpoint=tmp_path / "ck", resume=True)


def test_a_study_folder_is_carried_on_then_reused_and_never_overwritten(straight, deposit, tmp_path):
    # a study killed after one level: run again on its folder, it carries the run on from the
    # checkpoint (the straight run, exactly), then reads it back; another config is refused
    from rockfill.experiments.oedometer_studies import run_in_folder

    res, _ = straight
    folder = tmp_path / "a"
    OedometerTest(tiny()).run(checkpoint=folder / "checkpoint", deposit_cache=deposit, max_levels=1)
    assert not (folder / "summary.json").exists()
    cols = ["sigma_v", "e", "n_particles", "broken_total", "height", "steps"]
    said = []
    carried, how = run_in_folder(tiny(), folder, deposit, log=said.append)
    assert how == "resumed" and np.array_equal(carried.curve[cols].to_numpy(), res.curve[cols].to_numpy())
    again, how = run_in_folder(tiny(), folder, deposit, log=said.append)
    assert how == "reused" and np.array_equal(again.diameters, res.diameters)
    assert said == [f"{folder}: carried on from its checkpoint after level 1", f"{folder}: finished run read back"]
    # the tables are written with 6 significant digits
    assert np.allclose(again.curve[cols].to_numpy(), res.curve[cols].to_numpy(), rtol=1e-5, atol=0)
    with pytest.raises(InputError, match="breakage.q_s") as e:
        run_in_folder(tiny(q_s=9e6), folder, deposit)
    assert str(folder) in str(e.value) and "\n" not in str(e.value)
    shutil.rmtree(folder / "checkpoint")  # a finished run of another config, nothing to carry on
    with pytest.raises(InputError, match="breakage.q_s.*no checkpoint"):
        run_in_folder(tiny(q_s=9e6), folder, deposit)


def test_cached_deposition_is_the_same_sample(straight, deposit):
    res, _ = straight
    assert len(list(deposit.glob("deposit_*.npz"))) == 1
    t = OedometerTest(tiny())
    s = t.build(cache=deposit)
    fresh = OedometerTest(tiny())
    fresh.build()
    assert np.array_equal(s.particles.pos, fresh.scene.particles.pos)
    assert s.step_count == fresh.scene.step_count and t.height() == fresh.height()
    assert t.height() == res.curve["height"].iloc[0]
    # the key ignores the load steps but not the sample
    assert OedometerTest(tiny(q_s=1e7)).deposit_key() == t.deposit_key()
    other = tiny()
    other = other.model_copy(update=dict(sample=SampleConfig(n_balls=31, container_diameter=9e-3, seed=5)))
    assert OedometerTest(other).deposit_key() != t.deposit_key()


def test_run_without_breakage_keeps_the_balls(deposit):
    res = OedometerTest(tiny(breakage=False)).run(deposit_cache=deposit, max_levels=1)
    assert set(res.curve["n_particles"]) == {30}
    assert res.curve["broken_total"].iloc[-1] == 0


def test_config_validated_from_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('[sample]\nn_balls = 600\nnominal_diameter = 5e-3\n[breakage]\ncriterion = "q_cn"\n')
    cfg = load_config(OedometerConfig, p)
    assert cfg.sample.diameter() == 50e-3 and cfg.wall_speed() == pytest.approx(0.010)
    assert cfg.strength_law().q0_ref == pytest.approx(6 / math.pi * 4.61e6)
    assert cfg.levels()[0] == 125e3 and cfg.levels()[-1] == 16e6 and cfg.levels().size == 128
    p.write_text('[breakage]\ncriterion = "bogus"\n')
    with pytest.raises(InputError, match="breakage"):
        load_config(OedometerConfig, p)
    p.write_text('[sample]\nn_ball = 3\n')
    with pytest.raises(InputError, match="unknown field"):
        load_config(OedometerConfig, p)


@pytest.mark.parametrize("dn", ["2.5", "5", "10"])
def test_shipped_configs_expand_fragments_over_the_reference_time(dn):
    from pathlib import Path

    import rockfill

    cfg = load_config(OedometerConfig, Path(rockfill.__file__).parent / "data" / "configs" / f"oedometer_dn{dn}.toml")
    b = cfg.breakage
    ref = cfg.reference_expansion_time()
    # 100 reduced steps of 0.1 x 0.3 x R_min sqrt(rho/E), R_min = 1.1 mm for 2.5 mm: 4.975e-6 s, ∝ d_min
    assert ref == pytest.approx(100 * 0.1 * 0.3 * 0.5 * cfg.sample.grading()[0] * math.sqrt(2500 / 1.1e9), rel=1e-12)
    assert b.expansion_time is not None and 0.99 * ref <= b.expansion_time <= ref
    assert b.expansion_steps == 100 and b.expansion_every == 10 and b.density_scaling
    if dn == "2.5":
        assert ref == pytest.approx(4.975e-6, rel=1e-3)


def test_compare_runs_measures_e_and_gradation_differences(straight):
    import dataclasses

    from rockfill.experiments.oedometer_studies import compare_runs

    res, _ = straight
    sizes = np.array([1.5e-3, 2.0e-3, 2.5e-3])
    same = compare_runs(res, res, sizes=sizes)
    assert same.levels == 3 and same.e_max_rel == 0.0 and same.passing_max_abs == 0.0
    # 10 % more void and 10 % more passing in a doctored copy
    c = res.curve.copy()
    c["e"] *= 1.1
    g = res.gradation.copy()
    g["passing_mass"] *= 1.1
    other = dataclasses.replace(res, curve=c, gradation=g)
    d = compare_runs(other, res, sizes=sizes, min_passing=0.0)
    assert d.e_max_rel == pytest.approx(0.1, rel=1e-12)
    ok = d.passing_b > 0
    assert np.allclose(d.passing_a[ok] / d.passing_b[ok], 1.1)
    assert d.passing_max_rel == pytest.approx(0.1, rel=1e-9)
    with pytest.raises(InputError):
        compare_runs(res, dataclasses.replace(res, curve=res.curve.assign(target=res.curve["target"] * 2)),
                     sizes=sizes)


def test_average_runs_means_e_and_passing_over_seeds(straight):
    import dataclasses

    from rockfill.experiments.oedometer_studies import average_runs, compare_runs

    res, _ = straight
    c = res.curve.copy()
    c["e"] *= 1.2
    g = res.gradation.copy()
    # the other seed's sieves are 1 % coarser, with passing 2 points more at each of them:
    # on the first run's sieves it passes what the first passes there, + 2 points, up to interpolation
    g["size"] *= 1.01
    g["passing_mass"] = g["passing_mass"] + 2.0
    other = dataclasses.replace(res, curve=c, gradation=g)
    av = average_runs([res, other])
    assert av.n_runs == 2 and len(av.curve) == len(res.curve)
    assert np.allclose(av.curve["e"], 1.1 * res.curve["e"], rtol=1e-14)
    assert np.allclose(av.curve["e_std"], 0.2 * res.curve["e"] / math.sqrt(2), rtol=1e-12)
    last = int(res.curve["level"].iloc[-1])
    g0 = res.gradation[res.gradation["level"] == last]
    ga = av.gradation[av.gradation["level"] == last]
    assert np.array_equal(ga["size"].to_numpy(), g0["size"].to_numpy())
    shifted = np.interp(np.log(g0["size"]), np.log(g0["size"] * 1.01), g0["passing_mass"]) + 2.0
    assert np.allclose(ga["passing_mass"], 0.5 * (g0["passing_mass"].to_numpy() + shifted), atol=1e-12)
    # a seed average compares as a run; with itself there is no difference
    sizes = np.array([1.5e-3, 2.0e-3, 2.5e-3])
    same = compare_runs(av, av, sizes=sizes)
    assert same.e_max_rel == 0.0 and same.passing_max_abs == 0.0
    assert compare_runs(av, average_runs([res]), sizes=sizes).e_max_rel == pytest.approx(0.1, rel=1e-12)
    with pytest.raises(InputError):
        average_runs([res, dataclasses.replace(res, curve=res.curve.assign(target=res.curve["target"] * 2))])
    with pytest.raises(InputError):
        average_runs([])


def test_written_run_reads_back(straight, tmp_path):
    from rockfill.experiments.oedometer import read_result

    res, d = straight
    res.write(tmp_path)
    back = read_result(tmp_path)
    assert back.config == res.config
    assert np.array_equal(back.diameters, res.diameters)  # full precision
    assert np.allclose(back.record.void_ratio, res.record.void_ratio, rtol=1e-5)
    assert len(back.gradation) == len(res.gradation) and len(back.particle_stress) == len(res.particle_stress)
    # a run written before diameters.csv existed: the checkpoint's radii
    (tmp_path / "diameters.csv").unlink()
    shutil.copytree(d / "ck", tmp_path / "checkpoint")
    assert np.array_equal(read_result(tmp_path).diameters, res.diameters)
    (tmp_path / "curve.csv").unlink()
    with pytest.raises(InputError, match="curve.csv"):
        read_result(tmp_path)


def test_stops_once_the_particle_count_is_reached(straight, deposit):
    # one more level than the straight run, but a cap the second level's breakage passes
    res, _ = straight
    n2 = int(res.curve["n_particles"].iloc[-1])
    cfg = tiny()
    cfg = cfg.model_copy(update={"loading": cfg.loading.model_copy(update={"final_stress": 4.5e6,
                                                                           "max_particles": n2})})
    capped = OedometerTest(cfg).run(deposit_cache=deposit)
    assert list(capped.curve["level"]) == [0, 1, 2]
    assert int(capped.curve["n_particles"].iloc[-1]) >= n2


def test_study_figure_and_pages_of_finished_runs(straight, tmp_path):
    from rockfill.experiments.oedometer_report import (characteristic_stress, plot_normalised_ncl,
                                                       plot_parameter_groups, plot_study, run_summary,
                                                       write_run_report, write_study_report)

    res, _ = straight
    files = plot_study({"a": res, "b": res}, tmp_path)
    assert {p.suffix for p in files} == {".png", ".svg"} and all(p.stat().st_size > 10_000 for p in files)
    assert {p.stem for p in files} == {"study", "study_ncl_normalised"}
    # Fig. V.17b: e against σ_v/σ_0 of the run's own strength law, the thesis's 0.2 marked
    _, b = plot_normalised_ncl({"a": res})
    (line,) = [ln for ln in b.get_lines() if ln.get_label() == "a"]
    assert np.allclose(line.get_xdata(), res.curve["sigma_v"] / characteristic_stress(res.config), rtol=1e-12)
    assert any(np.allclose(ln.get_xdata(), 0.2) for ln in b.get_lines() if ln.get_label().startswith("0.2"))
    run_files = write_run_report(res, tmp_path / "a")
    names = {p.name for p in run_files}
    assert {"analysis.csv", "oedometer.html", "fig_compression.svg", "fig_gradation.svg", "fig_cn.svg",
            "fig_particle_stress.svg", "fig_cn_size.svg"} <= names
    page = (tmp_path / "a" / "oedometer.html").read_text()
    assert all(f"fig_{k}.svg" in page for k in ("compression", "gradation", "cn", "particle_stress"))
    row = pd.read_csv(tmp_path / "a" / "analysis.csv").iloc[0]
    assert row["particles"] == res.diameters.size and row["broken"] == res.curve["broken_total"].iloc[-1]
    assert row["sigma_v_end"] == pytest.approx(res.curve["sigma_v"].iloc[-1], rel=1e-5)
    study = write_study_report({"a": res, "b": res}, tmp_path, figures=files)
    table = pd.read_csv(tmp_path / "summary.csv")
    assert list(table["run"]) == ["a", "b"] and tmp_path / "oedometer_study.html" in study
    assert table["particles"].tolist() == [res.diameters.size] * 2
    assert "study.svg" in (tmp_path / "oedometer_study.html").read_text()
    # Figs. V.9-V.11: a figure per parameter of Table V.4 that has cases, beside the reference
    groups = plot_parameter_groups({"case01_reference": res, "case02_qs5": res, "case05_Ms0.5": res}, tmp_path)
    assert sorted(p.name for p in groups) == ["fig_V10_Ms.png", "fig_V10_Ms.svg", "fig_V9_qs.png", "fig_V9_qs.svg"]
    assert np.allclose(table.drop(columns=["run", "breakage"]).to_numpy(float),
                       run_summary({"a": res}).drop(columns=["run", "breakage"]).to_numpy(float)[[0, 0]],
                       rtol=1e-5, equal_nan=True)


@pytest.mark.slow  # spawns two worker processes (~40 s)
def test_study_runs_side_by_side_as_in_series(straight, tmp_path):
    # two processes: each variant is the run it would be in series (the same realisation)
    from rockfill.experiments.oedometer_studies import run_study

    res, _ = straight
    par = run_study({"a": {}, "b": {"breakage.q_s": 12e6}}, tiny(), out_dir=tmp_path, workers=2)
    assert list(par) == ["a", "b"]
    assert np.array_equal(par["a"].diameters, res.diameters)
    assert np.allclose(par["a"].record.void_ratio, res.record.void_ratio, rtol=1e-5)
    assert par["b"].config.breakage.q_s == 12e6 and par["b"].diameters.size < res.diameters.size
    assert (tmp_path / "curves.csv").exists() and (tmp_path / "a" / "summary.json").exists()
    assert (tmp_path / "oedometer_study.html").exists() and (tmp_path / "b" / "oedometer.html").exists()
    assert list(json.loads((tmp_path / "study.json").read_text())["variants"]) == ["a", "b"]
    assert list(pd.read_csv(tmp_path / "summary.csv")["run"]) == ["a", "b"]


@pytest.mark.slow  # starts a Dask scheduler and a worker process (~30 s)
def test_study_on_a_dask_scheduler_is_the_run_in_series(straight, tmp_path, monkeypatch):
    # the address of a running scheduler: its worker runs the variant and writes it into out_dir
    from distributed import LocalCluster

    from rockfill.experiments.oedometer_studies import run_study

    res, _ = straight
    monkeypatch.chdir(tmp_path)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        got = run_study({"a": {}}, tiny(), out_dir="study", scheduler=cluster.scheduler_address, reports=False)
    assert np.array_equal(got["a"].diameters, res.diameters)
    assert np.array_equal(got["a"].record.void_ratio, res.record.void_ratio)
    assert (tmp_path / "study" / "a" / "summary.json").exists() and (tmp_path / "study" / "curves.csv").exists()
