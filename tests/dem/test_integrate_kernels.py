"""The leapfrog kernel against a plain NumPy transcription of YADE's NewtonIntegrator.

The kernel is written for speed (flat unsigned indexing, selects for blocked DOFs); these
tests pin it to the textbook update, bit for bit where the operations are the same.
"""

import math

import numpy as np
import pytest

from rockfill.dem.kernels.integrate import leap_stage, leapfrog, leapfrog_serial, move_walls


def _reference(pos, vel, angvel, force, torque, ext, mass, inertia, fixed, g, lam, dt, ref):
    """NewtonIntegrator with Cundall local damping (dampGravity), one component at a time."""
    pos, vel, angvel = pos.copy(), vel.copy(), angvel.copy()
    ke = np.zeros(pos.shape[0])

    def damped(a, v):
        s = a * (v + 0.5 * dt * a)
        return a * (1.0 - lam * np.sign(s))

    for k in range(3):
        free = (fixed >> k) & 1 == 0
        a = (force[:, k] + ext[:, k]) / mass + g[k]
        v0 = vel[:, k].copy()
        vel[free, k] = v0[free] + dt * damped(a, v0)[free]
        pos[:, k] += dt * vel[:, k]
        ke += 0.5 * mass * (0.5 * (v0 + vel[:, k])) ** 2
        free = (fixed >> (k + 3)) & 1 == 0
        w0 = angvel[:, k].copy()
        angvel[free, k] = w0[free] + dt * damped(torque[:, k] / inertia, w0)[free]
        ke += 0.5 * inertia * (0.5 * (w0 + angvel[:, k])) ** 2
    d2 = ((pos - ref) ** 2).sum(axis=1)
    return pos, vel, angvel, ke.sum(), d2.max()


def _state(n, seed):
    rng = np.random.default_rng(seed)
    pos = rng.normal(0, 0.1, (n, 3))
    vel = rng.normal(0, 0.01, (n, 3))
    angvel = rng.normal(0, 1.0, (n, 3))
    force = rng.normal(0, 1.0, (n, 3))
    torque = rng.normal(0, 1e-3, (n, 3))
    ext = rng.normal(0, 0.1, (n, 3))
    mass = rng.uniform(0.5, 2.0, n)
    inertia = rng.uniform(1e-4, 1e-3, n)
    fixed = rng.integers(0, 64, n) * (rng.random(n) < 0.3)  # most spheres free
    # exact zeros (a resting sphere): the sign must give no damping and keep -0.0 as it is
    vel[:5] = -0.0
    force[:5] = 0.0
    torque[:5] = -0.0
    angvel[:5] = -0.0
    return pos, vel, angvel, force, torque, ext, mass, inertia, fixed.astype(np.int64)


@pytest.mark.parametrize("lam, groups", [(0.0, 1), (0.3, 1), (0.3, 3), (0.3, 64)])
def test_leapfrog_matches_newton_integrator_bitwise(lam, groups):
    # ``groups`` staging rows (the thread count): the chunks, and so the results, are the same
    n = 1001  # not a multiple of the chunk count
    pos, vel, angvel, force, torque, ext, mass, inertia, fixed = _state(n, seed=3)
    g = np.array([0.0, 0.0, -9.81])
    dt = 1e-4
    ref = pos + 1e-3
    want = _reference(pos, vel, angvel, force, torque, ext, mass, inertia, fixed, g, lam, dt, ref)
    orient = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    out = np.zeros(3)
    p, v, w = pos.copy(), vel.copy(), angvel.copy()
    step = leapfrog_serial if groups == 1 else leapfrog
    step(p, v, w, orient, force, torque, ext, mass, inertia, fixed, g, lam, dt, ref, False, out, leap_stage(groups))
    for got, exp in zip((p, v, w), want[:3]):
        assert got.tobytes() == exp.tobytes()
    # blocked DOFs really kept their velocity, free ones moved
    assert np.all(v[(fixed & 1) == 1, 0] == vel[(fixed & 1) == 1, 0])
    assert np.all(w[(fixed & 32) == 32, 2] == angvel[(fixed & 32) == 32, 2])
    assert np.all(v[5:][(fixed[5:] & 4) == 0, 2] != vel[5:][(fixed[5:] & 4) == 0, 2])
    # reductions: NumPy sums in another order, so equal to round-off only
    assert out[0] == pytest.approx(want[3], rel=1e-13)
    assert out[1] == want[4]
    assert out[2] == 0.0
    assert np.all(orient == [1.0, 0.0, 0.0, 0.0])  # orientation not tracked


def test_leapfrog_counts_non_finite_positions():
    n = 200
    pos, vel, angvel, force, torque, ext, mass, inertia, fixed = _state(n, seed=4)
    fixed[:] = 0
    force[7, 1] = np.nan
    force[150, 0] = np.inf
    out = np.zeros(3)
    leapfrog(pos, vel, angvel, np.zeros((n, 4)), force, torque, ext, mass, inertia, fixed, np.zeros(3), 0.2,
             1e-4, pos.copy(), False, out, leap_stage(2))
    assert out[2] == 2.0
    assert math.isfinite(out[1])


def test_orientation_follows_constant_spin():
    # no torque, no damping: ω is constant and q(t) = (cos(|ω|t/2), sin(|ω|t/2) ω/|ω|)
    n = 3
    w0 = np.array([[0.0, 0.0, 2.0], [1.0, -2.0, 0.5], [0.0, 0.0, 0.0]])
    pos, vel, torque, ext, force = (np.zeros((n, 3)) for _ in range(5))
    orient = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    angvel = w0.copy()
    out = np.zeros(3)
    dt, steps = 1e-3, 500
    ones = np.ones(n)
    for _ in range(steps):
        leapfrog(pos, vel, angvel, orient, force, torque, ext, ones, ones, np.zeros(n, np.int64), np.zeros(3),
                 0.0, dt, pos, True, out, leap_stage(1))
    t = dt * steps
    for k in range(n):
        wn = np.linalg.norm(w0[k])
        axis = w0[k] / wn if wn > 0 else np.zeros(3)
        want = np.concatenate([[math.cos(0.5 * wn * t)], math.sin(0.5 * wn * t) * axis])
        np.testing.assert_allclose(orient[k], want, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(orient, axis=1), 1.0, atol=1e-15)
    # rotational kinetic energy of the mid-step spins, I = 1
    assert out[0] == pytest.approx(0.5 * (w0 ** 2).sum(), rel=1e-14)


def test_move_walls_matches_numpy():
    rng = np.random.default_rng(1)
    point = rng.normal(size=(6, 3))
    vel = rng.normal(size=(6, 3))
    ref = point + rng.normal(0, 0.01, (6, 3))
    want = point + 1e-3 * vel
    dw = move_walls(point, vel, ref, 1e-3)
    assert point.tobytes() == want.tobytes()
    assert dw == float(np.sqrt(((want - ref) ** 2).sum(axis=1)).max())
    assert move_walls(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), 1.0) == 0.0


def test_p_wave_step_matches_yade_formula():
    from rockfill.dem.kernels.integrate import p_wave_step
    from rockfill.dem.timestep import p_wave_timestep

    rng = np.random.default_rng(2)
    n = 500
    radius = rng.uniform(1e-3, 1e-2, n)
    mats = np.array([[1e8, 0.3, 2600.0, 0.5], [7e10, 0.2, 2700.0, 0.6]])
    material = rng.integers(0, 2, n)
    mass = mats[material, 2] * 4 / 3 * np.pi * radius ** 3 * rng.uniform(1, 100, n)  # density scaling
    want = p_wave_timestep(radius, mass, mats[material, 0])
    assert p_wave_step(radius, mass, material, mats) == pytest.approx(want, rel=1e-14)
    # R sqrt(ρ/E) of the smallest soft sphere, by hand
    k = np.argmin(radius * np.sqrt(mass / (4 / 3 * np.pi * radius ** 3) / mats[material, 0]))
    assert want == pytest.approx(radius[k] * math.sqrt(mass[k] / (4 / 3 * math.pi * radius[k] ** 3)
                                                       / mats[material[k], 0]), rel=1e-14)
    assert p_wave_step(radius[:0], mass[:0], material[:0], mats) == math.inf
