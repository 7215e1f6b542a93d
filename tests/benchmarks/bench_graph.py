"""`bench` wall time for 30 s of sim time on the default scenario (lock-step, controller in the
loop), direct and --through-can, beside the batch run of the same case measured in the same
run (the same numbers without ROS). Prints numbers only.

    source .venv/ros_env.sh && python tests/benchmarks/bench_graph.py [--duration 30] [--repeat 2]
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))
os.environ.setdefault('ROS_DOMAIN_ID', '78')

from boom_roll_bringup.bench import DEFAULT_SCENARIO, BenchConfig, run_bench  # noqa: E402
from boom_roll_controller.presets import controller_params  # noqa: E402
from boom_roll_sim.batch import Case, run_batch  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--repeat', type=int, default=2)
    parser.add_argument('--style', default='5')
    args = parser.parse_args()
    print(f'scenario {DEFAULT_SCENARIO}, style {args.style}, {args.duration:g} s of sim time, '
          f'load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
    params, _ = controller_params(args.style, None, [])
    for _ in range(args.repeat):
        started = time.perf_counter()
        batch = run_batch([Case(DEFAULT_SCENARIO, params, duration=args.duration)])[0]
        wall = time.perf_counter() - started
        print(f'  batch (reference)   {wall:6.2f} s wall  {args.duration / wall:6.1f}x real time  '
              f'StDev R2 {batch.metrics["std_r2_height_m"] * 1e3:.1f} mm')
        for through_can in (False, True):
            run = run_bench(BenchConfig(style=args.style, duration=args.duration,
                                        through_can=through_can))
            label = 'bench --through-can' if through_can else 'bench (direct)'
            print(f'  {label:19s} {run.wall_seconds:6.2f} s wall  '
                  f'{run.sim_seconds / run.wall_seconds:6.1f}x real time  '
                  f'StDev R2 {run.metrics["std_r2_height_m"] * 1e3:.1f} mm  '
                  f'({run.wall_seconds / wall:.1f}x the batch)')


if __name__ == '__main__':
    main()
