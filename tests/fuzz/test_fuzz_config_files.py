"""Fuzz the config loaders: random bytes and mutated copies of the shipped files give either a
valid value or the package's own error (a ValueError subclass naming the file), never another
exception. Derandomized: the same examples on every run."""
from __future__ import annotations

import functools
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from tests.fuzz.strategies import FUZZ, assert_named, fresh_file, mutated_yaml, random_bytes

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config'
DBC = CONFIG / 'boom_roll.dbc'
CONTROLLER = (CONFIG / 'controller_constant.yaml').read_text()
BRIDGE = (CONFIG / 'bridge.yaml').read_text().replace('dbc: boom_roll.dbc', f'dbc: {DBC}')
MACHINE = (CONFIG / 'machine_30m.yaml').read_text()
SCENARIOS = (CONFIG / 'scenarios.yaml').read_text()
DRIVE = '# chassis roll\nt,chassis_roll\n' + ''.join(f'{0.1 * i:.1f},{0.001 * i:.4f}\n' for i in range(12))
file_content = st.one_of(random_bytes(), st.just(b''))


def controller_params(path: Path) -> None:
    from boom_roll_controller.params import load_params_file

    load_params_file(path)


def bridge_mapping(path: Path) -> None:
    from boom_roll_bridge.mapping import load_bridge_config

    load_bridge_config(path)


def machine(path: Path) -> None:
    from boom_roll_sim.machine import load_machine

    load_machine(path)


def scenarios(path: Path) -> None:
    """Every scenario the file defines (an unknown name is not this file's fault)."""
    import yaml

    from boom_roll_sim.scenarios import load_scenario

    try:
        doc = yaml.safe_load(path.read_bytes())
    except (yaml.YAMLError, ValueError):
        doc = None
    names = [n for n in doc if isinstance(n, str) and n != 'sine'] if isinstance(doc, dict) else ['ramp']
    if isinstance(doc, dict) and 'sine' in doc:
        names.append('sine_2deg_5s')
    m = _machine_30m()
    for name in names[:3]:
        load_scenario(name, m, scenarios_file=path)


@functools.cache
def _machine_30m():
    from boom_roll_sim.machine import load_machine

    return load_machine('30m')


def drive_file(path: Path) -> None:
    from boom_roll_sim.scenarios import read_drive_file

    read_drive_file(path)


GOOD = {'controller_params': CONTROLLER, 'bridge_mapping': BRIDGE, 'machine': MACHINE, 'scenarios': SCENARIOS}
LOADERS = {'controller_params': controller_params, 'bridge_mapping': bridge_mapping, 'machine': machine,
           'scenarios': scenarios, 'drive_file': drive_file}


def _cases(names):
    return [pytest.param(n, id=n) for n in names]


def _holds_the_contract(loader, suffix: str, content: bytes) -> None:
    with fresh_file(suffix, content) as path:
        try:
            loader(path)
        except ValueError as error:
            assert_named(error, path)
        # Anything else (TypeError, KeyError, UnicodeDecodeError, AttributeError, ...) fails here.


@pytest.mark.parametrize('name', list(GOOD))
def test_the_good_file_loads(name):
    with fresh_file('.yaml', GOOD[name].encode('utf-8')) as path:
        LOADERS[name](path)


@pytest.mark.parametrize('name', list(GOOD))
@FUZZ
@given(data=st.data())
def test_mutated_yaml_gives_a_value_or_a_named_error(name, data):
    _holds_the_contract(LOADERS[name], '.yaml', data.draw(mutated_yaml(GOOD[name])))


@pytest.mark.parametrize('name', _cases(LOADERS))
@FUZZ
@given(content=file_content)
def test_random_bytes_give_a_named_error(name, content):
    _holds_the_contract(LOADERS[name], '.csv' if name == 'drive_file' else '.yaml', content)


@st.composite
def mutated_drive_file(draw) -> bytes:
    lines = DRIVE.splitlines(keepends=True)
    i = draw(st.integers(0, len(lines) - 1))
    edit = draw(st.sampled_from(['replace', 'delete', 'truncate', 'swap']))
    if edit == 'replace':
        lines[i] = draw(st.sampled_from(['nan,0\n', '0.5,inf\n', 't\n', ',,,\n', '1e999,1\n', '0.3,0.9\n',
                                         'x,y\n', '"\n', '\xff\n', '0.2\n']))
    elif edit == 'delete':
        del lines[i]
    elif edit == 'swap' and i + 1 < len(lines):
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
    text = ''.join(lines).encode('utf-8', 'surrogateescape')
    return text[:draw(st.integers(0, len(text)))] if edit == 'truncate' else text


@FUZZ
@given(content=mutated_drive_file())
def test_mutated_drive_files_give_a_value_or_a_named_error(content):
    _holds_the_contract(drive_file, '.csv', content)
