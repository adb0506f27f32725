"""Sphere–sphere force kernels against a NumPy reference, across block boundaries."""

import numba
import numpy as np
import pytest

from rockfill.dem.kernels import forces as KF
from rockfill.dem.laws.linear import LinearLaw
from rockfill.dem.materials import Material, pack_materials
from rockfill.dem.state import ContactList

E, NU = 1e8, 0.3


def _setup(seed=3, n=1500):
    # random loose cloud: about half of the candidate pairs overlap, the others are gaps
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 0.06, (n, 3))
    rad = rng.uniform(0.0018, 0.0026, n)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    i, j = np.nonzero(np.triu(d < rad[:, None] + rad[None] + 0.002, 1))
    c = ContactList.allocate(i, j)
    assert c.m > 2 * KF.PAIR_BLOCK  # several blocks, a partial last one
    mats = pack_materials([Material(E, NU, 2600.0, friction_angle=0.5)])
    return rng, pos, rad, c, mats


def _moving(seed, speed):
    # the cloud of _setup with random velocities and spins, and the spheres' masses
    rng, pos, rad, c, mats = _setup(seed=seed)
    n = len(rad)
    vel = rng.normal(0, speed, (n, 3))
    w = rng.normal(0, 5.0, (n, 3))
    mass = 2600 * 4 / 3 * np.pi * rad ** 3
    return n, pos, rad, c, mats, vel, w, mass


def _call_scatter(law, pos, vel, w, rad, mass, c, mats, dt, f, t, order=None, keep=True):
    order = np.arange(c.m) if order is None else order
    KF.pair_forces_scatter(law, pos, vel, w, rad, mass, np.zeros(len(rad), np.int64), mats, c.i, c.j, c.real,
                           c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, dt, keep, order, f, t)


def test_fresh_contacts_match_numpy_reference():
    rng, pos, rad, c, mats = _setup()
    n = len(rad)
    # stale history on pairs that do not touch must be cleared
    gap = np.linalg.norm(pos[c.j] - pos[c.i], axis=1) >= rad[c.i] + rad[c.j]
    assert 0.2 < gap.mean() < 0.8
    c.real[gap] = 1
    c.fs_el[gap] = 1.0
    c.force[gap] = 1.0
    f, t = np.zeros((n, 3)), np.zeros((n, 3))
    zero = np.zeros((n, 3))
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        _call_scatter(LinearLaw(), pos, zero, zero.copy(), rad, np.ones(n), c, mats, 1e-6, f, t)
    finally:
        numba.set_num_threads(old)
    dx = pos[c.j] - pos[c.i]
    dist = np.linalg.norm(dx, axis=1)
    touch = ~gap
    assert np.array_equal(c.real.astype(bool), touch)
    assert not c.fs_el[gap].any() and not c.force[gap].any() and not c.fn[gap].any()
    nrm = dx / dist[:, None]
    delta = rad[c.i] + rad[c.j] - dist
    kn = 2 * E * rad[c.i] * rad[c.j] / (rad[c.i] + rad[c.j])  # Eq. IV.8, one material
    np.testing.assert_allclose(c.delta[touch], delta[touch], rtol=1e-12)
    np.testing.assert_allclose(c.normal[touch], nrm[touch], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.params[touch, 0], kn[touch], rtol=1e-12)
    np.testing.assert_allclose(c.fn[touch], (kn * delta)[touch], rtol=1e-12)
    cp = pos[c.i] + (rad[c.i] - 0.5 * delta)[:, None] * nrm
    np.testing.assert_allclose(c.cpoint[touch], cp[touch], rtol=1e-12)
    ref = np.zeros((n, 3))
    fc = (kn * delta)[:, None] * nrm
    np.add.at(ref, c.j[touch], fc[touch])
    np.add.at(ref, c.i[touch], -fc[touch])
    scale = np.abs(fc[touch]).max()
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-12 * scale)
    # central forces of fresh contacts: torques only from round-off of the lever
    assert np.abs(t).max() < 1e-12 * scale * rad.max()


@pytest.mark.parametrize("threads,nslab", [(1, 2), (2, 2), (2, 3)])
def test_slab_kernel_bit_identical_to_serial_with_history(threads, nslab):
    n, pos, rad, c, mats, vel, w, mass = _moving(5, 0.02)
    law = LinearLaw(beta_n=0.1, beta_s=0.1)
    order, starts = KF.slab_order(KF.slab_labels(pos, nslab), c.i, c.j, nslab)
    # a permutation: joining contacts first, then each slab's, each group in contact order
    assert np.array_equal(np.sort(order), np.arange(c.m)) and starts[0] == 0 and starts[-1] == c.m
    assert all(np.all(np.diff(order[starts[k]:starts[k + 1]]) > 0) for k in range(nslab + 1))
    assert 0 < starts[1] < c.m / 2  # slabs are compact: a minority of contacts joins two
    a = ContactList(**{k: v.copy() for k, v in c.arrays().items()})
    ref = ContactList(**{k: v.copy() for k, v in c.arrays().items()})
    fa, ta, fb, tb, fr, tr = (np.zeros((n, 3)) for _ in range(6))
    old = numba.get_num_threads()
    try:
        for step in range(3):  # steps 2 and 3 rotate and cap the shear history
            p = pos + step * 1e-5 * vel
            numba.set_num_threads(1)
            _call_scatter(law, p, vel, w, rad, mass, a, mats, 1e-5, fa, ta, order)
            _call_scatter(law, p, vel, w, rad, mass, ref, mats, 1e-5, fr, tr)
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            _call_scatter(law, p, vel, w, rad, mass, c, mats, 1e-5, fb, tb, order[:starts[1]])
            KF.pair_forces_slabs(law, p, vel, w, rad, mass, np.zeros(n, np.int64), mats, c.i, c.j, c.real,
                                 c.params, c.delta, c.normal, c.cpoint, c.fn, c.fs_el, c.force, 1e-5, True, order, starts,
                                 fb, tb)
    finally:
        numba.set_num_threads(old)
    assert np.any(c.fs_el != 0) and np.any(tb != 0)
    for name in ("real", "params", "delta", "normal", "cpoint", "fn", "fs_el", "force"):
        assert getattr(a, name).tobytes() == getattr(c, name).tobytes(), name
        # per-contact results do not depend on the order at all
        assert getattr(ref, name).tobytes() == getattr(c, name).tobytes(), name
    assert fa.tobytes() == fb.tobytes() and ta.tobytes() == tb.tobytes()
    # another order changes the sums by round-off only
    scale = np.abs(fr).max()
    np.testing.assert_allclose(fb, fr, rtol=0, atol=1e-13 * scale)


def test_steps_that_do_not_keep_outputs_change_nothing_else():
    # keep=False skips the stores of fn, cpoint and force (outputs only); the dynamics, the
    # history and the sums must not notice, and the next kept step writes what an
    # all-kept run has; rows that stop touching are cleared on any step
    n, pos, rad, c, mats, vel, w, mass = _moving(7, 0.05)
    law = LinearLaw(beta_n=0.05, beta_s=0.05)
    a = ContactList(**{k: v.copy() for k, v in c.arrays().items()})
    fa, ta, fb, tb = (np.zeros((n, 3)) for _ in range(4))
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        for step in range(4):
            p = pos + step * 2e-4 * vel
            keep = step == 3
            _call_scatter(law, p, vel, w, rad, mass, a, mats, 1e-4, fa, ta)
            before = {k: getattr(c, k).copy() for k in ("fn", "cpoint", "force")}
            _call_scatter(law, p, vel, w, rad, mass, c, mats, 1e-4, fb, tb, keep=keep)
            assert fa.tobytes() == fb.tobytes() and ta.tobytes() == tb.tobytes()
            for k in ("real", "params", "delta", "normal", "fs_el"):
                assert getattr(a, k).tobytes() == getattr(c, k).tobytes(), k
            if not keep:
                # touching rows keep their old outputs, rows that stopped touching hold zeros
                on = c.real == 1
                for k, v in before.items():
                    assert np.array_equal(getattr(c, k)[on], v[on]), k
                    assert not getattr(c, k)[~on].any(), k
                assert step == 0 or np.any(a.force[on] != c.force[on])
    finally:
        numba.set_num_threads(old)
    assert 0 < c.real.mean() < 1 and np.any(c.fs_el != 0)
    for k in ("fn", "cpoint", "force"):
        assert getattr(a, k).tobytes() == getattr(c, k).tobytes(), k
