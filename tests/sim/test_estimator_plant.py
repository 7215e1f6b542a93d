"""The estimator's plant constants from the machine file, and the presets generated from them."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from boom_roll_common.damper import current_to_rate
from boom_roll_controller.params import SPECS, load_params_file
from boom_roll_sim import estimator_plant as ep
from boom_roll_sim.machine import load_machine
from boom_roll_sim.model import GRAVITY, Plant

CONFIG = Path(__file__).resolve().parents[2] / 'src' / 'boom_roll_controller' / 'config'


@pytest.mark.parametrize('machine', ep.machine_names())
def test_every_committed_preset_is_what_its_machine_file_gives(machine: str) -> None:
    path = CONFIG / f'controller_estimated_{machine}.yaml'
    assert path.is_file(), f'{path.name} missing: make estimator-presets'
    assert path.read_text(encoding='utf-8') == ep.estimated_preset(machine), (
        f'{path.name} differs from machine_{machine}.yaml: make estimator-presets')
    params = load_params_file(path)
    for name, value in ep.estimator_plant(machine).items():
        assert getattr(params, name) == value, name
    assert params.style == 'estimated' and params.estimator_model == 'pendulum'


def test_the_check_fails_on_a_stale_preset_and_passes_on_fresh_ones(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert ep.main(['--out', str(tmp_path)]) == 0
    assert ep.main(['--check', str(tmp_path)]) == 0
    stale = tmp_path / 'controller_estimated_36m.yaml'
    stale.write_text(stale.read_text().replace('estimator_boom_inertia: ', 'estimator_boom_inertia: 1'))
    capsys.readouterr()
    assert ep.main(['--check', str(tmp_path)]) == 1
    assert 'controller_estimated_36m.yaml' in capsys.readouterr().err


def test_the_defaults_are_the_30m_machines_values_rounded() -> None:
    for name, value in ep.estimator_plant('30m').items():
        assert SPECS[name].default == pytest.approx(value, rel=1e-4, abs=1e-9), name


def test_the_constants_are_the_plants_own_quantities() -> None:
    m = load_machine('30m')
    plant = Plant(m, scalar=True)
    c = ep.estimator_plant(m)
    # the rigid boom's inertia about the pivot with the wings level, as the plant's rhs has it
    assert c['estimator_boom_inertia'] == pytest.approx(plant.I0 + 2 * plant.mwl * 2 * m.hinge_lateral)
    d = -plant.sGz0  # CG below the pivot
    assert c['estimator_gravity_stiffness'] == pytest.approx(plant.mb * GRAVITY * d)
    assert c['estimator_pivot_coupling'] == pytest.approx(-plant.mb * m.pivot_height * d)
    assert c['estimator_flex_inertia'] == pytest.approx(2 * m.wing_flex_modal_mass
                                                         * (m.hinge_lateral + m.wing_flex_point) ** 2)
    # the pendulum mode of the rigid boom on its centring spring and gravity: the 0.14 Hz of
    # docs/model.md within the flex and friction the estimate leaves out
    f = math.sqrt((c['estimator_gravity_stiffness'] + c['estimator_centering_stiffness'])
                  / c['estimator_boom_inertia']) / (2 * math.pi)
    assert 0.1 < f < 0.25


def test_a_machine_without_flex_or_mr_yield_gives_zeros(tmp_path: Path) -> None:
    path = tmp_path / 'machine_plain.yaml'
    path.write_text(yaml.safe_dump({'name': 'plain', 'extends': '30m', 'parameters': {
        'wing_flex_enabled': {'value': False, 'unit': '-', 'source': 'estimated (test)'},
        'mr_model': {'value': 'linear', 'unit': '-', 'source': 'estimated (test)'}}}))
    c = ep.estimator_plant(path)
    assert c['estimator_flex_inertia'] == 0.0
    assert c['estimator_yield_fraction_0A'] == c['estimator_yield_fraction_2A'] == 0.0
    assert ep.chassis_latency(path) == load_machine('30m').gps_latency


def test_an_unknown_machine_is_refused_in_one_line(capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(ep, 'machine_names', lambda: ['nonesuch'])
    assert ep.main(['--out', str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("estimator_plant: unknown machine 'nonesuch'")


def test_the_wing_trigger_is_the_studys_on_its_machine_and_scaled_elsewhere(tmp_path: Path) -> None:
    assert ep.wing_trigger('30m') == {'wing_triggered_current': 1.0, 'wing_hold_time': 0.5}
    assert ep.wing_trigger('30m_imu') == ep.wing_trigger('30m')
    # the 36 m boom: 3.7x the inertia on a 0.8 m lever arm asks for more than 2 A gives; the
    # hold makes up the rest, the same c r^2 / J x hold as the study's trigger
    m36, c30, c36 = load_machine('36m'), ep.estimator_plant('30m'), ep.estimator_plant('36m')
    want = (current_to_rate(1.0) * load_machine('30m').damper_lever_arm ** 2 / c30['estimator_boom_inertia']
            * c36['estimator_boom_inertia'] / m36.damper_lever_arm ** 2)
    w36 = ep.wing_trigger('36m')
    assert w36['wing_triggered_current'] == 2.0
    assert w36['wing_hold_time'] == pytest.approx(0.5 * want / current_to_rate(2.0), abs=0.005)
    # a longer lever arm on the same boom needs less current, by its square
    path = tmp_path / 'machine_long_arm.yaml'
    path.write_text(yaml.safe_dump({'name': 'long_arm', 'extends': '30m', 'parameters': {
        'damper_lever_arm': {'value': 1.488 * math.sqrt(2.0), 'unit': 'm',
                             'source': 'estimated (test)'}}}))
    long_arm = ep.wing_trigger(path)
    assert current_to_rate(long_arm['wing_triggered_current']) == pytest.approx(
        current_to_rate(1.0) / 2.0, rel=2e-3)
    assert long_arm['wing_hold_time'] == 0.5
