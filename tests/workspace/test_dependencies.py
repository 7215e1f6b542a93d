"""Every third-party module a package imports (lazy imports too) is declared in its package.xml,
under the rosdep key of this table, so `rosdep install` on a vehicle brings it."""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PYTHON_PACKAGES = ['boom_roll_common', 'boom_roll_controller', 'boom_roll_bridge', 'boom_roll_sim',
                   'boom_roll_recorder', 'boom_roll_bringup', 'boom_roll_study']

# import name -> rosdep key (ROS packages are their own key). None: an optional extra, imported
# only on request and named in the error when it is missing.
ROSDEP_KEY: dict[str, str | None] = {
    'can': 'python3-can',
    'cantools': 'python3-cantools-pip',
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'matplotlib': 'python3-matplotlib',
    'yaml': 'python3-yaml',
    'tqdm': 'python3-tqdm',
    'ruamel': 'python3-ruamel.yaml',
    'rosbags': 'python3-rosbags-pip',
    'mcap': 'python3-mcap-pip',
    'distributed': None,  # boom_roll_sim.sweep on a Dask cluster (--scheduler), optional
    **{ros: ros for ros in ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs',
                            'diagnostic_msgs', 'rosgraph_msgs', 'ament_index_python', 'can_msgs')},
}
# Gaps in packages other engineers are changing now: to be declared there (then drop the entry).
KNOWN_GAPS: dict[str, set[str]] = {}


def third_party_imports(package: str) -> set[str]:
    """Top-level modules imported anywhere in the package's modules, less stdlib and our own."""
    found: set[str] = set()
    for path in (REPO / 'src' / package / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {alias.name.split('.')[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and not m.startswith('boom_roll_')
            and m != '__future__'}


def declared(package: str) -> set[str]:
    from catkin_pkg.package import parse_package

    manifest = parse_package(str(REPO / 'src' / package / 'package.xml'))
    return {d.name for d in manifest.exec_depends + manifest.build_export_depends}


def test_the_table_knows_every_import() -> None:
    unknown = {m for p in PYTHON_PACKAGES for m in third_party_imports(p)} - set(ROSDEP_KEY)
    assert not unknown, f'add a rosdep key for {sorted(unknown)} to ROSDEP_KEY'


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_every_third_party_import_is_declared(package: str) -> None:
    wanted = {ROSDEP_KEY[m] for m in third_party_imports(package) if ROSDEP_KEY.get(m)}
    missing = wanted - declared(package)
    assert missing == KNOWN_GAPS.get(package, set()), (
        f'src/{package}/package.xml lacks <exec_depend> {sorted(missing)}')
