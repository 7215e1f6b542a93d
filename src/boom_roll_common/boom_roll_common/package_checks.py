"""The checks every ament_python package of the workspace runs under `colcon test` (its test/),
and the workspace suite runs over all of them: ruff over the package's own sources, its
package.xml declaring every third-party module it imports, and its setup.py installing its
own config/ (read from a copy of the package alone, as another workspace would hold it).

Stdlib only, no rclpy: a package's tests need nothing beyond the package and ruff.
"""
from __future__ import annotations

import ast
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

# import name -> rosdep key (ROS packages are their own key). None: an optional extra, imported
# only on request and named in the error when it is missing.
ROSDEP_KEY: dict[str, str | None] = {
    'can': 'python3-can',
    'cantools': 'python3-cantools-pip',
    'numpy': 'python3-numpy',
    'numba': 'python3-numba',  # boom_roll_sim's compiled plant; without it the numpy path runs
    'scipy': 'python3-scipy',
    'matplotlib': 'python3-matplotlib',
    'yaml': 'python3-yaml',
    'tqdm': 'python3-tqdm',
    'ruamel': 'python3-ruamel.yaml',
    'rosbags': 'python3-rosbags-pip',
    'mcap': 'python3-mcap-pip',
    'distributed': None,  # boom_roll_sim.sweep on a Dask cluster (--scheduler), optional
    **{ros: ros for ros in ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs',
                            'diagnostic_msgs', 'rosgraph_msgs', 'ament_index_python', 'can_msgs',
                            'lifecycle_msgs', 'geometry_msgs', 'tf2_msgs', 'tf2_ros')},
}


def third_party_imports(package_dir: Path) -> set[str]:
    """Top-level modules imported anywhere in the package's modules (lazy imports too), less the
    standard library and the workspace's own packages."""
    found: set[str] = set()
    for path in (package_dir / package_dir.name).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {alias.name.split('.')[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and not m.startswith('boom_roll_')
            and m != '__future__'}


def declared_run_depends(package_dir: Path) -> set[str]:
    """The keys package.xml gives at run time (<depend>, <exec_depend>, <build_export_depend>)."""
    root = ET.parse(package_dir / 'package.xml').getroot()
    return {(e.text or '').strip() for tag in ('depend', 'exec_depend', 'build_export_depend')
            for e in root.iter(tag)}


def unknown_imports(package_dir: Path) -> set[str]:
    """Imports ROSDEP_KEY has no rosdep key for (the table must grow first)."""
    return third_party_imports(package_dir) - set(ROSDEP_KEY)


def undeclared_imports(package_dir: Path) -> set[str]:
    """Rosdep keys of the package's imports that its package.xml does not declare."""
    wanted = {key for m in third_party_imports(package_dir) if (key := ROSDEP_KEY.get(m))}
    return wanted - declared_run_depends(package_dir)


def ruff_command() -> list[str]:
    """ruff of this Python (its module) or on PATH; a clear error when there is none, because a
    linter that silently does not run passes everything."""
    if importlib.util.find_spec('ruff') is not None:
        return [sys.executable, '-m', 'ruff']
    found = shutil.which('ruff')
    if found:
        return [found]
    raise RuntimeError(f'ruff not found: neither `{sys.executable} -m ruff` nor `ruff` on PATH; '
                       'install ruff (the version requirements.lock pins) to lint this package')


def ruff_findings(package_dir: Path) -> str:
    """ruff's report over the package's own sources ('' when clean). The nearest pyproject.toml
    above the package (the workspace's) holds the rules; alone, the package gets ruff's defaults."""
    done = subprocess.run([*ruff_command(), 'check', '--no-cache', '--quiet', str(package_dir)],
                          cwd=package_dir, capture_output=True, text=True, timeout=120)
    if done.returncode not in (0, 1):  # 2: ruff itself failed (bad config, bad arguments)
        raise RuntimeError(f'ruff failed on {package_dir} (exit {done.returncode}): {done.stderr.strip()}')
    return (done.stdout + done.stderr).strip()


_READ_SETUP = '''
import json, runpy, setuptools
captured = {}
setuptools.setup = lambda **kwargs: captured.update(kwargs)
runpy.run_path('setup.py', run_name='__main__')
print(json.dumps({key: captured.get(key) for key in ('data_files', 'extras_require')}))
'''


class SetupPyError(RuntimeError):
    """setup.py stopped (its exit message in the error)."""


def setup_arguments(package_dir: Path) -> dict[str, Any]:
    """data_files and extras_require of the package's setup.py, evaluated in its directory the
    way colcon evaluates it (a fresh Python, setup() captured instead of run)."""
    done = subprocess.run([sys.executable, '-c', _READ_SETUP], cwd=package_dir,
                          capture_output=True, text=True, timeout=60)
    if done.returncode != 0:
        raise SetupPyError(f'{package_dir / "setup.py"} exited {done.returncode}: {done.stderr.strip()}')
    arguments: dict[str, Any] = json.loads(done.stdout)
    return arguments


def setup_data_files(package_dir: Path) -> list[tuple[str, list[str]]]:
    """The data_files the package's setup.py passes to setuptools."""
    return [(destination, list(sources))
            for destination, sources in setup_arguments(package_dir)['data_files'] or []]


def config_install_problems(package_dir: Path) -> list[str]:
    """What is wrong with how the package installs its config/, judged on a copy of the package
    alone (no workspace around it): every file of its config/ must be installed to
    share/<package>/config, and nothing installed there may come from outside the package."""
    name = package_dir.name
    with tempfile.TemporaryDirectory() as tmp:
        # Symlinks stay symlinks, as in a git checkout: one pointing out of the package dangles.
        copy = Path(shutil.copytree(package_dir, Path(tmp) / name, symlinks=True,
                                    ignore=shutil.ignore_patterns('__pycache__', '*.egg-info')))
        try:
            data_files = setup_data_files(copy)
        except SetupPyError as error:
            return [str(error)]
        installed = [Path(os.path.normpath(copy / source)) for destination, sources in data_files
                     if destination == f'share/{name}/config' for source in sources]
        shipped = {p for p in (copy / 'config').glob('*') if p.is_file()}
        problems = [f'{name}: config/{p.name} is not installed to share/{name}/config'
                    for p in sorted(shipped - set(installed))]
        problems += [f'{name}: installs {os.path.relpath(p, copy)} to share/{name}/config, which a copy '
                     'of the package alone does not hold' for p in installed if p not in shipped]
        return problems


def package_tests(test_file: str) -> tuple[Callable[[], None], Callable[[], None], Callable[[], None]]:
    """The three checks as test functions for the package whose test/ holds `test_file`; a
    package's test module binds them to test_* names and pytest collects them there."""
    package_dir = Path(test_file).resolve().parents[1]

    def ruff_is_clean() -> None:
        findings = ruff_findings(package_dir)
        if findings:
            raise AssertionError(f'ruff over {package_dir}:\n{findings}')

    def package_xml_declares_every_import() -> None:
        if unknown := unknown_imports(package_dir):
            raise AssertionError(f'no rosdep key in package_checks.ROSDEP_KEY for {sorted(unknown)}')
        if missing := undeclared_imports(package_dir):
            raise AssertionError(f'{package_dir / "package.xml"} lacks <exec_depend> {sorted(missing)}')

    def config_is_installed() -> None:
        if problems := config_install_problems(package_dir):
            raise AssertionError('\n'.join(problems))

    return ruff_is_clean, package_xml_declares_every_import, config_is_installed
