"""The offline replay (`replay LOG --bag DIR`, codec + controller core without DDS) against the
lock-step replay (`vehicle --replay LOG --replay-rate 0 --bag DIR`) on CAN logs of the
simulator's open-loop default scenario (support.can_logs, as bench_soak.py writes them), style
5 field preset; each program in its own process, wall time from its start to its exit. The
lock-step replay runs a shorter log (`--lockstep-seconds`), the reference of the same run.
Prints numbers only: wall time, and CPU time (user + system), the fairer of the two on a
machine other work shares, each also as the ratio to the lock-step replay's of the same run.
`--profile`: then, on the shorter log in this process, the offline replay's loop against the
controller core alone fed the same samples at the same ticks (decoded beforehand), and the loop
with the core's outputs replayed (everything but the core), CPU time, best of `--repeat` (5)
each, alternating: the core's share, the time outside it, and the speed the core alone caps the
replay at; and the replay once more under cProfile, the share of its loop each part took (the
controller core, log reading, DBC decoding, CDR packing, bag writing, the rest; cProfile
weighs many small Python calls more than numpy's).

    source .venv/ros_env.sh && python tests/benchmarks/bench_replay.py [--duration 3600]
        [--lockstep-seconds 60] [--workdir DIR] [--profile]
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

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


# The parts of the replay loop, by the functions whose cumulative time they are (file, name).
PARTS = {
    'controller core': [('core.py', n) for n in ('on_chassis', 'on_boom', 'on_heights', 'step')],
    'log reading': [('replay.py', 'read_log')],
    'DBC decoding': [('codec.py', 'decode_all')],
    'CDR packing': [('raw_frames.py', 'frame_row')] + [('replay_cdr.py', n) for n in (
        'frame', 'chassis', 'boom', 'heights', 'clock', 'control', 'diagnostics', 'stamp')],
    'bag writing': [('writer.py', 'write_many')],
}


def _core_alone(log: Path) -> float:
    """CPU s of the controller core fed the log's samples, decoded beforehand, at its ticks."""
    from boom_roll_bridge.codec import Codec
    from boom_roll_bridge.mapping import load_bridge_config
    from boom_roll_bridge.node import default_config_file
    from boom_roll_bridge.replay import ReplayReport, read_log
    from boom_roll_common.stamps import seconds_to_ns
    from boom_roll_controller.core import Controller
    from boom_roll_controller.params import load_params_file

    codec = Codec(*load_bridge_config(default_config_file()))
    frames = [(seconds_to_ns(f.timestamp), codec.decode_all(f)) for f in read_log(log, ReplayReport(log))]
    ctl = Controller(load_params_file(STYLE5_FIELD, {}))
    feeds = {'ChassisSample': ctl.on_chassis, 'BoomSample': ctl.on_boom, 'HeightsSample': ctl.on_heights}
    period, origin, i, k = seconds_to_ns(ctl.control_period), frames[0][0], 0, 0
    started = time.process_time()
    while i < len(frames):
        k += 1
        t_k = origin + k * period
        while i < len(frames) and frames[i][0] <= t_k:
            for sample in frames[i][1]:
                feeds[type(sample).__name__](sample)
            i += 1
        ctl.step(t_k * 1e-9)
    return time.process_time() - started


def _replay_loop(log: Path, bag: Path, outputs: list[Any] | None = None) -> float:
    """CPU s of the offline replay of `log`, bag and all, in this process. With `outputs` (the
    core's outputs of a run before, appended to when empty): the core's inputs dropped and
    its outputs replayed, so what is measured is everything but the core."""
    from boom_roll_bringup.offline_replay import OfflineReplay, OfflineReplayConfig
    from boom_roll_controller.params import load_params_file

    replay = OfflineReplay(OfflineReplayConfig(log=log, params=load_params_file(STYLE5_FIELD, {}),
                                               bag=bag))
    if outputs is not None:
        replay.controller = _Replayed(replay.controller, outputs)  # type: ignore[assignment]
    started = time.process_time()
    replay.run()
    return time.process_time() - started


class _Replayed:
    """A controller core whose outputs are those recorded (recording them on the first run)."""

    def __init__(self, core: Any, outputs: list[Any]) -> None:
        self.control_period, self._core, self._outputs, self._k = core.control_period, core, outputs, 0
        self._record = not outputs

    def on_chassis(self, sample: Any) -> None:
        if self._record:
            self._core.on_sample(sample)

    on_boom = on_heights = on_chassis

    def step(self, now: float) -> Any:
        if self._record:
            self._outputs.append(self._core.step(now))
        self._k += 1
        return self._outputs[self._k - 1]


def core_share(log: Path, seconds: float, work: Path, repeat: int = 5) -> None:
    outputs: list[Any] = []
    _replay_loop(log, work / f'bag_{time.time_ns()}_record', outputs)
    core, loop, rest = [], [], []
    for k in range(repeat):
        core.append(_core_alone(log))
        loop.append(_replay_loop(log, work / f'bag_{time.time_ns()}_loop{k}'))
        rest.append(_replay_loop(log, work / f'bag_{time.time_ns()}_rest{k}', outputs))
    print(f'  in process, CPU, best of {repeat}: the offline replay loop {min(loop):.3f} s '
          f'({seconds / min(loop):.1f}x real time), the controller core alone {min(core):.3f} s '
          f'({seconds / min(core):.1f}x): the core {100 * min(core) / min(loop):.0f} % of the loop, '
          f'{min(loop) - min(core):.3f} s outside it; the loop with the core\'s outputs replayed '
          f'(everything but the core, measured directly) {min(rest):.3f} s')


def profile_split(log: Path, bag: Path) -> None:
    """The offline replay of `log` under cProfile: each part's share of the replay loop."""
    from boom_roll_bringup.offline_replay import OfflineReplay, OfflineReplayConfig
    from boom_roll_controller.params import load_params_file

    replay = OfflineReplay(OfflineReplayConfig(log=log, params=load_params_file(STYLE5_FIELD, {}),
                                               bag=bag))
    profiler = cProfile.Profile()
    profiler.runcall(replay.run)
    stats = pstats.Stats(profiler).stats  # type: ignore[attr-defined]

    def cumulative(keys: list[tuple[str, str]]) -> float:
        return sum(v[3] for (path, _, name), v in stats.items()
                   if any(path.endswith(f) and name == n for f, n in keys))

    loop = cumulative([('offline_replay.py', 'run')])
    parts = {label: cumulative(keys) for label, keys in PARTS.items()}
    parts['the rest (loop, stamps, ticks\' output, bag open/close)'] = loop - sum(parts.values())
    print(f'  profile of the offline replay, {log.name} (cProfile, {loop:.2f} s):')
    for label, seconds in parts.items():
        print(f'    {label:52s} {seconds:6.2f} s  {100 * seconds / loop:5.1f} %')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='s of log (3600)')
    parser.add_argument('--lockstep-seconds', type=float, default=60.0,
                        help='s of log for the lock-step reference (60)')
    parser.add_argument('--workdir', type=Path)
    parser.add_argument('--profile', action='store_true',
                        help='profile the offline replay of the shorter log')
    parser.add_argument('--repeat', type=int, default=5, help='runs of each in-process part (5)')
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
                ('offline replay', args.lockstep_seconds, [program('replay')])]
        if args.duration != args.lockstep_seconds:
            rows.append(('offline replay', args.duration, [program('replay')]))
        reference: tuple[float, float] | None = None
        for k, (label, seconds, command) in enumerate(rows):
            bag = work / f'bag_{time.time_ns()}_{k}'
            extra = ['--replay-rate', '0'] if label.startswith('lock') else []
            wall, cpu = timed([*command, str(logs[seconds]), *extra, '--params', str(STYLE5_FIELD),
                          '--bag', str(bag)], env)
            speed = (seconds / wall, seconds / cpu)
            reference = reference or speed
            print(f'  {label:18s} {seconds:7.0f} s of log  {wall:7.1f} s wall  '
                  f'{speed[0]:6.1f}x real time  ({cpu:7.1f} s CPU: {speed[1]:6.1f}x)  '
                  f'{speed[0] / reference[0]:5.1f}x / {speed[1] / reference[1]:5.1f}x the lock-step\'s  '
                  f'load {os.getloadavg()[0]:.1f}', flush=True)
    if args.profile:
        core_share(logs[args.lockstep_seconds], args.lockstep_seconds, work, args.repeat)
        profile_split(logs[args.lockstep_seconds], work / f'bag_{time.time_ns()}_profile')


if __name__ == '__main__':
    main()
