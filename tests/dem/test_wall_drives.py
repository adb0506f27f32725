"""Driven walls: a dead load (a mass pushed by a constant force) and a harmonic vibration.

The drive kernel runs inside the bursts and after single steps; these tests pin its motion
against closed forms, its statics against the load, and that bursts, single steps and a
checkpoint resume give the same run bit for bit.
"""

import math

import numba
import numpy as np
import pytest

from rockfill.dem import (DeadLoad, LinearLaw, Material, Scene, Servo, Vibration, disc, load_checkpoint, plane,
                          save_checkpoint)
from rockfill.dem.testing import assert_bursts_steps_and_resume_agree, lattice_spheres
from rockfill.dem.walls import DRIVE_SPEED
from rockfill.errors import InputError, SimulationError

G = 9.81


def _free_wall_scene(**wall):
    """A scene whose one sphere never reaches the wall: the wall moves by its drive alone."""
    s = Scene([Material(1e7, 0.3, 2600.0)], LinearLaw(), dt=1e-5)
    s.add_spheres([[0.0, 0.0, 0.0]], [0.001], fixed=1)
    k = s.add_wall(plane((0, 0, 1.0), (0, 0, -1), **wall))
    return s, k


def test_a_vibration_moves_the_wall_by_its_stroke_exactly_at_every_step():
    vib = Vibration(2e-3, 100 * math.pi, math.pi / 2)
    s, k = _free_wall_scene(vibration=vib)
    z0 = s.wall_arrays.point[k, 2]
    for _ in range(7):
        s.run(131)  # bursts of several steps, ending anywhere in the cycle
        u = vib.displacement(s.time)
        # along the normal (-z): the wall goes down by u
        assert s.wall_arrays.point[k, 2] == pytest.approx(z0 - u, abs=1e-13)
    # the stroke of A sin(ωt + φ0) shifted to start at 0: 0 .. -2A for φ0 = π/2
    assert vib.displacement(0.01) == pytest.approx(2e-3 * (math.sin(math.pi + math.pi / 2) - 1.0))


def test_a_vibration_rides_on_the_set_velocity_and_stops_where_it_took_the_wall():
    s, k = _free_wall_scene(velocity=(0, 0, -0.1))
    s.set_wall_vibration(k, Vibration(1e-3, 2 * math.pi * 20, 0.3))
    t0 = s.time
    z0 = s.wall_arrays.point[k, 2]
    s.run(1234)
    u = s.wall_displacement_of_vibration(k)
    assert s.wall_arrays.point[k, 2] == pytest.approx(z0 - 0.1 * (s.time - t0) - u, abs=1e-13)
    s.set_wall_vibration(k, None)
    z1 = s.wall_arrays.point[k, 2]
    s.run(100)
    assert s.wall_arrays.point[k, 2] == pytest.approx(z1 - 0.1 * 100 * s.dt, abs=1e-13)


def test_a_dead_load_without_contacts_falls_at_force_over_mass():
    s, k = _free_wall_scene(load=DeadLoad(force=30.0, mass=2.0))
    z0 = s.wall_arrays.point[k, 2]
    n, dt = 500, s.dt
    s.run(n)
    a = 30.0 / 2.0
    # semi-implicit Euler: v_k = k a dt after k steps, x_n = a dt² n(n+1)/2
    assert z0 - s.wall_arrays.point[k, 2] == pytest.approx(a * dt * dt * n * (n + 1) / 2, rel=1e-12)
    assert -s.wall_arrays.velocity[k, 2] == pytest.approx(a * dt * n, rel=1e-12)


def test_a_damped_dead_load_falls_at_the_damped_acceleration():
    s, k = _free_wall_scene(load=DeadLoad(force=30.0, mass=2.0, damping=0.5))
    z0 = s.wall_arrays.point[k, 2]
    n, dt = 400, s.dt
    s.run(n)
    # Cundall's local damping on a body accelerated one way: a (1 - λ)
    assert z0 - s.wall_arrays.point[k, 2] == pytest.approx(0.5 * 15.0 * dt * dt * n * (n + 1) / 2, rel=1e-12)


def _loaded_column(load, vibration=None, threads=1):
    """27 balls in a frictionless box, a loaded plate on top."""
    pos, rad = lattice_spheres(3, 0.01, 0.0049, 0.0, seed=2)
    s = Scene([Material(5e7, 0.3, 2600.0, friction_angle=0.3), Material(5e7, 0.3, 2600.0)], LinearLaw(),
              gravity=(0, 0, -G), damping=0.3, dt_safety=0.3, threads=threads, slabs=2)
    s.add_spheres(pos, rad)
    lo, hi = pos.min(0) - 0.0049, pos.max(0) + 0.0049
    for ax in range(2):
        for sign, x in ((1, lo[ax]), (-1, hi[ax])):
            p = np.zeros(3)
            p[ax] = x
            n = np.zeros(3)
            n[ax] = sign
            s.add_wall(plane(p, n, material=1))
    s.add_wall(plane((0, 0, lo[2]), (0, 0, 1), material=1, name="floor"))
    top = s.add_wall(disc((0.01, 0.01, hi[2] + 1e-4), (0, 0, -1), 0.05, material=1, load=load, vibration=vibration,
                          name="plate"))
    return s, top


def test_a_dead_load_comes_to_rest_carrying_its_force():
    s, top = _loaded_column(DeadLoad(force=40.0, mass=40.0 / G))
    s.run(40000)
    f_top = -s.wall_forces[top] @ s.wall_arrays.axis[top]
    assert f_top == pytest.approx(40.0, rel=2e-3)
    f_floor = s.wall_forces[4] @ np.array([0, 0, -1.0])
    # the floor carries the load and the balls' weight
    assert f_floor == pytest.approx(40.0 + s.particles.mass.sum() * G, rel=2e-3)
    assert abs(s.wall_arrays.velocity[top, 2]) < 1e-4


@pytest.mark.parametrize("threads", [1, 2])
def test_driven_walls_run_the_same_in_bursts_single_steps_and_after_a_resume(tmp_path, threads):
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("needs 2 threads")
    def make(max_burst):
        s, _ = _loaded_column(DeadLoad(40.0, 40.0 / G), Vibration(2e-4, 2 * math.pi * 50, math.pi / 2), threads)
        s.max_burst = max_burst
        return s

    def same_drives(saved, loaded):
        top = len(saved.walls) - 1
        assert loaded.walls[top].vibration == saved.walls[top].vibration
        assert loaded.walls[top].load == saved.walls[top].load

    assert_bursts_steps_and_resume_agree(make, tmp_path / "c.npz",
                                         lambda s: (s.particles.pos, s.wall_arrays.point, s.wall_arrays.drive),
                                         on_resume=same_drives)


def test_a_vibrating_dead_load_presses_with_its_force_on_average():
    s, top = _loaded_column(DeadLoad(40.0, 40.0 / G))
    s.run(20000)
    w = 2 * math.pi * 50
    # undamped while it vibrates: a damped body's mean push is not its force (the damping
    # takes λ|F - F_n| off, one way while it goes down, the other way up)
    s.set_wall_load(top, DeadLoad(40.0, 40.0 / G, damping=0.0))
    s.set_wall_vibration(top, Vibration(1e-4, w, math.pi / 2))
    period = int(round(2 * math.pi / w / s.dt))
    s.run(10 * period)
    forces = []
    s.add_recorder(lambda sc: forces.append(-sc.wall_forces[top] @ sc.wall_arrays.axis[top]), every=1)
    v0 = s.wall_arrays.drive[top, DRIVE_SPEED]
    s.run(10 * period)
    v1 = s.wall_arrays.drive[top, DRIVE_SPEED]
    forces = np.array(forces)
    # the plate bounces (lifts off part of the cycle: no force) but its body pushes with F:
    # exactly, the mean push is F less the body's momentum change over the time
    assert forces.min() < 0.5 * 40.0 < 1.5 * 40.0 < forces.max()
    assert forces.mean() == pytest.approx(40.0 - 40.0 / G * (v1 - v0) / (forces.size * s.dt), rel=1e-9)
    assert forces.mean() == pytest.approx(40.0, rel=0.1)


def test_bad_drives_are_refused_naming_the_field():
    with pytest.raises(InputError, match="mass"):
        DeadLoad(10.0, 0.0)
    with pytest.raises(InputError, match="amplitude"):
        Vibration(-1e-3, 10.0)
    with pytest.raises(InputError, match="load"):
        disc((0, 0, 0), (0, 0, 1), 0.1, servo=Servo(1e3), load=DeadLoad(1.0, 1.0))
    s, k = _free_wall_scene()
    with pytest.raises(InputError, match="vibration"):
        s.set_wall_vibration(k, 3.0)


def test_a_vibration_cannot_start_in_the_past_and_a_light_load_stops_the_run():
    s, k = _free_wall_scene()
    s.run(10)
    with pytest.raises(InputError, match="vibration.start"):
        s.set_wall_vibration(k, Vibration(1e-3, 10.0, start=0.0))
    s, top = _loaded_column(DeadLoad(1e-3, 1e-6))  # a milligram on springs of ~1e6 N/m
    with pytest.raises(SimulationError, match="dead load of wall 'plate' too light"):
        s.run(20000)


def test_a_checkpoint_of_before_the_drives_loads_and_runs_on_the_same(tmp_path):
    import json

    s = Scene([Material(5e7, 0.3, 2600.0, friction_angle=0.3)], LinearLaw(), gravity=(0, 0, -G), damping=0.3)
    pos, rad = lattice_spheres(3, 0.01, 0.0049, 0.0, seed=2)
    s.add_spheres(pos, rad)
    s.add_wall(plane((0, 0, 0.0051), (0, 0, 1)))
    s.add_wall(disc((0.015, 0.015, 0.03), (0, 0, -1), 0.05, servo=Servo(2e3, max_speed=0.05)))
    s.run(300)
    save_checkpoint(s, tmp_path / "new.npz")
    # the same file as the engine wrote it before: no drive arrays, no load/vibration keys, version 1
    data = dict(np.load(tmp_path / "new.npz"))
    meta = json.loads(bytes(data.pop("meta")).decode())
    data.pop("wa_drive")
    meta["version"] = 1
    for w in meta["walls"]:
        del w["load"], w["vibration"]
    np.savez(tmp_path / "old.npz", meta=np.frombuffer(json.dumps(meta).encode(), np.uint8), **data)
    old = load_checkpoint(tmp_path / "old.npz")
    s.run(500)
    old.run(500)
    assert np.array_equal(s.particles.pos, old.particles.pos)
    assert np.array_equal(s.wall_arrays.point, old.wall_arrays.point)
    meta["version"] = 99
    np.savez(tmp_path / "future.npz", meta=np.frombuffer(json.dumps(meta).encode(), np.uint8), **data)
    with pytest.raises(InputError, match="newer rockfill"):
        load_checkpoint(tmp_path / "future.npz")
