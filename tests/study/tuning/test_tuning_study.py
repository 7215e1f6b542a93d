"""End to end on short runs: the CLI writes a front and a preset; a rerun simulates nothing;
an interrupted run resumes to the same result."""
from __future__ import annotations

import csv
import re

import pytest

from boom_roll_controller.params import load_params_file
from boom_roll_sim.batch import run_batch
from boom_roll_study.tuning.cache import CaseCache
from boom_roll_study.tuning.cli import main
from boom_roll_study.tuning.evaluate import Evaluator
from boom_roll_study.tuning.study import REFERENCES, StudyConfig, run_study
from boom_roll_study.tuning.suites import SUITES, get_suite

pytestmark = pytest.mark.slow

ARGS = ['--samples', '6', '--seed', '1', '--suite', 'quick', '--max-duration', '3',
        '--starts', '2', '--opt-evals', '4', '--max-chassis-increase', '5', '--no-progress']
# The same study as ARGS, as the API sees it.
CONFIG = StudyConfig(samples=6, seed=1, suite='quick', max_duration=3.0, starts=2, opt_evals=4,
                     max_chassis_increase=0.05)


@pytest.fixture(scope='module')
def cli_run(tmp_path_factory):
    d = tmp_path_factory.mktemp('tune')
    preset = d / 'controller_tuned.yaml'
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(ARGS + ['--cache', str(d / 'cache'), '--out', str(d / 'out'),
                          '--write-preset', str(preset)])
    return rc, buf.getvalue(), d, preset


def test_cli_writes_report_front_plot_and_a_preset_that_loads(cli_run):
    rc, out, d, preset = cli_run
    assert rc == 0, out
    report = (d / 'out' / 'tuning_report.md').read_text()
    assert '## Pareto front' in report and '## Held-out check' in report
    assert (d / 'out' / 'pareto.png').read_bytes()[:4] == b'\x89PNG'
    rows = list(csv.DictReader((d / 'out' / 'points.csv').open()))
    front = [r for r in rows if r['on_front'] == '1']
    assert front and len(rows) >= 6
    assert {r['origin'] for r in rows} == {'sample', 'optimiser', 'study'}
    # No front point is dominated by any evaluated point.
    for f in front:
        hf, cf = float(f['height_ratio']), float(f['chassis_increase'])
        assert not any(float(r['height_ratio']) <= hf and float(r['chassis_increase']) <= cf and
                       (float(r['height_ratio']) < hf or float(r['chassis_increase']) < cf)
                       for r in rows)
    params = load_params_file(preset)
    text = preset.read_text()
    assert text.startswith('# Tuned by `tune --samples 6')
    for scenario in ('sine_3.5deg_4s', 'ramp', 'wing_raise'):
        assert re.search(rf'^#\s+{scenario}\s+\S+ (mm|deg) \(\d\.\d\dx of', text, re.M)
    assert 'Held-out check' in text
    # The chosen setting is the best feasible evaluated one (lowest objective).
    best = min(rows, key=lambda r: float(r['objective']))
    assert params.style == best['style']
    assert params.triggered_current == pytest.approx(float(best['triggered_current_A']))


def test_second_run_with_the_same_args_simulates_nothing(cli_run):
    _, _, d, preset = cli_run
    ev = Evaluator(CaseCache(d / 'cache'))
    r = run_study(CONFIG, ev)
    assert ev.evaluated == 0 and ev.reused > 0
    assert r.best.params == load_params_file(preset)


def test_interrupted_run_resumes_where_it_stopped(cli_run, tmp_path):
    _, _, d, preset = cli_run
    total = len(CaseCache(d / 'cache'))
    calls = []

    def dies_on_second_chunk(cases):
        if calls:
            raise KeyboardInterrupt
        calls.append(len(cases))
        return run_batch(cases)

    with pytest.raises(KeyboardInterrupt):
        run_study(CONFIG, Evaluator(CaseCache(tmp_path), batch=dies_on_second_chunk))
    assert len(CaseCache(tmp_path)) == calls[0] > 0
    ev = Evaluator(CaseCache(tmp_path))
    r = run_study(CONFIG, ev)
    assert ev.evaluated == total - calls[0]
    assert r.best.params == load_params_file(preset)


def test_help_and_bad_arguments(capsys):
    with pytest.raises(SystemExit) as e:
        main(['--help'])
    assert e.value.code == 0 and 'usage: tune' in capsys.readouterr().out
    assert main(['--samples', '2', '--styles', '5,wing', '--no-cache', '--no-progress']) == 2
    assert "styles ['5', 'wing'] invalid" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(['--range', 'hold_time=1'])
    assert e.value.code == 2 and 'must be NAME=LO,HI' in capsys.readouterr().err


@pytest.mark.parametrize('machine,match', [
    ('40m', r"unknown machine '40m'.*known: \['30m', '30m_balanced', '30m_imu', '30m_terrain', '30m_wing', '36m'\]"),
    ('/nonexistent/m.yaml', r'/nonexistent/m.yaml'),
])
def test_bad_machine_fails_before_simulating(capsys, tmp_path, machine, match):
    assert main(['--samples', '2', '--machine', machine, '--cache', str(tmp_path),
                 '--no-progress']) == 2
    assert re.search(match, capsys.readouterr().err)
    assert len(CaseCache(tmp_path)) == 0


def test_imu_machine_reaches_the_simulator_and_the_cache_key():
    # Style 5 reads the chassis rate: from the 100 Hz IMU it triggers differently than from
    # the 10 Hz GPS, so the same setting on the same item scores differently.
    ev = Evaluator()
    item = SUITES['quick'].tuning[0]
    p = REFERENCES[next(iter(REFERENCES))]
    gps, imu = (ev.metrics(get_suite('quick', m, 4.0).cases([item], p))[0]
                for m in ('30m', '30m_imu'))
    assert ev.evaluated == 2
    assert gps['trigger_duty_cycle'] != imu['trigger_duty_cycle']
    assert {c.machine for c in get_suite('full', '30m_imu').cases(SUITES['full'].heldout, p)} == \
        {'30m_imu'}
