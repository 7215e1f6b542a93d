"""The compiled plant against the numpy reference, and how a Simulation picks its path."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from boom_roll_sim import compiled_plant
from boom_roll_sim.errors import SimulationError
from boom_roll_sim.machine import load_machine
from boom_roll_sim.model import N_STATE, STATE_NAMES
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

needs_numba = pytest.mark.skipif(not compiled_plant.available(), reason='numba does not import here')

# every nonlinear term on: Bouc-Wen MR damper, LuGre friction, wing flex, the cab, the stops,
# the centring preload
ALL_ON = load_machine('30m').replace(mr_model='bouc_wen', friction_model='lugre', wing_flex_enabled=True,
                                     cab_enabled=True, centering_preload=3000.0)
KINDS = ('wing_raise', 'sine_3.5deg_4s', 'step_5deg', 'release_5deg', 'ramp', 'terrain_medium',
         'terrain_medium_plane', 'drive_file')


def _scenario(name: str, tmp_path) -> str:
    if name != 'drive_file':
        return name
    f = tmp_path / 'drive.csv'
    f.write_text('t,chassis_roll_deg\n' + ''.join(
        f'{0.1 * i:.1f},{3.0 * np.sin(0.17 * i) + np.sin(0.53 * i):.4f}\n' for i in range(320)))
    return f'drive_file:{f}'


def _run(m, name: str, seeds: list[int], plant: str, duration: float = 30.0) -> np.ndarray:
    n = len(seeds)
    sim = Simulation(m, load_scenario(name, m), seed=seeds, n_cases=n, plant=plant)
    assert sim.backend == plant
    out = []
    for k in range(1, round(duration / 0.02) + 1):
        cur = 1.0 + np.sin(0.07 * k + np.array(seeds))  # through the whole MR table
        sim.advance(k * 0.02, float(cur[0]) if n == 1 else cur)
        out.append(sim.state())
    return np.stack(out)  # (steps, N_STATE, n)


def _assert_close(ref: np.ndarray, got: np.ndarray) -> None:
    # relative to each state's own range over the run (a state crossing zero has no scale of
    # its own at the crossing)
    scale = np.maximum(np.max(np.abs(ref), axis=0, keepdims=True), 1e-12)
    err = np.abs(got - ref) / scale
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= 1e-9, f'{STATE_NAMES[worst[1]]} at step {worst[0]}: relative error {err.max():.3g}'


@needs_numba
@pytest.mark.slow
@pytest.mark.parametrize('name', KINDS)
def test_compiled_equals_numpy_over_30_s_every_term_on(name, tmp_path):
    scen = _scenario(name, tmp_path)
    got = _run(ALL_ON, scen, [0, 1], 'compiled')
    # the reference: numpy's one-case path, case by case (the batch path is checked below; the
    # two numpy paths themselves differ by rounding)
    ref = np.concatenate([_run(ALL_ON, scen, [j], 'numpy') for j in (0, 1)], axis=2)
    _assert_close(ref, got)


@needs_numba
@pytest.mark.slow
@pytest.mark.parametrize('variant', [{}, dict(mr_model='bingham', friction_model='tanh'),
                                     dict(mr_model='linear', wing_flex_enabled=False, cab_enabled=False)])
def test_compiled_equals_the_numpy_batch_path(variant):
    m = ALL_ON.replace(**variant)
    seeds = [0, 1, 2]
    _assert_close(_run(m, 'sine_3.5deg_4s', seeds, 'numpy', 10.0), _run(m, 'sine_3.5deg_4s', seeds, 'compiled', 10.0))


def test_the_environment_variable_picks_the_path(monkeypatch):
    m = load_machine('30m')
    monkeypatch.setenv(compiled_plant.ENV_VAR, 'numpy')
    assert Simulation(m, load_scenario('wing_raise', m)).backend == 'numpy'
    monkeypatch.setenv(compiled_plant.ENV_VAR, 'fortran')
    with pytest.raises(SimulationError, match=r"\$BOOM_ROLL_PLANT = 'fortran' must be one of numpy, compiled, auto"):
        Simulation(m, load_scenario('wing_raise', m))
    with pytest.raises(SimulationError, match=r"plant = 'gpu' must be one of numpy, compiled, auto"):
        Simulation(m, load_scenario('wing_raise', m), plant='gpu')


def test_without_numba_auto_runs_numpy_and_says_so_once(monkeypatch):
    monkeypatch.setattr(compiled_plant, 'numba', None)
    monkeypatch.setattr(compiled_plant, '_warned', False)
    with pytest.warns(RuntimeWarning, match='numba does not import: the plant runs on the numpy path'):
        assert compiled_plant.resolve_backend('auto') == 'numpy'
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert compiled_plant.resolve_backend('auto') == 'numpy'  # said once only
    with pytest.raises(SimulationError, match='plant = compiled needs numba'):
        compiled_plant.resolve_backend('compiled')


@needs_numba
def test_the_kernel_is_keyed_by_the_physics_sources():
    # numba's cache key hashes the kernel's closure cells: the sources' stamp is one of them
    from boom_roll_common import suspension
    from boom_roll_common.backends import source_stamp
    from boom_roll_sim import plant_rhs

    cells = [c.cell_contents for c in compiled_plant.rk4_kernel().py_func.__closure__]
    assert source_stamp([suspension, plant_rhs]) in cells


@needs_numba
def test_one_case_and_a_batch_step_alike():
    m = ALL_ON
    one = _run(m, 'ramp', [0], 'compiled', 4.0)
    many = _run(m, 'ramp', [0, 1, 2], 'compiled', 4.0)
    assert one.shape == (200, N_STATE, 1)
    np.testing.assert_array_equal(one[:, :, 0], many[:, :, 0])  # the same case, alone or in a batch
