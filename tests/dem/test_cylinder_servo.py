"""A cylinder whose servo drives its radius (the confining wall of a cylindrical triaxial sample).

Pinned against statics in closed form (three balls squeezed by the ring), against the
geometry of the overlaps it leaves, and for bursts, single steps and a checkpoint resume
giving the same run bit for bit.
"""

import math

import numpy as np
import pytest

from rockfill.dem import LinearLaw, Material, Scene, Servo, cylinder
from rockfill.dem.testing import assert_bursts_steps_and_resume_agree
from rockfill.dem.walls import DRIVE_PUSH
from rockfill.errors import InputError

R_BALL = 0.005
LENGTH = 0.02


def _three_balls(target, gap=2e-4, max_burst=1000):
    """Three frictionless balls touching in a ring round the axis of a servo cylinder a gap wider."""
    s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.0)], LinearLaw(), damping=0.5)
    s.max_burst = max_burst
    d0 = 2 * R_BALL / math.sqrt(3)  # centre distance from the axis of three balls in touch
    ang = np.arange(3) * 2 * math.pi / 3
    s.add_spheres(np.c_[d0 * np.cos(ang), d0 * np.sin(ang), np.zeros(3)], np.full(3, R_BALL))
    area = 2 * math.pi * (d0 + R_BALL) * LENGTH
    k = s.add_wall(cylinder((0, 0, -LENGTH / 2), (0, 0, 1), d0 + R_BALL + gap, LENGTH,
                            servo=Servo(target, area=area, max_speed=0.05, gain=0.3), name="ring"))
    return s, k, area


def test_the_ring_closes_until_it_pushes_with_its_target_and_the_balls_carry_it_in_statics():
    s, k, area = _three_balls(2e3)
    r0 = s.wall_arrays.radius[k]
    s.run(60000)
    push = s.wall_arrays.drive[k, DRIVE_PUSH]
    assert push == pytest.approx(2e3 * area, rel=1e-3)
    assert s.wall_arrays.radius[k] < r0 - 2e-4  # it closed the gap and squeezed
    wc, c = s.wall_contacts, s.contacts
    assert wc.fn.size == 3 and c.fn.size == 3
    # each ball: the ring's push balanced by its two neighbours, 2 F_c cos 30° = F_w
    assert np.allclose(wc.fn, push / 3, rtol=1e-3)
    assert np.allclose(c.fn, push / 3 / math.sqrt(3), rtol=1e-3)
    # the radius is where the overlaps put it: (2r − δ_c)/√3 + r − δ_w from the axis
    expect = (2 * R_BALL - c.delta.mean()) / math.sqrt(3) + R_BALL - wc.delta.mean()
    assert s.wall_arrays.radius[k] == pytest.approx(expect, rel=1e-6)
    # lower the target: the ring opens until it pushes with the new one
    s.walls[k].servo.target_stress = 5e2
    r1 = s.wall_arrays.radius[k]
    s.run(60000)
    assert s.wall_arrays.radius[k] > r1
    assert s.wall_arrays.drive[k, DRIVE_PUSH] == pytest.approx(5e2 * area, rel=1e-3)


def test_a_servo_cylinder_runs_the_same_in_bursts_single_steps_and_after_a_resume(tmp_path):
    def same_servo(saved, loaded):
        k = len(saved.walls) - 1
        assert loaded.walls[k].servo == saved.walls[k].servo

    assert_bursts_steps_and_resume_agree(
        lambda max_burst: _three_balls(2e3, max_burst=max_burst)[0], tmp_path / "c.npz",
        lambda s: (s.particles.pos, s.wall_arrays.radius, s.wall_arrays.drive), on_resume=same_servo)


def test_a_servo_on_an_endless_cylinder_needs_an_area():
    s = Scene([Material(1e7, 0.3, 2600.0)], LinearLaw(), dt=1e-5)
    with pytest.raises(InputError, match="area"):
        s.add_wall(cylinder((0, 0, 0), (0, 0, 1), 0.05, servo=Servo(1e3)))
    # a finite one loads 2π R L
    w = cylinder((0, 0, 0), (0, 0, 1), 0.05, 0.1, servo=Servo(1e3))
    assert w.area() == pytest.approx(2 * math.pi * 0.05 * 0.1)
