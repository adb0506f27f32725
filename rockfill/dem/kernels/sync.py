"""Atomics and a spin barrier for kernels whose threads stay together over many steps.

A ``prange`` ends with OpenMP's join, and with the passive wait policy the workers then
sleep: waking them again costs ~60-100 µs a launch on the KVM guests measured, and a core
that slept runs the next slab ~20 % slower (cold caches). A kernel that runs a burst of
steps (:func:`rockfill.dem.kernels.step.slab_bursts`) keeps its threads inside one
``prange`` and separates the phases of a step by :func:`barrier`, which spins (with the
CPU's ``pause``) about as long as two running threads wait for each other, then yields and
then sleeps between looks, so that a thread whose partner lost its core to another job
does not keep that core from it.

Numba has no atomics on the CPU target; these are LLVM atomic instructions emitted by
``numba.extending.intrinsic`` on elements of a 1-D int64 array (``sync``, see
:func:`new_sync`). Each counter sits on its own cache line.

A barrier is only correct when every ``prange`` iteration runs on its own thread, which
OpenMP's static schedule gives when the iteration count is at most the thread count. As a
guard, :func:`rendezvous` waits a bounded time for all of them to arrive and otherwise
marks the burst aborted, so that a caller falls back to one launch per step instead of
hanging.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import platform
import sys

import numpy as np
from llvmlite import binding as llvm_binding
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from rockfill.dem.kernels._jit import inline

#: int64 slots of a sync array, one cache line (8 slots) apart
ARRIVE = 0
COUNT = 8
GENERATION = 16
STOP = 24
SLEEPERS = 32
SPINS = 40  # this burst's pause rounds before a waiter gives its core away (new_sync)
SYNC_SIZE = 48

#: ``pause`` rounds before a waiting thread gives its core away (~27 ns each here: about the
#: 0.1 ms a thread waits at a barrier when both run, one slab finishing before the other)
SPIN_PAUSES = 4000
#: ``sched_yield`` rounds after the pauses, before the thread sleeps
YIELDS = 20
#: a barrier's waiter then sleeps on a futex until the last thread arrives (Linux; elsewhere
#: it sleeps this long between looks [µs]): the other thread lost its core to another job on
#: the machine, and a waiter that kept spinning would keep the core from it
SLEEP_US = 50
#: sleeping rounds after which :func:`rendezvous` gives up (~1-2 s)
RENDEZVOUS_SLEEPS = 7_000
_ABORTED = np.int64(-(1 << 40))

_MACHINE = platform.machine().lower()
_X86 = _MACHINE in ("x86_64", "amd64", "i386", "i686")
#: Linux's futex system call number (``SYS_futex``) on this machine, or None
_SYS_FUTEX = {"x86_64": 202, "amd64": 202, "aarch64": 98, "arm64": 98}.get(_MACHINE) if sys.platform.startswith(
    "linux") else None
_FUTEX_WAIT_PRIVATE, _FUTEX_WAKE_PRIVATE = 128, 129
_POSIX = False
if os.name == "posix":
    _libc_name = ctypes.util.find_library("c")
    try:
        _libc = ctypes.CDLL(_libc_name) if _libc_name else ctypes.CDLL(None)
        # registered for LLVM's linker, so that cached kernels find them at load time too
        for _name in ("sched_yield", "usleep") + (("syscall",) if _SYS_FUTEX else ()):
            llvm_binding.add_symbol(_name, ctypes.cast(getattr(_libc, _name), ctypes.c_void_p).value)
        _POSIX = True
    except (OSError, AttributeError):
        _POSIX = False
_FUTEX = _POSIX and _SYS_FUTEX is not None


def new_sync(nthreads: int = 1) -> np.ndarray:
    """A zeroed sync array for one burst kernel call on ``nthreads`` threads.

    Its waiters spin :data:`SPIN_PAUSES` rounds before they give the core away, or none when
    the threads outnumber the cores this process may run on: then a waiter spins on a core
    that a thread of its own burst needs (libgomp throttles its spinning the same way).
    """
    s = np.zeros(SYNC_SIZE, np.int64)
    s[SPINS] = SPIN_PAUSES if nthreads <= usable_cores() else 0
    return s


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _element(context, builder, aryty, ary, idx):
    a = context.make_array(aryty)(context, builder, ary)
    return cgutils.get_item_pointer(context, builder, aryty, a, [idx])


@intrinsic
def atomic_add(typingctx, ary, idx, val):
    """``ary[idx] += val`` atomically (sequentially consistent); returns the old value."""
    sig = types.int64(ary, idx, val)

    def codegen(context, builder, sig, args):
        ptr = _element(context, builder, sig.args[0], args[0], args[1])
        v = context.cast(builder, args[2], sig.args[2], types.int64)
        return builder.atomic_rmw("add", ptr, v, "seq_cst")

    return sig, codegen


@intrinsic
def atomic_cas(typingctx, ary, idx, expected, new):
    """Set ``ary[idx] = new`` if it holds ``expected`` (atomically); returns whether it did."""
    sig = types.boolean(ary, idx, expected, new)

    def codegen(context, builder, sig, args):
        ptr = _element(context, builder, sig.args[0], args[0], args[1])
        e = context.cast(builder, args[2], sig.args[2], types.int64)
        n = context.cast(builder, args[3], sig.args[3], types.int64)
        res = builder.cmpxchg(ptr, e, n, "seq_cst", "seq_cst")
        return builder.extract_value(res, 1)

    return sig, codegen


@intrinsic
def load_acquire(typingctx, ary, idx):
    """``ary[idx]`` read with acquire order (never hoisted out of a wait loop)."""
    sig = types.int64(ary, idx)

    def codegen(context, builder, sig, args):
        ptr = _element(context, builder, sig.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "acquire", 8)

    return sig, codegen


@intrinsic
def store_release(typingctx, ary, idx, val):
    """``ary[idx] = val`` with release order: what this thread wrote before is seen first."""
    sig = types.void(ary, idx, val)

    def codegen(context, builder, sig, args):
        ptr = _element(context, builder, sig.args[0], args[0], args[1])
        v = context.cast(builder, args[2], sig.args[2], types.int64)
        builder.store_atomic(v, ptr, "release", 8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def cpu_relax(typingctx):
    """The CPU's spin-wait hint (``pause`` on x86; nothing elsewhere)."""
    sig = types.void()

    def codegen(context, builder, sig, args):
        if _X86:
            fn = builder.module.declare_intrinsic("llvm.x86.sse2.pause", fnty=ir.FunctionType(ir.VoidType(), []))
            builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def yield_core(typingctx):
    """``sched_yield()``: let another runnable thread have this core (nothing where unavailable)."""
    sig = types.void()

    def codegen(context, builder, sig, args):
        if _POSIX:
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(32), []), "sched_yield")
            builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def sleep_us(typingctx, us):
    """``usleep(us)``: sleep at least ``us`` microseconds (a spin round where unavailable)."""
    sig = types.void(us)

    def codegen(context, builder, sig, args):
        if _POSIX:
            i32 = ir.IntType(32)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i32]), "usleep")
            builder.call(fn, [builder.trunc(context.cast(builder, args[0], sig.args[0], types.int64), i32)])
        return context.get_dummy_value()

    return sig, codegen


def _futex(context, builder, ary_type, ary, idx, op, val):
    # syscall(SYS_futex, &ary[idx] (its low 32 bits: little-endian), op, val, NULL)
    i32, i64 = ir.IntType(32), ir.IntType(64)
    ptr = builder.bitcast(_element(context, builder, ary_type, ary, idx), i32.as_pointer())
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i64, [i64], var_arg=True), "syscall")
    builder.call(fn, [ir.Constant(i64, _SYS_FUTEX), ptr, ir.Constant(i32, op), val,
                      ir.Constant(ir.IntType(8).as_pointer(), None)])


@intrinsic
def futex_wait(typingctx, ary, idx, expected):
    """Sleep while the low 32 bits of ``ary[idx]`` equal ``expected`` (until :func:`futex_wake`; Linux).

    Returns at once if the value differs; may return early (a signal, a spurious wake-up):
    the caller looks again. Elsewhere sleeps :data:`SLEEP_US` instead.
    """
    sig = types.void(ary, idx, expected)

    def codegen(context, builder, sig, args):
        if _FUTEX:
            v = builder.trunc(context.cast(builder, args[2], sig.args[2], types.int64), ir.IntType(32))
            _futex(context, builder, sig.args[0], args[0], args[1], _FUTEX_WAIT_PRIVATE, v)
        elif _POSIX:
            i32 = ir.IntType(32)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i32]), "usleep")
            builder.call(fn, [ir.Constant(i32, SLEEP_US)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def futex_wake(typingctx, ary, idx):
    """Wake every thread sleeping in :func:`futex_wait` on ``ary[idx]`` (Linux; nothing elsewhere)."""
    sig = types.void(ary, idx)

    def codegen(context, builder, sig, args):
        if _FUTEX:
            _futex(context, builder, sig.args[0], args[0], args[1], _FUTEX_WAKE_PRIVATE,
                   ir.Constant(ir.IntType(32), 0x7FFFFFFF))
        return context.get_dummy_value()

    return sig, codegen


@inline
def _wait_round(k, spins):
    # spin while the wait is as short as the imbalance of two running threads, then give
    # the core away: first by yielding, then by sleeping between looks
    if k < spins:
        cpu_relax()
    elif k < spins + YIELDS:
        yield_core()
    else:
        sleep_us(SLEEP_US)


@inline
def barrier(sync, nthreads):
    """Wait until all ``nthreads`` threads of the burst arrived here (centralised, by generation).

    What any thread wrote before the barrier is visible to all after it.
    """
    g = load_acquire(sync, GENERATION)
    spins = sync[SPINS]
    if atomic_add(sync, COUNT, 1) == nthreads - 1:
        sync[COUNT] = 0
        # read-modify-writes (sequentially consistent): a waiter that counted itself among
        # the sleepers before this is seen here, one that did it after sees the new generation
        atomic_add(sync, GENERATION, 1)
        if atomic_add(sync, SLEEPERS, 0) > 0:
            futex_wake(sync, GENERATION)
    else:
        k = 0
        while load_acquire(sync, GENERATION) == g:
            if k < spins + YIELDS:
                _wait_round(k, spins)
                k += 1
                continue
            atomic_add(sync, SLEEPERS, 1)
            while load_acquire(sync, GENERATION) == g:
                futex_wait(sync, GENERATION, g)
            atomic_add(sync, SLEEPERS, -1)


@inline
def rendezvous(sync, nthreads):
    """All ``nthreads`` iterations running at once? True when they all arrived, False if aborted.

    An iteration that waits more than :data:`RENDEZVOUS_SLEEPS` sleeps for the others marks
    the sync array aborted (they cannot be running: the ``prange`` put two iterations on one
    thread); an iteration arriving after that sees the mark and returns False too.
    """
    n = atomic_add(sync, ARRIVE, 1) + 1
    if n <= 0:
        return False
    spins = sync[SPINS]
    k = 0
    while True:
        seen = load_acquire(sync, ARRIVE)
        if seen >= nthreads:
            return True
        if seen < 0:
            return False
        if k >= spins + YIELDS + RENDEZVOUS_SLEEPS:
            if atomic_cas(sync, ARRIVE, seen, _ABORTED):
                return False
        _wait_round(k, spins)
        k += 1


def aborted(sync: np.ndarray) -> bool:
    """Whether the burst that used ``sync`` gave up at its :func:`rendezvous`."""
    return bool(sync[ARRIVE] < 0)
