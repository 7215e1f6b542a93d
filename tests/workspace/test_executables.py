"""Each executable resolves as `ros2 run <pkg> <exe>` would, and starts (`--help`)."""
from __future__ import annotations

import os
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

# The public executables of the workspace (what users type after `ros2 run`).
EXECUTABLES = [
    ('boom_roll_controller', 'controller'),
    ('boom_roll_bridge', 'bridge'),
    ('boom_roll_bridge', 'imu_adapter'),
    ('boom_roll_bringup', 'vehicle'),
    ('boom_roll_recorder', 'record'),
    ('boom_roll_sim', 'sim'),
    ('boom_roll_sim', 'sim_batch'),
    ('boom_roll_sim', 'identify'),
    ('boom_roll_sim', 'model_card'),
    ('boom_roll_bringup', 'bench'),
    ('boom_roll_bringup', 'tf_broadcaster'),
    ('boom_roll_bringup', 'urdf'),
    ('boom_roll_study', 'report'),
    ('boom_roll_study', 'stationary-test'),
    ('boom_roll_study', 'validate'),
    ('boom_roll_study', 'experiment'),
    ('boom_roll_study', 'tune'),
]


def ros2_run_path(package: str, executable: str) -> Path:
    """What `ros2 run` resolves: the package's prefix from the ament index, then lib/<pkg>/<exe>."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / 'lib' / package / executable


def test_every_installed_executable_is_listed() -> None:
    installed = set()
    for package in {p for p, _ in EXECUTABLES}:
        installed |= {(package, f.name) for f in ros2_run_path(package, 'x').parent.iterdir()}
    assert installed == set(EXECUTABLES)


@pytest.mark.parametrize('package,executable', EXECUTABLES, ids=lambda v: v)
def test_executable_resolves_and_prints_help(package: str, executable: str,
                                             ros_subprocess_env: Callable[[int], dict[str, str]]
                                             ) -> None:
    path = ros2_run_path(package, executable)
    assert path.is_file() and os.access(path, os.X_OK), f'{path} missing or not executable'
    done = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60,
                          env=ros_subprocess_env(1))
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'usage' in done.stdout.lower(), done.stdout[-2000:]


def test_ament_resource_markers_installed() -> None:
    from ament_index_python.packages import get_packages_with_prefixes

    packages = get_packages_with_prefixes()
    for package in ('boom_roll_msgs', 'boom_roll_controller', 'boom_roll_bridge',
                    'boom_roll_sim'):
        assert package in packages
