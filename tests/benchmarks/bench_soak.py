"""Soak: an hour of sim time through the real programs, each in its own process, with a bag:

  vehicle  `vehicle --replay LOG --replay-rate 0 --params controller_style5_field.yaml --bag DIR`
           on a CAN log this script writes first (the simulator's open-loop run of the scenario
           encoded through the project's DBC, support.can_logs), lock-step;
  bench    `bench --duration D --bag DIR` (sim + style 5 controller + recorder, lock-step).

For each it prints memory growth (VmRSS from /proc/<pid>/status every --sample-s: the mean of
the last quarter against the first quarter of the run after a warm-up; the run is the span in
which the bag grows, so start-up and teardown are outside it), message loss (per topic, the
messages expected against those in the bag) and tick misses (/clock ticks without a
/controller/status or /damper/command of that tick, the driver's missed answers, fail-safe
ticks from the program's own summary), the wall time and the machine's load average.
Targets: no loss, no missed tick, RSS growth < 10 %.

The bench keeps what its metrics read in memory (SeriesCollector with a MetricSeriesBuilder:
numpy blocks, the boom stream at the 10 Hz the metrics hold, nothing after the metric
window); its growth is set beside the size of that store, measured by feeding the bag's
messages to the same builder under tracemalloc (--no-series skips that).

  source .venv/ros_env.sh && python tests/benchmarks/bench_soak.py [--duration 3600]
      [--part vehicle,bench] [--sample-s 1] [--warmup 0.1] [--workdir DIR]
"""
from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / 'tests'))  # support.can_logs
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(REPO / 'config' / 'fastdds_localhost.xml'))

from boom_roll_bringup.bench import DEFAULT_SCENARIO  # noqa: E402
from boom_roll_common.domains import reserve_domain  # noqa: E402
from support.can_logs import LogContents, write_sim_can_log  # noqa: E402

PERIOD_NS = 20_000_000  # the control period of both presets (50 Hz)
EPOCH_S = 1.7e9  # the log's time line starts like a live log's
STATUS, COMMAND, CLOCK = '/controller/status', '/damper/command', '/clock'
SENSOR_TOPICS = ('/chassis/state', '/boom/state', '/boom/heights')
STYLE5_FIELD = REPO / 'config' / 'controller_style5_field.yaml'


def program(package: str, name: str) -> str:
    """The executable `ros2 run package name` resolves (the colcon install)."""
    return str(REPO / 'install' / package / 'lib' / package / name)


@dataclass
class Sample:
    wall_s: float  # since the process started
    rss_mb: float
    bag_bytes: int
    load1: float


@dataclass
class Run:
    name: str
    command: list[str]
    returncode: int = 0
    wall_s: float = 0.0
    samples: list[Sample] = field(default_factory=list)
    stdout: str = ''
    stderr: str = ''


def rss_mb(pid: int) -> float | None:
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def dir_bytes(path: Path) -> int:
    try:
        return sum(p.stat().st_size for p in path.rglob('*') if p.is_file())
    except OSError:  # a file renamed between listing and stat (the recorder closing)
        return -1


def monitor(name: str, command: list[str], bag: Path, sample_s: float, env: dict[str, str],
            log_dir: Path, pass_fds: tuple[int, ...] = ()) -> Run:
    """Run `command`, sampling its RSS, its bag's size and the load average until it ends;
    `pass_fds`: a domain lease's lock, held by the child too (it outlives this process)."""
    run = Run(name, command)
    out_path, err_path = log_dir / f'{name}.stdout', log_dir / f'{name}.stderr'
    csv_path = log_dir / f'{name}_rss.csv'  # kept as it goes: a run cut short still has it
    print(f'[{name}] {" ".join(command)}\n[{name}] samples in {csv_path}', flush=True)
    with open(out_path, 'w') as out, open(err_path, 'w') as err, open(csv_path, 'w') as csv:
        csv.write('wall_s,rss_mb,bag_bytes,load1\n')
        started = time.monotonic()
        proc = subprocess.Popen(command, stdout=out, stderr=err, env=env, pass_fds=pass_fds)
        last_report = started
        while proc.poll() is None:
            rss = rss_mb(proc.pid)
            now = time.monotonic()
            if rss is not None:
                s = Sample(now - started, rss, max(0, dir_bytes(bag)), os.getloadavg()[0])
                run.samples.append(s)
                csv.write(f'{s.wall_s:.2f},{s.rss_mb:.2f},{s.bag_bytes},{s.load1:.2f}\n')
                csv.flush()
            if now - last_report >= 60.0:  # a sign of life on a long run
                last_report = now
                s = run.samples[-1]
                print(f'[{name}] {s.wall_s:6.0f} s wall: RSS {s.rss_mb:.1f} MB, bag '
                      f'{s.bag_bytes / 1e6:.1f} MB, load {s.load1:.1f}', flush=True)
            time.sleep(sample_s)
        run.returncode = proc.returncode
        run.wall_s = time.monotonic() - started
    run.stdout, run.stderr = out_path.read_text(), err_path.read_text()
    return run


def run_window(samples: list[Sample]) -> list[Sample]:
    """The samples while the run went on: from the bag's first bytes to its last growth (the
    recorder writes chunk by chunk through the run; start-up and teardown lie outside)."""
    sizes = [s.bag_bytes for s in samples]
    first = next((i for i, b in enumerate(sizes) if b > 0), len(sizes))
    last = max((i for i in range(1, len(sizes)) if sizes[i] > sizes[i - 1]), default=first)
    return samples[first:last + 1]


@dataclass
class Growth:
    first_mb: float  # mean RSS of the first quarter after the warm-up
    last_mb: float  # mean RSS of the last quarter
    n: int  # samples after the warm-up
    slope_mb_per_h: float  # least-squares slope over the same samples, per hour of wall time
    start_mb: float
    peak_mb: float

    @property
    def percent(self) -> float:
        return (self.last_mb / self.first_mb - 1.0) * 100.0


def growth(window: list[Sample], warmup: float) -> Growth | None:
    kept = window[int(len(window) * warmup):]
    if len(kept) < 8:
        return None
    q = len(kept) // 4
    t = np.array([s.wall_s for s in kept])
    r = np.array([s.rss_mb for s in kept])
    slope = float(np.polyfit(t, r, 1)[0]) * 3600.0
    return Growth(float(r[:q].mean()), float(r[-q:].mean()), len(kept), slope,
                  window[0].rss_mb, max(s.rss_mb for s in window))


@dataclass
class BagTicks:
    counts: dict[str, int]
    clock_ns: np.ndarray
    status_ns: np.ndarray
    command_ns: np.ndarray
    series_mb: float | None = None  # the bench collector's series rebuilt from the bag


def read_bag(bag: Path, window_end: float | None) -> BagTicks:
    """Messages per topic (the bag's index), the stamps of /clock, status and command, and
    (window_end, s: the end of the run's metric window; None: skip it) the tracemalloc size of
    the bench's MetricSeriesBuilder, keeping until window_end as the bench does, fed the bag's
    series topics."""
    from rosbags.highlevel import AnyReader

    from boom_roll_common.stamps import stamp_ns
    from boom_roll_sim.series_io import SERIES_TOPICS, MetricSeriesBuilder
    from boom_roll_study.report.bagio import project_typestore

    stamps: dict[str, list[int]] = {CLOCK: [], STATUS: [], COMMAND: []}
    builder = None
    if window_end is not None:
        builder = MetricSeriesBuilder()
        builder.keep_until(window_end)
        tracemalloc.start()
    with AnyReader([bag], default_typestore=project_typestore()) as reader:
        counts = Counter({c.topic: c.msgcount for c in reader.connections})
        wanted = set(stamps) | (set(SERIES_TOPICS) if builder is not None else set())
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic in stamps:
                stamps[conn.topic].append(stamp_ns(msg.clock if conn.topic == CLOCK
                                                   else msg.header.stamp))
            if builder is not None and conn.topic in SERIES_TOPICS:
                builder.add(conn.topic, msg)
    series_mb = None
    if builder is not None:
        # Only what the builder's modules allocated: not the stamp lists above, not the reader.
        own = tracemalloc.take_snapshot().filter_traces(
            [tracemalloc.Filter(True, '*boom_roll_sim/series_*')])
        series_mb = sum(stat.size for stat in own.statistics('filename')) / 2**20
        tracemalloc.stop()
    return BagTicks(dict(counts), *(np.array(stamps[t], dtype=np.int64)
                                    for t in (CLOCK, STATUS, COMMAND)), series_mb)


def metric_window_end(args: argparse.Namespace) -> float:
    """Where the bench's metric window ends (s): the scenario's, cut at the run's duration."""
    from boom_roll_sim.machine import load_machine
    from boom_roll_sim.scenarios import load_scenario

    scenario = load_scenario(args.scenario, load_machine('30m'))
    return min(float(scenario.metric_window[1]), args.duration)


def ticks_without(clock_ns: np.ndarray, answer_ns: np.ndarray) -> int:
    """/clock ticks with no message stamped at that tick (within 1 us: the controller stamps
    through float seconds)."""
    answers = np.unique(answer_ns)
    if answers.size == 0:
        return int(clock_ns.size)
    i = np.searchsorted(answers, clock_ns)
    after = answers[np.minimum(i, answers.size - 1)]
    before = answers[np.maximum(i - 1, 0)]
    near = np.minimum(np.abs(after - clock_ns), np.abs(before - clock_ns))
    return int(np.sum(near > 1_000))


def grid_gaps(stamps_ns: np.ndarray) -> int:
    """Periods missing between consecutive distinct stamps (each should be one period on)."""
    u = np.unique(stamps_ns)
    if u.size < 2:
        return 0
    steps = np.rint(np.diff(u) / PERIOD_NS).astype(np.int64)
    return int(np.sum(np.maximum(steps - 1, 0)))


def report(run: Run, ticks: BagTicks, expected: dict[str, int], expected_ticks: int,
           warmup: float, sim_s: float) -> None:
    window = run_window(run.samples)
    g = growth(window, warmup)
    loads = [s.load1 for s in run.samples]
    print(f'\n== {run.name}: exit {run.returncode}, {run.wall_s:.0f} s wall for {sim_s:g} s sim '
          f'({sim_s / run.wall_s:.1f}x real time); load average {min(loads, default=math.nan):.1f}'
          f'-{max(loads, default=math.nan):.1f} (mean {np.mean(loads) if loads else math.nan:.1f}) '
          f'on {os.cpu_count()} CPUs')
    if g is None:
        print('  RSS: too few samples in the run window')
    else:
        verdict = 'met' if g.percent < 10.0 else 'NOT met'
        print(f'  RSS: {g.start_mb:.1f} MB at the run start, peak {g.peak_mb:.1f} MB; after '
              f'{warmup:.0%} warm-up: first quarter {g.first_mb:.1f} MB, last quarter '
              f'{g.last_mb:.1f} MB: growth {g.percent:+.1f} % (target < 10 %: {verdict}); slope '
              f'{g.slope_mb_per_h:+.1f} MB per wall hour ({g.n} samples over '
              f'{window[-1].wall_s - window[0].wall_s:.0f} s)')
    if ticks.series_mb is not None and g is not None:
        print(f'  what the bench keeps for its metrics (its MetricSeriesBuilder rebuilt from the '
              f'bag under tracemalloc): {ticks.series_mb:.2f} MB at the end of the run; RSS grew '
              f'{g.last_mb - g.first_mb:.1f} MB from the first to the last quarter')
    lost = 0
    for topic in (*SENSOR_TOPICS, *(t for t in expected if t not in SENSOR_TOPICS)):
        want, got = expected.get(topic), ticks.counts.get(topic, 0)
        if want is None:
            continue
        lost += max(0, want - got)
        extra = f'  ({got - want} more: a tick that changed its command twice)' if got > want else ''
        print(f'  {topic:18s} expected {want:8d}  in the bag {got:8d}  lost {max(0, want - got)}'
              + extra)
    others = {t: n for t, n in ticks.counts.items() if t not in expected}
    print('  also in the bag: ' + ', '.join(f'{t} {n}' for t, n in sorted(others.items())))
    no_status = ticks_without(ticks.clock_ns, ticks.status_ns)
    no_command = ticks_without(ticks.clock_ns, ticks.command_ns)
    print(f'  ticks: /clock {ticks.clock_ns.size} (expected {expected_ticks}), without a status '
          f'{no_status}, without a command {no_command}; missing periods between consecutive '
          f'status stamps {grid_gaps(ticks.status_ns)}, /clock stamps {grid_gaps(ticks.clock_ns)}')
    # The sim node logs '(N missing commands)', the vehicle 'lock-step: T ticks, N without a
    # controller answer'.
    misses = re.findall(r'\((\d+) missing commands\)|(\d+) without a controller answer',
                        run.stdout + run.stderr)
    misses = [a or b for a, b in misses]
    warned = run.stderr.count('no controller answer')
    print(f'  lock-step: driver misses {misses[-1] if misses else "(not printed by this program)"}'
          f', "no controller answer" warnings {warned} (throttled to one per 5 s)')
    for line in (run.stdout + run.stderr).splitlines():
        if any(w in line for w in ('fail-safe', 'recorded', 'replay ', 'lock-step: ')) \
                and 'no controller answer' not in line:
            print(f'  {run.name} says: {line.strip()}')
    missed = no_status + no_command + warned + (int(misses[-1]) if misses else 0)
    print(f'  verdict: loss {"none" if lost == 0 else lost} (target none), missed ticks '
          f'{"none" if missed == 0 else missed} (target none)')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=3600.0, help='s of sim time (3600)')
    parser.add_argument('--part', default='vehicle,bench', help='vehicle, bench or both')
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO)
    parser.add_argument('--sample-s', type=float, default=1.0, help='RSS sampling period (s)')
    parser.add_argument('--warmup', type=float, default=0.1,
                        help='share of the run window left out before the quarters (0.1)')
    parser.add_argument('--workdir', type=Path, help='keep the log, bags and outputs here')
    parser.add_argument('--no-series', action='store_true',
                        help='skip sizing the bench\'s in-memory series from its bag')
    args = parser.parse_args()
    parts = {p.strip() for p in args.part.split(',')}
    work = args.workdir or Path(tempfile.mkdtemp(prefix='boom_roll_soak_'))
    work.mkdir(parents=True, exist_ok=True)
    print(f'soak: {args.duration:g} s of sim time, scenario {args.scenario}, in {work}; '
          f'load average {" ".join(f"{x:.1f}" for x in os.getloadavg())} on {os.cpu_count()} '
          f'CPUs at the start', flush=True)

    # The sensor samples of the run: the log's, and the bench's too (same scenario, seed and
    # machine; the sensors' schedule does not depend on the damper current).
    contents = LogContents()
    log = work / 'soak.blf'
    started = time.monotonic()
    frames = write_sim_can_log(log, args.scenario, args.duration, EPOCH_S, contents=contents)
    samples = contents.samples
    print(f'log {log}: {frames} frames, {dict(samples)} samples, written in '
          f'{time.monotonic() - started:.0f} s ({log.stat().st_size / 1e6:.0f} MB)', flush=True)
    expected_ticks = round(args.duration * 1e9 / PERIOD_NS)
    env = dict(os.environ)

    if 'vehicle' in parts:
        bag = work / 'vehicle_bag'
        with reserve_domain() as lease:  # a domain of its own, as the bench takes one
            env['ROS_DOMAIN_ID'] = str(lease.domain_id)
            run = monitor('vehicle', [program('boom_roll_bringup', 'vehicle'), '--replay', str(log),
                                      '--replay-rate', '0', '--params', str(STYLE5_FIELD),
                                      '--bag', str(bag)], bag, args.sample_s, env, work, lease.pass_fds)
        ticks = read_bag(bag, None)
        # The replay's ticks run from its first frame until one reaches the last frame.
        span_ns = round((contents.last_s - contents.first_s) * 1e9)
        replay_ticks = max(1, -(-span_ns // PERIOD_NS))
        expected = dict(samples)
        for topic in (CLOCK, STATUS, COMMAND):
            expected[topic] = replay_ticks
        report(run, ticks, expected, replay_ticks, args.warmup, span_ns * 1e-9)

    if 'bench' in parts:
        bag = work / 'bench_bag'
        run = monitor('bench', [program('boom_roll_bringup', 'bench'), '--scenario', args.scenario,
                                '--duration', f'{args.duration:g}', '--bag', str(bag)],
                      bag, args.sample_s, env, work)
        started = time.monotonic()
        ticks = read_bag(bag, None if args.no_series else metric_window_end(args))
        print(f'(bench bag read in {time.monotonic() - started:.0f} s)')
        expected = dict(samples)
        for topic in (CLOCK, STATUS, COMMAND, '/sim/truth'):
            expected[topic] = expected_ticks
        report(run, ticks, expected, expected_ticks, args.warmup, args.duration)


if __name__ == '__main__':
    threading.current_thread().name = 'soak'
    main()
