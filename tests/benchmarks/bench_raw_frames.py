"""What the raw CAN frames (can/rx, can/tx) cost a field bag: `vehicle --replay LOG
--replay-rate 0 --bag DIR` on a sim-made CAN log, with the raw frames (the default) and
with --no-raw-frames (the reference) in the same run, interleaved: wall time, bag size,
messages and bytes per topic; and the bridge's own cost per frame (BridgeNode.feed, no
subscriber) with and without the raw frames, on the same frames. Prints numbers only.

    source .venv/ros_env.sh && python tests/benchmarks/bench_raw_frames.py [--seconds 30] [--repeat 2]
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
sys.path.insert(0, str(REPO / 'tests'))
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))


def bag_numbers(bag: Path) -> tuple[int, dict[str, tuple[int, int]]]:
    """Bytes on disk, and per topic (messages, CDR bytes)."""
    from rosbags.highlevel import AnyReader

    per: dict[str, tuple[int, int]] = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            n, b = per.get(conn.topic, (0, 0))
            per[conn.topic] = (n + 1, b + len(raw))
    return sum(p.stat().st_size for p in bag.rglob('*') if p.is_file()), per


def run(log: Path, bag: Path, raw: bool, pass_fds: tuple[int, ...]) -> float:
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('boom_roll_bringup')) / 'lib' / 'boom_roll_bringup' / 'vehicle'
    args = [str(exe), '--replay', str(log), '--replay-rate', '0', '--bag', str(bag)]
    if not raw:
        args.append('--no-raw-frames')
    started = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True, timeout=600, pass_fds=pass_fds)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f'vehicle failed ({done.returncode}): {done.stderr[-2000:]}')
    return wall


def feed_cost(frames: list, raw: bool) -> float:
    """Seconds per frame of BridgeNode.feed (decode, publish the samples, and the raw frame)."""
    import can
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    context = Context()
    rclpy.init(context=context)
    bus = can.Bus(interface='virtual', channel=f'bench_raw_{os.getpid()}_{raw}')
    node = BridgeNode(context=context, bus=bus, start_parameter_services=False,
                      parameter_overrides=[Parameter('publish_raw_frames', value=raw)])
    try:
        started = time.perf_counter()
        for frame in frames:
            node.feed(frame)
        return (time.perf_counter() - started) / len(frames)
    finally:
        node.destroy_node()
        bus.shutdown()
        rclpy.try_shutdown(context=context)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=30.0, help='length of the CAN log')
    parser.add_argument('--repeat', type=int, default=2)
    args = parser.parse_args()
    from boom_roll_common.domains import reserve_domain
    from programs.conftest import write_sim_can_log

    lease = reserve_domain()  # a domain no other run holds (the lock-step refuses a shared one)
    os.environ['ROS_DOMAIN_ID'] = str(lease.domain_id)
    with lease, tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / 'drive.blf'
        frames = write_sim_can_log(log, scenario='sine_3.5deg_4s', seconds=args.seconds)
        print(f'log: {frames} frames in {args.seconds:g} s ({frames / args.seconds:.0f} frames/s), '
              f'{log.stat().st_size / 1e3:.0f} kB .blf; load average {os.getloadavg()[0]:.1f} '
              f'on {os.cpu_count()} CPUs')
        import can

        with can.LogReader(str(log)) as reader:
            frames_read = list(reader)
        for _ in range(args.repeat):
            off, on = feed_cost(frames_read, False), feed_cost(frames_read, True)
            print(f'  bridge per frame: without raw frames {off * 1e6:6.1f} us, with '
                  f'{on * 1e6:6.1f} us ({on / off:.2f}x)')
        for k in range(args.repeat):
            results = {}
            for raw in (False, True):
                bag = Path(tmp) / f'bag_{k}_{raw}'
                wall = run(log, bag, raw, lease.pass_fds)
                results[raw] = (wall, *bag_numbers(bag))
            (w0, size0, _), (w1, size1, per) = results[False], results[True]
            print(f'  run {k + 1}: without raw frames {w0:6.2f} s wall, bag {size0 / 1e3:7.0f} kB; '
                  f'with {w1:6.2f} s ({w1 / w0:.2f}x), bag {size1 / 1e3:7.0f} kB ({size1 / size0:.2f}x)')
            if k == 0:
                for topic, (n, b) in sorted(per.items()):
                    print(f'    {topic:22s} {n:7d} messages {b / 1e3:8.0f} kB CDR')


if __name__ == '__main__':
    main()
