"""Parameter table, validation errors and the params-file loader."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from boom_roll_controller.errors import ParameterError
from boom_roll_controller.params import PARAMETERS, SPECS, ControllerParams, load_params_file, params_from_mapping

REPO = Path(__file__).resolve().parents[2]


def test_table_and_dataclass_agree() -> None:
    fields = {f.name: f.default for f in dataclasses.fields(ControllerParams) if f.name != 'law_values'}
    assert list(fields) == [s.name for s in PARAMETERS]  # the shipped laws' groups all have fields
    for spec in PARAMETERS:
        assert fields[spec.name] == spec.default, spec.name
        assert spec.description, spec.name
        if spec.type is float:
            assert spec.unit and spec.min is not None and spec.max is not None, spec.name
            assert spec.min <= spec.default <= spec.max, spec.name


def test_defaults_valid() -> None:
    p = ControllerParams()
    assert p.style == 'constant' and p.default_rate == pytest.approx(5e3)
    assert p.triggered_rate == pytest.approx(123e3)
    assert p.wing_triggered_rate == pytest.approx(64e3)


@pytest.mark.parametrize('changes, match', [
    ({'style': '7'}, r"parameter 'style' = '7' invalid: allowed one of 'constant'"),
    ({'style': 5}, r"parameter 'style' = 5 must be a string.*quote it: '5'"),
    ({'hold_time': -0.1}, r"parameter 'hold_time' = -0.1 out of range: allowed \[0, 10\] s"),
    ({'triggered_current': 2.5}, r"parameter 'triggered_current' = 2.5 out of range: allowed \[0, 2\] A"),
    ({'default_current': math.nan}, r"parameter 'default_current' = nan out of range"),
    ({'stale_timeout': 0.0}, r"parameter 'stale_timeout' = 0.0 out of range: allowed \[0.01, 10\] s"),
    ({'control_rate': 'fast'}, r"parameter 'control_rate' = 'fast' must be a number in \[1, 1000\] Hz"),
    ({'wing_trigger': 1}, r"parameter 'wing_trigger' = 1 must be true or false"),
    ({'hold_time': True}, r"parameter 'hold_time' = True must be a number"),
    ({'filter': 'kalman'}, r"parameter 'filter' = 'kalman' invalid: allowed one of 'ma5', 'lowlag'"),
    ({'skyhook_mode': 'on'}, r"parameter 'skyhook_mode' = 'on' invalid"),
    ({'triggered_rate_kNs_m': 3.0}, r"parameter 'triggered_rate_kNs_m' = 3.0 out of range: allowed 0 \(use the current\) or \[5, 123\] kN\*s/m"),
    ({'default_current': 1.0, 'triggered_current': 0.5}, r'below the default rate'),
    ({'style': 'wing', 'default_current': 1.5}, r'wing_triggered_current.*below the default rate'),
    ({'left_sensor': 'R2'}, r"left_sensor and right_sensor are both 'R2'"),
    ({'left_sensor': ''}, r"parameter 'left_sensor' must not be empty"),
])
def test_invalid_values_named(changes: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        ControllerParams(**changes)


def test_int_accepted_for_float() -> None:
    p = ControllerParams(triggered_current=2, hold_time=1)
    assert isinstance(p.triggered_current, float) and isinstance(p.hold_time, float)


@pytest.mark.parametrize('kwargs, triggered, default', [
    ({'triggered_current': 1.0}, 64e3, 5e3),
    ({'triggered_rate_kNs_m': 93.0}, 93e3, 5e3),
    ({'triggered_current': 0.5, 'triggered_rate_kNs_m': 123.0}, 123e3, 5e3),  # the rate wins
    ({'default_rate_kNs_m': 13.0}, 123e3, 13e3),
])
def test_rates_in_kNs_m_or_current(kwargs: dict, triggered: float, default: float) -> None:
    p = ControllerParams(**kwargs)
    assert p.triggered_rate == pytest.approx(triggered)
    assert p.default_rate == pytest.approx(default)


def test_replace_validates() -> None:
    p = ControllerParams(style='5')
    assert p.replace(hold_time=1.0).hold_time == 1.0
    with pytest.raises(ParameterError, match=r"'ramp_time' = 11.0 out of range"):
        p.replace(ramp_time=11.0)
    with pytest.raises(ParameterError, match=r"unknown parameter 'hold'"):
        p.replace(hold=1.0)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / 'controller_test.yaml'
    path.write_text(text)
    return path


@pytest.mark.parametrize('top', ['controller', '/controller', '/**'])
def test_load_params_file_node_keys(tmp_path: Path, top: str) -> None:
    path = _write(tmp_path, f"{top}:\n  ros__parameters:\n    style: '5'\n    hold_time: 0.25\n")
    p = load_params_file(path)
    assert p.style == '5' and p.hold_time == 0.25


def test_load_params_file_wildcard_then_node_then_overrides(tmp_path: Path) -> None:
    path = _write(tmp_path, "/**:\n  ros__parameters:\n    hold_time: 1.0\n    ramp_time: 1.0\n"
                            "controller:\n  ros__parameters:\n    hold_time: 2.0\n    use_sim_time: true\n")
    p = load_params_file(path, overrides={'ramp_time': 0.2})
    assert (p.hold_time, p.ramp_time) == (2.0, 0.2)


@pytest.mark.parametrize('text, match', [
    ("controller:\n  ros__parameters:\n    hold_time: 20.0\n", r"controller_test.yaml: parameter 'hold_time' = 20.0 out of range: allowed \[0, 10\] s"),
    ("controller:\n  ros__parameters:\n    holdtime: 1.0\n", r"controller_test.yaml: unknown parameter 'holdtime'"),
    ("controller:\n  ros__parameters:\n    style: 5\n", r"controller_test.yaml: parameter 'style' = 5 must be a string"),
    ("sim:\n  ros__parameters:\n    x: 1\n", r"controller_test.yaml: no 'controller' or \"/\*\*\" entry \(found sim\)"),
    ("controller:\n  hold_time: 1.0\n", r'controller_test.yaml: entry .controller. has no "ros__parameters:" mapping'),
    ("controller: [\n", r'controller_test.yaml: not valid YAML'),
    ("- 1\n", r'controller_test.yaml: expected a mapping'),
    ("controller:\n  ros__parameters:\n    default_current: 1.0\n    triggered_current: 0.5\n", r'controller_test.yaml: .*below the default rate'),
])
def test_load_params_file_errors_name_file_and_parameter(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        load_params_file(_write(tmp_path, text))


def test_load_params_file_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / 'latin1.yaml'
    path.write_bytes(b'controller:\n  ros__parameters:\n    style: \'5\'  # \xb0/s\n')
    with pytest.raises(ParameterError, match=r'latin1.yaml: not a UTF-8 text file \(byte 49\)'):
        load_params_file(path)


def test_load_params_file_missing(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r'params file .*nope.yaml: cannot read it: No such file'):
        load_params_file(tmp_path / 'nope.yaml')


def test_params_from_mapping_names_source() -> None:
    with pytest.raises(ParameterError, match=r"^cli: parameter 'ramp_time' = -1.0 out of range"):
        params_from_mapping({'ramp_time': -1.0}, 'cli')


PRESETS = {
    'controller_constant.yaml': dict(style='constant', default_current=0.0),
    'controller_wing.yaml': dict(style='wing', wing_triggered_current=1.0, wing_hold_time=0.5, wing_ramp_time=0.5),
    'controller_style5_field.yaml': dict(style='5', triggered_current=2.0, hold_time=0.5, ramp_time=0.1,
                                         chassis_rate_deadband=pytest.approx(math.radians(0.5), abs=1e-6)),
    'controller_skyhook.yaml': dict(style='skyhook'),
}


@pytest.mark.parametrize('name', sorted(PRESETS))
def test_presets_load_and_match_the_study(name: str) -> None:
    path = REPO / 'config' / name
    p = load_params_file(path)
    for key, value in PRESETS[name].items():
        assert getattr(p, key) == value, key
    # Every value in a preset carries a comment with its unit (or a word for strings/bools).
    for line in path.read_text().splitlines():
        stripped = line.strip()
        if ':' in stripped and not stripped.startswith('#') and not stripped.endswith(':'):
            assert '#' in stripped, f'{name}: uncommented value: {line}'
            key = stripped.split(':', 1)[0]
            if key in SPECS and SPECS[key].unit:
                assert SPECS[key].unit in stripped.split('#', 1)[1], f'{name}: {key} comment lacks unit'


def test_docs_list_every_parameter() -> None:
    doc = (REPO / 'docs' / 'controller.md').read_text()
    for spec in PARAMETERS:
        assert f'| `{spec.name}` |' in doc, spec.name


@pytest.mark.parametrize('style', ['constant', 'wing', '5', 'skyhook', 'estimated'])
def test_a_style_with_its_own_preset_starts_from_it(style: str) -> None:
    """`bench --style S` runs S's own preset: a style without one takes the style 5 field preset,
    which for `estimated` would mean the kinematic estimator and no mode term."""
    from boom_roll_controller.presets import STYLE_PRESETS, config_file, controller_params

    params, path = controller_params(style, None, [])
    assert path.name == STYLE_PRESETS[style]
    assert params.style == style
    assert params == load_params_file(config_file(STYLE_PRESETS[style]), {'style': style})
    if style == 'estimated':
        assert params.estimator_model == 'pendulum'


@pytest.mark.parametrize('machine, name, latency', [
    ('30m', 'controller_estimated_30m.yaml', 0.1), ('30m_imu', 'controller_estimated_30m_imu.yaml', 0.01),
    ('config/machine_30m.yaml', 'controller_estimated.yaml', 0.1)])
def test_estimated_on_a_shipped_machine_starts_from_its_own_preset(machine: str, name: str, latency: float) -> None:
    """`bench --style estimated --machine M` runs the preset generated for M (the estimator's
    plant constants and sensor latency of that machine); a machine file of the user's, the
    general one. The other styles have one preset for every machine."""
    from boom_roll_controller.presets import controller_params

    params, path = controller_params('estimated', None, [], machine)
    assert path.name == name and params.estimator_latency == latency
    assert controller_params('5', None, [], machine)[1].name == 'controller_style5_field.yaml'
