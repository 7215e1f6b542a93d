"""A replay through the bridge node ends with its one-line summary and the exit code it earns:
0 all replayed, 1 a line lost or no usable frame, 2 a log that cannot be read at all."""
from __future__ import annotations

import pytest
from tests.bridge.test_bridge_replay import T0, recorded, write_log

from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import subprocess_env


def _replay(ros_context, spin, path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    bridge = BridgeNode(context=ros_context, parameter_overrides=[
        Parameter('replay_file', value=str(path)), Parameter('replay_rate', value=0.0)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(bridge)
    try:
        assert spin(executor, lambda: bridge.replay_finished, 20.0)
        code = bridge.finish_replay()
        return code, bridge.replay_summary()[0], bridge.codec.stats.decoded
    finally:
        executor.shutdown(timeout_sec=1.0)
        bridge.destroy_node()


def test_a_good_log_is_rc_0_with_its_counts(ros_context, spin, tmp_path, sim_codec):
    path = tmp_path / 'drive.blf'
    write_log(path, recorded(sim_codec))
    code, text, decoded = _replay(ros_context, spin, path)
    assert code == 0 and decoded == 20
    assert text == f'replay {path}: 20 frames read, 20 decoded, 0 unknown id, 0 undecodable, 0 bad, 0 skipped lines'


@pytest.mark.parametrize('content', ['', 'not a CAN log\n'])
def test_a_log_without_usable_frames_is_rc_1(ros_context, spin, tmp_path, content):
    path = tmp_path / 'empty.asc'
    path.write_text(content)
    code, text, _ = _replay(ros_context, spin, path)
    assert code == 1
    assert text.startswith(f'replay {path}: 0 frames read, 0 decoded') and text.endswith('no usable frame in the log')


def test_a_bad_line_is_skipped_the_rest_replayed_and_rc_1(ros_context, spin, tmp_path, sim_codec):
    path = tmp_path / 'drive.log'
    write_log(path, recorded(sim_codec))
    lines = path.read_text().splitlines(keepends=True)
    lines[4] = '(garbage\n'
    path.write_text(''.join(lines))
    code, text, decoded = _replay(ros_context, spin, path)
    assert code == 1 and decoded == 19
    assert '19 frames read, 19 decoded' in text and '1 bad (line 5: ValueError' in text


def test_an_unreadable_log_is_refused_at_configure(tmp_path):
    from boom_roll_bridge.errors import ReplayError

    path = tmp_path / 'broken.blf'
    path.write_bytes(b'not a blf file' * 10)
    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'unreadable': Refusal('bridge', {
        'replay_file': str(path), 'replay_rate': 0.0})}, subprocess_env(5))
    with pytest.raises(ReplayError, match=f'{path}: cannot open CAN log: BLFParseError'):
        refused.raise_for('unreadable')


def test_stamps_beyond_2038_replay_as_valid_ros_time(ros_context, spin, tmp_path, sim_codec):
    frames = recorded(sim_codec)
    for f in frames:
        f.timestamp += 2459565876.0 - T0
    path = tmp_path / 'future.blf'
    write_log(path, frames)
    code, text, decoded = _replay(ros_context, spin, path)
    assert code == 0 and decoded == 20 and 'stamps shifted by -1459565876 s' in text
    assert '0 undecodable' in text  # published: rclpy took every stamp
