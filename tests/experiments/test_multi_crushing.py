"""Virtual multi-particle crushing test (C4): config, deposition, the agglomerate in the pack, failure, analysis."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rockfill.config import load_config, with_overrides
from rockfill.errors import InputError
from rockfill.experiments.multi_crushing import DepositedPack, MultiParticleCrushingTest, deposit_pack
from rockfill.experiments.multi_crushing_analysis import (
    cn_frequency, fit_failure_line, mean_index_by_cn)
from rockfill.experiments.multi_crushing_config import MultiCrushingConfig
from rockfill.experiments.multi_crushing_study import QUICK, strength_at_broken_fraction, study_rows

CONFIGS = Path(__file__).resolve().parents[2] / "rockfill" / "data" / "configs"


@pytest.fixture(scope="module")
def quick():
    return with_overrides(MultiCrushingConfig(), QUICK)


@pytest.fixture(scope="module")
def quick_pack(quick):
    return deposit_pack(quick)


@pytest.fixture(scope="module")
def quick_run(quick, quick_pack):
    return MultiParticleCrushingTest(with_overrides(quick, {"agglomerate.replaced": 12}), pack=quick_pack).run()


def test_defaults_are_table_v1_and_the_shipped_config():
    c = MultiCrushingConfig()
    assert (c.pack.n_balls, c.pack.ball_diameter, c.pack.container_diameter, c.pack.container_height) == (
        75, 7.76e-3, 40e-3, 80e-3)
    g, m = c.rigid, c.bonded
    assert (g.density, g.young, g.poisson, g.friction_angle) == (2680, 0.06e9, 0.45, 0.52)
    assert (m.density, m.young, m.poisson, m.friction_angle, m.tensile_strength, m.cohesion) == (
        2680, 6e9, 0.3, 0.52, 4.6e6, 46e6)
    # a section given in part keeps Table V.1's other values (not the single-particle test's)
    part = MultiCrushingConfig.from_dict({"bonded": {"tensile_strength": 5e6}})
    assert (part.bonded.cohesion, part.bonded.friction_angle) == (46e6, 0.52)
    assert (c.agglomerate.ball_diameter, c.agglomerate.gamma_int) == (0.8e-3, 1.0)
    assert (c.run.loading_rate, c.run.damping, c.run.failure_fraction) == (0.1, 0.3, 0.05)
    assert load_config(MultiCrushingConfig, CONFIGS / "multi_crushing.toml") == c
    # the thesis's agglomerate: 487 balls in the rigid ball's sphere
    agg = MultiParticleCrushingTest(c).agglomerate()
    assert agg.n_balls == 487


@pytest.mark.parametrize("data, field", [
    ({"agglomerate": {"ball_diameter": 4e-3}}, "agglomerate"),
    ({"pack": {"n_balls": 400}}, "pack"),
    ({"pack": {"ball_diameter": 0.05}}, "pack"),
    ({"agglomerate": {"replaced": 75}}, "agglomerate"),
    ({"run": {"failure_fraction": 0.0}}, "run.failure_fraction"),
    ({"bonded": {"friction_angle": 2.0}}, "bonded.friction_angle"),
    ({"material": {"young": 1e9}}, "material"),
    ({"run": {"speed": 1.0}}, "run.speed"),
])
def test_bad_config_names_the_field(data, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        MultiCrushingConfig.from_dict(data)


def test_deposition_is_seeded_at_rest_and_cached(quick, quick_pack, tmp_path):
    p = quick_pack
    rc, r = p.container_radius, p.radii
    n = quick.pack.n_balls
    assert p.positions.shape == (n, 3) and np.all(r == 0.5 * quick.pack.ball_diameter)
    # inside the cylinder and above the floor, to the overlaps of a pack at rest under its weight
    assert np.all(np.hypot(p.positions[:, 0], p.positions[:, 1]) + r <= rc + 1e-3 * r)
    assert np.all(p.positions[:, 2] - r >= -1e-3 * r)
    assert np.all(np.diff(p.positions[:, 2]) >= 0)  # counted from the lowest
    d = np.linalg.norm(p.positions[:, None] - p.positions[None], axis=2) + np.eye(n)
    assert d.min() > 2 * r[0] * (1 - 0.01)
    # settled well below the starting column (a 25 mm cylinder holds 3.2 balls across: a loose wall-bound pack)
    solid = n * 4 / 3 * math.pi * r[0] ** 3
    assert 0.35 < solid / (math.pi * rc ** 2 * p.height) < 0.65
    again = deposit_pack(quick, cache=tmp_path)
    assert np.array_equal(again.positions, p.positions)
    other = deposit_pack(with_overrides(quick, {"pack.seed": 1}), cache=tmp_path)
    assert not np.array_equal(other.positions, p.positions)
    assert len(list(tmp_path.glob("pack_*.npz"))) == 2  # one file per seed


def test_a_cached_pack_is_read_not_poured(quick, quick_pack, tmp_path, monkeypatch):
    import rockfill.experiments.multi_crushing as mc

    deposit_pack(quick, cache=tmp_path)

    def no_pouring(*a, **k):
        raise AssertionError("poured again instead of read from the cache")

    monkeypatch.setattr(mc, "place_in_cylinder", no_pouring)
    cached = deposit_pack(quick, cache=tmp_path)
    assert np.array_equal(cached.positions, quick_pack.positions) and cached.steps == quick_pack.steps
    with pytest.raises(AssertionError, match="poured again"):
        deposit_pack(with_overrides(quick, {"pack.gravity": 9.0}), cache=tmp_path)


def test_the_agglomerate_takes_the_place_of_the_ball(quick, quick_pack):
    t = MultiParticleCrushingTest(with_overrides(quick, {"agglomerate.replaced": 7}), pack=quick_pack)
    scene, members, top, k = t.build_scene()
    agg = t.agglomerate()
    p = scene.particles
    assert k == 7 and members.sum() == agg.n_balls and p.n == quick.pack.n_balls - 1 + agg.n_balls
    assert scene.bonds.list.k == agg.n_bonds
    # all bonds inside the agglomerate; its balls inside the replaced ball's sphere, centred on it
    b = scene.bonds.list
    assert members[b.i].all() and members[b.j].all()
    c = quick_pack.positions[7]
    R = 0.5 * quick.pack.ball_diameter
    assert np.all(np.linalg.norm(p.pos[members] - c, axis=1) + p.radius[members] <= R * (1 + 1e-12))
    assert np.allclose(p.pos[members].mean(0), c, atol=0.05 * R)
    vol = 4 / 3 * math.pi * p.radius[members] ** 3
    assert 0.4 < vol.sum() / (4 / 3 * math.pi * R ** 3) < 0.74  # a close packing carved: coarse balls lose more
    # the time step is the bonded balls' P-wave step
    assert scene.dt < 0.5 * quick.run.dt_safety * quick.pack.ball_diameter * math.sqrt(2680 / 0.06e9)


def test_a_quick_test_fails_by_its_rule_and_reports_the_state(quick, quick_run):
    r = quick_run
    s, h = r.summary, r.history
    need = math.ceil(quick.run.failure_fraction * s["n_bonds"])
    assert s["failed"] and s["broken_tensile"] + s["broken_shear"] >= need
    # the state is that of the step that reached the rule: searched step by step from half of it
    broken = (h["tensile"] + h["shear"]).to_numpy()
    assert broken[-2] < need <= broken[-1]
    assert h["step"].iloc[-1] == s["steps"]
    b = r.breaks
    # (a break's step is the index of the step it happened in, counted from 0: the last is steps - 1)
    assert b["step"].max() == s["steps"] - 1 and int((b["step"] < s["steps"] - 1).sum()) < need <= len(b)
    assert np.all(np.diff(h["travel"]) > 0) and np.all(np.diff(h["step"]) > 0)
    assert s["travel"] < quick.run.max_travel * s["pack_height"]
    # loaded by at least two neighbours; the indices as the thesis relates them
    assert 2 <= s["cn"] <= 12 and 0 <= s["nsf"] <= s["cn"]
    assert s["q_oct"] == pytest.approx(math.sqrt(2) / 3 * s["q"], rel=1e-12)
    assert s["sigma1"] >= s["sigma2"] >= s["sigma3"]
    assert s["p"] == pytest.approx((s["sigma1"] + s["sigma2"] + s["sigma3"]) / 3, rel=1e-12)
    assert s["sigma_fm"] == pytest.approx(s["fmax"] / quick.pack.ball_diameter ** 2)
    nb = r.neighbours
    assert (nb["normal_force"] > 0).sum() == s["cn"] and nb["strong"].sum() == s["nsf"]
    assert nb["normal_force"].max() == pytest.approx(s["fmax"])
    # the breaks table holds every broken bond
    assert len(r.breaks) == s["broken_tensile"] + s["broken_shear"]


def test_the_same_config_gives_the_same_test(quick, quick_pack, quick_run):
    again = MultiParticleCrushingTest(with_overrides(quick, {"agglomerate.replaced": 12}), pack=quick_pack).run()
    a, b = quick_run.summary, again.summary
    for k in ("steps", "cn", "nsf", "p", "q", "broken_tensile", "broken_shear", "fmax"):
        assert a[k] == b[k], k


def test_an_unloaded_agglomerate_is_reported_unfailed(quick, quick_pack):
    # stop long before the top wall can reach it: not failed, the state of the last record
    cfg = with_overrides(quick, {"agglomerate.replaced": 3, "run.max_travel": 0.01})
    r = MultiParticleCrushingTest(cfg, pack=quick_pack).run()
    assert not r.summary["failed"]
    assert r.summary["travel"] == pytest.approx(0.01 * r.summary["pack_height"], rel=0.02)


def test_a_drawn_ball_follows_its_seed(quick, quick_pack):
    ks = {MultiParticleCrushingTest(with_overrides(quick, {"agglomerate.choice_seed": s}),
                                    pack=quick_pack).replaced_ball() for s in range(6)}
    assert len(ks) > 1 and all(0 <= k < quick.pack.n_balls for k in ks)
    assert MultiParticleCrushingTest(quick, pack=quick_pack).replaced_ball() == \
        MultiParticleCrushingTest(quick, pack=quick_pack).replaced_ball()


def test_study_rows_draw_distinct_balls_per_pack(quick):
    rows = study_rows(quick, packs=3, per_pack=4, seed=5)
    assert len(rows) == 12 and len({r["key"] for r in rows}) == 12
    for s in (5, 6, 7):
        balls = [r["replaced"] for r in rows if r["pack_seed"] == s]
        assert len(set(balls)) == 4
    assert rows == study_rows(quick, packs=3, per_pack=4, seed=5)
    # another config, the same balls: rows of its own (a study folder never mixes two configs)
    other = study_rows(with_overrides(quick, {"run.failure_fraction": 0.06}), packs=3, per_pack=4, seed=5)
    assert [r["replaced"] for r in other] == [r["replaced"] for r in rows]
    assert not {r["key"] for r in other} & {r["key"] for r in rows}
    with pytest.raises(InputError, match="per_pack"):
        study_rows(quick, packs=1, per_pack=25)


def _table():
    # failure states on a known line q = 1 MPa + 0.4 p above p_s = 2 MPa, scattered below it
    p = np.array([0.5, 1.0, 1.5, 2.5, 3.0, 4.0, 5.0, 6.0]) * 1e6
    q = np.where(p > 2e6, 1e6 + 0.4 * p, 3e6)
    cn = np.array([2, 3, 3, 4, 4, 4, 5, 6])
    return pd.DataFrame({"failed": [True] * 8 + [False], "cn": list(cn) + [1], "p": list(p) + [9e6],
                         "q": list(q) + [9e6], "q_oct": list(math.sqrt(2) / 3 * q) + [0.0],
                         "sigma1": list(q + p) + [0.0], "sigma_fm": list(0.5 * q) + [0.0]})


def test_failure_line_recovers_a_known_line_above_p_s():
    line = fit_failure_line(_table(), 2e6)
    assert line.slope == pytest.approx(0.4, rel=1e-12) and line.intercept == pytest.approx(1e6, rel=1e-9)
    assert line.r2 == pytest.approx(1.0) and line.n == 5 and line.n_below == 3
    with pytest.raises(InputError, match="p_s"):
        fit_failure_line(_table(), 5.5e6)


def test_cn_histogram_and_means_count_failed_tests_only():
    t = _table()
    fr = cn_frequency(t)
    assert list(fr["cn"]) == [2, 3, 4, 5, 6] and list(fr["count"]) == [1, 2, 3, 1, 1]
    assert fr["frequency"].sum() == pytest.approx(1.0)
    m = mean_index_by_cn(t)
    f = t[t["failed"]]
    assert m.loc[m["cn"] == 4, "q_mean"].item() == pytest.approx(f[f["cn"] == 4]["q"].mean())
    assert m.loc[m["cn"] == 3, "p_std"].item() == pytest.approx(f[f["cn"] == 3]["p"].std())
    with pytest.raises(InputError, match="failed"):
        cn_frequency(pd.DataFrame({"cn": [1]}))


def test_strength_at_the_broken_fraction():
    h = pd.DataFrame({"force": [0.0, 5.0, 9.0, 7.0, 12.0], "tensile": [0, 1, 3, 4, 9], "shear": [0, 0, 1, 1, 1]})
    # 5 % of 100 bonds: first reached at the 4th record (5 broken); the largest force up to there is 9 N
    assert strength_at_broken_fraction(h, 100, 0.05, 0.5) == pytest.approx(9.0 / 0.25)
    assert math.isnan(strength_at_broken_fraction(h, 1000, 0.05, 0.5))


def test_pack_file_round_trip_and_version(tmp_path, quick_pack):
    p = tmp_path / "pack.npz"
    quick_pack.save(p)
    back = DepositedPack.load(p)
    assert np.array_equal(back.positions, quick_pack.positions) and back.deposit_time == quick_pack.deposit_time
    z = dict(np.load(p))
    z["meta"][3] = 99
    np.savez(p, **z)
    with pytest.raises(InputError, match="version"):
        DepositedPack.load(p)


def test_neighbours_are_named_by_their_place_in_the_pack(quick, quick_pack, quick_run):
    nb = quick_run.neighbours
    balls = nb[nb["body"] == "ball"]
    assert len(balls) and 12 not in set(balls["index"])  # the replaced ball is the agglomerate
    # a pack row maps to the scene row it had before ball 12 was taken out: the same start position
    t = MultiParticleCrushingTest(with_overrides(quick, {"agglomerate.replaced": 12}), pack=quick_pack)
    scene, members, top, k = t.build_scene()
    idx = balls["index"].to_numpy()
    rows = idx - (idx > k)
    assert not members[rows].any()
    assert np.array_equal(scene.particles.pos[rows], quick_pack.positions[idx])
    assert set(nb.loc[nb["body"] == "wall", "index"]) <= {0, 1, 2}
    with pytest.raises(InputError, match="MultiCrushingConfig"):
        MultiParticleCrushingTest("table V.1")
