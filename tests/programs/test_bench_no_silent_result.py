"""No silent wrong result from the bench: a graph of its own, a refusal when another graph
shares its domain, an incomplete bag is a failure, and the fail-safe share is stated."""
from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from boom_roll_bringup.bench import BenchConfig, run_bench
from boom_roll_bringup.bench_cli import main
from boom_roll_bringup.bench_report import print_runs
from boom_roll_recorder.errors import RecordingError
from boom_roll_recorder.writer import BagWriter

pytestmark = pytest.mark.slow

RUN = """
import json, sys
from boom_roll_bringup.bench import BenchConfig, run_bench
r = run_bench(BenchConfig(scenario='sine_3.5deg_4s', style='constant', duration=3.0))
s = r.series
print(json.dumps({'domain': r.domain, 'reserved': r.domain_reserved, 'metrics': r.metrics,
                  'command_t': s.command_t.tolist(), 'current': s.current.tolist(),
                  'boom_t': s.boom_t.tolist(), 'boom_roll': s.boom_roll.tolist()}))
"""


def _bench_process(env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, '-c', RUN], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env)


def _result(proc: subprocess.Popen[str]) -> dict:
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0
    return json.loads(out.strip().splitlines()[-1])


def test_two_benches_started_at_once_give_their_solo_numbers(ros_subprocess_env) -> None:
    env = ros_subprocess_env(1)  # the same ROS_DOMAIN_ID for both: 'auto' must part them
    both = [_bench_process(env), _bench_process(env)]
    parallel = [_result(proc) for proc in both]
    solo = _result(_bench_process(env))
    assert parallel[0]['domain'] != parallel[1]['domain']
    assert all(r['reserved'] for r in parallel)
    for run in parallel:
        for key in ('command_t', 'current', 'boom_t', 'boom_roll'):
            assert run[key] == solo[key], key  # sample for sample, bit for bit
        assert run['metrics']['mean_current_a'] == solo['metrics']['mean_current_a']
        assert run['metrics']['trigger_duty_cycle'] == solo['metrics']['trigger_duty_cycle'] == 0.0


def test_the_summary_names_the_domain(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['--duration', '0.5']) == 0
    out = capsys.readouterr().out
    assert 'ROS domain 1' in out and '(reserved)' in out


@pytest.fixture
def disk_full_at_1_5_s(monkeypatch: pytest.MonkeyPatch) -> None:
    """The bag's writer fails on the first message logged at sim time >= 1.5 s."""
    write = BagWriter.write

    def failing(self, topic_id, timestamp_ns, data):
        if timestamp_ns >= 1_500_000_000:
            raise RecordingError(f'bag {self.path}: writing failed: [Errno 28] No space left (injected)')
        return write(self, topic_id, timestamp_ns, data)

    monkeypatch.setattr(BagWriter, 'write', failing)


def test_a_recorder_that_stopped_early_makes_the_run_incomplete(tmp_path: Path,
                                                                disk_full_at_1_5_s) -> None:
    result = run_bench(BenchConfig(duration=3.0, bag=tmp_path / 'bag'))
    assert not result.recording_complete
    assert result.recorded_until is not None and 1.0 < result.recorded_until < 1.5
    assert result.recording_summary().startswith(f'bag {tmp_path / "bag"}: INCOMPLETE, 1.')
    assert ' of 3.00 s sim time recorded: ' in result.recording_summary()
    assert 'No space left (injected)' in result.recording_summary()


def test_bench_exits_1_and_says_how_much_the_bag_holds(tmp_path: Path, disk_full_at_1_5_s,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['--duration', '3', '--bag', str(tmp_path / 'bag')]) == 1
    captured = capsys.readouterr()
    assert 'INCOMPLETE, 1.' in captured.out
    assert any(line.startswith('bench: style 5: bag ') and ' of 3.00 s sim time recorded' in line
               for line in captured.err.splitlines())


def test_a_complete_recording_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['--duration', '1', '--bag', str(tmp_path / 'bag')]) == 0
    assert f'bag {tmp_path / "bag"}: 1.00 of 1.00 s sim time recorded' in capsys.readouterr().out


def test_a_run_in_fail_safe_says_so_and_why() -> None:
    result = run_bench(BenchConfig(style='6', overrides=('left_sensor=XX',), duration=1.0))
    assert result.failsafe.share == 1.0
    assert any('configured height sensor not in the message' in reason
               for reason in result.failsafe.reasons())
    out = io.StringIO()
    print_runs([result], out)
    assert 'fail-safe 100.0 % of the run (50 of 50 ticks): ' in out.getvalue()


def test_a_quiet_run_states_its_small_fail_safe_share() -> None:
    result = run_bench(BenchConfig(duration=1.0))
    assert 0.0 <= result.failsafe.share < 0.1
    assert os.environ.get('ROS_DOMAIN_ID') != str(result.domain)


@pytest.mark.parametrize('seconds', ['0.02', '0.05'])
def test_a_run_shorter_than_the_metrics_filter_gives_n_a_not_a_traceback(
        seconds: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['--duration', seconds, '--bag', str(tmp_path / 'bag')]) == 0
    captured = capsys.readouterr()
    assert 'std_boom_roll [deg]' in captured.out and 'n/a' in captured.out
    assert 'Traceback' not in captured.err


def test_a_recorder_at_the_disk_reserve_makes_the_run_incomplete(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The recorder's own stop: free space below min_free_bytes at a checkpoint once the bag
    holds 600 messages (about 2 s of the run), as a disk filling up mid-run."""
    checkpoint = BagWriter.checkpoint

    def filling(self):
        if self.durable_count + self.pending_count > 600:
            self.min_free_bytes = 2**62
        return checkpoint(self)

    monkeypatch.setattr(BagWriter, 'checkpoint', filling)
    result = run_bench(BenchConfig(duration=8.0, bag=tmp_path / 'bag'))
    assert not result.recording_complete
    assert 0.5 < result.recorded_until < 8.0
    summary = result.recording_summary()
    assert ' of 8.00 s sim time recorded: only ' in summary and 'MiB left on the disk' in summary
    from boom_roll_study.report.bagio import read_bag

    assert read_bag(tmp_path / 'bag').counts['/boom/state'] > 0  # closed normally: readable


FULL_DISK_BENCH = """
import sys
from boom_roll_bringup.bench_cli import main
from boom_roll_recorder.writer import BagWriter
checkpoint = BagWriter.checkpoint
def full(self):
    self.min_free_bytes = 2**62
    return checkpoint(self)
BagWriter.checkpoint = full
sys.exit(main(sys.argv[1:]))
"""


def test_a_disk_already_below_the_reserve_is_refused_before_the_run(tmp_path: Path, ros_subprocess_env) -> None:
    # As a process: the refusal tears down a graph just built, and in a long-lived pytest
    # worker such a teardown has hung it (README, Tests).
    done = subprocess.run([sys.executable, '-c', FULL_DISK_BENCH, '--duration', '2', '--bag', str(tmp_path / 'bag')],
                          env=ros_subprocess_env(2), capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr[-2000:]
    err = [line for line in done.stderr.splitlines() if line.startswith('bench:')]
    assert len(err) == 1 and err[0].startswith(f'bench: cannot record to {tmp_path / "bag"}: ')
    assert 'MiB left on the disk' in err[0]
