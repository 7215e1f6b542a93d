"""One case's samples of plain floats (the node's, the offline replay's) are checked without
numpy (inputs.chassis_code, boom_code): the same health codes as the batch form for every edge
value, and a one-case controller fed floats gives the outputs of one fed (1,) arrays, on the
compiled kernels as on the numpy path."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample
from boom_roll_controller import compiled, inputs
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams

EDGES = (0.0, -0.0, 0.1, -0.59, 0.6, 0.61, 0.2, -0.21, 2.0, -2.01, 2.99, 3.0, 3.01, -1.0, -1.01,
         math.nan, math.inf, -math.inf)


def test_chassis_code_is_the_batch_forms_for_every_edge_value() -> None:
    cases = list(itertools.product(EDGES, EDGES, (True, False)))
    roll, rate, valid = (np.array(c) for c in zip(*cases, strict=True))
    batch = inputs.chassis_codes(roll, rate, valid)
    one = [inputs.chassis_code(*c) for c in cases]
    assert one == batch.tolist()
    assert set(one) == {int(h) for h in (inputs.Health.OK, inputs.Health.FLAGGED,
                                         inputs.Health.NOT_FINITE, inputs.Health.OUT_OF_RANGE)}


@pytest.mark.parametrize('seed', range(3))
def test_boom_code_is_the_batch_forms_for_every_edge_value(seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.choice(np.array(EDGES), (4000, 6))
    flags = rng.random((4000, 2)) < 0.9
    batch = inputs.boom_codes(values[:, 0], values[:, 1], tuple(values[:, 2:].T), flags[:, 0], flags[:, 1])
    one = [inputs.boom_code(float(v[0]), float(v[1]), tuple(float(x) for x in v[2:]), bool(f[0]), bool(f[1]))
           for v, f in zip(values, flags, strict=True)]
    assert [r for r, _ in one] == batch[0].tolist()
    assert [c for _, c in one] == batch[1].tolist()
    assert len(set(batch[1].tolist())) == 4


def _feed(plain: bool) -> list[np.ndarray]:
    """A one-case style 5 and wing controller through 6 s of samples with bad values, a
    flagged and a backwards one; its outputs. `plain`: floats and bools, else (1,) arrays."""
    ctl = Controller(ControllerParams(style='5', wing_trigger=True))

    def v(x: float) -> float | np.ndarray:
        return x if plain else np.array([x])

    bad = {150: math.nan, 151: 0.3, 152: math.inf}
    out = []
    for k in range(1, 601):
        t = k * 0.01
        roll = bad.get(k, 0.02 * math.sin(1.6 * t))
        ext = 0.2 + (0.09 * (t - 2.0) if 2.0 < t < 3.0 else 0.0)
        ctl.on_boom(BoomSample(stamp=t if k != 300 else t - 0.5, roll=v(roll), roll_rate=v(math.nan),
                               left_cylinder_extension=v(ext if k != 400 else 5.0),
                               right_cylinder_extension=v(0.2), left_cylinder_rate=v(math.nan),
                               right_cylinder_rate=v(math.nan), roll_valid=True if plain else np.array([True]),
                               cylinders_valid=(k != 410) if plain else np.array([k != 410])))
        if k % 10 == 0:
            ctl.on_chassis(ChassisSample(stamp=t, roll=v(0.05 * math.sin(1.1 * t) if k != 200 else 0.7),
                                         roll_rate=v(math.nan), pitch=0.0, yaw_rate=0.0, speed=5.0,
                                         source=ChassisSource.GPS,
                                         valid=(k != 250) if plain else np.array([k != 250])))
            ctl.on_heights(HeightsSample(stamp=t, names=('L2', 'R2'), positions=np.array([12.0, -12.0]),
                                         heights=np.array([1.0, 1.1 if k != 330 else math.inf]),
                                         valid=np.ones(2, bool), target_height=1.0 if k != 340 else 25.0))
        if k % 2 == 0:
            o = ctl.step(t)
            out += [o.current, o.damping_rate, o.mode, o.failsafe, o.messages_rejected, o.trigger_count,
                    np.array(o.failsafe_reason)]
    return out


def test_a_case_of_plain_floats_runs_as_one_of_arrays() -> None:
    plain, arrays = _feed(True), _feed(False)
    assert len(plain) == len(arrays)
    for a, b in zip(plain, arrays, strict=True):
        np.testing.assert_array_equal(a, b)
    assert plain[-3][0] >= 6  # the bad samples were counted
    assert (np.array(plain[1::7]) > 5e3).any()  # and the triggers fired


@pytest.mark.skipif(not compiled.available(), reason='numba does not import here')
def test_plain_floats_on_the_compiled_kernels_give_the_numpy_paths_outputs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(compiled.ENV_VAR, 'numpy')
    reference = _feed(False)
    monkeypatch.setenv(compiled.ENV_VAR, 'compiled')
    got = _feed(True)
    for a, b in zip(reference, got, strict=True):
        assert np.asarray(a).tobytes() == np.asarray(b).tobytes()


def test_the_shared_codes_are_read_only() -> None:
    ctl = Controller(ControllerParams(style='5'))
    ctl.on_chassis(ChassisSample(stamp=0.1, roll=0.01, roll_rate=math.nan, pitch=0.0, yaw_rate=0.0,
                                 speed=5.0, source=ChassisSource.GPS, valid=True))
    code = ctl.state.arrival.code[int(inputs.Input.CHASSIS)]
    assert code.tolist() == [int(inputs.Health.OK)]
    with pytest.raises(ValueError, match='read-only'):
        code[0] = 1
