"""identify's cache: every figure keyed by all that changes it (the machine, the terrain seeds
and run length), never a failure written, the file replaced atomically in its own directory;
a --cache that is no cache is refused by name. On a stand-in for the simulator."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from boom_roll_sim import identify
from boom_roll_sim.identify_cache import Cache, CacheError, Settings
from boom_roll_sim.machine import load_machine

FREE = [f for f in identify.FREE if f.name in ('mr_yield_fraction_0A', 'damper_lever_arm')]


def _figures_by_settings(calls: list[tuple[int, float | None]]):
    """Figures that depend on the terrain settings: the optimum's lever arm is 0.8 m plus
    0.2 m per terrain seed plus 1 mm per second of terrain run."""
    def fake(machine, seeds=(0,), terrain_duration=None):
        calls.append((len(seeds), terrain_duration))
        target = 0.8 + 0.2 * len(seeds) + 0.001 * (terrain_duration or 0.0)
        d = (machine.mr_yield_fraction_0A - 0.3) ** 2 + (machine.damper_lever_arm - target) ** 2
        out = {f.key: f.field * (1.0 + d) for f in identify.FIGURES}
        out['terrain_chassis_rate_mild'] = 0.5
        return out
    return fake


def _run(cache_path: Path, seeds, duration, lhs: int = 6, nm: int = 30):
    return identify.identify(load_machine('30m'), FREE, Cache(cache_path), n_lhs=lhs, n_nm=nm,
                             seed=0, seeds=seeds, terrain_duration=duration, log=lambda s: None)


@pytest.mark.parametrize('first, second', [
    (((0,), None), ((0, 1), None)),          # --terrain-seeds 1, then 2
    (((0,), 10.0), ((0,), 200.0)),           # --terrain-duration 10, then 200
])
def test_other_terrain_settings_are_not_served_the_first_runs_figures(tmp_path, monkeypatch,
                                                                      first, second):
    calls: list[tuple[int, float | None]] = []
    monkeypatch.setattr(identify, 'figures', _figures_by_settings(calls))
    cache_path = tmp_path / 'cache.json'
    a = _run(cache_path, *first)
    n_first = len(calls)
    b = _run(cache_path, *second)
    assert len(calls) > n_first and set(calls[n_first:]) == {(len(second[0]), second[1])}
    target = lambda s, d: 0.8 + 0.2 * len(s) + 0.001 * (d or 0.0)  # noqa: E731
    assert a['values']['damper_lever_arm'] == pytest.approx(target(*first), abs=0.05)
    assert b['values']['damper_lever_arm'] == pytest.approx(target(*second), abs=0.05)
    # both runs' rows are kept, each under its own settings; the first run again reads only them
    settings = {json.dumps(r['settings'], sort_keys=True)
                for r in json.loads(cache_path.read_text())['rows'].values()}
    assert len(settings) == 2
    calls.clear()
    again = _run(cache_path, *first, nm=0)
    assert calls == [] and again['values'] == _run(cache_path, *first, nm=0)['values']


def test_a_changed_base_machine_is_another_key():
    m = load_machine('30m')
    values = {'damper_lever_arm': 1.0}
    one = Cache.key(Settings.of(m, (0, 1), None), values)
    assert one == Cache.key(Settings.of(load_machine('30m'), (0, 1), None), values)
    assert one != Cache.key(Settings.of(m.replace(wheel_damping=m.wheel_damping + 1.0), (0, 1), None),
                            values)


def test_a_failure_is_never_written_and_is_evaluated_again_by_the_next_run(tmp_path, monkeypatch):
    calls: list[tuple[int, float | None]] = []
    good = _figures_by_settings(calls)

    def sometimes(machine, seeds=(0,), terrain_duration=None):
        if machine.damper_lever_arm > 1.5:
            raise ValueError('a machine that cannot exist')
        return good(machine, seeds, terrain_duration)

    monkeypatch.setattr(identify, 'figures', sometimes)
    cache_path = tmp_path / 'cache.json'
    cache = Cache(cache_path)
    identify.identify(load_machine('30m'), FREE, cache, n_lhs=12, n_nm=0, seed=0, seeds=(0,),
                      terrain_duration=None, log=lambda s: None)
    assert cache.failures  # some points of the hypercube lie beyond 1.5 m
    rows = json.loads(cache_path.read_text())['rows'].values()
    assert rows and all(r['values']['damper_lever_arm'] <= 1.5 for r in rows)
    assert all('error' not in r['model'] for r in rows)
    monkeypatch.setattr(identify, 'figures', good)  # fixed code: the failed points now run
    calls.clear()
    identify.identify(load_machine('30m'), FREE, Cache(cache_path), n_lhs=12, n_nm=0, seed=0,
                      seeds=(0,), terrain_duration=None, log=lambda s: None)
    assert len(calls) == len(cache.failures)


def test_no_success_at_all_is_an_identify_error_not_an_assertion(tmp_path, monkeypatch):
    def never(*_a, **_k):
        raise ValueError('cannot exist')

    monkeypatch.setattr(identify, 'figures', never)
    with pytest.raises(identify.IdentifyError, match=r'no evaluation succeeded \(3 failed; last: cannot exist\)'):
        identify.identify(load_machine('30m'), FREE, Cache(tmp_path / 'c.json'), n_lhs=2, n_nm=0,
                          seed=0, seeds=(0,), terrain_duration=None, log=lambda s: None)
    assert not (tmp_path / 'c.json').exists()


def test_the_file_is_replaced_in_its_own_directory_and_never_left_half_written(tmp_path,
                                                                               monkeypatch):
    calls: list[tuple[int, float | None]] = []
    monkeypatch.setattr(identify, 'figures', _figures_by_settings(calls))
    inside = tmp_path / 'runs'
    inside.mkdir()
    _run(inside / 'cache.json', (0,), None, lhs=2, nm=0)
    assert sorted(os.listdir(tmp_path)) == ['runs'] and os.listdir(inside) == ['cache.json']
    before = (inside / 'cache.json').read_bytes()

    def broken(src, dst):
        raise OSError(28, 'No space left on device')

    monkeypatch.setattr(os, 'replace', broken)
    with pytest.raises(OSError, match='No space left'):
        _run(inside / 'cache.json', (0, 1), None, lhs=2, nm=0)
    assert os.listdir(inside) == ['cache.json'] and (inside / 'cache.json').read_bytes() == before


@pytest.mark.parametrize('content, match', [
    (None, r'--cache .*: a directory; allowed a JSON file'),
    (b'\x00garbage{', r'--cache .*: not an identify cache \('),
    (b'[1, 2, 3]', r'--cache .*: not an identify cache \(expected'),
    (b'{"format": "boom_roll_sim.identify cache 2", "rows": {"k": 3}}', r'not an identify cache'),
    (b'{"{\\"damper_lever_arm\\": 1.0}": {"values": {}, "model": {}}}',
     r'--cache .*: an older identify cache, its figures not keyed by the machine and terrain'),
])
def test_a_cache_that_is_no_cache_is_refused_by_name(tmp_path, content, match):
    path = tmp_path / 'cache.json'
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    with pytest.raises(CacheError, match=match):
        Cache(path)


def test_the_committed_caches_are_refused_as_older_not_misread():
    from boom_roll_sim.machine import config_dir

    with pytest.raises(CacheError, match='an older identify cache'):
        Cache(config_dir() / 'identify_cache_30m_bounded.json')


@pytest.mark.parametrize('special', ['/dev/zero', 'fifo'])
def test_a_cache_that_is_no_regular_file_is_refused_before_reading(tmp_path, special):
    path = Path(special) if special.startswith('/') else tmp_path / special
    if special == 'fifo':
        os.mkfifo(path)
    with pytest.raises(CacheError, match=r'--cache .*: a (device|FIFO); allowed a regular file'):
        Cache(path)


def test_write_fails_cleanly_on_a_machine_file_without_the_parameter(tmp_path, monkeypatch, capsys):
    """A machine file that extends another has no line to set: exit 1, the file unchanged."""
    monkeypatch.setattr(identify, 'figures', _figures_by_settings([]))
    machine = tmp_path / 'm.yaml'
    machine.write_text('extends: 30m\nparameters: {}\n')
    code = identify.main(['--machine', str(machine), '--cache', str(tmp_path / 'c.json'),
                          '--free', 'mr_yield_fraction_0A,damper_lever_arm', '--lhs', '2', '--nm', '0',
                          '--write'])
    assert code == 1
    assert capsys.readouterr().err == (f'identify: --write: {machine}: no line for '
                                       'mr_yield_fraction_0A; the machine file is unchanged\n')
    assert machine.read_text() == 'extends: 30m\nparameters: {}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['c.json', 'm.yaml']
