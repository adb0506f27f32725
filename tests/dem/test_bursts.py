"""Bursts: several steps per kernel call (`Scene.run`), the same run as one call per step.

The bit-identity of bursts with single steps, on one and two threads with walls, a servo
and rebuilds, is pinned in test_kernels_policy.py and test_run_outputs.py; here the ends
of a burst: an unstable run stops at the same step with the same message, and a burst whose
threads do not run at once falls back to single steps instead of hanging.
"""

import numba
import numpy as np
import pytest

import rockfill.dem.scene as scene_mod
from rockfill.dem import LinearLaw, Material, Scene
from rockfill.dem.testing import box_walls, lattice_spheres
from rockfill.errors import SimulationError


def _scene(threads, max_burst):
    pos, rad = lattice_spheres(6, 0.01, 0.00515, 0.02, seed=3)
    s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.4)], LinearLaw(), gravity=(0, 0, -9.81), damping=0.1,
              threads=threads, slabs=2)
    s.add_spheres(pos, rad, vel=np.random.default_rng(4).normal(0, 0.3, (len(rad), 3)))
    box_walls(s, 0.062)
    s.max_burst = max_burst
    return s


@pytest.mark.parametrize("threads", [1, 2])
def test_a_burst_stops_at_the_step_that_went_non_finite(threads):
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("needs 2 threads")
    msgs = []
    for max_burst in (1, 1000):
        s = _scene(threads, max_burst)
        s.run(30)
        s.particles.ext_force[5] = (np.nan, 0.0, 0.0)
        with pytest.raises(SimulationError) as e:
            s.run(500)
        msgs.append(str(e.value))
        assert s.step_count == 31
    assert msgs[0] == msgs[1] and "non-finite sphere position at step 31" in msgs[0]


def test_the_burst_span_ends_at_the_next_step_something_runs_after():
    s = _scene(1, 1000)
    s.check_every = 100
    s.step_count = 37
    s.add_recorder(lambda scene: None, every=25)
    assert s._burst_span(1000, None) == 13  # step 50: the recorder
    assert s._burst_span(1000, 40) == 3  # step 40: a checkpoint
    assert s._burst_span(5, None) == 5  # the end of the call
    s.recorders.clear()
    assert s._burst_span(1000, None) == 63  # step 100: the energy check
    s.max_burst = 7
    assert s._burst_span(1000, None) == 7


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_a_burst_whose_threads_cannot_all_run_falls_back_to_single_steps(monkeypatch):
    # more prange iterations than threads: two land on one thread, and a barrier between
    # them could never open; the rendezvous gives up, nothing is stepped, and the scene goes
    # on one launch per step, the same run as one that never tried
    ref = _scene(2, 1)
    ref.slabs = 3
    ref.run(200)
    s = _scene(2, 1000)
    s.slabs = 3
    real, calls = scene_mod.slab_bursts, []

    def three_iterations(*a):
        # the scene asks for min(2 threads, 3 slabs) iterations; ask for 3
        nsteps, keep, skin, _ = a[-4]  # (..., burst, sync, result, end_time)
        calls.append(nsteps)
        real(*a[:-4], (nsteps, keep, skin, np.int64(3)), *a[-3:])

    monkeypatch.setattr(scene_mod, "slab_bursts", three_iterations)
    with pytest.warns(RuntimeWarning, match="did not run at once"):
        s.run(200)
    assert len(calls) == 1 and not s._burst_ok and s.step_count == 200
    for name in ("pos", "vel", "angvel", "force"):
        assert getattr(s.particles, name).tobytes() == getattr(ref.particles, name).tobytes(), name


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_a_barrier_waiter_that_slept_is_woken_and_sees_what_the_other_wrote():
    # one thread arrives late at every barrier (a partner that lost its core): the other
    # spins, then sleeps on the futex; it must wake for every generation and read the
    # values written before the barrier
    from numba import njit, prange

    from rockfill.dem.kernels.sync import SLEEPERS, barrier, cpu_relax, new_sync, rendezvous

    @njit(parallel=True)
    def late_partner(s, rounds, delay, out):
        for t in prange(2):
            if not rendezvous(s, 2):
                continue
            for r in range(rounds):
                if t == 1:
                    for _ in range(delay):
                        cpu_relax()
                out[t, r % 2] = r + t
                barrier(s, 2)
                if out[1 - t, r % 2] != r + 1 - t:
                    out[t, 2] += 1
                barrier(s, 2)

    old = numba.get_num_threads()
    numba.set_num_threads(2)
    out = np.zeros((2, 3), np.int64)
    s = new_sync()
    try:
        late_partner(s, 20, 40_000, out)  # ~1 ms late: well past the spin
    finally:
        numba.set_num_threads(old)
    assert out[:, 2].tolist() == [0, 0] and s[SLEEPERS] == 0


def test_a_burst_is_cut_to_the_time_budget_from_the_last_step_time():
    s = _scene(1, 1000)
    s.check_every = 1000
    s._step_seconds = s.BURST_SECONDS / 40  # as if a step had taken 1/40 of the budget
    assert s._burst_span(1000, None) == 40
    s._step_seconds = 10 * s.BURST_SECONDS  # a huge scene: one step a call
    assert s._burst_span(1000, None) == 1


def test_waiters_do_not_spin_when_the_threads_outnumber_the_cores():
    from rockfill.dem.kernels.sync import SPIN_PAUSES, SPINS, new_sync, usable_cores

    assert new_sync(1)[SPINS] == SPIN_PAUSES
    assert new_sync(usable_cores())[SPINS] == SPIN_PAUSES
    assert new_sync(usable_cores() + 1)[SPINS] == 0
