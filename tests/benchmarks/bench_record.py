"""Recorder throughput: messages/s recorded with none dropped, beside bare rclpy pub -> sub.

A publisher process sends N ChassisState messages at a paced rate (reliable, deep queues);
in this process either a bare rclpy subscriber (deserializes and counts) or RecorderNode
(raw subscription, MCAP bag, fsync at checkpoints) takes them on a SingleThreadedExecutor.
Both receivers see the same publisher at the same rates in the same run, interleaved and
repeated (the machine is shared: the best of the repeats is the capability, the spread is
the noise). For the recorder the bag is read back afterwards, so "in bag" means on disk and
readable. CPU is this process's CPU time per message received (includes DDS threads).

    source .venv/ros_env.sh && python tests/benchmarks/bench_record.py
    python tests/benchmarks/bench_record.py --rates 5000,10000,0 --duration 3
      (rate 0 = as fast as the publisher can go)
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PROFILE = REPO / 'config' / 'fastdds_localhost.xml'
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(PROFILE))
os.environ.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', str(PROFILE))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

DEPTH = 20_000

PUBLISHER = f'''
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from boom_roll_msgs.msg import ChassisState
rate, count = float(sys.argv[1]), int(sys.argv[2])
rclpy.init()
node = rclpy.create_node('bench_pub')
pub = node.create_publisher(ChassisState, '/bench', QoSProfile(depth={DEPTH}, reliability=ReliabilityPolicy.RELIABLE))
deadline = time.monotonic() + 30
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)  # let the match settle on both sides (discovery is asynchronous)
msg = ChassisState()
t0 = time.monotonic()
for i in range(count):
    msg.roll = float(i)
    msg.header.stamp.sec = i
    pub.publish(msg)
    if rate > 0:
        ahead = t0 + (i + 1) / rate - time.monotonic()
        if ahead > 0.001:
            time.sleep(ahead)
elapsed = time.monotonic() - t0
print(f'{{count / elapsed:.0f}}', flush=True)
time.sleep(2.0)  # keep the writer alive while the reader drains (reliable resends)
node.destroy_node()
rclpy.shutdown()
'''


def _run(receiver: str, rate: float, count: int, domain: int, workdir: Path) -> dict[str, float]:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from boom_roll_msgs.msg import ChassisState
    from boom_roll_recorder.node import RecorderConfig, RecorderNode

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.pop('_ROS_WHEELS_BOOTSTRAP_COMPLETE', None)
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    executor = SingleThreadedExecutor(context=context)
    times: list[float] = []
    bag = workdir / f'{receiver}_{int(rate)}'
    if receiver == 'bare':
        node = rclpy.create_node('bench_sub', context=context)
        node.create_subscription(
            ChassisState, '/bench', lambda m: times.append(time.monotonic()),
            QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE),
        )
        received = lambda: len(times)  # noqa: E731
    else:
        node = RecorderNode(
            RecorderConfig(output=bag, topics=('/bench',), qos_depth=DEPTH, fsync=True),
            context=context,
        )
        received = lambda: node.stats.accepted  # noqa: E731
    executor.add_node(node)
    pub = subprocess.Popen(
        [sys.executable, '-c', PUBLISHER, str(rate), str(count)],
        env=env, stdout=subprocess.PIPE, text=True,
    )
    first = last = None
    idle_deadline = time.monotonic() + 60.0
    seen = 0
    cpu0 = 0.0
    while time.monotonic() < idle_deadline and seen < count:
        executor.spin_once(timeout_sec=0.01)
        now_seen = received()
        if now_seen != seen:
            now = time.monotonic()
            if first is None:
                first, cpu0 = now, time.process_time()
            last, seen = now, now_seen
            idle_deadline = now + 3.0  # give up 3 s after the last message
    cpu_us = (time.process_time() - cpu0) / max(seen, 1) * 1e6
    pub_rate = float(pub.communicate(timeout=60)[0].strip() or 'nan')
    written = float('nan')
    if receiver == 'recorder':
        node.destroy_node()
        from rosbags.rosbag2 import Reader

        with Reader(bag) as reader:
            written = reader.message_count
    else:
        node.destroy_node()
    executor.shutdown()
    rclpy.try_shutdown(context=context)
    span = (last - first) if first is not None and last is not None and last > first else float('nan')
    return {
        'received': seen, 'written': written, 'rate': seen / span, 'pub_rate': pub_rate,
        'cpu_us': cpu_us,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rates', default='2000,5000,8000,0', help='msg/s, 0 = unpaced')
    parser.add_argument('--duration', type=float, default=3.0, help='s per run at paced rates')
    parser.add_argument('--count', type=int, default=30_000, help='messages per unpaced run')
    parser.add_argument('--repeat', type=int, default=3, help='runs per receiver and rate')
    parser.add_argument('--domain', type=int, default=228)
    ns = parser.parse_args()
    rates = [float(r) for r in ns.rates.split(',')]
    print(f'{"receiver":9} {"target/s":>9} {"pub/s":>8} {"sent":>7} {"received":>9} '
          f'{"in bag":>7} {"dropped":>8} {"recv/s":>8} {"CPU us/msg":>10}')
    summary: dict[tuple[str, float], list[dict[str, float]]] = {}
    with tempfile.TemporaryDirectory(prefix='bench_record_') as tmp:
        for rate in rates:
            count = int(rate * ns.duration) if rate > 0 else ns.count
            for rep in range(ns.repeat):
                for receiver in ('bare', 'recorder'):
                    r = _run(receiver, rate, count, ns.domain, Path(tmp) / str(rep))
                    r['dropped'] = count - (r['written'] if receiver == 'recorder' else r['received'])
                    summary.setdefault((receiver, rate), []).append(r)
                    target = 'max' if rate == 0 else f'{rate:.0f}'
                    in_bag = '-' if receiver == 'bare' else f"{r['written']:.0f}"
                    print(
                        f"{receiver:9} {target:>9} {r['pub_rate']:8.0f} {count:7d} "
                        f"{r['received']:9.0f} {in_bag:>7} {r['dropped']:8.0f} "
                        f"{r['rate']:8.0f} {r['cpu_us']:10.1f}",
                        flush=True,
                    )
    print('\nper receiver and rate: runs with none dropped, best recv/s, median CPU us/msg')
    for (receiver, rate), runs in summary.items():
        clean = sum(1 for r in runs if r['dropped'] == 0)
        cpu = sorted(r['cpu_us'] for r in runs)[len(runs) // 2]
        target = 'max' if rate == 0 else f'{rate:.0f}'
        print(f'{receiver:9} {target:>6}: {clean}/{len(runs)} clean, '
              f"best {max(r['rate'] for r in runs):6.0f} msg/s, CPU {cpu:6.1f} us/msg")


if __name__ == '__main__':
    main()
