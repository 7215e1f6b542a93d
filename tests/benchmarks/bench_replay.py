"""The offline replay (`replay LOG --bag DIR`, codec + controller core without DDS) against the
lock-step replay (`vehicle --replay LOG --replay-rate 0 --bag DIR`) on CAN logs of the
simulator's open-loop default scenario (support.can_logs, as bench_soak.py writes them), style
5 field preset; each program in its own process, wall time from its start to its exit. The
lock-step replay runs a shorter log (`--lockstep-seconds`), the reference of the same run.
Prints numbers only: wall time, and CPU time (user + system), the fairer of the two on a
machine other work shares.

    source .venv/ros_env.sh && python tests/benchmarks/bench_replay.py [--duration 3600]
        [--lockstep-seconds 60] [--workdir DIR]
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / 'tests'))  # support.can_logs
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))

from boom_roll_bringup.bench import DEFAULT_SCENARIO  # noqa: E402
from boom_roll_common.domains import reserve_domain  # noqa: E402
from support.can_logs import write_sim_can_log  # noqa: E402

STYLE5_FIELD = REPO / 'config' / 'controller_style5_field.yaml'


def program(name: str) -> str:
    return str(REPO / 'install' / 'boom_roll_bringup' / 'lib' / 'boom_roll_bringup' / name)


def timed(command: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s: user + system of the program and its children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f'{command[0]} exited {done.returncode}: {done.stderr[-2000:]}')
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='s of log (3600)')
    parser.add_argument('--lockstep-seconds', type=float, default=60.0,
                        help='s of log for the lock-step reference (60)')
    parser.add_argument('--workdir', type=Path)
    args = parser.parse_args()
    work = args.workdir or Path(tempfile.mkdtemp(prefix='bench_replay_'))
    work.mkdir(parents=True, exist_ok=True)
    logs = {}
    for seconds in (args.duration, args.lockstep_seconds):
        logs[seconds] = work / f'{DEFAULT_SCENARIO}_{seconds:g}s.blf'
        if not logs[seconds].exists():
            frames = write_sim_can_log(logs[seconds], scenario=DEFAULT_SCENARIO, seconds=seconds)
            print(f'log {logs[seconds].name}: {frames} frames')
    print(f'style 5 field preset, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
    with reserve_domain() as lease:
        env = {**os.environ, 'ROS_DOMAIN_ID': str(lease.domain_id)}
        rows = [('lock-step vehicle', args.lockstep_seconds, [program('vehicle'), '--replay']),
                ('offline replay', args.lockstep_seconds, [program('replay')]),
                ('offline replay', args.duration, [program('replay')])]
        for k, (label, seconds, command) in enumerate(rows):
            bag = work / f'bag_{k}'
            extra = ['--replay-rate', '0'] if label.startswith('lock') else []
            wall, cpu = timed([*command, str(logs[seconds]), *extra, '--params', str(STYLE5_FIELD),
                          '--bag', str(bag)], env)
            print(f'  {label:18s} {seconds:7.0f} s of log  {wall:7.1f} s wall  '
                  f'{seconds / wall:6.1f}x real time  ({cpu:7.1f} s CPU: {seconds / cpu:6.1f}x)  '
                  f'load {os.getloadavg()[0]:.1f}', flush=True)


if __name__ == '__main__':
    main()
