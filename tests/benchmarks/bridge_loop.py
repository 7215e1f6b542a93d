"""The vehicle loop on a python-can virtual bus for the benchmarks (bench_bridge, bench_load):
bridge + ControllerNode on one executor, a thread playing the machine's end of the bus at
100 Hz, and what comes back (damper command frames with their arrival times).

Import it before rclpy: it points DDS at the repository's loopback profile.
"""
from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))

import can  # noqa: E402
import numpy as np  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from boom_roll_bridge.damper_ecu import load_ecu_codec  # noqa: E402
from boom_roll_bridge.node import BridgeNode  # noqa: E402
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource  # noqa: E402

BRIDGE_YAML = str(REPO / 'config' / 'bridge.yaml')
BOOM_SAMPLE_COMPLETE = 0xFF1000  # BRP, the boom sample's last frame (PGN bits only)
MACHINE_PERIOD_S = 0.01  # the machine's side sends its boom frames at 100 Hz


def bridge(context, channel: str, **extra) -> BridgeNode:
    params = {'config_file': BRIDGE_YAML, 'interface': 'virtual', 'channel': channel}
    params.update(extra)
    return BridgeNode(context=context, start_parameter_services=False,
                      parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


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


def percentiles(values: list[float]) -> str:
    if not values:
        return 'n=0'
    a = np.array(values) * 1e3
    return (f'n={len(a)} p50={np.percentile(a, 50):.2f} ms p99={np.percentile(a, 99):.2f} ms '
            f'max={a.max():.2f} ms')


def completes_boom_sample(frame: can.Message) -> bool:
    return frame.arbitration_id & 0xFFFF00 == BOOM_SAMPLE_COMPLETE


def closed_loop(ex, sim_bus: can.BusABC, seconds: float,
                frames_for: Callable[[int, float], list[can.Message]],
                on_boom_sample_sent: Callable[[int, float], None],
                on_command: Callable[[Any, float, float], None]) -> None:
    """Spin `ex` for `seconds` while a thread plays the machine's side of the bus at 100 Hz:
    period k sends frames_for(k, wall time), reports when the boom sample's completing frame
    went out, and hands every damper command frame it receives (decoded, with its arrival on
    the monotonic clock and the frame's own stamp: the wall time the bridge sent it)."""
    codec = load_ecu_codec(BRIDGE_YAML)

    def io(stop: threading.Event) -> None:
        k, start = 0, time.monotonic()
        while not stop.is_set():
            for frame in frames_for(k, time.time()):
                if completes_boom_sample(frame):
                    on_boom_sample_sent(k, time.monotonic())
                sim_bus.send(frame)
            k += 1
            while (remaining := start + k * MACHINE_PERIOD_S - time.monotonic()) > 0:
                got = sim_bus.recv(remaining)
                command = codec.decode_command(got) if got is not None else None
                if command is not None:
                    on_command(command, time.monotonic(), got.timestamp)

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


def teardown(ex, nodes, sim_bus: can.BusABC) -> None:
    ex.shutdown()
    for n in nodes:
        n.destroy_node()
    sim_bus.shutdown()


@dataclass
class LoopRun:
    """One closed-loop run: per boom sample, the latency to the next damper frame out (s),
    every damper frame's send time (the frame's stamp, wall s), the controller's and the
    bridge's periods."""

    latencies: list[float]
    command_at: list[float]
    control_period_s: float
    command_period_s: float
    extra: dict[str, int] = field(default_factory=dict)

    def gaps(self, share: float = 1.5) -> tuple[int, float]:
        """(command frame gaps longer than `share` periods: the missed periods, the longest
        gap in s) over the run's damper frames, by when the bridge sent them (not when the
        machine's thread got to read them)."""
        d = np.diff(np.asarray(self.command_at))
        if d.size == 0:
            return 0, math.nan
        return int(np.sum(d > share * self.command_period_s)), float(d.max())


def run_loop(context, seconds: float, channel: str = 'bench-latency-loop') -> LoopRun:
    """Boom frames at 100 Hz (chassis at 10 Hz); each boom sample's latency is to the first
    damper frame out after it; with the controller's 50 Hz tick that includes the wait for its
    next tick unless the sample changes the command."""
    ex, nodes, sim_bus = bridge_and_controller(context, channel)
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
    stamps: list[float] = []

    def on_command(command: Any, t: float, stamp: float) -> None:
        out_at.append(t)
        stamps.append(stamp)

    closed_loop(ex, sim_bus, seconds, frames_for, lambda k, t: sent_at.append(t), on_command)
    out = np.array(out_at)
    lat = []
    for s in sent_at[10:-10]:
        i = np.searchsorted(out, s)
        if i < len(out):
            lat.append(out[i] - s)
    run = LoopRun(lat, stamps, nodes[1].controller.control_period, nodes[0].scheduler.period_s)
    teardown(ex, nodes, sim_bus)
    return run


def run_change(context, seconds: float, channel: str = 'bench-latency-change') -> LoopRun:
    """The latency that moves the damper: from the CAN frame that makes the controller change
    its command to the damper frame carrying the new current. The wing trigger (style 'wing', no
    hold or ramp) on a 50 mm step of the left wing cylinder every 0.2 s, boom frames at 100 Hz,
    chassis at 10 Hz; the step's first sample moves the filtered cylinder rate far past the
    threshold, so the step frame is the cause (a reaction that came a frame later would show as
    a latency over 10 ms). The filtered rate stays above the threshold for about 90 ms, so the
    current is back at 0 A well before the next step (with the default 0.5 s hold it would not
    be, and there would be no change to time). `extra`: steps, no reaction, raises before the
    first step (should be none)."""
    ex, nodes, sim_bus = bridge_and_controller(
        context, channel, Parameter('style', value='wing'),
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
    stamps: list[float] = []
    was_raised = [True]

    def on_command(command: Any, t: float, stamp: float) -> None:
        stamps.append(stamp)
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
    early = int(np.sum(raised < steps_at[0])) if steps_at else len(raised)
    run = LoopRun(lat, stamps, nodes[1].controller.control_period, nodes[0].scheduler.period_s,
                  {'steps': len(steps_at) - 1, 'no reaction': missed,
                   'raises before the first step': early})
    teardown(ex, nodes, sim_bus)
    return run
