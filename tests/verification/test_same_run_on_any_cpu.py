"""A seeded run is the same run whatever CPU-specific code NumPy and OpenBLAS pick.

NumPy evaluates ``exp``, ``log``, ``power`` and ``cbrt`` with its own AVX-512 routines where
the CPU has them, and OpenBLAS picks its kernels (``eigh``, ``dot``) per CPU; both round
differently from one CPU to the next. The run below goes through deposition, pre-compression,
loading with breakage, fragment strengths and split axes. It is repeated in fresh processes with
NumPy's AVX-512 routines switched off (``NPY_DISABLE_CPU_FEATURES``) and with OpenBLAS forced to
its Prescott kernels (``OPENBLAS_CORETYPE``), which round differently from the Haswell,
SkylakeX and Zen kernels of today's x86-64 CPUs, and with one numba thread (a one-core
machine: the default slab count of a Scene follows the cores); the final states must agree
bit for bit.
Before :mod:`rockfill.dem.portable`, the quick oedometer ended with 144, 145 and 139 particles
under these three settings on one machine.
"""

import json
import os
import platform
import subprocess
import sys

import pytest

SCRIPT = r"""
import hashlib, json, sys
import numpy as np
from rockfill.experiments.oedometer import (BreakageConfig, LoadingConfig, OedometerConfig, OedometerTest,
                                            SampleConfig)
cfg = OedometerConfig(
    name="cpu", sample=SampleConfig(n_balls=30, container_diameter=9e-3, seed=5),
    loading=LoadingConfig(increment=1.5e6, final_stress=3e6, deposit_gravity=2000.0, max_wall_speed=0.05,
                          max_level_time=0.03),
    breakage=BreakageConfig(density_scaling=True, q_s=8e6, quiet_time=2e-4, max_dynamic_time=2e-4,
                            expansion_steps=30, detect_every=100),
    output=dict(directory=sys.argv[1], vtk_every=0))
t = OedometerTest(cfg)
res = t.run()
p = t.scene.particles
h = hashlib.sha256()
for a in (p.pos, p.radius, p.mass, p.strength, p.vel):
    h.update(np.ascontiguousarray(a).tobytes())
print(json.dumps(dict(n=int(p.n), broken=int(res.curve["broken_total"].iloc[-1]), e=float(res.record.void_ratio[-1]),
                      state=h.hexdigest())))
"""

AVX512 = "AVX512F AVX512CD AVX512VL AVX512BW AVX512DQ AVX512_SKX AVX512_ICL AVX512_SPR X86_V4"


def _start(tmp_path, name, **env):
    return subprocess.Popen([sys.executable, "-c", SCRIPT, str(tmp_path / name)], env=dict(os.environ, **env),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(proc):
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-2000:]
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 CPU features")
def test_oedometer_run_does_not_depend_on_cpu_specific_math(tmp_path):
    # the two runs side by side (one core each); the second as on a machine with one core
    # too: the slab count (the order of the force sums) is the config's, not the machine's
    ref = _start(tmp_path, "default")
    other = _start(tmp_path, "portable", NPY_DISABLE_CPU_FEATURES=AVX512, OPENBLAS_CORETYPE="Prescott",
                   NUMBA_NUM_THREADS="1")
    ref, other = _result(ref), _result(other)
    assert ref["broken"] > 0  # the breakage path ran
    assert other == ref
