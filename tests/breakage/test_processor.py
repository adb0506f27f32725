"""Breakage processor (Fig. V.8) on real scenes: stress from engine contacts, split geometry, mass, stability."""

import math

import numpy as np
import pytest

from rockfill.breakage.processor import (BreakageProcessor, BreakageSettings, compute_sphere_stresses,
                                         unbalanced_force_ratio)
from rockfill.breakage.replacement import FRAGMENT_RATIO
from rockfill.breakage.strength import WeibullStrength
from rockfill.dem import FIX_ALL, HertzMindlinLaw, Material, Scene, plane
from rockfill.dem.resize import density_scaled_masses, resize_spheres, set_material
from rockfill.dem.testing import lattice_spheres
from rockfill.errors import InputError

R = 1.25e-3
BALL = Material(1.1e9, 0.25, 2500.0, 0.35)
WALL = Material(200e9, 0.3, 2500.0, 0.0)


def squeezed_sphere(dz=2e-6, dx=1e-6):
    """One fixed sphere pressed by two z-planes (overlap dz) and two x-planes (overlap dx)."""
    s = Scene([BALL, WALL], HertzMindlinLaw())
    s.add_spheres([[0.0, 0.0, 0.0]], [R], fixed=FIX_ALL)
    for k, d in ((2, dz), (0, dx)):
        n = np.zeros(3)
        n[k] = 1.0
        s.add_wall(plane(-(R - d) * n, n, material=1))
        s.add_wall(plane((R - d) * n, -n, material=1))
    s.run(1)
    return s


def test_stress_of_squeezed_sphere_matches_forces_and_minor_axis():
    s = squeezed_sphere()
    w = s.wall_contacts
    assert w.fn.size == 4
    on_z, on_x = np.abs(w.normal[:, 2]) > 0.9, np.abs(w.normal[:, 0]) > 0.9
    fz, fx = w.fn[on_z].mean(), w.fn[on_x].mean()
    # the contact point sits at R - δ/2 from the centre (Eq. V.1 with the engine's lever)
    lz, lx = (R - 0.5 * w.delta[on_z]).mean(), (R - 0.5 * w.delta[on_x]).mean()
    vol = 4 / 3 * math.pi * R ** 3
    szz, sxx = fz * 2 * lz / vol, fx * 2 * lx / vol  # compression positive
    ss = compute_sphere_stresses(s)
    st = ss.state
    assert st.p[0] == pytest.approx((szz + sxx) / 3, rel=1e-9)
    q = math.sqrt(0.5 * ((szz - sxx) ** 2 + sxx ** 2 + szz ** 2))
    assert st.q[0] == pytest.approx(q, rel=1e-9)
    assert st.sigma1[0] == pytest.approx(szz, rel=1e-9)
    assert st.cn[0] == 4
    assert st.fmax_d2[0] == pytest.approx(fz / (2 * R) ** 2, rel=1e-9)
    assert abs(ss.minor_axis[0] @ [0, 1, 0]) == pytest.approx(1.0, abs=1e-12)


def test_fragments_lie_on_minor_axis_and_expand_to_the_parent_volume():
    s = squeezed_sphere()
    s.particles.fixed[:] = 0
    law = WeibullStrength(1.0, 2 * R)  # 1 Pa: breaks for sure
    proc = BreakageProcessor(s, law, BreakageSettings(expansion_steps=10, quiet_time=1e-5, detect_every=10,
                                                      min_cn=2), rng=1)
    v0 = proc.solid_volume()
    rows, ss = proc.detect()
    assert rows.tolist() == [0]
    proc.break_rows(rows, ss)
    p = s.particles
    assert p.n == 2
    assert np.allclose(p.pos[:, [0, 2]], 0.0, atol=1e-15)  # both centres on the y axis
    assert np.allclose(np.sort(p.pos[:, 1]), [-R / 2, R / 2], rtol=1e-12)
    assert np.allclose(p.radius, R / 2)
    assert proc.solid_volume() == pytest.approx(v0, rel=1e-14)
    assert proc.generations().tolist() == [1, 1]
    for _ in range(10):
        proc._expand_one_step()
    assert not proc.expansions
    assert np.allclose(p.radius, R * FRAGMENT_RATIO, rtol=1e-15)
    assert abs(4 / 3 * math.pi * (p.radius ** 3).sum() - v0) <= 1e-12 * v0
    assert np.all(np.isfinite(p.strength)) and np.all(p.strength > 0)


def packed_scene(n=4, seed=3):
    pos, rad = lattice_spheres(n, 2 * R, R * 1.02, 0.02, seed)  # overlapping: loaded from the start
    s = Scene([BALL, WALL], HertzMindlinLaw(), damping=0.5)
    s.add_spheres(pos, rad)
    box = n * 2 * R
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        s.add_wall(plane(np.zeros(3), e, material=1))
        s.add_wall(plane(box * e, -e, material=1))
    s.run(200)
    return s


def test_burst_of_breakages_conserves_volume_and_stays_stable():
    s = packed_scene(5)
    n0 = s.particles.n
    law = WeibullStrength(1e3, 2 * R)  # weak: almost every loaded sphere breaks in the first wave
    d_limit = 0.6 * 2 * R
    proc = BreakageProcessor(s, law, BreakageSettings(d_limit=d_limit, expansion_steps=20, quiet_time=2e-5,
                                                      detect_every=20, max_dynamic_time=2e-5,
                                                      density_scaling=True), rng=2)
    v0 = proc.solid_volume()
    rep = proc.process()
    p = s.particles
    assert rep.broken >= 0.8 * n0  # a burst of ~100+ simultaneous breakages
    assert rep.waves >= 1 and rep.states[-1] == "quasi-static"
    assert abs(4 / 3 * math.pi * (p.radius ** 3).sum() - v0) <= 1e-12 * v0
    assert np.all(2 * p.radius >= d_limit)  # no fragment below the comminution limit
    assert np.isfinite(p.pos).all() and np.isfinite(p.vel).all()
    assert math.isfinite(rep.max_kinetic) and s.kinetic_energy_now() < 10 * s.energy()["elastic"] + 1e-12
    assert s.walls[0].servo is None and proc.state == "quasi-static"


def test_only_cn2_and_above_can_break():
    s = Scene([BALL, WALL], HertzMindlinLaw())
    s.add_spheres([[0, 0, 0], [0.01, 0, 0]], [R, R])
    s.add_wall(plane([0, 0, -R + 1e-6], [0, 0, 1], material=1))  # each sphere touches the plane only: CN = 1
    s.run(1)
    proc = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), rng=0)
    rows, ss = proc.detect()
    assert ss.state.cn.tolist() == [1, 1] and rows.size == 0
    proc2 = BreakageProcessor(squeezed_sphere(), WeibullStrength(1.0, 2 * R), rng=0)
    assert proc2.detect()[0].tolist() == [0]  # same stress level, CN = 4: breaks


def test_density_scaling_raises_only_small_masses():
    r = np.array([1e-3, 1e-4, 1e-5])
    dt = 0.3 * 1e-3 / math.sqrt(1.1e9 / 2500)
    m = density_scaled_masses(r, 2500.0, 1.1e9, dt, 0.3)
    true = 2500 * 4 / 3 * math.pi * r ** 3
    assert m[0] == pytest.approx(true[0])
    assert np.all(m[1:] > true[1:])
    # each scaled sphere's P-wave step equals the target step / safety
    rho = m / (4 / 3 * math.pi * r ** 3)
    assert np.allclose(r[1:] * np.sqrt(rho[1:] / 1.1e9), dt / 0.3, rtol=1e-12)


def test_resize_and_set_material_remix_contacts():
    s = packed_scene(3)
    k0 = s.pairs.params[s.pairs.real == 1, 0].copy()
    resize_spheres(s, np.arange(s.particles.n), s.particles.radius * 1.0)
    assert np.allclose(s.pairs.params[s.pairs.real == 1, 0], k0, rtol=1e-14)
    set_material(s, 0, Material(1.1e9, 0.25, 2500.0, 0.0))
    assert np.all(s.pairs.params[s.pairs.real == 1, 2] == 0.0)
    with pytest.raises(InputError):
        resize_spheres(s, [0], -1.0)


def test_unbalanced_ratio_zero_without_contacts_and_settings_validated():
    s = Scene([BALL], HertzMindlinLaw())
    s.add_spheres([[0, 0, 0]], [R])
    assert unbalanced_force_ratio(s) == 0.0
    with pytest.raises(InputError):
        BreakageSettings(criterion="nope")
    with pytest.raises(InputError):
        BreakageSettings(dynamic_dt_factor=2.0)


def test_expansion_in_blocks_follows_the_schedule_and_ends_at_full_size():
    s = squeezed_sphere()
    s.particles.fixed[:] = 0
    proc = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), BreakageSettings(expansion_steps=10, expansion_every=4),
                             rng=1)
    rows, ss = proc.detect()
    proc.break_rows(rows, ss)
    sched = proc.expansions[0].radii[:, 0]
    seen, ran = [], []
    while proc.expansions:
        ran.append(proc._expand_one_step(4))
        seen.append(s.particles.radius[0])
    assert ran == [4, 4, 2]  # 10 reduced steps in blocks of 4: the last block is short
    assert np.allclose(seen, sched[[3, 7, 9]], rtol=1e-15)
    assert np.allclose(s.particles.radius, R * FRAGMENT_RATIO, rtol=1e-15)


def test_target_dt_above_the_sample_step_makes_every_sphere_heavier():
    s = packed_scene(3)
    m_true = s.particles.mass.copy()
    dt0 = s.dt
    proc = BreakageProcessor(s, WeibullStrength(1e9, 2 * R), BreakageSettings(density_scaling=True),
                             dt_target=2.0 * dt0, rng=0)
    assert s.dt == 2.0 * dt0 == proc.dt_normal
    # P-wave step ∝ sqrt(m): twice the step needs four times the mass (radii all ~R)
    assert np.all(s.particles.mass > 3.5 * m_true)
    assert s.critical_timestep() * s.dt_safety == pytest.approx(2.0 * dt0, rel=1e-9)
    s.run(50)  # and it runs stably at the target
    assert np.isfinite(s.particles.pos).all()
    # without scaling the default step is the scene's own and the masses stay true
    s2 = packed_scene(3)
    BreakageProcessor(s2, WeibullStrength(1e9, 2 * R), rng=0)
    assert np.array_equal(s2.particles.mass, m_true) and s2.dt == pytest.approx(dt0)


def test_event_log_survives_state_dict():
    s = squeezed_sphere()
    s.particles.fixed[:] = 0
    proc = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), BreakageSettings(expansion_steps=10), rng=1)
    rows, ss = proc.detect()
    proc.break_rows(rows, ss)
    while proc.expansions:
        s.run(proc._expand_one_step())
    d = proc.state_dict()
    other = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), rng=5)
    other.load_state_dict(d)
    assert other.events == proc.events and len(other.events) == 1
    t = other.events_table()
    assert t["parent_diameter"].tolist() == [2 * R] and t["cn"].tolist() == [4]
    assert other.total_broken == 1 and other.generations().tolist() == [1, 1]


def test_expansion_time_sets_the_number_of_reduced_steps():
    s = squeezed_sphere()
    s.particles.fixed[:] = 0
    dt = 1e-8
    st = BreakageSettings(expansion_time=25 * 0.1 * dt, density_scaling=True)
    proc = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), st, dt_target=dt, rng=1)
    proc.break_rows(*proc.detect())
    assert proc.expansions[0].radii.shape[0] == 25
    with pytest.raises(InputError):
        BreakageSettings(expansion_time=0.0)


def test_time_defined_expansion_grows_by_the_same_jumps_at_the_same_times_whatever_the_step():
    # 10 updates of the reference schedule (100 steps, every 10): at a 15x shorter step the
    # fragments take 15x more steps but reach each radius at the same physical time
    seen = {}
    for dt in (1e-8, 1e-8 / 15):
        s = squeezed_sphere()
        s.particles.fixed[:] = 0
        st = BreakageSettings(expansion_steps=100, expansion_every=10, expansion_time=100 * 0.1 * 1e-8,
                              density_scaling=True)
        proc = BreakageProcessor(s, WeibullStrength(1.0, 2 * R), st, dt_target=dt, rng=1)
        proc.break_rows(*proc.detect())
        assert proc.expansion_schedule() == ((100, 10) if dt == 1e-8 else (1500, 150))
        t, r = [], []
        while proc.expansions:
            n = proc._expand_one_step()
            r.append(s.particles.radius[0])
            t.append(n * 0.1 * dt)
        seen[dt] = np.cumsum(t), np.array(r)
    (ta, ra), (tb, rb) = seen.values()
    assert ta.size == tb.size == 10
    assert np.allclose(ta, tb, rtol=1e-12) and np.allclose(ra, rb, rtol=1e-12)
    assert rb[-1] == pytest.approx(R * FRAGMENT_RATIO, rel=1e-15)
    # an expansion shorter than the update count updates every step
    st = BreakageSettings(expansion_time=5 * 0.1 * 1e-8, density_scaling=True)
    proc = BreakageProcessor(squeezed_sphere(), WeibullStrength(1.0, 2 * R), st, dt_target=1e-8, rng=1)
    assert proc.expansion_schedule() == (5, 1)
