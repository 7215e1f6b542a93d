"""Case keys, the JSON-lines cache and the chunked evaluator (with a stand-in batch)."""
from __future__ import annotations

import json
import subprocess
import sys
from types import SimpleNamespace

import pytest

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case
from boom_roll_study.tuning import cache as cache_mod
from boom_roll_study.tuning.cache import (
    CACHE_FILE,
    MODEL_PACKAGES,
    CaseCache,
    case_key,
    model_modules,
    model_version,
)
from boom_roll_study.tuning.errors import CacheError
from boom_roll_study.tuning.evaluate import Evaluator

BASE = Case('sine_3.5deg_4s', P(style='5'), seed=0, machine='30m', duration=None)


@pytest.mark.parametrize('other', [
    Case('sine_3.5deg_5s', P(style='5')),
    Case('sine_3.5deg_4s', P(style='5', hold_time=0.501)),
    Case('sine_3.5deg_4s', P(style='5'), seed=1),
    Case('sine_3.5deg_4s', P(style='5'), machine='36m'),
    Case('sine_3.5deg_4s', P(style='5'), duration=30.0),
])
def test_key_changes_with_every_part_of_the_case(other):
    assert case_key(BASE) != case_key(other)


def test_key_is_stable_and_follows_the_model_version(monkeypatch):
    assert case_key(BASE) == case_key(Case('sine_3.5deg_4s', P(style='5')))
    assert len(model_version()) == 16
    before = case_key(BASE)
    monkeypatch.setattr(cache_mod, 'model_version', lambda: 'a-changed-model')
    assert case_key(BASE) != before


# What a batch simulation really loads, in a fresh interpreter: every module of the sim,
# controller and common packages it imports must be in the model hash.
_LOADED = """
import sys
from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
run_batch([Case('sine_3.5deg_4s', ControllerParams(style=s, wing_trigger=True, lag_match=True),
                duration=0.5) for s in ('5', '6', 'skyhook')])
print('rclpy' in sys.modules)
print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in {packages!r})))
"""


def test_every_module_the_batch_simulation_loads_is_in_the_model_hash():
    out = subprocess.run([sys.executable, '-c', _LOADED.format(packages=set(MODEL_PACKAGES))],
                         capture_output=True, text=True, timeout=120, check=True).stdout.splitlines()
    assert out[0] == 'False'  # no ROS edge on the way: they stay out of the hash
    loaded = set(out[1].split())
    assert {'boom_roll_controller.core', 'boom_roll_common.damper', 'boom_roll_sim.model'} <= loaded
    assert loaded - set(model_modules()) == set()


def test_a_model_module_that_does_not_exist_fails_loudly(monkeypatch):
    monkeypatch.setattr(cache_mod, 'MODEL_ROOTS', ('boom_roll_sim.batch', 'boom_roll_controller.damper'))
    model_modules.cache_clear()
    try:
        with pytest.raises(CacheError, match=r"model module 'boom_roll_controller.damper' has no source"):
            model_modules()
    finally:
        monkeypatch.undo()
        model_modules.cache_clear()


def test_cache_round_trip_on_disk(tmp_path):
    c = CaseCache(tmp_path / 'c')
    c.put_many([('k1', BASE, {'std_r2_height_m': 0.5, 'x': float('nan')})])
    again = CaseCache(tmp_path / 'c')
    assert len(again) == 1
    assert again.get('k1')['std_r2_height_m'] == 0.5
    row = json.loads((tmp_path / 'c' / CACHE_FILE).read_text())
    assert row['case']['scenario'] == 'sine_3.5deg_4s' and row['case']['params']['style'] == '5'


def test_line_cut_by_a_kill_is_skipped_and_the_next_append_is_readable(tmp_path):
    c = CaseCache(tmp_path)
    c.put_many([('k1', BASE, {'a': 1.0})])
    with (tmp_path / CACHE_FILE).open('a') as f:
        f.write('{"key": "k2", "metrics": {"a": 2')  # no closing, no newline
    c2 = CaseCache(tmp_path)
    assert c2.skipped_lines == 1 and c2.get('k2') is None
    c2.put_many([('k3', BASE, {'a': 3.0})])
    c3 = CaseCache(tmp_path)
    assert c3.get('k1') == {'a': 1.0} and c3.get('k3') == {'a': 3.0} and c3.skipped_lines == 1


def test_cache_dir_that_cannot_be_created(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    with pytest.raises(CacheError, match=r'file/sub: cannot create the cache directory'):
        CaseCache(blocker / 'sub')


class FakeBatch:
    """Stands in for run_batch: metrics from the case, every call recorded."""

    def __init__(self) -> None:
        self.calls: list[list[str]] = []

    def __call__(self, cases):
        self.calls.append([c.scenario for c in cases])
        return [SimpleNamespace(metrics={'hold': c.controller.hold_time, 'seed': float(c.seed)})
                for c in cases]


def test_evaluator_chunks_by_family_dedupes_and_reuses(tmp_path):
    cases = [Case(s, P(style='5', hold_time=h)) for s in ('sine_1.0deg_2s', 'ramp', 'sine_2.0deg_2s')
             for h in (0.1, 0.2, 0.3)]
    cases.append(cases[0])  # the same case twice is run once
    fb = FakeBatch()
    ev = Evaluator(CaseCache(tmp_path), chunk_size=4, batch=fb)
    got = ev.metrics(cases)
    assert [m['hold'] for m in got] == [c.controller.hold_time for c in cases]
    assert ev.evaluated == 9 and ev.reused == 0  # the duplicate was not in the cache yet
    assert fb.calls == [['ramp'] * 3, ['sine_1.0deg_2s'] * 3 + ['sine_2.0deg_2s'],
                        ['sine_2.0deg_2s'] * 2]
    ev2 = Evaluator(CaseCache(tmp_path), batch=fb)
    assert ev2.metrics(cases) == got
    assert ev2.evaluated == 0 and len(fb.calls) == 3


def test_interrupted_evaluation_keeps_finished_chunks(tmp_path):
    cases = [Case('sine_1.0deg_2s', P(style='5', hold_time=0.01 * i)) for i in range(10)]
    fb = FakeBatch()

    def dies_on_second_call(cs):
        if fb.calls:
            raise KeyboardInterrupt
        return fb(cs)

    with pytest.raises(KeyboardInterrupt):
        Evaluator(CaseCache(tmp_path), chunk_size=4, batch=dies_on_second_call).metrics(cases)
    ev = Evaluator(CaseCache(tmp_path), chunk_size=4, batch=fb)
    ev.metrics(cases)
    assert ev.evaluated == 6 and ev.reused == 4
