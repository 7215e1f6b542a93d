"""The vehicle's summary: the fail-safe share of the run and its reasons, how much of the run
the bag holds (exit 1 when not all of it), and a refusal when another graph shares the domain."""
from __future__ import annotations

from pathlib import Path

import pytest

from boom_roll_bringup.vehicle import main
from boom_roll_recorder.errors import RecordingError
from boom_roll_recorder.writer import BagWriter

pytestmark = pytest.mark.slow

EPOCH = 1.7e9  # the log's time line (support.can_logs.write_sim_can_log)


def _replay(log: Path, *extra: str) -> list[str]:
    return ['--replay', str(log), '--replay-rate', '0', *extra]


def test_a_replay_in_fail_safe_says_so_and_why(sim_can_log: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(_replay(sim_can_log, '--set', 'style=6', '--set', 'left_sensor=XX')) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith('vehicle: fail-safe')]
    assert len(line) == 1
    assert line[0].startswith('vehicle: fail-safe 100.0 % of the run (')
    assert 'configured height sensor not in the message' in line[0]


def test_a_replay_with_its_whole_bag_says_so(sim_can_log: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(_replay(sim_can_log, '--bag', str(tmp_path / 'bag'))) == 0
    out = capsys.readouterr().out
    assert 'vehicle: fail-safe ' in out
    assert f'vehicle: bag {tmp_path / "bag"}: ' in out and ' s recorded' in out
    assert 'INCOMPLETE' not in out


def test_a_lockstep_replay_says_its_ticks_and_missed_answers(
        sim_can_log: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import can

    stamps = [frame.timestamp for frame in can.LogReader(str(sim_can_log))]
    ticks = -(-round((stamps[-1] - stamps[0]) * 1e9) // 20_000_000)  # periods to the last frame
    assert main(_replay(sim_can_log)) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith('vehicle: lock-step')]
    assert line == [f'vehicle: lock-step: {ticks} ticks, 0 without a controller answer within 2 s']


def test_a_bag_that_stopped_early_is_exit_1_saying_how_much_it_holds(
        sim_can_log: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    write = BagWriter.write

    def failing(self, topic_id, timestamp_ns, data):
        if timestamp_ns >= int((EPOCH + 1.5) * 1e9):
            raise RecordingError(f'bag {self.path}: writing failed: [Errno 28] No space left (injected)')
        return write(self, topic_id, timestamp_ns, data)

    monkeypatch.setattr(BagWriter, 'write', failing)
    assert main(_replay(sim_can_log, '--bag', str(tmp_path / 'bag'))) == 1
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith('vehicle: bag ')]
    assert len(err) == 1
    assert 'INCOMPLETE, 1.' in err[0] and ' s recorded: writing failed: [Errno 28]' in err[0]


def test_a_replay_with_another_clock_in_its_domain_is_refused(
        sim_can_log: Path, ros_context, capsys: pytest.CaptureFixture[str]) -> None:
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    intruder = Node('intruder', context=ros_context, start_parameter_services=False)
    intruder.create_publisher(Clock, '/clock', 10)
    try:
        assert main(_replay(sim_can_log)) == 2
    finally:
        intruder.destroy_node()
    err = [x for x in capsys.readouterr().err.splitlines() if x.startswith('vehicle: ')]
    assert len(err) == 1
    assert err[0].startswith('vehicle: stopped: lock-step: another graph shares ROS domain ')
    assert '/clock: 2 publishers (' in err[0]
