"""Kernel policy: jit options only from _jit.py; results independent of the thread count."""

import re
from pathlib import Path

import numba
import pytest

import rockfill.dem as dem
import numpy as np

from rockfill.dem import HertzMindlinLaw, LinearLaw, Material, Scene
from rockfill.dem.testing import box_walls, lattice_spheres

ENGINE = Path(dem.__file__).parent
OTHERS = {"measure.py", "vtk.py", "timeseries.py"}  # not the engine core's files


def test_no_hard_coded_jit_flags():
    for p in ENGINE.rglob("*.py"):
        if p.name in OTHERS or p.name == "_jit.py":
            continue
        text = p.read_text()
        assert not re.search(r"@(numba\.)?(njit|jit|vectorize)\b", text), f"{p} decorates with numba directly"
        assert "cache=True" not in text, p


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
@pytest.mark.parametrize("law", [LinearLaw(), HertzMindlinLaw()])
def test_one_and_two_threads_bit_identical(law):
    # one thread uses the fused scatter kernels, two the parallel kernels + CSR gather
    runs = []
    for thr in (1, 2):
        # a pack in contact from the start: radii overlap their lattice neighbours
        pos, rad = lattice_spheres(5, 0.01, 0.0051, 0.02, seed=8)
        s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.5)], law, gravity=(0, 0, -9.81), damping=0.2,
                  threads=thr)
        s.add_spheres(pos, rad)
        box_walls(s, 0.05)
        s.run(600)
        runs.append(s)
    a, b = runs
    for name in ("pos", "vel", "angvel", "force", "torque"):
        assert getattr(a.particles, name).tobytes() == getattr(b.particles, name).tobytes(), name
    assert a.pairs.fs_el.tobytes() == b.pairs.fs_el.tobytes()
    assert a.contacts.fn.size > 100 and np.any(a.pairs.fs_el != 0)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_bonded_pack_one_and_two_threads_bit_identical():
    # bonds and contacts on three slabs (joining ones summed first), some bonds broken
    from rockfill.dem.bonds import attach_bonds
    from rockfill.dem.laws.jcfpm import JCFPMLaw

    runs = []
    for thr in (1, 2):
        pos, rad = lattice_spheres(6, 0.002, 0.00101, 0.005, seed=3)
        s = Scene([Material(1e8, 0.3, 2600.0, friction_angle=0.5)], LinearLaw(), damping=0.2, threads=thr, slabs=3)
        # random velocities stretch and shear the bonds
        s.add_spheres(pos, rad, vel=np.random.default_rng(4).normal(0.0, 0.2, pos.shape))
        b = attach_bonds(s, JCFPMLaw(2e4, 2e5, 0.5, 0.3), gamma_int=1.01)
        box_walls(s, 0.012)
        s.set_wall_velocity(5, (0.0, 0.0, -0.5))
        s.run(1500)
        runs.append((s, b))
    (a, ba), (c, bc) = runs
    starts = ba._order[2]
    assert a.slabs == c.slabs == 3 and 0 < starts[1] < ba.list.k / 2  # some bonds join two slabs
    for name in ("pos", "vel", "angvel", "force", "torque"):
        assert getattr(a.particles, name).tobytes() == getattr(c.particles, name).tobytes(), name
    assert ba.list.fs.tobytes() == bc.list.fs.tobytes()
    assert 0 < (ba.list.break_mode > 0).sum() < ba.list.k, "some bonds break, not all"
    assert a.pairs.real.sum() > 0  # broken bonds became contacts, on the slabs too
    assert np.array_equal(ba.list.break_step, bc.list.break_step)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_serial_and_parallel_kernels_share_one_compiled_body():
    # the prange bodies are compiled functions called by both entries (_jit.shared); an
    # argument typed differently by one entry (a literal 0, prange's unsigned index)
    # compiles the body twice and brings back the cold-start cost this removed
    from rockfill.dem.bonds import attach_bonds
    from rockfill.dem.kernels.bonds import _bond_range
    from rockfill.dem.kernels.forces import _pairs_in_order
    from rockfill.dem.kernels.integrate import _leap_group
    from rockfill.dem.laws.jcfpm import JCFPMLaw

    for thr in (1, 2):
        pos, rad = lattice_spheres(4, 0.002, 0.00101, 0.005, seed=3)
        s = Scene([Material(1e8, 0.3, 2600.0, friction_angle=0.5)], LinearLaw(), damping=0.2, threads=thr, slabs=2)
        s.add_spheres(pos, rad)
        attach_bonds(s, JCFPMLaw(2e4, 2e5, 0.5, 0.3), gamma_int=1.01)
        box_walls(s, 0.01)
        s.run(3)
    bodies = (_pairs_in_order, _bond_range, _leap_group)
    if not any(b.signatures for b in bodies):
        pytest.skip("the kernels came from the disk cache: nothing was compiled in this process")
    for b in bodies:
        # one compilation per law type (the first argument of the force bodies)
        keys = [sig[0] if b is not _leap_group else None for sig in b.signatures]
        assert len(keys) == len(set(keys)), (b.py_func.__name__, b.signatures)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
@pytest.mark.parametrize("bonded", [False, True])
def test_one_launch_step_equals_the_two_kernel_step_and_the_serial_one(monkeypatch, bonded):
    # three slabs on two threads; a cylinder, a servo platen, a fixed sphere, an external
    # force and gravity, with or without bonds (some of which break); a no-op force kernel
    # sends a run through the two-kernel step; max_burst=1 gives one kernel call per step,
    # otherwise the runs without that force kernel go in bursts of steps
    import rockfill.dem.scene as scene_mod
    from rockfill.dem import Servo, cylinder, plane
    from rockfill.dem.bonds import attach_bonds
    from rockfill.dem.laws.jcfpm import JCFPMLaw

    launches, bursts = [], []
    real_slab_steps, real_bursts = scene_mod.slab_steps, scene_mod.slab_bursts
    monkeypatch.setattr(scene_mod, "slab_steps", lambda *a: launches.append(1) or real_slab_steps(*a))
    monkeypatch.setattr(scene_mod, "slab_bursts", lambda *a: bursts.append(a[-4][0]) or real_bursts(*a))

    def run(threads, force_kernel, burst=False):
        pos, rad = lattice_spheres(6, 0.01, 0.0051, 0.02, seed=5)
        pos[:, :2] -= 0.03
        # the bonded case with the linear law: the kernels the other bonded tests compile
        law = LinearLaw() if bonded else HertzMindlinLaw()
        s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.5)], law, gravity=(0, 0, -9.81), damping=0.2,
                  threads=threads, slabs=3)
        s.add_spheres(pos, rad, vel=np.random.default_rng(6).normal(0.0, 0.05, pos.shape))
        s.particles.fixed[7] = 0b111111
        s.particles.ext_force[11] = (0.01, -0.02, 0.03)
        s.add_wall(cylinder([0, 0, 0], [0, 0, 1], 0.045))
        s.add_wall(plane([0, 0, 0], [0, 0, 1]))
        s.add_wall(plane([0, 0, 0.062], [0, 0, -1], servo=Servo(2e3, area=0.0064, max_speed=0.05, gain=0.3)))
        s.max_burst = 1000 if burst else 1
        if bonded:
            attach_bonds(s, JCFPMLaw(2e4, 2e5, 0.5, 0.3), gamma_int=1.01)
        if force_kernel:
            s.add_force_kernel(lambda scene: None)
        kin = []
        s.add_recorder(lambda scene: kin.append(scene.kinetic_energy_now()), every=50)
        s.run(800)
        return s, kin

    before = len(launches)
    fused, kin_fused = run(2, False)
    assert len(launches) - before == 800  # every step took the one launch
    two_kernel, kin_two = run(2, True)
    serial, kin_serial = run(1, False)
    assert len(launches) - before == 800
    in_bursts, kin_bursts = run(2, False, burst=True)
    serial_bursts, kin_serial_bursts = run(1, False, burst=True)
    # bursts up to each recorder step (50), rebuild or erased bond, after the first step
    assert len(bursts) >= 800 // 50 and max(bursts) > 10
    assert in_bursts.detector.builds > 1
    for other, kin in ((two_kernel, kin_two), (serial, kin_serial), (in_bursts, kin_bursts),
                       (serial_bursts, kin_serial_bursts)):
        assert other.step_count == 800 and other.time == fused.time
        for name in ("pos", "vel", "angvel", "force", "torque"):
            assert getattr(fused.particles, name).tobytes() == getattr(other.particles, name).tobytes(), name
        assert fused.pairs.fs_el.tobytes() == other.pairs.fs_el.tobytes()
        assert fused.wall_pairs.fs_el.tobytes() == other.wall_pairs.fs_el.tobytes()
        assert fused.wall_arrays.force.tobytes() == other.wall_arrays.force.tobytes()
        assert fused.wall_arrays.point.tobytes() == other.wall_arrays.point.tobytes()
        assert fused._integ.tobytes() == other._integ.tobytes()
        assert kin_fused == kin
        if bonded:
            for name in ("fs", "force", "state", "break_step"):
                assert getattr(fused.bonds.list, name).tobytes() == getattr(other.bonds.list, name).tobytes(), name
    if bonded:
        b = fused.bonds.list
        assert 0 < np.count_nonzero(b.break_mode) < b.k  # some bonds broke, not all
        assert fused.bonds._order[2][1] > 0  # some join two slabs
    p = fused.particles
    assert np.all(p.vel[7] == np.random.default_rng(6).normal(0.0, 0.05, p.pos.shape)[7])  # the fixed one
    # candidates on every slab, wall candidates on two or more, and contacts that join two slabs
    order, starts = fused._sum_order
    assert starts[1] > 0 and np.all(np.diff(starts[1:]) > 0)
    assert np.count_nonzero(np.diff(fused._wall_order[1][1:])) >= 2
    assert fused.wall_pairs.real.sum() > 5 and fused.pairs.real.sum() > 10
    assert fused.wall_arrays.point[2, 2] != 0.062  # the servo moved
