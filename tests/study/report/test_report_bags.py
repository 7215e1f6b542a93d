"""`report` on bags written in the test: the same numbers as study_metrics on the same series,
dropouts excluded and counted, Markdown/HTML with PNGs, group mode."""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.metrics import study_metrics
from boom_roll_study.report.bagio import read_bag, write_series_bag
from boom_roll_study.report.cli import main, parse_groups
from boom_roll_study.report.errors import BagReadError, ReportError

WINDOW = (0.0, 6.0)


@pytest.fixture(scope='module')
def runs():
    cases = [Case('wing_raise', ControllerParams(style='wing'), seed=s) for s in range(3)]
    cases += [Case('wing_raise', ControllerParams(style='constant'), seed=s) for s in range(3)]
    return run_batch(cases)


@pytest.fixture(scope='module')
def bags(runs, tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    return [write_series_bag(root / f'run{i}', r.series) for i, r in enumerate(runs)]


def with_dropouts(series, every=7, sensor='R2'):
    h = series.heights.copy()
    j = series.height_names.index(sensor)
    h[::every, j] = np.nan
    return dataclasses.replace(series, heights=h)


def test_bag_metrics_equal_study_metrics_on_the_same_series(runs, bags):
    run = read_bag(bags[0])
    assert run.origin == 0.0  # sim time kept: t = 0 stays the event start
    got = study_metrics(run.series, WINDOW)
    want = runs[0].metrics
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12, nan_ok=True), key


def test_report_table_prints_human_units(bags, capsys):
    assert main([str(bags[0]), '--start', '0', '--end', '6']) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith('StDev R2 height [mm]'))
    r2 = study_metrics(read_bag(bags[0]).series, WINDOW)['std_r2_height_m']
    assert float(line.split()[-1]) == pytest.approx(r2 * 1e3, abs=0.05)


def test_dropouts_are_counted_and_never_read_as_heights(runs, tmp_path, capsys):
    s = with_dropouts(runs[3].series)
    bag = write_series_bag(tmp_path / 'drops', s)
    read = read_bag(bag)
    r2 = read.series.heights[:, read.series.height_names.index('R2')]
    n_drop = int(np.count_nonzero(np.isnan(s.heights[:, s.height_names.index('R2')])))
    assert n_drop > 10 and np.count_nonzero(np.isnan(r2)) == n_drop
    m = study_metrics(read.series, WINDOW)
    finite = r2[np.isfinite(r2)]
    assert m['std_r2_height_m'] == pytest.approx(np.std(finite, ddof=1))
    assert m['r2_dropouts'] == n_drop
    assert main([str(bag), '--start', '0', '--end', '6']) == 0
    out = capsys.readouterr().out
    row = next(ln for ln in out.splitlines() if ln.startswith('R2 dropouts'))
    assert int(row.split()[-1]) == n_drop
    row = next(ln for ln in out.splitlines() if ln.startswith('All ultrasonic dropouts'))
    w = (s.heights_t >= WINDOW[0]) & (s.heights_t <= WINDOW[1] + 1e-9)
    assert int(row.split()[-1]) == int(np.count_nonzero(np.isnan(s.heights[w]))) >= n_drop


@pytest.mark.parametrize('fmt', ['md', 'html'])
def test_report_files_with_plots(bags, tmp_path, fmt):
    out = tmp_path / fmt
    assert main([str(bags[0]), str(bags[3]), '--format', fmt, '--out', str(out)]) == 0
    doc = (out / f'report.{fmt}').read_text()
    pngs = sorted(out.glob('*.png'))
    assert {'run0_timeseries.png', 'run3_timeseries.png', 'bars_std_r2_height_m.png'} <= {
        p.name for p in pngs}
    for p in pngs:
        assert p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and p.stat().st_size > 5000
        assert p.name in doc
    assert 'StDev R2 height [mm]' in doc


def test_group_mode_letters_and_anova(runs, bags, tmp_path, capsys):
    out = tmp_path / 'g'
    args = ['--group', f'wing={bags[0]}', str(bags[1]), str(bags[2]),
            '--group', f'constant={bags[3]},{bags[4]},{bags[5]}', '--start', '0', '--end', '6',
            '--format', 'md', '--out', str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    row = next(ln for ln in text.splitlines() if ln.startswith('StDev R2 height [mm]'))
    wing = np.mean([r.metrics['std_r2_height_m'] for r in runs[:3]]) * 1e3
    const = np.mean([r.metrics['std_r2_height_m'] for r in runs[3:]]) * 1e3
    assert f'{wing:.1f} +-' in row and f'{const:.1f} +-' in row
    # the wing trigger clearly lowers StDev R2: different letters, constant (larger) is 'a'
    assert re.findall(r'\] ([a-z]+)', row) == ['b', 'a']
    md = (out / 'report.md').read_text()
    assert 'ANOVA F' in md and (out / 'groups_std_r2_height_m.png').stat().st_size > 5000


@pytest.mark.parametrize('items,match', [
    ([['nobags']], 'expected NAME=BAG'),
    ([['=a']], 'empty group name'),
    ([['x=a'], ['x=b']], "'x' given twice"),
    ([['x=']], "'x': no bags"),
])
def test_bad_group_arguments(items, match):
    with pytest.raises(ReportError, match=match):
        parse_groups(items)


def test_parse_groups_takes_spaces_and_commas():
    assert {k: [p.name for p in v] for k, v in parse_groups([['a=x', 'y'], ['b=z,w']]).items()} == {
        'a': ['x', 'y'], 'b': ['z', 'w']}


def test_missing_bag_is_an_error_naming_it(tmp_path, capsys):
    with pytest.raises(BagReadError, match='nope: does not exist'):
        read_bag(tmp_path / 'nope')
    assert main([str(tmp_path / 'nope')]) == 2
    assert 'nope: does not exist' in capsys.readouterr().err


def test_a_message_that_does_not_decode_is_an_error_naming_the_topic(tmp_path):
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter

    bag = BagWriter(tmp_path / 'bad', fsync=False)
    bag.open()
    tid = bag.add_topic('/chassis/state', MessageTypes().definition('boom_roll_msgs/msg/ChassisState'))
    bag.write(tid, 1, b'\x00\x01\x00\x00\x07')  # a CDR header and one byte of a message
    bag.close()
    with pytest.raises(BagReadError, match=r'bad: topic /chassis/state \(boom_roll_msgs/msg/ChassisState\): '
                       'cannot decode a message'):
        read_bag(tmp_path / 'bad')


def test_wall_clock_stamps_count_from_the_first_sample(runs, tmp_path):
    from boom_roll_study.report.bagio import shift_series

    s = shift_series(runs[0].series, -1.7e9)  # as a field bag: epoch stamps
    run = read_bag(write_series_bag(tmp_path / 'field', s))
    assert run.origin == pytest.approx(1.7e9 + float(runs[0].series.boom_t[0]))
    assert float(run.series.boom_t[0]) == pytest.approx(0.0, abs=1e-6)


def test_empty_window_is_refused(bags, capsys):
    assert main([str(bags[0]), '--start', '5', '--end', '5']) == 2
    assert 'window [5, 5] s is empty' in capsys.readouterr().err


def test_format_without_out_is_a_usage_error(bags):
    with pytest.raises(SystemExit) as e:
        main([str(bags[0]), '--format', 'md'])
    assert e.value.code == 2
