"""Scenario names, definitions, drive files, machine files: the error paths name the place."""
from __future__ import annotations

import math

import numpy as np
import pytest

from boom_roll_sim.errors import MachineError, ScenarioError
from boom_roll_sim.machine import config_dir, load_machine
from boom_roll_sim.scenarios import load_scenario, scenario_names
from boom_roll_sim.simulation import Simulation

M30 = load_machine('30m')


@pytest.mark.parametrize('name,duration', [
    ('wing_raise', 6.0), ('sine_3.5deg_4s', 30.0), ('sine_1deg_2.5s', 30.0), ('step_5deg', 15.0),
    ('release_5deg', 15.0), ('ramp', 12.0), ('terrain_mild', 60.0), ('terrain_medium', 60.0),
    ('terrain_aggressive', 60.0)])
def test_known_scenarios_load(name, duration):
    s = load_scenario(name, M30)
    assert s.duration == duration
    assert s.metric_window[1] <= s.duration


def test_unknown_name_lists_known():
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope'; known: wing_raise.*sine_<A>deg_<P>s"):
        load_scenario('nope', M30)
    assert 'terrain_aggressive' in scenario_names()


@pytest.mark.parametrize('body,match', [
    ('wing_raise:\n  kind: flying\n  duration: 6\n', r"scenarios.yaml: scenario 'wing_raise' field 'kind'"),
    ('wing_raise:\n  kind: wing_raise\n  duration: -1\n  side: left\n  raise_time: 1\n',
     r"field 'duration' = -1"),
    ('wing_raise:\n  kind: wing_raise\n  duration: 6\n  side: up\n  raise_time: 1\n', r"field 'side' = 'up'"),
    ('wing_raise:\n  kind: wing_raise\n  duration: 6\n  side: left\n', r"missing field 'raise_time'"),
    ('wing_raise:\n  kind: wing_raise\n  duration: 6\n  side: left\n  raise_time: 1\n  colour: red\n',
     r"unknown field\(s\) \['colour'\]"),
])
def test_malformed_scenario_file(tmp_path, body, match):
    f = tmp_path / 'scenarios.yaml'
    f.write_text(body)
    with pytest.raises(ScenarioError, match=match):
        load_scenario('wing_raise', M30, scenarios_file=f)


def test_drive_file_replay_holds_last_value(tmp_path):
    f = tmp_path / 'drive.csv'
    f.write_text('t,chassis_roll_deg\n0.0,0\n0.1,2\n0.2,2\n0.3,-1\n' +
                 ''.join(f'{0.4 + 0.1 * i:.1f},-1\n' for i in range(60)))
    s = load_scenario(f'drive_file:{f}', M30)
    zl, zr = s.wheel_ground(np.array([0.05, 0.15, 0.25, 0.35]))
    assert zl[1] == zl[2] > 0 > zl[3] and np.allclose(zl, -zr) and zl[0] == 0
    sim = Simulation(M30, s)
    sim.advance(6.0, 0.0)
    assert math.degrees(sim.truth().chassis_roll) == pytest.approx(-1.0, rel=0.1)


@pytest.mark.parametrize('text,match', [
    ('t,roll\n0,1\n', r"line 1: no field 'chassis_roll'"),
    ('t,chassis_roll\n0,0\n0.1,abc\n', r"line 3: field 'chassis_roll' = 'abc' is not a number"),
    ('t,chassis_roll\n0,0\n0.1\n', r"line 3: field 'chassis_roll' = '<missing>'"),
    ('t,chassis_roll\n0,0\n0,0.1\n', r"line 3: field 't' = 0.0 does not increase"),
    ('t,chassis_roll_deg\n0,0\n0.1,45\n', r"line 3: field 'chassis_roll_deg' = 45.0 outside"),
])
def test_malformed_drive_file(tmp_path, text, match):
    f = tmp_path / 'bad.csv'
    f.write_text(text)
    with pytest.raises(ScenarioError, match=rf'drive file .*bad.csv, {match}' if 'line' in match else match):
        load_scenario(f'drive_file:{f}', M30)


@pytest.mark.parametrize('edit,match', [
    (('wing_mass: {value: 350.0', 'wing_mass: {value: -3.0'), r"parameter 'wing_mass' = -3.0 kg out of range"),
    (('unit: N/m,', 'unit: kN/m,'), r"parameter 'wheel_stiffness' has unit 'kN/m', expected 'N/m'"),
    (('source: measured (docs/field_figures.md 3 m tread)', 'source: guessed'), r"'track_width' source 'guessed'"),
    (('  wheelbase:', '  wheelbase_x:'), r"missing parameter 'wheelbase'"),
])
def test_malformed_machine_file(tmp_path, edit, match):
    text = (config_dir() / 'machine_30m.yaml').read_text()
    assert edit[0] in text
    f = tmp_path / 'machine_bad.yaml'
    f.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(MachineError, match=match):
        load_machine(f)


def test_unknown_machine():
    with pytest.raises(MachineError, match=r"unknown machine '99m'.*known: \['30m', '30m_balanced', '30m_imu', '30m_terrain', '30m_wing', '36m'\]"):
        load_machine('99m')


def test_imu_variant_takes_the_base_machine_and_its_overrides():
    imu = load_machine('30m_imu')
    assert imu.name == '30m_imu' and imu.imu_enabled and not M30.imu_enabled
    assert imu.replace(name='30m', imu_enabled=False) == M30
    sim = Simulation(imu, load_scenario('wing_raise', imu))
    chassis = [s for s in sim.advance(0.1, 0.0) if type(s).__name__ == 'ChassisSample']
    assert len(chassis) == 10 and all(math.isfinite(s.roll_rate) for s in chassis)


@pytest.mark.parametrize('body,match', [
    ("extends: 99m\nparameters: {}\n", r"machine_var.yaml: field 'extends' = '99m': cannot read"),
    ("extends: ../30m\nparameters: {}\n", r"field 'extends' = '../30m' must name another machine"),
    ("extends: 30m\nparameters:\n  imu_rate: {value: 5000.0, unit: Hz, source: estimated}\n",
     r"machine_var.yaml: parameter 'imu_rate' = 5000.0 Hz out of range"),
    ("extends: 30m\nparameters:\n  imu_speed: {value: 1.0, unit: Hz, source: estimated}\n",
     r"machine_var.yaml: unknown parameter\(s\) \['imu_speed'\]"),
])
def test_malformed_machine_variant(tmp_path, body, match):
    f = tmp_path / 'machine_var.yaml'
    f.write_text(body)
    with pytest.raises(MachineError, match=match):
        load_machine(f)


def test_sine_amplitude_as_requested():
    s = load_scenario('sine_2deg_4s', M30)
    sim = Simulation(M30, s)
    roll = []
    for k in range(1, 1501):
        sim.advance(k * 0.01, 0.0)
        roll.append(sim.truth().chassis_roll)
    amp = (max(roll[500:]) - min(roll[500:])) / 2
    assert math.degrees(amp) == pytest.approx(2.0, rel=0.15)


def test_ramp_rolls_chassis_about_8_deg():
    s = load_scenario('ramp', M30)
    sim = Simulation(M30, s)
    peak = 0.0
    for k in range(1, 401):
        sim.advance(k * 0.01, 0.0)
        peak = max(peak, abs(sim.truth().chassis_roll))
    assert 6.5 <= math.degrees(peak) <= 10.0
