"""The flexible membrane: a confining pressure as forces on the outermost spheres of a sample.

Pinned against its geometry in closed form (a ring of balls round two inner ones: the regular
polygon of their outer points; a ring with gaps that the hull spans), against statics (three
balls squeezed by the membrane: each carries σ Δz √3 ρ_out / 2, each contact F_w/√3), for the membrane as one more contact of the spheres it holds (stress
and CN of the breakage criteria), and for bursts, single steps and a checkpoint resume giving
the same run bit for bit.
"""

import math

import numpy as np
import pytest

from rockfill.breakage.processor import compute_sphere_stresses, unbalanced_force_ratio
from rockfill.dem import LinearLaw, Material, Scene, plane
from rockfill.dem.membrane import FlexibleMembrane
from rockfill.dem.testing import assert_bursts_steps_and_resume_agree
from rockfill.errors import InputError

R_BALL = 0.005
SIGMA = 2e3


def _scene(pos, radius, half_height):
    s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.0)], LinearLaw(), damping=0.5)
    s.add_spheres(np.asarray(pos, float), radius)
    s.add_wall(plane((0, 0, -half_height), (0, 0, 1), name="bottom"))
    s.add_wall(plane((0, 0, half_height), (0, 0, -1), name="top"))
    return s


def _ring(rho, n, drop=()):
    ang = (np.arange(n) + 0.5) * 2 * math.pi / n
    keep = np.array([k not in drop for k in range(n)])
    return np.c_[rho * np.cos(ang[keep]), rho * np.sin(ang[keep]), np.zeros(keep.sum())]


def test_the_membrane_is_the_hull_of_the_outermost_balls_with_the_pressure_on_its_corners():
    # twelve balls round a ring and two inside it (behind balls 0 and 6): point-symmetric, so the
    # ring's centroid is the axis; the hull is the regular 12-gon of the balls' outer points
    rho, n = 0.04, 12
    out = rho + R_BALL
    ring = _ring(rho, n)
    inner = 0.5 * ring[[0, 6]]
    s = _scene(np.r_[ring, inner], R_BALL, R_BALL)
    h = 2 * R_BALL
    m = FlexibleMembrane(SIGMA, 0, 1, cell=h)
    cells = m.apply(s)
    assert cells.dz == pytest.approx(h) and cells.ring_area.size == 1
    assert cells.rows.tolist() == list(range(n))  # the inner balls carry nothing
    side = 2 * out * math.sin(math.pi / n)
    assert cells.area == pytest.approx(n * side * h, rel=1e-12)
    assert cells.volume == pytest.approx(0.5 * n * out * out * math.sin(2 * math.pi / n) * h, rel=1e-12)
    f = s.particles.ext_force
    assert np.all(f[n:] == 0.0) and np.all(f[:, 2] == 0.0)
    # each corner: half of each of its two edges' pressure σ L Δz, at ±π/n from the radius
    mag = np.linalg.norm(f[:n], axis=1)
    assert np.allclose(mag, SIGMA * side * h * math.cos(math.pi / n), rtol=1e-12)
    radial = ring[:, :2] / rho
    assert np.allclose(np.einsum("ij,ij->i", f[:n, :2], radial), -mag, rtol=1e-12)
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * mag.sum()  # a closed hull: no net push
    assert m.measured_stress(s) == pytest.approx(SIGMA, rel=1e-12)


def test_the_membrane_spans_a_gap_and_rests_harder_on_the_balls_at_its_sides():
    # the same ring without balls 2 and 8: the hull's long edges across the gaps load balls 1, 3, 7, 9 more
    rho, n = 0.04, 12
    ring = _ring(rho, n, drop=(2, 8))
    s = _scene(ring, R_BALL, R_BALL)
    h = 2 * R_BALL
    m = FlexibleMembrane(SIGMA, 0, 1, cell=h)
    cells = m.apply(s)
    assert cells.rows.tolist() == list(range(10))
    q = cells.outer  # the rows go round the ring counter-clockwise
    nxt = np.roll(q, -1, axis=0)
    assert cells.area == pytest.approx(h * np.linalg.norm(nxt - q, axis=1).sum(), rel=1e-12)
    assert cells.volume == pytest.approx(0.5 * h * (q[:, 0] * nxt[:, 1] - q[:, 1] * nxt[:, 0]).sum(), rel=1e-12)
    mag = np.linalg.norm(cells.force, axis=1)
    next_to_gap = np.isin(np.flatnonzero([k not in (2, 8) for k in range(n)]), [1, 3, 7, 9])
    assert mag[next_to_gap].min() > 1.4 * mag[~next_to_gap].max()
    assert np.abs(cells.force.sum(axis=0)).max() < 1e-12 * mag.sum()
    assert m.measured_stress(s) == pytest.approx(SIGMA, rel=1e-12)


def _three_balls(gap=2e-4):
    """Three frictionless balls a gap apart round the axis, between platens clear of them."""
    d0 = 2 * R_BALL / math.sqrt(3) + gap
    ang = np.radians([60.0, 180.0, 300.0])  # one ball in the middle of each of three sectors
    s = _scene(np.c_[d0 * np.cos(ang), d0 * np.sin(ang), np.zeros(3)], R_BALL, 2 * R_BALL)
    m = FlexibleMembrane(SIGMA, 0, 1, cell=4 * R_BALL)
    m.apply(s)
    s.add_recorder(m.apply, 20)
    return s, m


def test_the_membrane_squeezes_three_balls_into_the_statics_of_its_pressure():
    s, m = _three_balls()
    s.run(40000)
    cells = m.cells(s)
    assert cells.rows.tolist() == [0, 1, 2]
    p, c = s.particles, s.contacts
    assert c.fn.size == 3 and s.wall_contacts.fn.size == 0
    h = 4 * R_BALL
    rho = np.hypot(p.pos[:, 0], p.pos[:, 1])
    # the hull is the triangle of the outer points, side √3 ρ_out: each corner takes σ Δz √3 ρ_out / 2
    f_w = SIGMA * h * math.sqrt(3) * (rho + R_BALL) / 2
    assert np.allclose(np.linalg.norm(p.ext_force, axis=1), f_w, rtol=1e-6)
    # each ball: the membrane's push balanced by its two neighbours, 2 F_c cos 30° = F_w
    assert np.allclose(c.fn, f_w.mean() / math.sqrt(3), rtol=1e-4)
    # the balls sit where the overlaps put them, and the pack is balanced with the membrane's forces
    assert np.allclose(rho, (2 * R_BALL - c.delta.mean()) / math.sqrt(3), rtol=1e-9)
    assert unbalanced_force_ratio(s) < 1e-6
    assert cells.area == pytest.approx(3 * math.sqrt(3) * (rho.mean() + R_BALL) * h, rel=1e-9)
    assert m.measured_stress(s) == pytest.approx(SIGMA, rel=1e-6)
    # for the breakage criteria the membrane is one more contact, at the outer side of each ball
    st = compute_sphere_stresses(s)
    assert st.state.cn.tolist() == [3, 3, 3]
    vol = 4.0 / 3.0 * math.pi * R_BALL ** 3
    lever = R_BALL - 0.5 * c.delta.mean()  # a contact point is the middle of the overlap
    assert np.allclose(st.state.p, (R_BALL * f_w + 2 * lever * c.fn.mean()) / (3 * vol), rtol=1e-4)
    # without it the balls would read only their two contacts
    assert compute_sphere_stresses(s, include_walls=False).state.cn.tolist() == [2, 2, 2]


def test_a_membrane_run_is_the_same_in_bursts_single_steps_and_after_a_resume(tmp_path):
    def make(max_burst):
        s, _ = _three_balls()
        s.max_burst = max_burst
        return s

    def reattach(saved, loaded):  # the membrane is a recorder: the caller adds it again
        loaded.add_recorder(FlexibleMembrane(SIGMA, 0, 1, cell=4 * R_BALL).apply, 20)

    # 3010 steps: the checkpoint falls between two updates of the membrane
    assert_bursts_steps_and_resume_agree(make, tmp_path / "c.npz", lambda s: (s.particles.pos, s.particles.ext_force),
                                         steps=3010, on_resume=reattach)


def test_bad_membranes_and_radii_are_named():
    with pytest.raises(InputError, match="stress"):
        FlexibleMembrane(-1.0, 0, 1, cell=1e-3)
    with pytest.raises(InputError, match="cell"):
        FlexibleMembrane(1e3, 0, 1, cell=0.0)
    s = _scene([[0.0, 0.0, 0.0]], R_BALL, R_BALL)
    with pytest.raises(InputError, match="top"):
        FlexibleMembrane(1e3, 0, 0, cell=1e-3).cells(s)  # the bottom platen faces up, not down
    with pytest.raises(InputError, match="radius"):
        s.set_wall_radius(0, 0.1)  # a plane has none
