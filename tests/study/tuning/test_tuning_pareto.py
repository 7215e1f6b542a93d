"""The Pareto front on constructed sets."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_study.tuning.pareto import pareto_front, plot_front


@pytest.mark.parametrize('points,front', [
    # a clear staircase (0, 1, 2) with dominated points above it (3, 4)
    ([[0.6, 0.05], [0.8, 0.01], [1.0, 0.0], [0.9, 0.05], [1.1, 0.02]], [0, 1, 2]),
    # equal in one objective, worse in the other: dominated
    ([[0.5, 0.1], [0.5, 0.2], [0.7, 0.1]], [0]),
    # an exact duplicate keeps only the first
    ([[0.9, 0.03], [0.9, 0.03], [0.95, 0.01]], [0, 2]),
    # NaN rows are never on the front and dominate nothing
    ([[math.nan, 0.0], [0.8, 0.02], [0.7, math.nan]], [1]),
    # one point
    ([[1.0, 0.0]], [0]),
])
def test_front(points, front):
    assert list(pareto_front(points)) == front


def test_front_against_brute_force_on_random_sets():
    rng = np.random.default_rng(4)
    for _ in range(20):
        p = rng.random((40, 2)).round(2)
        got = set(pareto_front(p).tolist())
        for i in range(len(p)):
            dominated = any(np.all(p[j] <= p[i]) and np.any(p[j] < p[i]) for j in range(len(p)))
            first_copy = all(not np.array_equal(p[j], p[i]) for j in range(i))
            assert (i in got) == (not dominated and first_copy)


def test_front_is_sorted_by_the_first_objective():
    p = [[1.0, 0.0], [0.6, 0.05], [0.8, 0.01]]
    assert list(pareto_front(p)) == [1, 2, 0]


def test_bad_shape_is_refused():
    with pytest.raises(ValueError, match=r'2-D array \(n, k\), got shape \(3,\)'):
        pareto_front([1.0, 2.0, 3.0])


def test_plot_writes_a_png(tmp_path):
    p = np.array([[0.6, 0.05], [0.8, 0.01], [1.0, 0.0], [0.9, 0.05]])
    out = tmp_path / 'front.png'
    plot_front(out, p, [0, 1, 2], ['sample', 'sample', 'optimiser', 'sample'],
               {'constant 0 A': (1.0, 0.0)}, (0.8, 0.01), 0.05, 'test')
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
