"""Controller.on_sample: one entry for every sensor sample, dispatched by type."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from boom_roll_common.samples import ChassisSample
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import InputShapeError
from boom_roll_controller.params import ControllerParams
from support import synthetic as syn


@dataclasses.dataclass(frozen=True)
class TaggedChassis(ChassisSample):
    tag: str = 'x'


def _samples(t: float) -> list:
    return [syn.boom(t, roll=0.01 * t), syn.chassis(t, roll=0.02 * t), syn.heights(t, (1.1, 1.0, 1.0, 0.9))]


def test_on_sample_equals_the_typed_methods() -> None:
    p = ControllerParams(style='6', wing_trigger=True)
    a, b = Controller(p), Controller(p)
    for k in range(1, 60):
        t = k * 0.1
        for s in _samples(t):
            a.on_sample(s)
        b.on_boom(_samples(t)[0])
        b.on_chassis(_samples(t)[1])
        b.on_heights(_samples(t)[2])
        oa, ob = a.step(t), b.step(t)
        assert np.array_equal(oa.current, ob.current) and oa.trigger == ob.trigger
    assert a.messages_received[0] == b.messages_received[0] == 3 * 59


def test_a_subclass_goes_to_its_base_types_method() -> None:
    ctl = Controller(ControllerParams(style='2'))
    ctl.on_sample(TaggedChassis(**dataclasses.asdict(syn.chassis(0.1, roll=0.01))))
    assert ctl.messages_received[0] == 1
    assert ctl.state.arrival.last_stamp[0] == 0.1


def test_anything_else_is_refused_naming_its_type() -> None:
    with pytest.raises(InputShapeError, match='on_sample: str is no sensor sample'):
        Controller(ControllerParams()).on_sample('chassis')  # type: ignore[arg-type]
