"""`bench` wall time for 30 s of sim time on the default scenario (lock-step, controller in the
loop): direct without and with a bag, and --through-can, beside the batch run of the same case
measured in the same run (the same numbers without ROS). `--before` adds the direct runs on
rclpy's SingleThreadedExecutor with rosbags' ruamel metadata rendering, the graph as it ran
before the EventsExecutor and the libyaml checkpoint. Prints numbers only.

    source .venv/ros_env.sh && python tests/benchmarks/bench_graph.py [--duration 30] [--repeat 2] [--before]
"""
from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))
os.environ.setdefault('ROS_DOMAIN_ID', '78')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402

import boom_roll_bringup.graph_runner as graph_runner  # noqa: E402
import boom_roll_recorder.writer as bag_writer  # noqa: E402
from boom_roll_bringup.bench import DEFAULT_SCENARIO, BenchConfig, run_bench  # noqa: E402
from boom_roll_controller.presets import controller_params  # noqa: E402
from boom_roll_sim.batch import Case, run_batch  # noqa: E402


def _single_threaded(context: Any, nodes: Any) -> SingleThreadedExecutor:
    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    return executor


@contextlib.contextmanager
def _before() -> Iterator[None]:
    """The graph's previous executor and metadata rendering, for this block."""
    executor, metadata = graph_runner.lockstep_executor, bag_writer._libyaml_metadata
    graph_runner.lockstep_executor = _single_threaded
    bag_writer._libyaml_metadata = contextlib.nullcontext  # type: ignore[assignment]
    try:
        yield
    finally:
        graph_runner.lockstep_executor, bag_writer._libyaml_metadata = executor, metadata


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--repeat', type=int, default=2)
    parser.add_argument('--style', default='5')
    parser.add_argument('--before', action='store_true')
    args = parser.parse_args()
    print(f'scenario {DEFAULT_SCENARIO}, style {args.style}, {args.duration:g} s of sim time, '
          f'load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
    params, _ = controller_params(args.style, None, [])
    variants = [('bench (direct)', False, False, False), ('bench --bag', False, True, False),
                ('bench --through-can', True, False, False)]
    if args.before:
        variants += [('before (direct)', False, False, True), ('before --bag', False, True, True)]
    for _ in range(args.repeat):
        started = time.perf_counter()
        batch = run_batch([Case(DEFAULT_SCENARIO, params, duration=args.duration)])[0]
        wall = time.perf_counter() - started
        print(f'  batch (reference)   {wall:6.2f} s wall  {args.duration / wall:6.1f}x real time  '
              f'StDev R2 {batch.metrics["std_r2_height_m"] * 1e3:.1f} mm')
        for label, through_can, bag, before in variants:
            with tempfile.TemporaryDirectory() as tmp, (_before() if before else contextlib.nullcontext()):
                run = run_bench(BenchConfig(style=args.style, duration=args.duration,
                                            through_can=through_can, keep_series=False,
                                            bag=Path(tmp) / 'bag' if bag else None))
            print(f'  {label:19s} {run.wall_seconds:6.2f} s wall  '
                  f'{run.sim_seconds / run.wall_seconds:6.1f}x real time  '
                  f'StDev R2 {run.metrics["std_r2_height_m"] * 1e3:.1f} mm  '
                  f'({run.wall_seconds / wall:.1f}x the batch)', flush=True)


if __name__ == '__main__':
    main()
