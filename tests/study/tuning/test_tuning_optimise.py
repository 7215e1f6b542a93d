"""Batched Nelder-Mead: same answer as one start at a time, evaluated in shared rounds."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from boom_roll_study.tuning.optimise import initial_simplex, minimise_batched

CENTRE = np.array([0.3, 0.7, 0.55])


def _f(x: np.ndarray) -> float:
    return float(np.sum((x - CENTRE) ** 2 * np.array([1.0, 3.0, 0.5])))


def test_batched_equals_sequential_and_shares_rounds():
    starts = [np.array([0.9, 0.1, 0.2]), np.array([0.1, 0.2, 0.9]), np.array([0.5, 0.5, 0.5])]
    sizes = []

    def many(xs):
        sizes.append(len(xs))
        return [_f(x) for x in xs]

    got = minimise_batched(many, starts, max_evals=120)
    for s, r in zip(starts, got):
        alone = minimize(_f, s, method='Nelder-Mead', bounds=[(0, 1)] * 3,
                         options={'maxfev': 120, 'xatol': 0.01, 'fatol': 1e-3,
                                  'initial_simplex': initial_simplex(s, 0.1)})
        assert r.fun == pytest.approx(alone.fun, rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(r.x, alone.x)
        assert r.fun < 1e-3
        assert len(r.history) == r.nfev <= 120
    assert max(sizes) == len(starts)
    assert sum(sizes) == sum(r.nfev for r in got)


def test_bounds_are_kept():
    got = minimise_batched(lambda xs: [float(np.sum(x)) for x in xs], [np.array([0.5, 0.5])], 80)
    assert all(np.all((x >= 0) & (x <= 1)) for x, _ in got[0].history)
    assert got[0].fun == pytest.approx(0.0, abs=0.02)


def test_initial_simplex_steps_inward():
    s = initial_simplex(np.array([0.0, 1.0, 0.5]), 0.1)
    np.testing.assert_allclose(s, [[0, 1, 0.5], [0.1, 1, 0.5], [0, 0.9, 0.5], [0, 1, 0.6]])


def test_error_in_the_evaluation_reaches_the_caller():
    calls = []

    def many(xs):
        calls.append(len(xs))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return [_f(x) for x in xs]

    with pytest.raises(KeyboardInterrupt):
        minimise_batched(many, [np.array([0.2, 0.2, 0.2]), np.array([0.8, 0.8, 0.8])], 50)
    assert len(calls) == 3


@pytest.mark.parametrize('objectives,origins,expected', [
    ([0.9, 0.75119, 0.75120], ['sample', 'optimiser', 'study'], 2),   # tie: the study's
    ([0.9, 0.70, 0.75], ['sample', 'optimiser', 'study'], 1),         # clearly better: tuned
    ([0.9, 0.70, 0.75], ['sample', 'optimiser', 'sample'], 1),
])
def test_chosen_point_prefers_a_study_setting_only_on_a_tie(objectives, origins, expected):
    from boom_roll_controller.params import ControllerParams
    from boom_roll_study.tuning.design import Setting
    from boom_roll_study.tuning.study import Point, choose
    from boom_roll_study.tuning.suites import Scores

    pts = [Point(Setting('5', (0.0,) * 5), ControllerParams(style='5'), Scores(j, 0.0, ()), o)
           for j, o in zip(objectives, origins)]
    assert choose(pts, np.array(objectives)) == expected
