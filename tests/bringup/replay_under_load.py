"""Reproduce the vehicle replay under CPU load: RUNS runs of `vehicle --replay LOG
--replay-rate RATE --bag DIR` on the 1 s log stamped beyond 2038 (the contract test's), with
HOGS CPU-bound processes beside it (started under nice, ended by their pid afterwards).

Per run: the exit code, the bag's counts, and one of: clean (exit 0, the bag complete: 100
/boom/state, 250 /can/rx, 1 /tf_static, 100 /tf), empty (no /boom/state), silent loss (exit 0,
the bag short), rc N (a loss or refusal the vehicle reported). Not a test: a script that
prints. `python tests/bringup/replay_under_load.py --runs 20 --rate 50 --hogs 2`
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

HOG = 'while True: pass'


def main() -> int:
    from ament_index_python.packages import get_package_prefix
    from rosbags.highlevel import AnyReader

    from boom_roll_study.report.bagio import project_typestore
    from support.can_logs import write_sim_can_log

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=10)
    parser.add_argument('--rate', default='50')
    parser.add_argument('--hogs', type=int, default=2)
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '70')))
    opts = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix='replay_under_load_'))
    log = tmp / 'future.blf'
    write_sim_can_log(log, seconds=1.0, epoch=2459565876.0)
    exe = Path(get_package_prefix('boom_roll_bringup')) / 'lib' / 'boom_roll_bringup' / 'vehicle'
    env = {**os.environ, 'ROS_DOMAIN_ID': str(opts.domain)}
    env.pop('_ROS_WHEELS_BOOTSTRAP_COMPLETE', None)
    hogs = [subprocess.Popen(['nice', '-n', '10', sys.executable, '-c', HOG]) for _ in range(opts.hogs)]
    tally: collections.Counter[str] = collections.Counter()
    try:
        for i in range(opts.runs):
            bag = tmp / f'bag{i}'
            done = subprocess.run([str(exe), '--replay', str(log), '--replay-rate', opts.rate, '--bag', str(bag)],
                                  capture_output=True, text=True, timeout=120, env=env)
            counts: collections.Counter[str] = collections.Counter()
            with AnyReader([bag], default_typestore=project_typestore()) as reader:
                for con in reader.connections:
                    counts[con.topic] += con.msgcount
            complete = (counts['/boom/state'], counts['/can/rx'], counts['/tf_static'], counts['/tf']) == (100, 250, 1, 100)
            kind = ('empty' if counts['/boom/state'] == 0 else 'clean' if done.returncode == 0 and complete
                    else 'silent loss' if done.returncode == 0 else f'rc {done.returncode}')
            tally[kind] += 1
            said = [line for line in done.stderr.splitlines() if 'INCOMPLETE' in line]
            shown = {t: counts[t] for t in ('/boom/state', '/can/rx', '/tf_static', '/tf', '/clock', '/controller/status')}
            print(i, 'rc', done.returncode, shown, kind, said[:2], flush=True)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    print(f'rate {opts.rate}, {opts.hogs} hogs, {opts.runs} runs:', dict(tally))
    return 0


if __name__ == '__main__':
    sys.exit(main())
