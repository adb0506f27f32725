"""Small scene factories for tests, examples and benchmarks (random packs, boxes of planes), and the
bursts-versus-single-steps-versus-resume check that every feature of the step must pass."""

from __future__ import annotations

import numpy as np

from rockfill.dem import LinearLaw, Material, Scene, load_checkpoint, plane, save_checkpoint


def random_spheres(n, box, rmin, rmax, seed, max_tries=200000):
    """Non-overlapping spheres in the box [0, box]³ by random sequential addition."""
    rng = np.random.default_rng(seed)
    pos, rad = [], []
    tries = 0
    while len(pos) < n and tries < max_tries:
        tries += 1
        r = rng.uniform(rmin, rmax)
        x = rng.uniform(r, box - r, 3)
        if pos:
            d = np.linalg.norm(np.asarray(pos) - x, axis=1)
            if np.any(d < np.asarray(rad) + r):
                continue
        pos.append(x)
        rad.append(r)
    return np.array(pos), np.array(rad)


def box_walls(scene, box, material=0):
    for k in range(3):
        n = np.zeros(3)
        n[k] = 1.0
        scene.add_wall(plane(np.zeros(3), n, material=material))
        p = np.zeros(3)
        p[k] = box
        scene.add_wall(plane(p, -n, material=material))


def gravity_box(law=None, n=150, seed=1, friction=0.5, damping=0.2):
    box = 0.1
    pos, rad = random_spheres(n, box, 0.004, 0.007, seed)
    mat = Material(1e7, 0.3, 2600.0, friction_angle=friction)
    s = Scene([mat], law or LinearLaw(), gravity=(0, 0, -9.81), damping=damping, dt_safety=0.3)
    s.add_spheres(pos, rad, vel=np.random.default_rng(seed + 1).normal(0, 0.2, (len(rad), 3)))
    box_walls(s, box)
    return s


def lattice_spheres(nx, spacing, radius, jitter, seed):
    """Spheres on a simple cubic lattice (``nx``³ sites) with radii ``radius·(1 ± jitter)``.

    Centres start at ``spacing/2`` from the origin, so the pack fills ``[0, nx·spacing]³``.
    """
    rng = np.random.default_rng(seed)
    g = (np.arange(nx) + 0.5) * spacing
    pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    rad = radius * (1.0 + jitter * rng.uniform(-1.0, 1.0, pos.shape[0]))
    return pos, rad


def assert_bursts_steps_and_resume_agree(make, checkpoint, arrays, *, steps=3000, more=2000, on_resume=None):
    """Check that a scene runs the same in single steps, in bursts and after a checkpoint resume.

    ``make(max_burst)`` builds the scene (with ``max_burst`` set); ``arrays(scene)`` returns the
    arrays compared bit for bit. Two scenes run ``steps`` steps, one step per kernel call and in
    bursts; the burst one is saved to ``checkpoint``; the single-step one runs ``more`` steps, and
    so does the scene loaded back, after ``on_resume(saved, loaded)`` (re-attach recorders, check
    what the checkpoint carried). Raises ``AssertionError`` naming the first array that differs.
    """
    a, b = make(1), make(1000)
    a.run(steps)
    b.run(steps)
    for k, (x, y) in enumerate(zip(arrays(a), arrays(b))):
        assert np.array_equal(x, y), f"array {k} differs between single steps and bursts"
    save_checkpoint(b, checkpoint)
    a.run(more)
    c = load_checkpoint(checkpoint)
    if on_resume is not None:
        on_resume(b, c)
    c.run(more)
    for k, (x, y) in enumerate(zip(arrays(a), arrays(c))):
        assert np.array_equal(x, y), f"array {k} differs between the straight run and the resumed one"
