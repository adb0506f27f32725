"""Elementwise math and 3×3 eigen-decompositions that give the same bits on every x86-64 CPU.

A seeded run must be the same run on any machine. NumPy does not promise that: on CPUs with
AVX-512 it evaluates ``exp``, ``log``, ``log1p``, ``power`` (``x ** 3`` included) and ``cbrt``
with its own SIMD routines, elsewhere with the C library, and the two differ in the last bit;
``numpy.linalg.eigh``, ``@`` and ``numpy.linalg.norm`` of a vector go to OpenBLAS, whose kernels
are chosen per CPU and round differently. One ulp in a mass or a strength is enough: a particle
then breaks a step earlier and the run goes its own way (measured: the quick oedometer ends
with 144, 145 or 139 particles on one machine with NumPy's AVX-512 routines on, off, or
OpenBLAS's Haswell kernels). Everything that feeds the state of a run goes through here:

* :func:`cube` — ``x·x·x`` (two IEEE products, no ``pow``);
* :func:`power`, :func:`exp`, :func:`log1p`, :func:`cbrt` — NumPy ufuncs compiled by numba that
  call the C library (glibc picks one implementation for every CPU with FMA);
* :func:`eigh_sym3` — cyclic Jacobi on symmetric 3×3 matrices, in place of LAPACK;
* :func:`dot3`, :func:`norm3` — in Python floats.
"""

from __future__ import annotations

import math

import numpy as np

from rockfill.dem.kernels._jit import kernel, ufunc


def cube(x):
    """``x³`` elementwise as ``x·x·x``."""
    x = np.asarray(x, dtype=float)
    return x * x * x


@ufunc(["float64(float64, float64)"])
def power(x, y):
    """``x ** y`` elementwise (C library ``pow``); broadcasts like a NumPy ufunc."""
    return math.pow(x, y)


@ufunc(["float64(float64)"])
def exp(x):
    """``e ** x`` elementwise (C library ``exp``)."""
    return math.exp(x)


@ufunc(["float64(float64)"])
def log1p(x):
    """``ln(1 + x)`` elementwise (C library ``log1p``)."""
    return math.log1p(x)


@ufunc(["float64(float64)"])
def cbrt(x):
    """Real cube root elementwise (C library ``cbrt``)."""
    return np.cbrt(x)


def dot3(a, b) -> float:
    """``a·b`` of two 3-vectors, summed left to right in Python floats."""
    return float(a[0]) * float(b[0]) + float(a[1]) * float(b[1]) + float(a[2]) * float(b[2])


def norm3(a) -> float:
    """Euclidean length of a 3-vector."""
    return math.sqrt(dot3(a, a))


@kernel
def _jacobi3(a, w, v):
    # a: (n, 3, 3) symmetric (only the upper triangle is read); w: (n, 3); v: (n, 3, 3)
    m = np.empty((3, 3))
    for k in range(a.shape[0]):
        # scaled by a power of two (exact) to |a_ij| <= 1: the squares below neither
        # overflow nor underflow
        amax = 0.0
        for r in range(3):
            for c in range(r, 3):
                amax = max(amax, abs(a[k, r, c]))
        sc = math.ldexp(1.0, -math.frexp(amax)[1]) if 0.0 < amax < math.inf else 1.0
        for r in range(3):
            for c in range(3):
                m[r, c] = sc * a[k, min(r, c), max(r, c)]
                v[k, r, c] = 1.0 if r == c else 0.0
        for _sweep in range(60):
            off = m[0, 1] * m[0, 1] + m[0, 2] * m[0, 2] + m[1, 2] * m[1, 2]
            diag = m[0, 0] * m[0, 0] + m[1, 1] * m[1, 1] + m[2, 2] * m[2, 2]
            if not off > 1e-36 * diag:  # also stops on 0/0 and NaN
                break
            for p, q in ((0, 1), (0, 2), (1, 2)):
                apq = m[p, q]
                if apq == 0.0:
                    continue
                theta = (m[q, q] - m[p, p]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                m[p, p] -= t * apq
                m[q, q] += t * apq
                m[p, q] = 0.0
                m[q, p] = 0.0
                r = 3 - p - q
                arp = m[r, p]
                arq = m[r, q]
                m[r, p] = c * arp - s * arq
                m[p, r] = m[r, p]
                m[r, q] = s * arp + c * arq
                m[q, r] = m[r, q]
                for i in range(3):
                    vip = v[k, i, p]
                    viq = v[k, i, q]
                    v[k, i, p] = c * vip - s * viq
                    v[k, i, q] = s * vip + c * viq
        # ascending, eigenvectors as columns (numpy.linalg.eigh's layout)
        d0, d1, d2 = m[0, 0], m[1, 1], m[2, 2]
        o0, o1, o2 = 0, 1, 2
        if d1 < d0:
            d0, d1, o0, o1 = d1, d0, o1, o0
        if d2 < d1:
            d1, d2, o1, o2 = d2, d1, o2, o1
        if d1 < d0:
            d0, d1, o0, o1 = d1, d0, o1, o0
        w[k, 0] = d0 / sc
        w[k, 1] = d1 / sc
        w[k, 2] = d2 / sc
        for i in range(3):
            x0, x1, x2 = v[k, i, o0], v[k, i, o1], v[k, i, o2]
            v[k, i, 0] = x0
            v[k, i, 1] = x1
            v[k, i, 2] = x2


def eigh_sym3(a):
    """Eigenvalues (ascending) and unit eigenvectors (columns) of symmetric 3×3 matrices.

    The layout of ``numpy.linalg.eigh`` for ``a`` of shape ``(3, 3)`` or ``(n, 3, 3)`` (upper
    triangle read), by cyclic Jacobi rotations to an off-diagonal below 1e-18 of the diagonal
    (relative): eigenvalues as accurate as LAPACK's, the same bits on every CPU. The sign of an
    eigenvector, and the basis of a repeated eigenvalue's eigenspace, are arbitrary.
    """
    a = np.ascontiguousarray(a, dtype=float)
    single = a.ndim == 2
    a3 = a.reshape(-1, 3, 3)
    w = np.empty((a3.shape[0], 3))
    v = np.empty((a3.shape[0], 3, 3))
    _jacobi3(a3, w, v)
    return (w[0], v[0]) if single else (w, v)
