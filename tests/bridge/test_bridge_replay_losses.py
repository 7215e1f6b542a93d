"""A replay that loses data says so, by name and count: a .blf or .asc cut short (head -c),
frames out of time order beyond the reorder window; frames out of order within it are sorted
and said so. What the counts are: ReplayReport.losses() (ReplayFeed.losses() in the node)."""
from __future__ import annotations

import can
import pytest

from boom_roll_bridge.replay import REORDER_WINDOW_S, ReplayReport, open_log_writer, read_log


def write_log(path, stamps):
    writer = open_log_writer(path)
    for i, t in enumerate(stamps):
        writer.on_message_received(can.Message(timestamp=t, arbitration_id=0x100 + i % 7,
                                               is_extended_id=False, data=bytes([i % 256] * 8)))
    writer.stop()


def write_candump(path, stamps):
    """By hand: python-can's writer clamps a stamp that goes backwards to the previous one."""
    path.write_text(''.join(f'({t:.6f}) can0 {0x100 + i % 7:03X}#{i % 256:02X}\n' for i, t in enumerate(stamps)))


def replay(path) -> tuple[list[can.Message], ReplayReport]:
    report = ReplayReport(path)
    return list(read_log(path, report)), report


@pytest.fixture(scope='module')
def good_blf(tmp_path_factory):
    path = tmp_path_factory.mktemp('blf') / 'good.blf'
    write_log(path, [1.0 + 0.01 * i for i in range(1000)])
    return path


@pytest.mark.parametrize('size', [1000, 2000, 4000, 6000])
def test_a_blf_cut_short_is_a_loss_named_with_its_missing_frames(good_blf, tmp_path, size):
    path = tmp_path / 'cut.blf'
    path.write_bytes(good_blf.read_bytes()[:size])
    got, report = replay(path)
    assert len(got) < 1000 and report.lost
    assert report.missing == 1000 - len(got), report.truncated
    assert report.losses()['truncated'] == 1 and report.losses()['missing'] == report.missing
    assert f'the file is {size} of the ' in report.truncated and 'ends mid-block' in report.truncated
    assert 'log corrupt after that' in report.summary()


def test_an_intact_blf_loses_nothing(good_blf):
    got, report = replay(good_blf)
    assert len(got) == 1000 and not report.lost and report.losses() == {
        'bad': 0, 'skipped': 0, 'truncated': 0, 'missing': 0, 'out_of_order': 0}


@pytest.mark.parametrize('suffix, cut', [('.asc', 30000), ('.asc', None), ('.log', None), ('.csv', None),
                                         ('.trc', None)])
def test_a_text_log_cut_short_is_a_loss(tmp_path, suffix, cut):
    good = tmp_path / f'good{suffix}'
    write_log(good, [1.0 + 0.01 * i for i in range(1000)])
    data = good.read_bytes()
    cut = cut or data.index(b'\n', len(data) // 2) - 3  # mid-line
    assert len(data) > cut
    path = tmp_path / f'cut{suffix}'
    path.write_bytes(data[:cut])
    got, report = replay(path)
    assert report.lost and report.truncated, report.summary()
    assert 'cut short' in report.truncated
    assert 'log corrupt after that' in report.summary()
    whole, intact = replay(good)
    assert not intact.lost and len(whole) == 1000


def test_an_asc_cut_at_a_line_end_still_misses_its_end_of_block(tmp_path):
    good = tmp_path / 'good.asc'
    write_log(good, [1.0 + 0.01 * i for i in range(100)])
    text = good.read_text()
    path = tmp_path / 'cut.asc'
    path.write_text(text[:text.index('\n', len(text) // 2) + 1])
    _, report = replay(path)
    assert 'no "End TriggerBlock"' in report.truncated and report.lost


def test_halves_swapped_within_the_window_are_sorted_and_said_so(tmp_path):
    path = tmp_path / 'swapped.log'
    stamps = [10.0 + 0.005 * i for i in range(200)]  # 1 s
    write_candump(path, stamps[100:] + stamps[:100])
    got, report = replay(path)
    assert [m.timestamp for m in got] == pytest.approx(stamps)
    assert not report.lost and report.sorted_frames == 100
    assert any('100 frames out of time order by up to' in n and 'sorted' in n for n in report.notes)


def test_a_reversed_log_within_the_window_is_replayed_sorted(tmp_path):
    path = tmp_path / 'reversed.log'
    stamps = [10.0 + 0.004 * i for i in range(200)]  # 0.8 s
    write_candump(path, stamps[::-1])
    got, report = replay(path)
    assert [m.timestamp for m in got] == pytest.approx(stamps) and not report.lost


def test_a_reversed_log_longer_than_the_window_stops_and_counts_the_rest(tmp_path):
    path = tmp_path / 'reversed.log'
    stamps = [10.0 + 0.01 * i for i in range(200)]  # 2 s
    write_candump(path, stamps[::-1])
    got, report = replay(path)
    assert len(got) + report.out_of_order == 200 and report.out_of_order > 0 and report.lost
    times = [m.timestamp for m in got]
    assert times == sorted(times)  # what went out went out in time order


def test_a_jump_back_beyond_the_window_stops_there_and_counts_the_rest(tmp_path):
    path = tmp_path / 'jump.log'
    late = [20.0 + 0.01 * i for i in range(300)]  # 3 s, then back to 10 s
    early = [10.0 + 0.01 * i for i in range(50)]
    write_candump(path, late + early)
    got, report = replay(path)
    assert [m.timestamp for m in got] == pytest.approx(late)  # all before the jump, in order
    assert report.out_of_order == 50 and report.lost and report.losses()['out_of_order'] == 50
    assert '50 frames out of time order not replayed' in report.summary()
    assert any(f'more than {REORDER_WINDOW_S:g} s out of time order' in n and 'stops there' in n
               for n in report.notes)


def bridge_replay(env, path) -> tuple[int, list[str]]:
    import subprocess
    from pathlib import Path

    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('boom_roll_bridge')) / 'lib' / 'boom_roll_bridge' / 'bridge'
    done = subprocess.run([str(exe), '--ros-args', '-p', f'replay_file:={path}', '-p', 'replay_rate:=0.0'],
                          env=env, capture_output=True, text=True, timeout=120)
    return done.returncode, [line for line in done.stderr.splitlines() if line.startswith('bridge: ')]


@pytest.fixture(scope='module')
def sim_blf(tmp_path_factory):
    from support.can_logs import write_sim_can_log

    path = tmp_path_factory.mktemp('sim') / 'wing_raise.blf'
    assert write_sim_can_log(path, seconds=1.0) > 0
    return path


def test_the_bridge_program_ends_with_the_replay_and_its_exit_code(ros_subprocess_env, sim_blf, tmp_path):
    env = ros_subprocess_env(4)
    assert bridge_replay(env, sim_blf) == (0, [])
    cut = tmp_path / 'cut.blf'
    cut.write_bytes(sim_blf.read_bytes()[:len(sim_blf.read_bytes()) // 2])
    rc, err = bridge_replay(env, cut)
    assert rc == 1 and len(err) == 1 and 'the log ends mid-block' in err[0] and 'frames of its header' in err[0]
    garbage = tmp_path / 'garbage.blf'
    garbage.write_bytes(bytes(range(256)) * 10)
    rc, err = bridge_replay(env, garbage)
    assert (rc, err) == (2, [f'bridge: refusing to start: {garbage}: cannot open CAN log: BLFParseError: '
                             'Unexpected file format'])
