"""CPU-independent math (rockfill.dem.portable): what it computes, and that it is the C library's."""

import math

import numpy as np
import pytest

from rockfill.dem.portable import cbrt, cube, dot3, eigh_sym3, exp, log1p, norm3, power


def _sym(n, seed):
    a = np.random.default_rng(seed).normal(size=(n, 3, 3))
    return a + np.swapaxes(a, 1, 2)


def test_eigh_matches_lapack_and_reconstructs():
    a = _sym(2000, 1)
    w, v = eigh_sym3(a)
    w0, _ = np.linalg.eigh(a)
    scale = np.abs(w0).max(axis=1, keepdims=True)
    assert np.all(np.abs(w - w0) <= 4e-15 * scale)
    assert np.all(np.diff(w, axis=1) >= 0)  # ascending, as numpy.linalg.eigh
    np.testing.assert_allclose(np.einsum("nji,njk->nik", v, v), np.broadcast_to(np.eye(3), a.shape), atol=4e-15)
    back = np.einsum("nij,nj,nkj->nik", v, w, v)
    assert np.all(np.abs(back - a) <= 1e-14 * scale[:, :, None])


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1.0, 1e150, 1e300])
def test_eigh_any_magnitude(scale):
    # the squares of 1e±300 over- and underflow: the kernel scales by a power of two first
    a = _sym(50, 2) * scale
    w, _ = eigh_sym3(a)
    w0, _ = np.linalg.eigh(a)
    np.testing.assert_allclose(w, w0, rtol=1e-13, atol=1e-13 * scale)


def test_eigh_special_matrices():
    w, v = eigh_sym3(np.zeros((3, 3)))
    assert np.all(w == 0) and np.all(v == np.eye(3))
    w, v = eigh_sym3(np.diag([3.0, -1.0, 2.0]))
    assert np.all(w == [-1.0, 2.0, 3.0])
    assert np.all(np.abs(v) == np.eye(3)[:, [1, 2, 0]])
    # a repeated eigenvalue: any orthonormal basis of its plane
    c, s = math.cos(0.3), math.sin(0.3)
    r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    w, v = eigh_sym3(r @ np.diag([1.0, 1.0, 5.0]) @ r.T)
    np.testing.assert_allclose(w, [1.0, 1.0, 5.0], rtol=1e-15)
    assert abs(abs(v[2, 2]) - 1.0) < 1e-15
    w, _ = eigh_sym3(np.full((3, 3), np.nan))
    assert np.all(np.isnan(w))


def test_elementwise_functions_are_the_c_librarys():
    # bit for bit Python's math module (the C library): NumPy's own AVX-512 routines are not used
    x = np.random.default_rng(3).uniform(1e-4, 3.0, 500)
    y = np.random.default_rng(4).uniform(-3.0, 3.0, 500)
    assert np.array_equal(power(x, y), [math.pow(a, b) for a, b in zip(x, y)])
    assert np.array_equal(exp(-x), [math.exp(-a) for a in x])
    assert np.array_equal(log1p(-x / 4), [math.log1p(-a / 4) for a in x])
    assert np.array_equal(cbrt(x), [math.cbrt(a) for a in x])
    np.testing.assert_allclose(cube(cbrt(x)), x, rtol=3e-16 * 6)
    assert np.array_equal(cube(x), x * x * x)
    assert power(2.0, 3.0) == 8.0 and np.shape(power(x, 0.5)) == x.shape


def test_vector_helpers():
    a, b = [1.0, 2.0, 3.0], np.array([4.0, -5.0, 6.0])
    assert dot3(a, b) == 12.0 and isinstance(dot3(a, b), float)
    assert norm3([3.0, 4.0, 12.0]) == 13.0
