"""The written preset loads back as exactly the setting, through the controller's own loader."""
from __future__ import annotations

import math

import pytest

from boom_roll_controller.params import ControllerParams as P
from boom_roll_controller.params import load_params_file
from boom_roll_study.tuning.errors import TuningError
from boom_roll_study.tuning.preset import preset_text, write_preset


@pytest.mark.parametrize('params', [
    P(style='5', triggered_current=1.234, hold_time=0.731, ramp_time=0.05,
      chassis_rate_deadband=0.01234, severity_gate=0.00321),
    P(style='skyhook', triggered_current=0.8, severity_gate=0.002),
    P(style='3', triggered_current=2.0, wing_trigger=True, wing_triggered_current=1.5),
], ids=['style5', 'skyhook', 'with-wing'])
def test_preset_loads_back_equal(tmp_path, params):
    path = write_preset(tmp_path / 'sub' / 'tuned.yaml', params, ['made by a test'],
                        ['score line 1', 'score line 2'])
    assert load_params_file(path) == params
    text = path.read_text()
    assert text.startswith('# made by a test\n/**/controller:\n  ros__parameters:\n')
    assert text.rstrip().endswith('# score line 2')


def test_preset_comments_give_human_units():
    text = preset_text(P(style='5', triggered_current=1.0, chassis_rate_deadband=math.radians(0.5)),
                       [], [])
    assert '(64 kN*s/m)' in text
    assert '(0.50 deg/s)' in text
    assert "style: '5'" in text
    assert 'skyhook_gain' not in text


def test_unwritable_preset_path(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    with pytest.raises(TuningError, match=r'file/p.yaml: cannot write the preset'):
        write_preset(blocker / 'p.yaml', P(style='5'), [], [])


@pytest.mark.parametrize('name,machine', [('controller_tuned.yaml', '30m'),
                                          ('controller_tuned_imu.yaml', '30m_imu')])
def test_committed_tuned_preset_loads_and_is_a_searched_style(name, machine):
    from boom_roll_controller.params import CHASSIS_STYLES
    from boom_roll_controller.presets import config_file

    path = config_file(name)
    p = load_params_file(path)
    assert p.style in CHASSIS_STYLES
    text = path.read_text()
    assert text.startswith('# Tuned by `tune ')
    assert f'machine {machine},' in text
