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
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from boom_roll_bridge.damper_ecu import load_ecu_codec  # noqa: E402
from boom_roll_bridge.node import BridgeNode  # noqa: E402
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource  # noqa: E402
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


def spin_beside(ex, seconds: float, machine: Callable[[threading.Event], None]) -> float:
    """Spin `ex` for `seconds` while `machine(stop)` plays the other end of the bus on its own
    thread until `stop` is set; returns the monotonic time the spinning began."""
    stop = threading.Event()
    thread = threading.Thread(target=machine, args=(stop,), daemon=True)
    t0 = time.monotonic()
    thread.start()
    while time.monotonic() - t0 < seconds:
        ex.spin_once(timeout_sec=0.01)
    stop.set()
    thread.join()
    return t0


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


def percentiles(values: list[float]) -> str:
    a = np.array(values) * 1e3
    return (f'n={len(a)} p50={np.percentile(a, 50):.2f} ms p99={np.percentile(a, 99):.2f} ms '
            f'max={a.max():.2f} ms')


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


BOOM_SAMPLE_COMPLETE = 0xFF1000  # BRP, the boom sample's last frame (PGN bits only)


def completes_boom_sample(frame: can.Message) -> bool:
    return frame.arbitration_id & 0xFFFF00 == BOOM_SAMPLE_COMPLETE


def closed_loop(ex, sim_bus: can.BusABC, seconds: float,
                frames_for: Callable[[int, float], list[can.Message]],
                on_boom_sample_sent: Callable[[int, float], None],
                on_command: Callable[[Any, float], None]) -> None:
    """Spin `ex` for `seconds` while a thread plays the machine's side of the bus at 100 Hz:
    period k sends frames_for(k, wall time), reports when the boom sample's completing frame
    went out, and hands every damper command frame it receives (decoded, with its arrival)."""
    codec = load_ecu_codec(BRIDGE_YAML)

    def io(stop: threading.Event) -> None:
        k, start = 0, time.monotonic()
        while not stop.is_set():
            for frame in frames_for(k, time.time()):
                if completes_boom_sample(frame):
                    on_boom_sample_sent(k, time.monotonic())
                sim_bus.send(frame)
            k += 1
            while (remaining := start + k * 0.01 - time.monotonic()) > 0:
                got = sim_bus.recv(remaining)
                command = codec.decode_command(got) if got is not None else None
                if command is not None:
                    on_command(command, time.monotonic())

    spin_beside(ex, seconds, io)


def bridge_and_controller(context, channel: str, *controller_parameters: Parameter):
    """Bridge + ControllerNode on one executor, and the machine's end of the virtual bus."""
    from boom_roll_controller.node import ControllerNode

    node = bridge(context, channel, command_timeout=1.0)
    ctl = ControllerNode(context=context, start_parameter_services=False,
                         parameter_overrides=list(controller_parameters))
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(ctl)
    sim_bus = can.Bus(interface='virtual', channel=channel,
                      can_filters=load_ecu_codec(BRIDGE_YAML).command_filters())
    deadline = time.monotonic() + 5.0
    while (node._pub_boom.get_subscription_count() < 1 or not node.can_transmit) \
            and time.monotonic() < deadline:  # matched, and the J1939 address claimed
        ex.spin_once(timeout_sec=0.05)
    return ex, (node, ctl), sim_bus


def latency_through_controller(context, seconds: float) -> None:
    """Boom frames at 100 Hz; each frame's latency is to the first damper frame out after it;
    with the controller's 50 Hz tick that includes the wait for its next tick unless the
    sample changes the command."""
    ex, nodes, sim_bus = bridge_and_controller(context, 'bench-latency-loop')
    sim_codec = load_ecu_codec(BRIDGE_YAML)

    def frames_for(k: int, t: float) -> list[can.Message]:
        frames = sim_codec.encode_samples(BoomSample(t, 0.001 * (k % 50), math.nan, 0.3,
                                                     math.nan, 0.3, math.nan, True, True))
        if k % 10 == 0:
            frames += sim_codec.encode_samples(ChassisSample(
                t, 0.01 * math.sin(k / 40), 0.0, 0.0, 0.0, 5.0, ChassisSource.GPS, True))
        return frames

    sent_at: list[float] = []
    out_at: list[float] = []
    closed_loop(ex, sim_bus, seconds, frames_for, lambda k, t: sent_at.append(t),
                lambda command, t: out_at.append(t))
    out = np.array(out_at)
    lat = []
    for s in sent_at[10:-10]:
        i = np.searchsorted(out, s)
        if i < len(out):
            lat.append(out[i] - s)
    rate = nodes[1].controller.control_period ** -1
    print(f'latency bridge + ControllerNode (control_rate {rate:g} Hz), CAN frame in -> next '
          f'damper frame out: {percentiles(lat)} (command frames out {len(out)})')
    teardown(ex, nodes, sim_bus)


def latency_of_a_change(context, seconds: float) -> None:
    """The latency that moves the damper: from the CAN frame that makes the controller change
    its command to the damper frame carrying the new current. The wing trigger (style 'wing', no
    hold or ramp) on a 50 mm step of the left wing cylinder every 0.2 s, boom frames at 100 Hz,
    chassis at 10 Hz; the step's first sample moves the filtered cylinder rate far past the
    threshold, so the step frame is the cause (a reaction that came a frame later would show as
    a latency over 10 ms). The filtered rate stays above the threshold for about 90 ms, so the
    current is back at 0 A well before the next step (with the default 0.5 s hold it would not
    be, and there would be no change to time)."""
    ex, nodes, sim_bus = bridge_and_controller(
        context, 'bench-latency-change', Parameter('style', value='wing'),
        Parameter('wing_hold_time', value=0.0), Parameter('wing_ramp_time', value=0.0))
    sim_codec = load_ecu_codec(BRIDGE_YAML)

    def is_step(k: int) -> bool:
        return k >= 100 and k % 20 == 0  # after a settling second, every 0.2 s

    def frames_for(k: int, t: float) -> list[can.Message]:
        left = 0.30 + 0.05 * ((k - 80) // 20 % 2 if k >= 100 else 0)
        frames = sim_codec.encode_samples(BoomSample(t, 0.0, math.nan, left, math.nan, 0.3,
                                                     math.nan, True, True))
        if k % 10 == 0:
            frames += sim_codec.encode_samples(ChassisSample(
                t, 0.0, 0.0, 0.0, 0.0, 5.0, ChassisSource.GPS, True))
        return frames

    steps_at: list[float] = []
    raised_at: list[float] = []  # a damper frame raising the current from 0 A received
    was_raised = [True]

    def on_command(command: Any, t: float) -> None:
        raised = float(np.max(command.currents)) > 0.0
        if raised and not was_raised[0]:
            raised_at.append(t)
        was_raised[0] = raised

    closed_loop(ex, sim_bus, seconds, frames_for,
                lambda k, t: steps_at.append(t) if is_step(k) else None, on_command)
    raised = np.array(raised_at)
    lat, missed = [], 0
    for i, s in enumerate(steps_at[:-1]):
        j = np.searchsorted(raised, s)
        if j < len(raised) and raised[j] < steps_at[i + 1]:
            lat.append(raised[j] - s)
        else:
            missed += 1
    early = int(np.sum(raised < steps_at[0])) if steps_at else len(raised)  # should be none
    print(f'latency bridge + ControllerNode, CAN frame that changes the command -> damper frame '
          f'with the new current: {percentiles(lat)} (steps {len(steps_at) - 1}, no reaction '
          f'{missed}, raises before the first step {early})')
    teardown(ex, nodes, sim_bus)


def teardown(ex, nodes, sim_bus: can.BusABC) -> None:
    ex.shutdown()
    for n in nodes:
        n.destroy_node()
    sim_bus.shutdown()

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
