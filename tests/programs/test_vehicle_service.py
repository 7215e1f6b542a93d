"""The systemd unit of the vehicle: installed to share/, the settings docs/install.md promises,
systemd's own check, and its ExecStop and journal settings tried on a running vehicle."""
from __future__ import annotations

import re
import shutil
import subprocess
import threading
import time
from pathlib import Path

import pytest

from support.programs import exe, wait_for

pytestmark = pytest.mark.slow

UNIT = Path(__file__).resolve().parents[2] / 'src' / 'boom_roll_bringup' / 'systemd' / 'boom_roll_vehicle.service'
ROS_LINE = re.compile(r'^\[(DEBUG|INFO|WARN|ERROR|FATAL)\] \[[A-Za-z0-9_.]+\]: \S')


def unit() -> dict[str, list[str]]:
    """key -> its values in file order (systemd allows a key many times)."""
    keys: dict[str, list[str]] = {}
    for line in UNIT.read_text().splitlines():
        if line and not line.startswith(('#', '[')):
            key, _, value = line.partition('=')
            keys.setdefault(key, []).append(value)
    return keys


def unescaped(value: str) -> str:
    """What systemd hands the shell: $$ -> $, %% -> %."""
    return value.replace('$$', '$').replace('%%', '%')


def environment() -> dict[str, str]:
    env = {}
    for value in unit()['Environment']:
        key, _, text = value.strip('"').partition('=')
        env[key] = text
    return env


def test_the_unit_is_installed_to_share() -> None:
    from ament_index_python.packages import get_package_share_directory

    installed = Path(get_package_share_directory('boom_roll_bringup')) / 'systemd' / UNIT.name
    assert installed.read_text() == UNIT.read_text()


def test_the_unit_has_what_the_install_docs_say() -> None:
    keys = unit()
    assert keys['User'] == ['boomroll'] and keys['StateDirectory'] == ['boom_roll']
    assert keys['CPUSchedulingPolicy'] == ['fifo'] and keys['CPUSchedulingPriority'] == ['10']
    assert keys['Restart'] == ['on-failure'] and keys['RestartPreventExitStatus'] == ['2']
    assert int(keys['TimeoutStopSec'][0]) > 5  # the program's 5 s first, then systemd's signals
    (start,) = keys['ExecStart']
    assert '/install/boom_roll_bringup/lib/boom_roll_bringup/vehicle" --bag "/var/lib/boom_roll/bags/' in unescaped(start)
    env = environment()
    assert env['RCUTILS_COLORIZED_OUTPUT'] == '0' and env['PYTHONUNBUFFERED'] == '1'


@pytest.mark.skipif(shutil.which('systemd-analyze') is None, reason='no systemd-analyze here')
def test_systemd_accepts_the_unit() -> None:
    done = subprocess.run(['systemd-analyze', 'verify', str(UNIT)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stderr == '', done.stderr


def test_execstop_stops_the_vehicle_within_5_s_and_its_log_is_plain(tmp_path: Path, ros_subprocess_env) -> None:
    env = {**ros_subprocess_env(7), **{k: v for k, v in environment().items()
                                       if k.startswith(('RCUTILS_', 'PYTHON'))}}
    log = tmp_path / 'journal.txt'
    with log.open('w') as out:  # a pipe, as the journal is: no terminal
        proc = subprocess.Popen([exe('boom_roll_bringup', 'vehicle'), '--interface', 'virtual', '--channel',
                                 f'service_{time.monotonic_ns()}'], stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        assert wait_for(lambda: 'claimed' in log.read_text(), 30.0), log.read_text()[-3000:]
        (stop,) = unit()['ExecStop']
        _, script = unescaped(stop).split(' -c ', 1)
        reaper = threading.Thread(target=proc.wait)  # as systemd reaps its main process at once
        reaper.start()
        started = time.monotonic()
        subprocess.run(['/bin/sh', '-c', script.strip("'")], env={'MAINPID': str(proc.pid)}, timeout=20,
                       check=True)
        took = time.monotonic() - started
        reaper.join(10.0)
        assert proc.poll() == 0, log.read_text()[-3000:]  # exited by the time ExecStop returned
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    assert took < 5.0
    lines = log.read_text().splitlines()
    assert lines and '\x1b[' not in log.read_text()
    strays = [line for line in lines if not (ROS_LINE.match(line) or line.startswith('vehicle: '))]
    assert strays == []  # every line one ROS record (no second timestamp) or one of ours
    assert lines[-1].startswith('vehicle: fail-safe')  # the summary, last, in order
