"""Controller benchmark: core compute time per sensor message, and sensor message in ->
command out latency through rclpy in one process at 100 Hz input, beside a bare rclpy pub/sub
round trip measured in the same run. Prints numbers; asserts nothing.

    source .venv/ros_env.sh && PYTHONPATH=tests python tests/benchmarks/bench_controller.py [--seconds 10]

The core part also times the `estimated` preset (pendulum estimator) per message: a boom pot
sample (100 Hz), a GPS sample (10 Hz), a tick (50 Hz), one case (`--cpu`: in thread CPU time).

Paths measured (one SingleThreadedExecutor, one process, loopback DDS):
  reference  driver publishes BoomState on /bench/ping, an echo node republishes it on
             /bench/pong, the driver receives it (two hops, like message in -> command out).
  event      driver publishes /boom/state alternately valid and invalid: every message changes
             the command (fail-safe and back), which the node publishes at once.
  tick       driver publishes valid /boom/state and /chassis/state that change nothing: the
             message is in the next periodic command (50 Hz), so the wait for the tick shows.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))
os.environ.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))


def pct(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q)) if xs else float('nan')


def line(name: str, xs: list[float], unit: str = 'us', scale: float = 1e6) -> str:
    return (f'{name:<46} n={len(xs):>6}  p50={pct(xs, 50) * scale:9.1f} {unit}  '
            f'p99={pct(xs, 99) * scale:9.1f} {unit}  max={max(xs) * scale if xs else float("nan"):9.1f} {unit}')


def bench_core(iterations: int) -> None:
    from boom_roll_controller.core import Controller
    from boom_roll_controller.params import STYLES, ControllerParams
    from support import synthetic as syn

    print('== core (no ROS), one case, style 5 + wing trigger, per call')
    ctl = Controller(ControllerParams(style='5', wing_trigger=True))
    t_ch, t_bo, t_he, t_st, t_pk = [], [], [], [], []
    h = syn.heights(0.0)
    for k in range(iterations):
        t = k * 0.01
        c = syn.chassis(t, roll=0.02 * np.sin(t), roll_rate=0.02 * np.cos(t))
        b = syn.boom(t, roll=-0.01 * np.sin(t - 0.3))
        hs = syn.heights(t, h.heights)
        p0 = time.perf_counter()
        ctl.on_chassis(c)
        p1 = time.perf_counter()
        ctl.on_boom(b)
        p2 = time.perf_counter()
        ctl.on_heights(hs)
        p3 = time.perf_counter()
        ctl.peek(t)
        p4 = time.perf_counter()
        ctl.step(t)
        p5 = time.perf_counter()
        t_ch.append(p1 - p0), t_bo.append(p2 - p1), t_he.append(p3 - p2), t_pk.append(p4 - p3), t_st.append(p5 - p4)
    for name, xs in [('on_chassis', t_ch), ('on_boom', t_bo), ('on_heights', t_he),
                     ('step (one control tick)', t_st), ('peek (event-driven check)', t_pk)]:
        print(line(name, xs))
    ref = []
    for _ in range(iterations):
        p0 = time.perf_counter()
        np.where(np.ones(1, bool), np.zeros(1), np.ones(1))
        ref.append(time.perf_counter() - p0)
    print(line('reference: one np.where on 1 element', ref))

    n = 1000
    print(f'== core batch, {n} cases (all styles), per tick: 1 boom + 0.2 chassis + 0.5 heights msgs + step')
    ctl = Controller([ControllerParams(style=STYLES[i % len(STYLES)], wing_trigger=bool(i % 2)) for i in range(n)])
    hh = np.ones((n, 4))
    ticks = []
    for k in range(max(200, iterations // 20)):
        t = k * 0.02
        p0 = time.perf_counter()
        if k % 5 == 0:
            ctl.on_chassis(syn.chassis(t, roll=np.full(n, 0.02 * np.sin(t))))
        ctl.on_boom(syn.boom(t, roll=np.full(n, -0.01 * np.sin(t))))
        if k % 2 == 0:
            ctl.on_heights(syn.heights(t, hh))
        ctl.step(t)
        ticks.append(time.perf_counter() - p0)
    print(line(f'tick, {n} cases', ticks))
    print(f'{"  = per case per tick":<46} p50={pct(ticks, 50) / n * 1e6:9.3f} us')


def bench_estimated(iterations: int, clock: Callable[[], float] = time.perf_counter) -> None:
    from boom_roll_controller.core import Controller
    from boom_roll_controller.params import load_params_file
    from boom_roll_controller.presets import config_file
    from support import synthetic as syn

    print('== core (no ROS), one case, estimated preset (pendulum estimator), per call'
          + (', thread CPU time' if clock is time.thread_time else ''))
    ctl = Controller(load_params_file(config_file('controller_estimated.yaml')))
    times: dict[str, list[float]] = {'on_boom (pot sample, 100 Hz)': [], 'on_chassis (GPS sample, 10 Hz)': [],
                                     'step (one control tick, 50 Hz)': []}
    t_bo, t_ch, t_st = times.values()
    for k in range(iterations):
        t = k * 0.01
        b = syn.boom(t, roll=0.01 * np.sin(0.9 * t))
        p0 = clock()
        ctl.on_boom(b)
        t_bo.append(clock() - p0)
        if k % 10 == 0:
            c = syn.chassis(t, roll=0.02 * np.sin(0.5 * t))
            p0 = clock()
            ctl.on_chassis(c)
            t_ch.append(clock() - p0)
        if k % 2 == 1:
            p0 = clock()
            ctl.step(t)
            t_st.append(clock() - p0)
    for name, xs in times.items():
        print(line(name, xs[len(xs) // 10:]))  # after a warm-up (the kernels' first calls)


def bench_ros(seconds: float) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from boom_roll_common import conversions as conv
    from boom_roll_controller.node import ControllerNode
    from boom_roll_msgs.msg import BoomState, ChassisState, ControllerStatus, DamperCommand
    from support import synthetic as syn

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get('ROS_DOMAIN_ID', '0')) or 77)
    ctl = ControllerNode(context=ctx, start_parameter_services=False, parameter_overrides=[
        Parameter('style', value='5'), Parameter('stale_timeout', value=1.0)])
    drv = Node('bench_driver', context=ctx, start_parameter_services=False)
    echo = Node('bench_echo', context=ctx, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    for nd in (ctl, echo, drv):
        ex.add_node(nd)

    pong_pub = echo.create_publisher(BoomState, '/bench/pong', 10)
    echo.create_subscription(BoomState, '/bench/ping', pong_pub.publish, 10)
    ping_pub = drv.create_publisher(BoomState, '/bench/ping', 10)
    boom_pub = drv.create_publisher(BoomState, '/boom/state', 10)
    chassis_pub = drv.create_publisher(ChassisState, '/chassis/state', 10)

    sent: dict[int, float] = {}
    lat: dict[str, list[float]] = {'reference': [], 'event': [], 'tick': []}
    phase = {'name': 'warmup', 'k': 0, 'expect_fs': None, 'pending': None, 'count_base': 0}

    def on_pong(msg: BoomState) -> None:
        t_sent = sent.pop(msg.header.stamp.nanosec, None)
        if t_sent is not None and phase['name'] == 'reference':
            lat['reference'].append(time.perf_counter() - t_sent)
    drv.create_subscription(BoomState, '/bench/pong', on_pong, 10)

    def on_cmd(msg: DamperCommand) -> None:
        p = phase['pending']
        if phase['name'] == 'event' and p is not None and (msg.mode == 4) == phase['expect_fs']:
            lat['event'].append(time.perf_counter() - p)
            phase['pending'] = None
    drv.create_subscription(DamperCommand, '/damper/command', on_cmd, 50)

    waiting: list[tuple[int, float]] = []  # (messages_received once in, publish time)

    def on_status(msg: ControllerStatus) -> None:
        if phase['name'] != 'tick':
            return
        now = time.perf_counter()
        while waiting and waiting[0][0] <= msg.messages_received:
            lat['tick'].append(now - waiting.pop(0)[1])
    drv.create_subscription(ControllerStatus, '/controller/status', on_status, 50)

    def now_s() -> float:
        return drv.get_clock().now().nanoseconds * 1e-9

    def publish() -> None:
        k = phase['k'] = phase['k'] + 1
        t = now_s()
        name = phase['name']
        if name == 'idle':
            return
        if name == 'reference':
            msg = conv.boom_to_msg(syn.boom(t))
            msg.header.stamp.nanosec = k  # a key for the echo
            sent[k] = time.perf_counter()
            ping_pub.publish(msg)
        elif name == 'event':
            valid = k % 2 == 0
            chassis_pub.publish(conv.chassis_to_msg(syn.chassis(t, 0.0, 0.0)))
            phase['expect_fs'] = not valid
            phase['pending'] = time.perf_counter()
            boom_pub.publish(conv.boom_to_msg(syn.boom(t, 0.0, 0.0, roll_valid=valid)))
        elif name in ('tick', 'warmup'):
            chassis_pub.publish(conv.chassis_to_msg(syn.chassis(t, 0.0, 0.0)))
            # Messages are in order on one executor: this one is in once the count passes it.
            phase['sent_msgs'] = phase.get('sent_msgs', 0) + 2
            if name == 'tick':
                waiting.append((phase['sent_msgs'] + phase['count_base'], time.perf_counter()))
            boom_pub.publish(conv.boom_to_msg(syn.boom(t, 0.0, 0.0)))
    drv.create_timer(0.01, publish)  # 100 Hz input

    def run(name: str, secs: float) -> None:
        phase.update(name=name, pending=None, sent_msgs=0,
                     count_base=int(ctl.controller.messages_received[0]))
        waiting.clear()
        end = time.monotonic() + secs
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)

    try:
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not (ping_pub.get_subscription_count() and boom_pub.get_subscription_count()):
            ex.spin_once(timeout_sec=0.05)
        run('warmup', 1.0)
        for name in ('reference', 'event', 'tick'):
            run('idle', 0.3)  # let the previous path's messages drain before counting
            run(name, seconds)
    finally:
        ex.shutdown()
        for nd in (drv, echo, ctl):
            nd.destroy_node()
        rclpy.try_shutdown(context=ctx)

    print(f'== rclpy, one process, SingleThreadedExecutor, 100 Hz input, {seconds:g} s per path')
    print(line('reference: bare pub/sub round trip (2 hops)', lat['reference']))
    print(line('controller: message in -> command out (change)', lat['event']))
    print(line('controller: message in -> next tick status', lat['tick']))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=10.0, help='duration of each rclpy path (s)')
    ap.add_argument('--iterations', type=int, default=20000, help='core iterations')
    ap.add_argument('--no-ros', action='store_true', help='core only')
    ap.add_argument('--cpu', action='store_true',
                    help="the estimated preset's per-call times in thread CPU time (a loaded machine's preemption left out)")
    args = ap.parse_args(argv)
    print(f'python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} CPUs')
    bench_core(args.iterations)
    bench_estimated(args.iterations, time.thread_time if args.cpu else time.perf_counter)
    if not args.no_ros:
        bench_ros(args.seconds)
    return 0


if __name__ == '__main__':
    sys.exit(main())
