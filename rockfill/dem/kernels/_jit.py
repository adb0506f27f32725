"""All numba jit options of the engine, in one place.

Every ``@njit`` in :mod:`rockfill.dem` goes through :func:`kernel`, :func:`pkernel`,
:func:`shared` or :func:`inline` (and every ``vectorize`` through :func:`ufunc`), so a test can check that no kernel hard-codes its own flags.

Numba keys its disk cache on the file of the decorated function only; a cached force loop
would keep stale physics after an edit of a law file it inlines. The cache therefore lives
in a folder named by a hash of all engine sources (``rockfill/dem/**/*.py``), so any edit
gives a fresh cache. ``ROCKFILL_NO_JIT_CACHE=1`` turns caching off; an explicit
``NUMBA_CACHE_DIR`` set by the user is respected.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path

import numba

_DEM_ROOT = Path(__file__).resolve().parent.parent


def _source_hash() -> str:
    h = hashlib.sha1()
    for p in sorted(_DEM_ROOT.rglob("*.py")):
        h.update(p.relative_to(_DEM_ROOT).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


CACHE = os.environ.get("ROCKFILL_NO_JIT_CACHE", "0") != "1"
SOURCE_HASH = _source_hash()

if CACHE and not os.environ.get("NUMBA_CACHE_DIR"):
    _base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(_base / "rockfill-numba" / SOURCE_HASH)

# OpenMP with passive waiting unless the user chose a threading layer. Measured on this
# 2-core machine at load 7 (an empty parallel kernel, per call): workqueue 22 µs with one
# thread and 36 µs with two (it hands even a one-thread loop to a worker and waits for
# it; a step runs ~5 parallel kernels, so a 200-sphere step spent ~80 % of its time
# there); OpenMP 1.8 µs / 51 µs with its default spinning workers, 2.1 µs / 9.9 µs with
# OMP_WAIT_POLICY=PASSIVE; TBB 1.9 µs / 1 ms (its workers spin). Where libgomp is missing
# numba falls back to workqueue. GNU OpenMP is not fork-safe after a parallel region:
# rockfill's Dask workers are spawned, not forked. OMP_WAIT_POLICY only takes effect if
# no library loaded libgomp before rockfill.
#
# ROCKFILL_OMP_SPIN=1 is for a machine given over to one run: the workers spin for a
# while (OMP_WAIT_POLICY=ACTIVE, GOMP_SPINCOUNT=10000) before they sleep, as YADE's
# OpenMP does by default. Waking a sleeping worker costs ~60-110 µs a launch here (a
# microVM; benchmarks/omp_wake.py), which on two threads ate a third of the gain of the
# parallel step: the 10k random pack runs 1.86x faster on two threads than on one with
# spinning, 1.33x passive. 10000 spins last ~0.2-0.4 ms here, longer than the serial part
# between two launches of a 10k-sphere step (~0.1-0.15 ms), and are as fast alone as the
# 30000 (~1 ms) used before; with one busy process beside the run, a two-thread step took
# ~2.6 ms with 10000, ~4.1 ms with 30000 and ~1.65 ms passive (median of four runs each),
# because a worker that spins steals the core of any other job. Scene.run now runs most
# steps in bursts (rockfill.dem.kernels.step.slab_bursts): one launch, hence one wake-up,
# per burst, the threads meeting at spin barriers of their own between steps, so the passive
# default costs little there.
_SPIN = os.environ.get("ROCKFILL_OMP_SPIN", "0") == "1"
#: environment variables rockfill set itself (removed by :func:`child_env`)
SET_HERE: dict = {}
if not os.environ.get("NUMBA_THREADING_LAYER"):
    wanted = dict(OMP_WAIT_POLICY="ACTIVE", GOMP_SPINCOUNT="10000") if _SPIN else dict(OMP_WAIT_POLICY="PASSIVE")
    if not any(k in os.environ for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")):
        for k, v in wanted.items():
            os.environ[k] = v
            SET_HERE[k] = v
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
    numba.config.THREADING_LAYER = "default"


def child_env() -> dict:
    """``os.environ`` without the variables rockfill set for its own OpenMP workers.

    For other programs started from a rockfill process (YADE in the benchmarks), so that
    they run with their own defaults, not with rockfill's wait policy.
    """
    env = dict(os.environ)
    for k, v in SET_HERE.items():
        if env.get(k) == v:
            del env[k]
    return env

# fastmath stays off: it would let LLVM drop the NaN checks the run relies on to stop
# an unstable simulation, and reorder sums between builds.
_BASE = dict(cache=CACHE, nogil=True, fastmath=False, error_model="numpy")


def kernel(fn):
    """Serial entry kernel (``njit(cache=True)``)."""
    return numba.njit(**_BASE)(fn)


def pkernel(fn):
    """Parallel entry kernel (``njit(parallel=True, cache=True)``)."""
    return numba.njit(parallel=True, **_BASE)(fn)


def shared(fn):
    """Compiled body called by a serial and a parallel entry kernel (``njit(cache=True)``, not inlined).

    The loop of a ``prange`` is one call of such a body per slab or group of chunks: numba's
    parfor pass then analyses a few lines instead of the whole inlined force law, and the
    serial and parallel entries share one compilation of the body. Cold compilation of the
    three parallel step kernels (pairs, bonds, leapfrog) took 22-25 s each when their
    bodies were inlined (measured on a 2.0 GHz Xeon). The body takes its arrays once per
    call (once per slab a step), so the call costs nothing measurable.
    """
    return numba.njit(**_BASE)(fn)


def serial_twin(parallel_kernel, name: str):
    """Serial kernel compiled from the source of a :func:`pkernel` (``prange`` is ``range`` there).

    For the one-thread path: the same loops in the same order, so results are
    bit-identical, without a parallel launch. The twin is a copy of the Python function
    under its own name, because numba names its cache files after the function: the two
    compilations must not share one.
    """
    fn = parallel_kernel.py_func
    twin = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    twin.__qualname__ = name
    twin.__module__ = fn.__module__
    twin.__doc__ = f"One-thread twin of :func:`{fn.__name__}` (same source, no parallel launch)."
    return kernel(twin)


def ufunc(signatures):
    """Decorator: a NumPy ufunc compiled for ``signatures`` (``numba.vectorize``, cached)."""
    return numba.vectorize(signatures, cache=CACHE, nopython=True)


def inline(fn):
    """Helper inlined into the kernels that call it."""
    return numba.njit(inline="always", **_BASE)(fn)


OVERLOAD_OPTIONS = dict(_BASE)
