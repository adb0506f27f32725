"""The flexible membrane: a confining pressure as forces on the outermost spheres of a sample.

Pinned against its geometry in closed form (a ring of balls round two inner ones: the hull of
their discs, its area, perimeter and the chord each ball carries; a ring with gaps that the
hull spans; balls counted in every slice they reach into; the outline drawn in VTK frames, on
each slice's hull), against statics (three balls
squeezed by the membrane: each carries σ Δz √3 (R + ρ/2) a slice, each contact F_w/√3), for
the membrane as one more contact of the spheres it holds (stress and CN of the breakage
criteria), and for bursts, single steps and a checkpoint resume giving the same run bit for bit.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from rockfill.breakage.processor import compute_sphere_stresses, unbalanced_force_ratio
from rockfill.dem import LinearLaw, Material, Scene, plane
from rockfill.dem.membrane import FlexibleMembrane
from rockfill.dem.testing import assert_bursts_steps_and_resume_agree
from rockfill.errors import InputError

R_BALL = 0.005
SIGMA = 2e3
DATA = Path(__file__).resolve().parents[1] / "data"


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


def _disc_hull(rho, n):
    """Area and perimeter of the hull of n discs of radius R_BALL centred on a regular n-gon of radius rho."""
    side = 2 * rho * math.sin(math.pi / n)
    return 0.5 * n * rho * rho * math.sin(2 * math.pi / n) + n * side * R_BALL + math.pi * R_BALL ** 2, \
        n * side + 2 * math.pi * R_BALL


def test_the_membrane_is_the_hull_of_the_outermost_discs_with_the_pressure_on_their_chords():
    # twelve balls round a ring and two inside it (behind balls 0 and 6), between platens at
    # their poles; four slices, each the hull of the twelve discs: straight spans along the
    # outer tangents, arcs of 2π/n round each ball
    rho, n = 0.04, 12
    ring = _ring(rho, n)
    inner = 0.5 * ring[[0, 6]]
    s = _scene(np.r_[ring, inner], R_BALL, R_BALL)
    h = 2 * R_BALL
    m = FlexibleMembrane(SIGMA, 0, 1, cell=h / 4)
    cells = m.apply(s)
    assert cells.dz == pytest.approx(h / 4) and cells.slice_area.size == 4
    assert cells.rows.tolist() == list(range(n))  # the inner balls carry nothing
    area, perimeter = _disc_hull(rho, n)
    assert np.allclose(cells.slice_area, area, rtol=1e-12)
    assert cells.area == pytest.approx(perimeter * h, rel=1e-12)
    assert cells.volume == pytest.approx(area * h, rel=1e-12)
    f = s.particles.ext_force
    assert np.all(f[n:] == 0.0) and np.all(f[:, 2] == 0.0)
    # each ball: the chord of its arc (2R sin(π/n)) and half of each span beside it, together
    # ρ sin(2π/n) + 2R sin(π/n), times σ h, radially inwards
    mag = np.linalg.norm(f[:n], axis=1)
    assert np.allclose(mag, SIGMA * h * (rho * math.sin(2 * math.pi / n) + 2 * R_BALL * math.sin(math.pi / n)),
                       rtol=1e-12)
    radial = ring[:, :2] / rho
    assert np.allclose(np.einsum("ij,ij->i", f[:n, :2], radial), -mag, rtol=1e-12)
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * mag.sum()  # a closed hull: no net push
    # Green's theorem: the forces' virial about the centres and the arcs' lever R make 2 σ V
    virial = -np.einsum("ij,ij->", f[:n, :2], ring[:, :2]) + SIGMA * h * R_BALL * perimeter
    assert virial == pytest.approx(2 * SIGMA * cells.volume, rel=1e-12)
    assert m.measured_stress(s) == pytest.approx(SIGMA, rel=1e-12)
    # the support function is found from the directions, but the hull is exact: fewer give the same
    coarse = FlexibleMembrane(SIGMA, 0, 1, cell=h / 4, directions=24).cells(s)
    assert np.allclose(coarse.slice_area, area, rtol=1e-12)


def test_the_membrane_spans_a_gap_and_rests_harder_on_the_balls_at_its_sides():
    # the same ring without balls 2 and 8: the hull's long spans across the gaps load balls 1, 3, 7, 9 more
    rho, n = 0.04, 12
    ring = _ring(rho, n, drop=(2, 8))
    s = _scene(ring, R_BALL, R_BALL)
    h = 2 * R_BALL
    m = FlexibleMembrane(SIGMA, 0, 1, cell=h)
    cells = m.apply(s)
    assert cells.rows.tolist() == list(range(10))
    # the hull of the discs is the hull of their centres grown by R: area A + P R + π R², perimeter P + 2π R
    c = ring[:, :2]
    nxt = np.roll(c, -1, axis=0)  # the rows go round the ring counter-clockwise
    a_c = 0.5 * (c[:, 0] * nxt[:, 1] - c[:, 1] * nxt[:, 0]).sum()
    p_c = np.linalg.norm(nxt - c, axis=1).sum()
    assert cells.volume == pytest.approx(h * (a_c + p_c * R_BALL + math.pi * R_BALL ** 2), rel=1e-12)
    assert cells.area == pytest.approx(h * (p_c + 2 * math.pi * R_BALL), rel=1e-12)
    mag = np.linalg.norm(cells.force, axis=1)
    next_to_gap = np.isin(np.flatnonzero([k not in (2, 8) for k in range(n)]), [1, 3, 7, 9])
    assert mag[next_to_gap].min() > 1.4 * mag[~next_to_gap].max()
    assert np.abs(cells.force.sum(axis=0)).max() < 1e-12 * mag.sum()
    assert m.measured_stress(s) == pytest.approx(SIGMA, rel=1e-12)


def test_a_ball_counts_in_every_slice_it_reaches_into_and_the_membrane_wraps_a_lone_one():
    # a ball of the ring lifted by 1.5 R: it reaches into the upper slices only, where it stands
    # out alone above the others; below the rest of the ring closes without it
    rho, n = 0.04, 12
    ring = _ring(rho, n)
    ring[0, 2] = 1.5 * R_BALL
    s = _scene(ring, R_BALL, 3.2 * R_BALL)
    # six slices of 1.067 R from −3.2 R: no ball ends on a slice's boundary
    m = FlexibleMembrane(SIGMA, 0, 1, cell=1.07 * R_BALL)
    cells = m.apply(s)
    area, _ = _disc_hull(rho, n)
    a = cells.slice_area
    # the ring reaches from −R to R (slices 2 and 3), the lifted ball from 0.5 R to 2.5 R (3 to 5)
    assert a[0] == 0.0 and a[1] == 0.0
    assert a[2] < area  # the ring without it
    assert a[3] == pytest.approx(area, rel=1e-12)  # the whole ring: the lifted ball reaches down into it
    assert a[4] == pytest.approx(math.pi * R_BALL ** 2, rel=1e-12) and a[5] == a[4]  # the lifted ball alone
    assert cells.slice_perimeter[4] == pytest.approx(2 * math.pi * R_BALL, rel=1e-12)
    # a lone disc is wrapped all round: no net push on it from that slice
    assert np.abs(s.particles.ext_force.sum(axis=0)).max() < 1e-12 * np.abs(s.particles.ext_force).sum()


def _brute_disc_hull(c, r):
    """Area and perimeter of the hull of discs (centres c, radii r) by brute force, in numpy: the
    outer tangents i → j that no disc crosses are its edges (of discs in a row on one, the two at
    its ends), taken in the order of their normals, and the region swept from the origin along
    them and round the arcs between."""
    n = len(r)
    edges = []
    for i in range(n):
        for j in range(n):
            d = c[j] - c[i]
            dist = math.hypot(*d)
            if i == j or dist <= abs(r[i] - r[j]):
                continue
            sb = (r[i] - r[j]) / dist
            e = np.array([d[1], -d[0]]) / dist
            nrm = e * math.sqrt(1 - sb * sb) + d / dist * sb
            if np.all(c @ nrm + r <= c[i] @ nrm + r[i] + 1e-12 * R_BALL):
                edges.append((math.atan2(nrm[1], nrm[0]), i, j, nrm))
    edges.sort()
    # discs in a row on one tangent give an edge for every pair of them: keep the longest
    merged = []
    for e in edges:
        if merged and e[0] - merged[-1][0] < 1e-9:
            length = lambda f: math.hypot(*(c[f[2]] - c[f[1]]))  # noqa: E731
            if length(e) > length(merged[-1]):
                merged[-1] = e
        else:
            merged.append(e)
    if len(merged) > 1 and merged[0][0] + 2 * math.pi - merged[-1][0] < 1e-9:
        merged.pop()  # the same edge at −π and π
    edges = merged
    twice_area = perimeter = 0.0
    for k, (alpha, i, j, nrm) in enumerate(edges):
        t1, t2 = c[i] + r[i] * nrm, c[j] + r[j] * nrm
        twice_area += t1[0] * t2[1] - t1[1] * t2[0]
        perimeter += math.hypot(*(t2 - t1))
        beta = edges[(k + 1) % len(edges)][0]  # disc j's arc runs from this normal to the next
        phi = (beta - alpha) % (2 * math.pi)
        cj = c[j]
        twice_area += r[j] * (cj[0] * (math.sin(alpha + phi) - math.sin(alpha))
                              + cj[1] * (math.cos(alpha) - math.cos(alpha + phi))) + r[j] ** 2 * phi
        perimeter += r[j] * phi
    return 0.5 * twice_area, perimeter


def _disc_cloud(seed, n=60):
    """n discs of many sizes at height 0, some far out (long spans between them)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.2, 1.0, n) * R_BALL
    ang = rng.uniform(0, 2 * math.pi, n)
    rho = 8 * R_BALL * np.sqrt(rng.uniform(0, 1, n))
    return np.c_[rho * np.cos(ang), rho * np.sin(ang), np.zeros(n)], r


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_slice_is_the_hull_of_its_discs_whatever_the_directions(seed):
    # a cloud of discs of many sizes in one slice, some far out (long spans that a coarse
    # sweep of directions cuts short): the hull is exact from 8 directions on, and agrees
    # with a brute-force hull of the discs
    pos, r = _disc_cloud(seed)
    s = _scene(pos, r, 1.05 * R_BALL)
    cells = {d: FlexibleMembrane(SIGMA, 0, 1, cell=2.1 * R_BALL, directions=d).cells(s) for d in (8, 16, 128, 1024)}
    area, perimeter = _brute_disc_hull(pos[:, :2], r)
    for d, c in cells.items():
        assert c.rows.tolist() == cells[1024].rows.tolist(), d
        assert c.slice_area[0] == pytest.approx(area, rel=1e-12), d
        assert c.slice_perimeter[0] == pytest.approx(perimeter, rel=1e-12), d
        assert np.allclose(c.force, cells[1024].force, rtol=1e-12, atol=1e-12 * np.abs(c.force).max())
    f = cells[8].force
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * np.abs(f).sum()


@pytest.mark.parametrize("directions", [8, 12, 32, 1024])
def test_discs_in_a_row_on_the_hull_give_one_straight_span(directions):
    # a square grid of equal discs: five on each side lie exactly on one tangent (ties of the
    # support along the axes); the hull is the square of the centres grown by R, whatever the
    # directions (a sweep that ran back along a side would wind round the hull twice)
    g = (np.arange(7) - 3) * 2.5 * R_BALL
    x, y = np.meshgrid(g, g)
    pos = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    s = _scene(pos, R_BALL, 1.05 * R_BALL)
    cells = FlexibleMembrane(SIGMA, 0, 1, cell=2.1 * R_BALL, directions=directions).cells(s)
    side = g[-1] - g[0]
    assert cells.slice_area[0] == pytest.approx(side ** 2 + 4 * side * R_BALL + math.pi * R_BALL ** 2, rel=1e-12)
    assert cells.slice_perimeter[0] == pytest.approx(4 * side + 2 * math.pi * R_BALL, rel=1e-12)
    # only the rim carries the membrane, and its forces close
    rim = (np.abs(pos[cells.rows, 0]) == g[-1]) | (np.abs(pos[cells.rows, 1]) == g[-1])
    assert rim.all() and cells.rows.size >= 4
    assert np.abs(cells.force.sum(axis=0)).max() < 1e-12 * np.abs(cells.force).sum()
    # the right column's stretch of membrane runs from the middle of a bottom span to the middle
    # of a top span, both on the lines y = ∓(side/2 + R): its push along −x is σ h (side + 2R)
    m = FlexibleMembrane(SIGMA, 0, 1, cell=2.1 * R_BALL, directions=directions)
    m.apply(s)
    right = pos[:, 0] == g[-1]
    push = s.particles.ext_force[right, 0].sum()
    assert push == pytest.approx(-SIGMA * cells.dz * (side + 2 * R_BALL), rel=1e-12)


@pytest.mark.parametrize("directions", [8, 32, 128, 1024])
def test_a_sheared_lattice_whose_discs_tie_on_its_tangents_is_hulled_once_round(directions):
    # a slice of an FCC cylinder a few steps into a run: rows of discs on one tangent to within
    # rounding. A sweep that let such a tie go to a disc farther along the row than the next
    # direction's ran back along it, and the hull wound round twice (area 2×, 8× at 1024 directions)
    c = np.loadtxt(DATA / "membrane_slice_of_a_sheared_lattice.csv", delimiter=",", skiprows=3)
    r = np.full(len(c), R_BALL)
    s = _scene(np.c_[c, np.zeros(len(c))], r, 1.05 * R_BALL)
    cells = FlexibleMembrane(SIGMA, 0, 1, cell=2.1 * R_BALL, directions=directions).cells(s)
    area, perimeter = _brute_disc_hull(c, r)
    assert cells.slice_area[0] == pytest.approx(area, rel=1e-12)
    assert cells.slice_perimeter[0] == pytest.approx(perimeter, rel=1e-12)
    assert np.abs(cells.force.sum(axis=0)).max() < 1e-12 * np.abs(cells.force).sum()


def test_the_outline_touches_each_slices_hull_of_discs_and_closes_on_it():
    # the random cloud of discs of the test above, and the ring with a lifted ball: each outline
    # point is where the hull's support line at its normal touches it (on a disc's rim, inside no
    # disc), the polygon is inscribed in the exact hull and closes on it with more points, and a
    # slice with no sphere has none
    pos, r = _disc_cloud(0)
    s = _scene(pos, r, 1.05 * R_BALL)
    m = FlexibleMembrane(SIGMA, 0, 1, cell=2.1 * R_BALL)
    exact = m.cells(s).slice_area[0]
    areas = []
    for points in (16, 64, 4096):
        z, rings = m.outline(s, points=points)
        assert z.tolist() == [-1.05 * R_BALL, 1.05 * R_BALL] and rings.shape == (1, points, 2)
        ring = rings[0]
        u = np.c_[np.cos(2 * math.pi * np.arange(points) / points), np.sin(2 * math.pi * np.arange(points) / points)]
        support = (pos[:, :2] @ u.T + r[:, None]).max(axis=0)
        assert np.allclose(np.einsum("ij,ij->i", ring, u), support, rtol=0, atol=1e-15)
        gap = np.linalg.norm(ring[:, None, :] - pos[None, :, :2], axis=2) - r[None, :]
        assert np.allclose(gap.min(axis=1), 0.0, rtol=0, atol=1e-15)
        x, y = ring.T
        areas.append(0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))
    assert areas[0] < areas[1] < areas[2] < exact and areas[2] == pytest.approx(exact, rel=1e-5)
    ring = _ring(0.04, 12)
    ring[0, 2] = 1.5 * R_BALL
    s = _scene(ring, R_BALL, 3.2 * R_BALL)
    z, rings = FlexibleMembrane(SIGMA, 0, 1, cell=1.07 * R_BALL).outline(s, points=32)
    assert np.allclose(z, np.linspace(-3.2 * R_BALL, 3.2 * R_BALL, 7), rtol=0, atol=1e-18)
    assert np.isnan(rings[:2]).all() and np.isfinite(rings[2:]).all()
    lone = rings[4] - ring[0, :2]  # the lifted ball alone: its rim
    assert np.allclose(np.hypot(*lone.T), R_BALL, rtol=1e-12) and np.array_equal(rings[5], rings[4])
    with pytest.raises(InputError, match="points"):
        FlexibleMembrane(SIGMA, 0, 1, cell=R_BALL).outline(s, points=4)


def _three_balls(gap=2e-4):
    """Three frictionless balls a gap apart round the axis, between platens clear of them."""
    d0 = 2 * R_BALL / math.sqrt(3) + gap
    ang = np.radians([60.0, 180.0, 300.0])  # one ball in the middle of each of three sectors
    s = _scene(np.c_[d0 * np.cos(ang), d0 * np.sin(ang), np.zeros(3)], R_BALL, 2.2 * R_BALL)
    m = FlexibleMembrane(SIGMA, 0, 1, cell=1.1 * R_BALL)  # four slices, the balls in the middle two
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
    h = 2 * cells.dz  # the two slices the balls reach into
    assert cells.dz == pytest.approx(1.1 * R_BALL) and np.count_nonzero(cells.slice_area) == 2
    rho = np.hypot(p.pos[:, 0], p.pos[:, 1])
    # the hull of three discs: each carries the chord of its 120° arc, √3 R, and half of each
    # span beside it, √3 ρ / 2 together: σ h √3 (R + ρ/2)
    f_w = SIGMA * h * math.sqrt(3) * (R_BALL + rho / 2)
    assert np.allclose(np.linalg.norm(p.ext_force, axis=1), f_w, rtol=1e-6)
    # each ball: the membrane's push balanced by its two neighbours, 2 F_c cos 30° = F_w
    assert np.allclose(c.fn, f_w.mean() / math.sqrt(3), rtol=1e-4)
    # the balls sit where the overlaps put them, and the pack is balanced with the membrane's forces
    assert np.allclose(rho, (2 * R_BALL - c.delta.mean()) / math.sqrt(3), rtol=1e-9)
    assert unbalanced_force_ratio(s) < 1e-6
    assert cells.area == pytest.approx((3 * math.sqrt(3) * rho.mean() + 2 * math.pi * R_BALL) * h, rel=1e-9)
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
        loaded.add_recorder(FlexibleMembrane(SIGMA, 0, 1, cell=1.1 * R_BALL).apply, 20)

    # 3010 steps: the checkpoint falls between two updates of the membrane
    assert_bursts_steps_and_resume_agree(make, tmp_path / "c.npz", lambda s: (s.particles.pos, s.particles.ext_force),
                                         steps=3010, on_resume=reattach)


def test_bad_membranes_and_radii_are_named():
    with pytest.raises(InputError, match="stress"):
        FlexibleMembrane(-1.0, 0, 1, cell=1e-3)
    with pytest.raises(InputError, match="cell"):
        FlexibleMembrane(1e3, 0, 1, cell=0.0)
    with pytest.raises(InputError, match="directions"):
        FlexibleMembrane(1e3, 0, 1, cell=1e-3, directions=4)
    s = _scene([[0.0, 0.0, 0.0]], R_BALL, R_BALL)
    # a lone ball is wrapped all round: its volume, no push, and no pressure to measure
    lone = FlexibleMembrane(1e3, 0, 1, cell=R_BALL)
    assert lone.apply(s).volume == pytest.approx(2 * math.pi * R_BALL ** 3, rel=1e-12)
    assert np.all(s.particles.ext_force == 0.0) and math.isnan(lone.measured_stress(s))
    with pytest.raises(InputError, match="top"):
        FlexibleMembrane(1e3, 0, 0, cell=1e-3).cells(s)  # the bottom platen faces up, not down
    with pytest.raises(InputError, match="radius"):
        s.set_wall_radius(0, 0.1)  # a plane has none
