"""RecorderNode in-process: publishers and recorder on one executor, bags read back."""
from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader

from boom_roll_recorder.errors import BagOpenError
from boom_roll_recorder.node import RecorderConfig, RecorderNode, StampSource
from boom_roll_recorder.typestore import MessageTypes
from boom_roll_recorder.writer import StorageFormat
from support.refused_nodes import Refusal, refuse_in_a_process
from support.ros import WHOLE_DOMAIN_ID, ros_context_on, subprocess_env
from support.rosidl import installed_type_hash

rclpy = pytest.importorskip('rclpy')
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from boom_roll_msgs.msg import BoomHeights, ChassisState, DamperCommand  # noqa: E402

NAN = float('nan')
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


# These tests assert on every topic of their domain, so no other test may share it, not even
# the lingering discovery of an earlier in-process graph of this worker (a vehicle's lifecycle
# topics turned up once): a domain of their own per worker, the last of its block (support.ros).
RECORDER_DOMAIN = WHOLE_DOMAIN_ID


@pytest.fixture
def ros_context():
    with ros_context_on(RECORDER_DOMAIN) as context:
        yield context


@pytest.fixture
def graph(ros_context):
    """(executor, publishing node, list of nodes to destroy) on the private context."""
    executor = SingleThreadedExecutor(context=ros_context)
    node = rclpy.create_node('pub', context=ros_context, start_parameter_services=False)
    executor.add_node(node)
    nodes = [node]
    yield executor, node, nodes
    for n in reversed(nodes):
        n.destroy_node()
    executor.shutdown()


def _recorder(graph, ros_context, output: Path, *, rosout: bool = False, **config) -> RecorderNode:
    """A recorder on the graph; /rosout (recorded by default) left out unless `rosout`."""
    executor, _, nodes = graph
    if not rosout and 'topics' not in config and 'exclude' not in config:
        config['exclude'] = '^/rosout$'
    recorder = RecorderNode(
        RecorderConfig(output=output, fsync=False, **config), context=ros_context,
        start_parameter_services=False,
    )
    executor.add_node(recorder)
    nodes.append(recorder)
    return recorder


def _matched(executor, spin, publishers, timeout_s=10.0) -> None:
    assert spin(executor, lambda: all(p.get_subscription_count() >= 1 for p in publishers), timeout_s)


def _chassis(i: int) -> ChassisState:
    msg = ChassisState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = i, 250_000_000
    msg.roll, msg.roll_rate, msg.speed, msg.source, msg.valid = 0.001 * i, NAN, 5.36, 1, True
    return msg


def _heights(i: int) -> BoomHeights:
    msg = BoomHeights()
    msg.names = ['L2', 'L1', 'R1', 'R2']
    msg.positions = [15.0, 5.0, -5.0, -15.0]
    msg.heights = [1.0 + 0.001 * i, NAN, 0.95, NAN]
    msg.valid = [True, False, True, False]
    msg.target_height = 1.0
    return msg


def _command(i: int) -> DamperCommand:
    msg = DamperCommand()
    msg.currents = [2.0, 2.0, 0.5 * (i % 3), 0.0]
    msg.damping_rate, msg.mode, msg.trigger = 123e3, 1, 'style5'
    return msg


@pytest.mark.parametrize('storage', list(StorageFormat))
def test_records_every_message_of_several_types(graph, ros_context, spin, tmp_path, storage):
    executor, node, _ = graph
    publishers = {
        '/chassis/state': (node.create_publisher(ChassisState, '/chassis/state', BEST_EFFORT), _chassis),
        '/boom/heights': (node.create_publisher(BoomHeights, '/boom/heights', LATCHED), _heights),
        '/damper/command': (node.create_publisher(DamperCommand, '/damper/command', 10), _command),
        '/value': (node.create_publisher(Float64, '/value', 10), lambda i: Float64(data=float(i))),
    }
    recorder = _recorder(graph, ros_context, tmp_path / 'bag', storage=storage)
    assert spin(executor, lambda: recorder.recorded_topics == sorted(publishers), 10.0)
    _matched(executor, spin, [p for p, _ in publishers.values()])
    n = 40
    for i in range(n):
        for publisher, make in publishers.values():
            publisher.publish(make(i))
        executor.spin_once(timeout_sec=0)
    assert spin(executor, lambda: recorder.stats.accepted == 4 * n, 10.0), recorder.stats
    recorder.close()

    types = MessageTypes()
    with Reader(tmp_path / 'bag') as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgcount for t, c in conns.items()} == {t: n for t in publishers}
        for conn in conns.values():
            assert conn.digest == installed_type_hash(conn.msgtype)
        qos = {t: c.ext.offered_qos_profiles[0] for t, c in conns.items()}
        msgs: dict[str, list[object]] = {}
        for conn, _, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(types.typestore.deserialize_cdr(raw, conn.msgtype))
    assert qos['/chassis/state'].reliability is QosReliability.BEST_EFFORT
    assert qos['/boom/heights'].reliability is QosReliability.RELIABLE
    assert qos['/boom/heights'].durability is QosDurability.TRANSIENT_LOCAL
    assert qos['/value'].durability is QosDurability.VOLATILE
    assert [m.roll for m in msgs['/chassis/state']] == pytest.approx([0.001 * i for i in range(n)])
    assert all(math.isnan(m.roll_rate) for m in msgs['/chassis/state'])
    assert msgs['/chassis/state'][9].header.stamp.sec == 9
    assert all(math.isnan(m.heights[1]) and math.isnan(m.heights[3]) for m in msgs['/boom/heights'])
    assert list(msgs['/boom/heights'][5].names) == ['L2', 'L1', 'R1', 'R2']
    assert [m.currents[2] for m in msgs['/damper/command']] == [0.5 * (i % 3) for i in range(n)]
    assert [m.data for m in msgs['/value']] == [float(i) for i in range(n)]

    if storage is StorageFormat.MCAP:
        with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
            counts: dict[str, int] = {}
            for schema, channel, _ in make_reader(stream).iter_messages():
                assert schema.encoding == 'ros2msg'
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert counts == {t: n for t in publishers}


def test_all_topics_picks_up_a_topic_created_later(graph, ros_context, spin, tmp_path):
    executor, node, _ = graph
    early = node.create_publisher(Float64, '/early', 10)
    recorder = _recorder(graph, ros_context, tmp_path / 'bag', discovery_period_s=0.05)
    assert spin(executor, lambda: '/early' in recorder.recorded_topics, 10.0)
    late = node.create_publisher(ChassisState, '/late/chassis', 10)
    assert spin(executor, lambda: '/late/chassis' in recorder.recorded_topics, 10.0)
    _matched(executor, spin, [early, late])
    for i in range(10):
        late.publish(_chassis(i))
        early.publish(Float64(data=1.0))
    assert spin(executor, lambda: recorder.stats.accepted == 20, 10.0)
    recorder.close()
    with Reader(tmp_path / 'bag') as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {'/early': 10, '/late/chassis': 10}


@pytest.mark.parametrize(
    ('config', 'expected'),
    [
        ({}, ['/a', '/b/x', '/rosout']),  # /rosout as `ros2 bag record -a`, not /parameter_events
        ({'topics': ('/a',)}, ['/a']),
        ({'topics': ('a', 'rosout')}, ['/a', '/rosout']),  # relative names, asked for
        ({'exclude': '^/b/'}, ['/a', '/rosout']),
        ({'exclude': '^/rosout$'}, ['/a', '/b/x']),
        ({'include_system_topics': True}, ['/a', '/b/x', '/parameter_events', '/rosout']),
        ({'include_hidden_topics': True}, ['/_hidden', '/a', '/b/x', '/rosout']),
    ],
)
def test_topic_selection(graph, ros_context, spin, tmp_path, config, expected):
    executor, node, _ = graph
    for name in ('/a', '/b/x', '/_hidden'):
        node.create_publisher(Float64, name, 10)
    # a node with parameter services publishes /parameter_events; every node has /rosout
    noisy = rclpy.create_node('noisy', context=ros_context)
    graph[2].append(noisy)
    recorder = _recorder(
        graph, ros_context, tmp_path / 'bag', rosout=True, discovery_period_s=0.05, **config
    )
    assert spin(executor, lambda: recorder.recorded_topics == expected, 10.0), recorder.recorded_topics
    # and nothing else turns up a few discovery rounds later
    deadline = time.monotonic() + 0.3
    spin(executor, lambda: time.monotonic() > deadline, 1.0)
    assert recorder.recorded_topics == expected


def test_log_time_is_the_node_clock_under_sim_time(graph, ros_context, spin, tmp_path):
    executor, node, _ = graph
    clock_pub = node.create_publisher(Clock, '/clock', 10)
    value = node.create_publisher(Float64, '/value', 10)
    recorder = RecorderNode(
        RecorderConfig(output=tmp_path / 'bag', topics=('/value',), fsync=False),
        context=ros_context, parameter_overrides=[Parameter('use_sim_time', value=True)],
    )
    executor.add_node(recorder)
    graph[2].append(recorder)
    _matched(executor, spin, [clock_pub, value])
    sim = Clock()
    sim.clock.sec, sim.clock.nanosec = 42, 5
    clock_pub.publish(sim)
    assert spin(executor, lambda: recorder.get_clock().now().nanoseconds == 42_000_000_005, 10.0)
    for i in range(5):
        value.publish(Float64(data=float(i)))
    assert spin(executor, lambda: recorder.stats.accepted == 5, 10.0)
    recorder.close()
    with Reader(tmp_path / 'bag') as reader:
        assert [t for _, t, _ in reader.messages()] == [42_000_000_005] * 5


def test_header_stamp_as_log_time(graph, ros_context, spin, tmp_path):
    executor, node, _ = graph
    chassis = node.create_publisher(ChassisState, '/chassis/state', 10)
    value = node.create_publisher(Float64, '/value', 10)
    recorder = _recorder(graph, ros_context, tmp_path / 'bag', stamp=StampSource.HEADER)
    assert spin(executor, lambda: len(recorder.recorded_topics) == 2, 10.0)
    _matched(executor, spin, [chassis, value])
    before = time.time_ns()
    for i in range(3):
        chassis.publish(_chassis(7 + i))
        value.publish(Float64(data=0.0))
    assert spin(executor, lambda: recorder.stats.accepted == 6, 10.0)
    recorder.close()
    with Reader(tmp_path / 'bag') as reader:
        stamps: dict[str, list[int]] = {}
        for conn, t, _ in reader.messages():
            stamps.setdefault(conn.topic, []).append(t)
    assert stamps['/chassis/state'] == [7_250_000_000, 8_250_000_000, 9_250_000_000]
    assert all(t >= before for t in stamps['/value'])  # no header: receive time


def test_unwritable_output_is_an_error_at_start(tmp_path):
    (tmp_path / 'file').write_text('')
    output = tmp_path / 'file' / 'bag'
    # In a process of its own (support.refused_nodes): a refused node's teardown has hung a worker.
    refused = refuse_in_a_process({'unwritable': Refusal('recorder', {'output': str(output)})}, subprocess_env(5))
    with pytest.raises(BagOpenError, match=f'bag {output}: cannot create it'):
        refused.raise_for('unwritable')


@pytest.mark.parametrize(
    ('field', 'value', 'match'),
    [
        ('qos_depth', 0, r'qos_depth must be in \[1, 100000\], got 0'),
        ('discovery_period_s', 0.0, r'discovery_period_s must be in \[0.01, 10\] s, got 0.0'),
        ('checkpoint_period_s', 1.5, r'checkpoint_period_s must be in \(0, 1\] s, got 1.5'),
        ('exclude', '(', r"exclude: invalid regular expression '\('"),
        ('storage', 'zip', "'zip' is not a valid StorageFormat"),
    ],
)
def test_config_rejects_bad_values(tmp_path, field, value, match):
    with pytest.raises(ValueError, match=match):
        RecorderConfig(output=tmp_path / 'bag', **{field: value})


def test_a_burst_beyond_one_batch_is_recorded_in_order(graph, ros_context, spin, tmp_path):
    executor, node, _ = graph
    value = node.create_publisher(Float64, '/value', QoSProfile(depth=2000))
    recorder = _recorder(graph, ros_context, tmp_path / 'bag', topics=('/value',), qos_depth=2000)
    _matched(executor, spin, [value])
    for i in range(1500):  # queued while nothing spins: the callbacks take it in batches
        value.publish(Float64(data=float(i)))
    assert spin(executor, lambda: recorder.stats.accepted == 1500, 20.0), recorder.stats
    recorder.close()
    import struct

    with Reader(tmp_path / 'bag') as reader:
        values = [struct.unpack_from('<d', raw, 4)[0] for _, _, raw in reader.messages()]
    assert values == [float(i) for i in range(1500)]
