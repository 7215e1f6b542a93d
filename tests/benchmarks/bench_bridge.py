"""Bridge benchmarks on the python-can virtual bus (one process); prints numbers, asserts nothing.

  throughput  frames in -> messages published, sustained, with the receive-queue drops, beside
              a bare rclpy publisher's rate measured in the same run (the ceiling of publish()).
  latency     CAN frame in -> topic out (bridge only), and CAN frame in -> damper frame out
              through bridge + ControllerNode on one executor, 100 Hz sensor input.

  python tests/benchmarks/bench_bridge.py [--duration 30] [--rate 4000] [--latency-s 10]
"""
from __future__ import annotations

import argparse
import math
import os
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))
os.environ.setdefault('ROS_DOMAIN_ID', '77')

import can  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from boom_roll_bridge.codec import load_codec  # noqa: E402
from boom_roll_bridge.node import BridgeNode  # noqa: E402
from boom_roll_controller.samples import BoomSample, ChassisSample, ChassisSource  # noqa: E402
from boom_roll_msgs.msg import BoomState, ChassisState  # noqa: E402

BRIDGE_YAML = str(REPO / 'config' / 'bridge.yaml')


def bridge(context, channel: str, **extra) -> BridgeNode:
    params = {'config_file': BRIDGE_YAML, 'interface': 'virtual', 'channel': channel}
    params.update(extra)
    return BridgeNode(context=context, start_parameter_services=False,
                      parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def bare_publisher_rate(context, seconds: float = 3.0) -> float:
    """publish() calls per second of ChassisState with one matched (unspun) subscriber."""
    pub_node = Node('bare_pub', context=context, start_parameter_services=False)
    sub_node = Node('bare_sub', context=context, start_parameter_services=False)
    pub = pub_node.create_publisher(ChassisState, '/bench/bare', 10)
    sub_node.create_subscription(ChassisState, '/bench/bare', lambda m: None, 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(sub_node)
    deadline = time.monotonic() + 5.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    msg = ChassisState()
    n, start = 0, time.monotonic()
    while time.monotonic() - start < seconds:
        msg.roll = float(n)
        pub.publish(msg)
        n += 1
        if n % 100 == 0:
            ex.spin_once(timeout_sec=0.0)  # drain as a subscriber would
    rate = n / (time.monotonic() - start)
    ex.shutdown()
    pub_node.destroy_node()
    sub_node.destroy_node()
    return rate


def throughput(context, duration: float, rate: float) -> None:
    channel = 'bench-throughput'
    codec = load_codec(BRIDGE_YAML)
    node = bridge(context, channel)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    sender = can.Bus(interface='virtual', channel=channel)
    # Every frame a slope frame: each one completes and publishes a ChassisState (worst case).
    frame = codec.encode_samples(ChassisSample(0.0, 0.01, 0.0, 0.0, 0.0, 1.0, ChassisSource.GPS,
                                               True))[-1]
    sent = [0]
    stop = threading.Event()

    def send() -> None:
        start = time.monotonic()
        while not stop.is_set():
            due = int((time.monotonic() - start) * rate)
            while sent[0] < due:
                sender.send(frame)
                sent[0] += 1
            time.sleep(0.001)

    thread = threading.Thread(target=send, daemon=True)
    t0 = time.monotonic()
    thread.start()
    while time.monotonic() - t0 < duration:
        ex.spin_once(timeout_sec=0.01)
    stop.set()
    thread.join()
    drain_deadline = time.monotonic() + 5.0
    while node.codec.stats.decoded < sent[0] and time.monotonic() < drain_deadline:
        ex.spin_once(timeout_sec=0.01)
    elapsed = time.monotonic() - t0
    stats = node.bus.stats()
    print(f'throughput: offered {rate:.0f} frames/s for {duration:.0f} s: sent {sent[0]}, '
          f'received {stats.frames_received}, dropped {stats.frames_dropped}, '
          f'decoded {node.codec.stats.decoded}, published {node.published} '
          f'({node.published / elapsed:.0f} msg/s sustained)')
    ex.shutdown()
    node.destroy_node()
    sender.shutdown()


def percentiles(values: list[float]) -> str:
    a = np.array(values) * 1e3
    return (f'n={len(a)} p50={np.percentile(a, 50):.2f} ms p99={np.percentile(a, 99):.2f} ms '
            f'max={a.max():.2f} ms')


def latency_bridge_only(context, seconds: float) -> None:
    channel = 'bench-latency-bridge'
    codec = load_codec(BRIDGE_YAML)
    node = bridge(context, channel)
    probe = Node('probe', context=context, start_parameter_services=False)
    arrivals: dict[int, float] = {}  # frame number (carried in the left cylinder) -> arrival
    probe.create_subscription(BoomState, '/boom/state', lambda m: arrivals.setdefault(
        round(m.left_cylinder_extension * 1e4), time.monotonic()), 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(probe)
    deadline = time.monotonic() + 5.0
    while node._pub_boom.get_subscription_count() < 1 and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    sender = can.Bus(interface='virtual', channel=channel)
    sent_at: dict[int, float] = {}
    stop = threading.Event()

    def send() -> None:  # 100 Hz boom frames
        k, start = 0, time.monotonic()
        while not stop.is_set():
            for f in codec.encode_samples(BoomSample(0.0, 0.001 * (k % 50), math.nan,
                                                     1e-4 * (k + 1), math.nan, 0.3, math.nan,
                                                     True, True)):
                if f.arbitration_id & 0xFFFF00 == 0xFF1000:  # BRP: completes the sample
                    sent_at[k + 1] = time.monotonic()
                sender.send(f)
            k += 1
            stop.wait(max(0.0, start + k * 0.01 - time.monotonic()))

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.01)
    stop.set()
    thread.join()
    end = time.monotonic() + 1.0
    while len(arrivals) < len(sent_at) and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    lat = [arrivals[k] - t for k, t in sent_at.items() if k in arrivals]
    print(f'latency bridge only, CAN frame in -> /boom/state received: {percentiles(lat)} '
          f'(frames {len(sent_at)}, messages {len(arrivals)})')
    ex.shutdown()
    node.destroy_node()
    probe.destroy_node()
    sender.shutdown()


def latency_through_controller(context, seconds: float) -> None:
    """Boom frames at 100 Hz; each frame's latency is to the first damper frame out after it
    that the controller's reaction to it (/damper/command) caused; with the controller's
    50 Hz tick that includes the wait for its next tick unless the sample changes the command."""
    from boom_roll_controller.node import ControllerNode
    from boom_roll_msgs.msg import DamperCommand

    channel = 'bench-latency-loop'
    sim_codec = load_codec(BRIDGE_YAML)
    node = bridge(context, channel, command_timeout=1.0)
    ctl = ControllerNode(context=context, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(ctl)
    cmd_published: list[float] = []
    tap = Node('tap', context=context, start_parameter_services=False)
    tap.create_subscription(DamperCommand, '/damper/command',
                            lambda m: cmd_published.append(time.monotonic()), 10)
    ex.add_node(tap)
    sim_bus = can.Bus(interface='virtual', channel=channel, can_filters=sim_codec.command_filters())
    deadline = time.monotonic() + 5.0
    while node._pub_boom.get_subscription_count() < 2 and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    sent_at: list[float] = []
    out_at: list[float] = []
    stop = threading.Event()

    def io() -> None:
        k, start = 0, time.monotonic()
        while not stop.is_set():
            t = time.time()
            frames = sim_codec.encode_samples(BoomSample(t, 0.001 * (k % 50), math.nan, 0.3,
                                                         math.nan, 0.3, math.nan, True, True))
            if k % 10 == 0:
                frames += sim_codec.encode_samples(ChassisSample(
                    t, 0.01 * math.sin(k / 40), 0.0, 0.0, 0.0, 5.0, ChassisSource.GPS, True))
            sent_at.append(time.monotonic())
            for f in frames:
                sim_bus.send(f)
            k += 1
            while True:
                remaining = start + k * 0.01 - time.monotonic()
                if remaining <= 0:
                    break
                got = sim_bus.recv(remaining)
                if got is not None and sim_codec.decode_command(got) is not None:
                    out_at.append(time.monotonic())

    thread = threading.Thread(target=io, daemon=True)
    thread.start()
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.01)
    stop.set()
    thread.join()
    out = np.array(out_at)
    lat = []
    for s in sent_at[10:-10]:
        i = np.searchsorted(out, s)
        if i < len(out):
            lat.append(out[i] - s)
    print(f'latency bridge + ControllerNode (control_rate {ctl.controller.control_period ** -1:g} Hz), '
          f'CAN frame in -> next damper frame out: {percentiles(lat)} '
          f'(command frames out {len(out)}, /damper/command {len(cmd_published)})')
    ex.shutdown()
    for n in (node, ctl, tap):
        n.destroy_node()
    sim_bus.shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=30.0, help='s of sustained throughput')
    parser.add_argument('--rate', type=float, default=4000.0, help='offered frames/s')
    parser.add_argument('--latency-s', type=float, default=10.0, help='s per latency run')
    parser.add_argument('--skip', default='', help='comma list: throughput,latency')
    args = parser.parse_args()
    context = Context()
    rclpy.init(context=context)
    try:
        print(f'reference: bare rclpy publisher {bare_publisher_rate(context):.0f} ChassisState/s')
        if 'throughput' not in args.skip:
            throughput(context, args.duration, args.rate)
        if 'latency' not in args.skip:
            latency_bridge_only(context, args.latency_s)
            latency_through_controller(context, args.latency_s)
    finally:
        rclpy.try_shutdown(context=context)


if __name__ == '__main__':
    main()
