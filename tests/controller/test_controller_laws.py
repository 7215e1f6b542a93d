"""Control laws as plug-ins: the registry, a law added from outside the package, the parameter
groups, and every shipped preset through the groups and back."""
from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from boom_roll_common.damper import current_to_rate
from boom_roll_common.samples import DamperMode
from boom_roll_controller import core, laws
from boom_roll_controller.core import Controller
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.inputs import Input
from boom_roll_controller.laws.base import B, ControlLaw, LawStep, TickInputs
from boom_roll_controller.params import (
    PARAMETER_GROUPS,
    PARAMETERS,
    STYLES,
    ControllerParams,
    ParamSpec,
    group_values,
    load_params_file,
    params_from_mapping,
    params_yaml,
)
from support import synthetic as syn

CONFIG = Path(__file__).resolve().parents[2] / 'src' / 'boom_roll_controller' / 'config'


class HalfwayLaw(ControlLaw):
    """A toy law: halfway between the default and the triggered rate while the chassis rolls
    right (its filtered rate > 0), default otherwise; needs the chassis only."""

    key = 'halfway'
    outputs = ('halfway_on',)

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        return frozenset((Input.CHASSIS,))

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self.mask = mask

    def initial(self) -> int:
        return 0

    def rate(self, state: int, inp: TickInputs) -> LawStep:
        on = self.mask & ~inp.failsafe & (inp.chassis_rate > 0.0)
        rate = np.where(on, 0.5 * (inp.default_rate + inp.triggered_rate), inp.default_rate)
        mode = np.where(on, int(DamperMode.TRIGGERED), int(DamperMode.DEFAULT))
        return LawStep(rate, mode, state + int(on.sum()), {'halfway_on': on})


@pytest.fixture
def halfway(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(laws.LAWS, 'halfway', HalfwayLaw)  # the one registry line


def _drive(ctl: Controller, rate: float, t_end: float = 2.0) -> list:
    outs = []
    for k in range(1, round(t_end * 100) + 1):
        t = k * 0.01
        ctl.on_boom(syn.boom(t))
        if k % 10 == 0:
            ctl.on_chassis(syn.chassis(t, roll=rate * t))
        if k % 2 == 0:
            outs.append(ctl.step(t))
    return outs


@pytest.mark.usefixtures('halfway')
def test_a_law_registered_from_outside_runs_through_the_core_beside_the_shipped_ones() -> None:
    assert 'halfway' in STYLES
    ps = [ControllerParams(style='halfway'), ControllerParams(style='5'), ControllerParams(style='constant')]
    ctl = Controller(ps)
    outs = _drive(ctl, 0.02)
    last = outs[-1]
    half = 0.5 * (current_to_rate(0.0) + current_to_rate(2.0))
    assert last.damping_rate[0] == pytest.approx(half)
    assert last.mode[0] == DamperMode.TRIGGERED and last.trigger[0] == 'halfway'
    assert last.current[2] == 0.0 and last.trigger[2] == ''
    assert last.halfway_on.tolist() == [True, False, False]
    assert ctl.state.laws['halfway'] > 0
    # rolling the other way: default; without the chassis: fail-safe for its case only
    assert _drive(Controller(ps[0]), -0.02)[-1].mode[0] == DamperMode.DEFAULT
    ctl = Controller(ps)
    for k in range(1, 50):
        ctl.on_boom(syn.boom(k * 0.01))
    out = ctl.step(0.5)
    assert out.failsafe.tolist() == [True, True, False]
    assert out.halfway_on.tolist() == [False, False, False]


def test_an_unregistered_style_is_refused_naming_the_known_ones() -> None:
    with pytest.raises(ParameterError, match=r"parameter 'style' = 'halfway' invalid: allowed one of 'constant'"):
        ControllerParams(style='halfway')


def test_a_value_no_running_law_adds_is_none_and_an_unknown_name_an_attribute_error() -> None:
    out = Controller(ControllerParams(style='5')).step(0.02)
    assert out.est_chassis_roll is None
    with pytest.raises(AttributeError, match='no attribute .nonsense'):
        _ = out.nonsense


def test_the_core_names_no_style() -> None:
    source = Path(core.__file__).read_text(encoding='utf-8')
    named = [s for s in laws.LAWS if re.search(rf"""['"]{re.escape(s)}['"]""", source)]
    assert named == []
    assert re.findall(r'\best_\w+|skyhook|style\d|wing', source) == []


def test_every_style_has_a_law_and_every_law_class_is_a_control_law() -> None:
    assert set(laws.LAWS) == set(STYLES)
    assert all(issubclass(cls, ControlLaw) for cls in laws.law_classes())
    with pytest.raises(KeyError, match="unknown style 'x'; known: constant, wing"):
        laws.law_for('x')


def test_parameter_groups_partition_the_table() -> None:
    assert list(PARAMETER_GROUPS) == ['common', 'trigger', 'skyhook', 'estimated', 'estimator']
    names = [s.name for g in PARAMETER_GROUPS.values() for s in g]
    assert names == [s.name for s in PARAMETERS] and len(set(names)) == len(names)
    assert all(n.startswith('estimated_') for n in (s.name for s in PARAMETER_GROUPS['estimated']))
    assert all(n.startswith('estimator_') for n in (s.name for s in PARAMETER_GROUPS['estimator']))
    assert [f.name for f in dataclasses.fields(ControllerParams)] == [*names, 'law_values']
    assert group_values(ControllerParams(), 'skyhook') == {'skyhook_mode': 'continuous', 'skyhook_gain': 60e3}
    with pytest.raises(ParameterError, match="unknown parameter group 'x'; known: common, trigger"):
        group_values(ControllerParams(), 'x')


@pytest.mark.parametrize('preset', sorted(p.name for p in CONFIG.glob('controller_*.yaml')))
@pytest.mark.parametrize('only_changed', [True, False])
def test_every_shipped_preset_round_trips(preset: str, only_changed: bool, tmp_path: Path) -> None:
    params = load_params_file(CONFIG / preset)
    text = params_yaml(params, only_changed=only_changed)
    out = tmp_path / preset
    out.write_text(text, encoding='utf-8')
    assert load_params_file(out) == params
    groups = re.findall(r'^    # (\w+)$', text, flags=re.MULTILINE)
    assert groups[0] == 'common' and set(groups) <= set(PARAMETER_GROUPS)


FRACTION = ParamSpec('fraction_of_triggered', float, 0.5, 0.0, 1.0, '',
                     'share of the way from the default to the triggered rate while the chassis rolls right')


class FractionLaw(HalfwayLaw):
    """The toy law with a parameter of its own (no ControllerParams field): `fraction_of_triggered`
    of the way to the triggered rate instead of half."""

    key = 'fraction'
    outputs = ()
    parameter_groups = (('fraction', (FRACTION,)),)

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self.mask = mask
        self.share = np.array([p.value('fraction_of_triggered') for p in plist])

    def rate(self, state: int, inp: TickInputs) -> LawStep:
        on = self.mask & ~inp.failsafe & (inp.chassis_rate > 0.0)
        rate = np.where(on, inp.default_rate + self.share * (inp.triggered_rate - inp.default_rate),
                        inp.default_rate)
        return LawStep(rate, np.where(on, int(DamperMode.TRIGGERED), int(DamperMode.DEFAULT)), state)


@pytest.fixture
def fraction(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(laws.LAWS, 'fraction', FractionLaw)  # the one registry line


def _rate_at(share: float) -> float:
    lo, hi = current_to_rate(0.0), current_to_rate(2.0)
    return float(lo + share * (hi - lo))


@pytest.mark.usefixtures('fraction')
def test_a_registered_laws_own_parameter_is_in_the_table_the_presets_and_the_core() -> None:
    assert PARAMETER_GROUPS['fraction'] == (FRACTION,) and FRACTION in PARAMETERS
    assert 'fraction_of_triggered' not in {f.name for f in dataclasses.fields(ControllerParams)}
    assert ControllerParams(style='fraction').value('fraction_of_triggered') == 0.5
    p = params_from_mapping({'style': 'fraction', 'fraction_of_triggered': 0.25})
    assert p.value('fraction_of_triggered') == 0.25 and p != ControllerParams(style='fraction')
    assert p.replace(fraction_of_triggered=0.75).value('fraction_of_triggered') == 0.75
    assert group_values(p, 'fraction') == {'fraction_of_triggered': 0.25}
    assert 'fraction_of_triggered: 0.25' in params_yaml(p)
    with pytest.raises(ParameterError, match=r"parameter 'fraction_of_triggered' = 1.5 out of range: allowed "):
        p.replace(fraction_of_triggered=1.5)
    last = _drive(Controller([p, p.replace(fraction_of_triggered=1.0)]), 0.02)[-1]
    assert last.damping_rate.tolist() == pytest.approx([_rate_at(0.25), _rate_at(1.0)])


def test_without_the_law_its_parameter_is_unknown() -> None:
    with pytest.raises(ParameterError, match=r"unknown parameter 'fraction_of_triggered'; known: style"):
        params_from_mapping({'fraction_of_triggered': 0.25})
    assert ControllerParams().law_values == ()


@pytest.mark.usefixtures('fraction')
def test_a_registered_laws_own_parameter_is_declared_on_the_node_settable_and_read_by_the_law(
        ros_context: object) -> None:
    from rclpy.parameter import Parameter

    from boom_roll_controller.node import ControllerNode, usage

    assert 'fraction_of_triggered (float, default 0.5, [0, 1]' in usage()
    node = ControllerNode(context=ros_context, start_parameter_services=False, parameter_overrides=[
        Parameter('style', value='fraction'), Parameter('fraction_of_triggered', value=0.25)])
    try:
        assert node.get_parameter('fraction_of_triggered').value == 0.25
        descriptor = node.describe_parameter('fraction_of_triggered')
        assert descriptor.floating_point_range[0].to_value == 1.0
        assert node.controller.params[0].value('fraction_of_triggered') == 0.25
        result = node.set_parameters([Parameter('fraction_of_triggered', value=0.75)])[0]
        assert result.successful, result.reason
        ctl = node.controller
        assert ctl.params[0].value('fraction_of_triggered') == 0.75
        assert _drive(ctl, 0.02)[-1].damping_rate[0] == pytest.approx(_rate_at(0.75))
        refused = node.set_parameters([Parameter('fraction_of_triggered', value=1.5)])[0]
        assert not refused.successful and ctl.params[0].value('fraction_of_triggered') == 0.75
    finally:
        node.destroy_node()
