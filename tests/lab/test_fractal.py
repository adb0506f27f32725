"""Fractal range of a crushed population (rockfill.lab.fractal.developed_size_range)."""

import numpy as np
import pytest

from rockfill.errors import InputError
from rockfill.lab.fractal import developed_size_range, fractal_dimension_count


def crushed_population(D, d_lo, top, n, tail, seed):
    """N_cum ∝ d^-D above d_lo (a Pareto law, some particles above ``top``, as the unbroken
    ones of a crushed sample), an undeveloped tail (few particles) below d_lo."""
    rng = np.random.default_rng(seed)
    d = d_lo * rng.random(n) ** (-1.0 / D)
    return np.concatenate([d, rng.uniform(0.3 * d_lo, d_lo, tail)])


@pytest.mark.parametrize("D", [2.0, 2.5, 2.8])
def test_developed_range_recovers_the_fractal_part(D):
    d = crushed_population(D, 0.5e-3, 2.0e-3, 30_000, 2_000, seed=int(10 * D))
    lo, hi = developed_size_range(d, top=2.0e-3)
    assert hi == 2.0e-3
    # the lower edge is the class edge at or just above d_lo (classes of 2^(1/3))
    assert 0.5e-3 * (1 - 1e-9) <= lo < 0.5e-3 * 2 ** (1 / 3)
    assert fractal_dimension_count(d, d_range=(lo, hi)).D == pytest.approx(D, abs=0.1)
    # the whole population, tail included, reads a lower D
    assert fractal_dimension_count(d, d_range=(0.3 * 0.5e-3, 2.0e-3)).D < D - 0.15


def test_particles_at_or_above_top_are_left_out():
    d = crushed_population(2.5, 0.5e-3, 2.0e-3, 20_000, 500, seed=3)
    with_big = np.concatenate([d, np.full(5_000, 2.5e-3)])
    assert developed_size_range(with_big, top=2.0e-3) == developed_size_range(d, top=2.0e-3)


def test_bad_input():
    with pytest.raises(InputError, match="top"):
        developed_size_range([1e-3, 2e-3], top=-1.0)
    with pytest.raises(InputError, match="ratio"):
        developed_size_range([1e-3, 2e-3], top=3e-3, ratio=1.0)
    with pytest.raises(InputError, match="fewer than 2"):
        developed_size_range([1e-3, 2e-3], top=1.5e-3)
