"""The installed ``record`` program as a user runs it: help, SIGTERM, SIGKILL, bad paths."""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from boom_roll_recorder.writer import StorageFormat

REPO = Path(__file__).resolve().parents[2]
RECORD = REPO / 'install' / 'boom_roll_recorder' / 'lib' / 'boom_roll_recorder' / 'record'

pytestmark = pytest.mark.slow


def _values_on_disk(bag: Path) -> list[float] | None:
    """/seq values in the bag as it is on disk now (None while it does not open)."""
    import struct

    try:
        with Reader(bag) as reader:
            return [struct.unpack_from('<d', raw, 4)[0] for _, _, raw in reader.messages()]
    except Exception:  # noqa: BLE001 - mid-checkpoint or not created yet: try again
        return None


class _Publisher:
    """A /seq Float64 publisher (0, 1, 2, ...) on the domain of the record subprocess."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Float64

        self.rclpy = rclpy
        self.Float64 = Float64
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('seq_pub', context=self.context)
        self.pub = self.node.create_publisher(Float64, '/seq', 1000)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sent: list[float] = []  # monotonic time of each publish

    def publish_for(self, seconds: float, rate_hz: float = 500.0) -> None:
        end = time.monotonic() + seconds
        period = 1.0 / rate_hz
        next_t = time.monotonic()
        while (now := time.monotonic()) < end:
            if now >= next_t:
                self.pub.publish(self.Float64(data=float(len(self.sent))))
                self.sent.append(now)
                next_t += period
            self.executor.spin_once(timeout_sec=min(period, 0.002))

    def wait_matched(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while self.pub.get_subscription_count() < 1:
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def close(self) -> None:
        self.node.destroy_node()
        self.executor.shutdown()
        self.rclpy.try_shutdown(context=self.context)


@contextlib.contextmanager
def _recording(env: dict[str, str], tmp_path: Path, storage: StorageFormat):
    """`record` of /seq into tmp_path/bag, with a publisher matched to it and the first 100
    messages already checkpointed on disk; yields (process, bag, publisher, log)."""
    bag, log = tmp_path / 'bag', tmp_path / 'record.log'
    with log.open('w') as out:
        proc = subprocess.Popen(
            [str(RECORD), '-o', str(bag), '--storage', storage.value, '/seq'],
            env=env, stdout=out, stderr=subprocess.STDOUT,
        )
    publisher = _Publisher(int(env['ROS_DOMAIN_ID']))
    try:
        assert publisher.wait_matched(30.0), log.read_text()
        # Live checkpoints: the bag opens and fills while recording.
        _wait_on_disk(bag, 100, 20.0, publisher)
        yield proc, bag, publisher, log
    finally:
        if proc.poll() is None:
            proc.kill()
        publisher.close()


def _first_of_consecutive(values: list[float] | None) -> int:
    """The first /seq value of a bag whose values follow one another with no gap."""
    assert values is not None
    first = int(values[0])
    assert values == [float(v) for v in range(first, first + len(values))]  # no gap
    return first


def _wait_on_disk(bag: Path, count: int, timeout_s: float, publisher: _Publisher) -> list[float]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        publisher.publish_for(0.1)
        values = _values_on_disk(bag)
        if values is not None and len(values) >= count:
            return values
    raise AssertionError(f'{bag}: fewer than {count} messages on disk after {timeout_s} s')


def test_help_exits_zero():
    proc = subprocess.run([str(RECORD), '--help'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith('usage: record')
    assert '--storage {mcap,sqlite3}' in proc.stdout and '--exclude REGEX' in proc.stdout


def test_unwritable_output_fails_at_start_naming_it(ros_subprocess_env, tmp_path):
    (tmp_path / 'file').write_text('')
    proc = subprocess.run(
        [str(RECORD), '-o', str(tmp_path / 'file' / 'bag')],
        env=ros_subprocess_env(1), capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 2  # a refusal to start, as every program's
    assert f'record: bag {tmp_path / "file" / "bag"}: cannot create it' in proc.stderr


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_sigterm_closes_a_complete_bag(ros_subprocess_env, tmp_path, storage):
    with _recording(ros_subprocess_env(2), tmp_path, storage) as (proc, bag, publisher, log):
        publisher.publish_for(0.5)
        proc.send_signal(signal.SIGTERM)
        t_signal = time.monotonic()
        publisher.publish_for(0.2)  # still publishing while it shuts down
        assert proc.wait(timeout=10) == 0, log.read_text()
        shutdown_s = time.monotonic() - t_signal
    values = _values_on_disk(bag)
    first = _first_of_consecutive(values)
    sent_before_signal = sum(1 for t in publisher.sent if t < t_signal - 0.2)
    assert first + len(values) >= sent_before_signal
    with Reader(bag) as reader:
        assert reader.message_count == len(values)  # metadata.yaml of the closed bag
    if storage is StorageFormat.MCAP:
        with (bag / 'bag_0.mcap').open('rb') as stream:
            reader = make_reader(stream)
            assert sum(1 for _ in reader.iter_messages()) == len(values)
            assert reader.get_summary().statistics.message_count == len(values)
    print(f'shutdown after SIGTERM: {shutdown_s:.2f} s')
    assert shutdown_s < 5.0


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_sigkill_loses_at_most_the_last_second(ros_subprocess_env, tmp_path, storage):
    with _recording(ros_subprocess_env(3), tmp_path, storage) as (proc, bag, publisher, _):
        publisher.publish_for(1.5)
        os.kill(proc.pid, signal.SIGKILL)
        t_kill = time.monotonic()
        assert proc.wait(timeout=10) == -signal.SIGKILL
    values = _values_on_disk(bag)  # opens as it is, no repair
    assert values is not None, sorted(p.name for p in bag.iterdir())
    first = _first_of_consecutive(values)
    due = sum(1 for t in publisher.sent if t < t_kill - 1.0)
    assert first + len(values) >= due, (first, len(values), due, len(publisher.sent))
    lost = [t_kill - t for t in publisher.sent[first + len(values):] if t < t_kill]
    print(f'SIGKILL lost the last {len(lost)} messages, {max(lost, default=0.0):.2f} s')
    with Reader(bag) as reader:
        # metadata.yaml follows the storage file within microseconds (MCAP) or one
        # commit (sqlite3); a kill in between leaves it one checkpoint behind.
        if storage is StorageFormat.MCAP:
            assert reader.message_count == len(values)
        else:
            assert 0 <= len(values) - reader.message_count <= 400


def test_max_duration_stops_with_a_complete_bag(ros_subprocess_env, tmp_path):
    t0 = time.monotonic()
    proc = subprocess.run(
        [str(RECORD), '-o', str(tmp_path / 'bag'), '--max-duration', '0.5', '--no-fsync'],
        env=ros_subprocess_env(4), capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    # An otherwise empty graph: only the recorder's own /rosout, recorded as by `ros2 bag record -a`.
    assert 'on 1 topics' in proc.stderr
    with Reader(tmp_path / 'bag') as reader:
        assert [(c.topic, c.msgtype) for c in reader.connections] == [('/rosout', 'rcl_interfaces/msg/Log')]
        typestore = get_typestore(Stores.ROS2_JAZZY)
        names = {typestore.deserialize_cdr(raw, c.msgtype).name for c, _, raw in reader.messages()}
    assert names <= {'recorder'}
    assert time.monotonic() - t0 < 30.0


def test_recover_option_repairs_a_truncated_bag(tmp_path, capsys):
    from boom_roll_recorder.cli import main
    from boom_roll_recorder.typestore import MessageTypes
    from boom_roll_recorder.writer import BagWriter

    with BagWriter(tmp_path / 'bag', fsync=False) as bag:
        tid = bag.add_topic('/v', MessageTypes().definition('std_msgs/msg/Float64'))
        for i in range(30):
            bag.write(tid, i, b'\x00\x01\x00\x00' + bytes(8))
            if i % 10 == 9:
                bag.checkpoint()
    mcap = tmp_path / 'bag' / 'bag_0.mcap'
    mcap.write_bytes(mcap.read_bytes()[:-10])
    assert main(['--recover', str(tmp_path / 'bag')]) == 0
    assert capsys.readouterr().out.strip() == f'{tmp_path / "bag"}: 30 messages'
    assert main(['--recover', str(tmp_path / 'nothing')]) == 2
    assert capsys.readouterr().err == f'record: --recover {tmp_path / "nothing"}: no such bag\n'
    (tmp_path / 'not_a_bag').mkdir()
    assert main(['--recover', str(tmp_path / 'not_a_bag')]) == 1  # tried, could not repair
    assert 'not_a_bag: does not open' in capsys.readouterr().err
