"""Under load: the vehicle loop (bridge + ControllerNode on one executor, a python-can virtual
bus, the machine's side at 100 Hz: bridge_loop) beside CPU-bound processes (`--hogs`, each
`python -c 'while True: pass'`, started and killed here), against the same run without them
in the same script run. Prints numbers, asserts nothing.

  loop    CAN frame in -> next damper frame out (includes the wait for the next 50 Hz tick,
          so its p99 sits near one control period even on a quiet machine)
  change  CAN frame that changes the command -> damper frame with the new current (wing
          trigger, a 50 mm cylinder step every 0.2 s)

For both: p50/p99/max latency and the damper command frames' gaps longer than 1.5 command
periods (the bridge repeats the command every period, so each such gap is a missed period).
Targets: no missed command period, p99 below one control period. `--priority nice:-10` or
`--priority fifo:10` (root) adds a third run per pair: loaded, with the loop's process at that
nice value or SCHED_FIFO priority, what a vehicle computer would give the actuator path
(nice/chrt) when it shares its CPUs.

  source .venv/ros_env.sh && python tests/benchmarks/bench_load.py [--duration 30] [--hogs 2]
      [--repeat 1]

Each measurement runs in a fresh interpreter (--part NAME --child runs one here), as in
bench_bridge; quiet and loaded runs alternate.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
os.environ.setdefault('ROS_DOMAIN_ID', '79')

HOG = 'while True: pass'
PARTS = ('loop', 'change')


def child(part: str, seconds: float) -> None:
    import numpy as np
    import rclpy
    from bridge_loop import run_change, run_loop
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        run = (run_loop if part == 'loop' else run_change)(context, seconds)
    finally:
        rclpy.try_shutdown(context=context)
    lat = np.array(run.latencies) * 1e3
    gaps, longest = run.gaps()
    print('RESULT ' + json.dumps({
        'n': int(lat.size), 'p50_ms': float(np.percentile(lat, 50)) if lat.size else None,
        'p99_ms': float(np.percentile(lat, 99)) if lat.size else None,
        'max_ms': float(lat.max()) if lat.size else None, 'frames': len(run.command_at),
        'gaps': gaps, 'longest_gap_ms': longest * 1e3,
        'control_period_ms': run.control_period_s * 1e3,
        'command_period_ms': run.command_period_s * 1e3, **run.extra}), flush=True)


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def priority(spec: str) -> tuple[str, int]:
    """argparse type of --priority: 'nice:N' or 'fifo:N'."""
    kind, _, value = spec.partition(':')
    if kind not in ('nice', 'fifo') or not value.lstrip('-').isdigit():
        raise argparse.ArgumentTypeError(f'{spec!r}: allowed nice:N (-20..19) or fifo:N (1..99)')
    return kind, int(value)


def _apply(prio: tuple[str, int] | None) -> None:
    if prio is None:
        return
    kind, value = prio
    if kind == 'nice':
        os.nice(value)
    else:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(value))


def measure(part: str, seconds: float, hogs: int,
            prio: tuple[str, int] | None = None) -> tuple[dict, str]:
    """One measurement in a fresh interpreter with `hogs` spinning processes beside it; the
    result and what the load was (load average, the hogs' CPU share)."""
    procs = [subprocess.Popen([sys.executable, '-c', HOG]) for _ in range(hogs)]
    try:
        time.sleep(1.0 if hogs else 0.0)  # the hogs at full speed before the loop starts
        cpu0 = [cpu_seconds(p.pid) for p in procs]
        started = time.monotonic()
        out = subprocess.run([sys.executable, __file__, '--child', '--part', part,
                              '--duration', str(seconds)], check=True, capture_output=True,
                             text=True, preexec_fn=lambda: _apply(prio)).stdout
        elapsed = time.monotonic() - started
        shares = [(cpu_seconds(p.pid) - c) / elapsed for p, c in zip(procs, cpu0, strict=True)]
    finally:
        for p in procs:  # only the processes started here, by their own handle
            p.kill()
            p.wait()
    result = json.loads(next(line for line in out.splitlines()
                             if line.startswith('RESULT '))[len('RESULT '):])
    load = f'load average {os.getloadavg()[0]:.1f}'
    if prio is not None:
        load += f', loop at {prio[0]} {prio[1]}'
    if hogs:
        load += ', hogs at ' + ', '.join(f'{s:.0%}' for s in shares) + ' CPU'
    return result, load


def line(label: str, r: dict, load: str) -> str:
    fmt = lambda v: 'n/a' if v is None else f'{v:.2f}'  # noqa: E731
    text = (f'  {label:7s} n={r["n"]:5d} p50 {fmt(r["p50_ms"])} ms  p99 {fmt(r["p99_ms"])} ms  '
            f'max {fmt(r["max_ms"])} ms  command frames {r["frames"]}, gaps > 1.5 periods '
            f'{r["gaps"]} (longest {r["longest_gap_ms"]:.1f} ms)')
    extra = {k: v for k, v in r.items() if k in ('steps', 'no reaction', 'raises before the first step')}
    if extra:
        text += '  ' + ', '.join(f'{k} {v}' for k, v in extra.items())
    return text + f'  [{load}]'


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=30.0, help='s per measurement (30)')
    parser.add_argument('--hogs', type=int, default=2, help='CPU-bound processes beside (2)')
    parser.add_argument('--repeat', type=int, default=1, help='quiet/loaded pairs per part')
    parser.add_argument('--priority', type=priority,
                        help='also a loaded run with the loop at nice:N or fifo:N')
    parser.add_argument('--part', choices=PARTS, action='append', help='only this part')
    parser.add_argument('--child', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.part[0], args.duration)
        return
    print(f'under load: {args.duration:g} s per run, {args.hogs} CPU-bound processes beside the '
          f'loaded runs, {os.cpu_count()} CPUs, load average '
          f'{" ".join(f"{x:.1f}" for x in os.getloadavg())} at the start', flush=True)
    for part in args.part or PARTS:
        print(f'{part}: ' + ('CAN frame in -> next damper frame out' if part == 'loop' else
                             'CAN frame that changes the command -> damper frame with it'))
        loaded: dict[str, list[dict]] = {}  # condition -> its runs
        quiet: dict = {}
        for _ in range(args.repeat):
            conditions = [(0, None), (args.hogs, None)]
            if args.priority is not None:
                conditions.append((args.hogs, args.priority))
            for hogs, prio in conditions:
                r, load = measure(part, args.duration, hogs, prio)
                label = 'quiet' if not hogs else 'loaded' if prio is None else f'{prio[0]}{prio[1]:+d}'
                print(line(label, r, load), flush=True)
                if not hogs:
                    quiet = r
                    continue
                loaded.setdefault(label, []).append(r)
                if quiet.get('p99_ms') and r['p99_ms']:
                    print(f'          p99 {label} / quiet {r["p99_ms"] / quiet["p99_ms"]:.2f}')
        for label, runs in loaded.items():
            period = runs[0]['control_period_ms']
            p99_ok = all(r['p99_ms'] is not None and r['p99_ms'] < period for r in runs)
            gaps_ok = all(r['gaps'] == 0 for r in runs)
            print(f'  targets, {label}: p99 < one control period ({period:g} ms): '
                  f'{"met" if p99_ok else "NOT met"}; no missed command period: '
                  f'{"met" if gaps_ok else "NOT met"}')

if __name__ == '__main__':
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
