"""What a run shows is the same whichever steps write the contacts' outputs.

`Scene.run` writes the contacts' normal force, contact point and total force only on the
steps after which something can read them (the last step of the call, recorders,
checkpoints, `until`, force kernels); these tests pin that the reader cannot tell.
"""

import numpy as np
import pytest

from rockfill.dem import HertzMindlinLaw, LinearLaw, Material, Scene
from rockfill.dem.testing import box_walls, lattice_spheres


def pressed_box(law):
    # a cubic lattice whose radii overlap their six neighbours by ~3 %, stirred, in a box of
    # planes a little larger than it: contacts carry force from the first step, open and close
    pos, rad = lattice_spheres(6, 0.01, 0.00515, 0.02, seed=3)
    s = Scene([Material(1e7, 0.3, 2600.0, friction_angle=0.4)], law, gravity=(0, 0, -9.81), damping=0.1)
    s.add_spheres(pos, rad, vel=np.random.default_rng(4).normal(0, 0.3, (len(rad), 3)))
    box_walls(s, 0.062)
    return s


def _arrays(s):
    out = {("p", k): v.copy() for k, v in s.particles.arrays().items()}
    out.update({("c", k): v.copy() for k, v in s.pairs.arrays().items()})
    out.update({("w", k): v.copy() for k, v in s.wall_pairs.arrays().items()})
    return out


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k


def _contacts(s):
    c = s.contacts
    return c.i.copy(), c.j.copy(), c.fn.copy(), c.cpoint.copy(), c.force.copy()


@pytest.mark.parametrize("law", [LinearLaw(), HertzMindlinLaw(0.05, 0.05)])
def test_one_call_equals_step_by_step_and_recorders_see_fresh_outputs(law):
    n = 1200
    one = pressed_box(law)
    one.run(n)
    each = pressed_box(law)
    seen = []
    for _ in range(n):
        each.run(1)
        if each.step_count % 100 == 0:
            seen.append(_contacts(each))
    _same(_arrays(one), _arrays(each))
    assert one.contacts.fn.size > 150 and np.any(one.pairs.fs_el != 0) and one.detector.builds > 1
    # a recorder every 100 steps reads what the step-by-step run read at those steps
    rec = pressed_box(law)
    got = []
    rec.add_recorder(lambda s: got.append(_contacts(s)), every=100)
    rec.run(n)
    assert len(got) == len(seen) == n // 100
    for g, e in zip(got, seen):
        for x, y in zip(g, e):
            assert x.tobytes() == y.tobytes()


def test_until_reads_the_outputs_of_the_step_just_done():
    s = pressed_box(LinearLaw())
    s.run(300)
    ref = pressed_box(LinearLaw())
    ref.run(300)
    peaks = []

    def until(scene):
        f = scene.contacts.fn
        peaks.append(float(f.max()) if f.size else 0.0)
        return scene.step_count >= 360

    s.run(until=until)
    ref_peaks = []
    for _ in range(61):
        f = ref.contacts.fn
        ref_peaks.append(float(f.max()) if f.size else 0.0)
        if ref.step_count >= 360:
            break
        ref.run(1)
    assert peaks == ref_peaks and len(set(peaks)) > 10
