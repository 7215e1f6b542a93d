"""The shell environment `source .venv/ros_env.sh` gives: every executable by its bare name,
after the system's, so a system tool (iproute2's `bridge`) is never shadowed."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ROS_ENV = REPO / '.venv' / 'ros_env.sh'

pytestmark = pytest.mark.skipif(not ROS_ENV.is_file(), reason='no .venv/ros_env.sh (make setup)')


def resolve(name: str, path: str) -> str:
    done = subprocess.run(['bash', '-c', f'export PATH={path}; source {ROS_ENV} >/dev/null; command -v {name}'],
                          capture_output=True, text=True, timeout=60)
    return done.stdout.strip()


@pytest.mark.parametrize('name, package', [('vehicle', 'boom_roll_bringup'), ('bench', 'boom_roll_bringup'),
                                           ('report', 'boom_roll_study'), ('imu_adapter', 'boom_roll_bridge')])
def test_executables_run_by_their_bare_name(name: str, package: str) -> None:
    assert resolve(name, '/usr/bin:/bin') == str(REPO / 'install' / package / 'lib' / package / name)


def test_a_system_tool_of_the_same_name_wins(tmp_path: Path) -> None:
    tool = tmp_path / 'bridge'  # as iproute2's /usr/sbin/bridge
    tool.write_text('#!/bin/sh\n')
    tool.chmod(0o755)
    assert resolve('bridge', f'{tmp_path}:/usr/bin:/bin') == str(tool)
    assert resolve('bridge', '/usr/bin:/bin').endswith('/install/boom_roll_bridge/lib/boom_roll_bridge/bridge')


def test_no_two_packages_install_one_name() -> None:
    names = [p.name for p in REPO.glob('install/boom_roll_*/lib/boom_roll_*/*') if p.is_file()]
    assert names and len(names) == len(set(names))
