"""Bridge benchmarks on the python-can virtual bus (one process); prints numbers, asserts nothing.

  throughput  frames in -> messages published, sustained, with the receive-queue drops, beside
              a bare rclpy publisher's rate measured in the same run (the ceiling of publish()).
  latency     CAN frame in -> topic out (bridge only); CAN frame in -> next damper frame out
              through bridge + ControllerNode on one executor, 100 Hz sensor input; and CAN
              frame that changes the command -> damper frame with the new current.

  python tests/benchmarks/bench_bridge.py [--duration 30] [--rate 4000] [--latency-s 10]

  Each part runs in its own interpreter (--part NAME runs one here).
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))
os.environ.setdefault('ROS_DOMAIN_ID', '77')

import can  # noqa: E402
import rclpy  # noqa: E402
from bridge_loop import (  # noqa: E402
    BRIDGE_YAML,
    bridge,
    completes_boom_sample,
    percentiles,
    run_change,
    run_loop,
    spin_beside,
)
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from boom_roll_bridge.damper_ecu import load_ecu_codec  # noqa: E402
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource  # noqa: E402
from boom_roll_msgs.msg import BoomState, ChassisState  # noqa: E402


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
    codec = load_ecu_codec(BRIDGE_YAML)
    node = bridge(context, channel)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    sender = can.Bus(interface='virtual', channel=channel)
    # Every frame a slope frame: each one completes and publishes a ChassisState (worst case).
    frame = codec.encode_samples(ChassisSample(0.0, 0.01, 0.0, 0.0, 0.0, 1.0, ChassisSource.GPS,
                                               True))[-1]
    sent = [0]

    def send(stop: threading.Event) -> None:
        start = time.monotonic()
        while not stop.is_set():
            due = int((time.monotonic() - start) * rate)
            while sent[0] < due:
                sender.send(frame)
                sent[0] += 1
            time.sleep(0.001)

    t0 = spin_beside(ex, duration, send)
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


def latency_bridge_only(context, seconds: float) -> None:
    channel = 'bench-latency-bridge'
    codec = load_ecu_codec(BRIDGE_YAML)
    node = bridge(context, channel)
    probe = Node('probe', context=context, start_parameter_services=False)
    arrivals: dict[int, float] = {}  # frame number (carried in the left cylinder) -> arrival
    probe.create_subscription(BoomState, '/boom/state', lambda m: arrivals.setdefault(
        round(m.left_cylinder_extension * 1e4), time.monotonic()), 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(probe)
    deadline = time.monotonic() + 5.0
    while (node._pub_boom.get_subscription_count() < 1 or not node.can_transmit) \
            and time.monotonic() < deadline:  # matched, and the J1939 address claimed
        ex.spin_once(timeout_sec=0.05)
    sender = can.Bus(interface='virtual', channel=channel)
    sent_at: dict[int, float] = {}

    def send(stop: threading.Event) -> None:  # 100 Hz boom frames
        k, start = 0, time.monotonic()
        while not stop.is_set():
            for f in codec.encode_samples(BoomSample(0.0, 0.001 * (k % 50), math.nan,
                                                     1e-4 * (k + 1), math.nan, 0.3, math.nan,
                                                     True, True)):
                if completes_boom_sample(f):
                    sent_at[k + 1] = time.monotonic()
                sender.send(f)
            k += 1
            stop.wait(max(0.0, start + k * 0.01 - time.monotonic()))

    spin_beside(ex, seconds, send)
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
    run = run_loop(context, seconds)
    print(f'latency bridge + ControllerNode (control_rate {run.control_period_s ** -1:g} Hz), '
          f'CAN frame in -> next damper frame out: {percentiles(run.latencies)} '
          f'(command frames out {len(run.command_at)})')


def latency_of_a_change(context, seconds: float) -> None:
    run = run_change(context, seconds)
    print(f'latency bridge + ControllerNode, CAN frame that changes the command -> damper frame '
          f'with the new current: {percentiles(run.latencies)} (steps {run.extra["steps"]}, '
          f'no reaction {run.extra["no reaction"]}, raises before the first step '
          f'{run.extra["raises before the first step"]})')


PARTS: dict[str, Callable[[Any, argparse.Namespace], None]] = {
    'reference': lambda c, a: print(f'reference: bare rclpy publisher '
                                    f'{bare_publisher_rate(c):.0f} ChassisState/s', flush=True),
    'throughput': lambda c, a: throughput(c, a.duration, a.rate),
    'latency_bridge': lambda c, a: latency_bridge_only(c, a.latency_s),
    'latency_loop': lambda c, a: latency_through_controller(c, a.latency_s),
    'latency_change': lambda c, a: latency_of_a_change(c, a.latency_s),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=30.0, help='s of sustained throughput')
    parser.add_argument('--rate', type=float, default=4000.0, help='offered frames/s')
    parser.add_argument('--latency-s', type=float, default=10.0, help='s per latency run')
    parser.add_argument('--skip', default='', help='comma list: throughput,latency')
    parser.add_argument('--part', choices=PARTS, help='run this part only, in this process')
    args = parser.parse_args()
    if args.part is not None:
        context = Context()
        rclpy.init(context=context)
        try:
            PARTS[args.part](context, args)
        finally:
            rclpy.try_shutdown(context=context)
        return
    skipped = set(args.skip.split(','))
    for name in PARTS:
        if name.split('_')[0] in skipped:
            continue
        # Each part in a fresh interpreter: after the 120,000-message throughput run a shared
        # process measured the later latencies up to twice as high (a measurement of the
        # leftovers, not of the part), with a fresh rclpy context per part too.
        subprocess.run([sys.executable, __file__, '--part', name, '--duration', str(args.duration),
                        '--rate', str(args.rate), '--latency-s', str(args.latency_s)], check=True)

if __name__ == '__main__':
    main()
