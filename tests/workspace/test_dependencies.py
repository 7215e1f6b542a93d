"""Every third-party module a package imports (lazy imports too) is declared in its package.xml,
under the rosdep key of boom_roll_common.package_checks.ROSDEP_KEY, so `rosdep install` on a
vehicle brings it. The same check is each package's own `colcon test` (its test/)."""
from __future__ import annotations

from pathlib import Path

import pytest

from boom_roll_common.package_checks import declared_run_depends, undeclared_imports, unknown_imports

REPO = Path(__file__).resolve().parents[2]
PYTHON_PACKAGES = ['boom_roll_common', 'boom_roll_controller', 'boom_roll_bridge', 'boom_roll_sim',
                   'boom_roll_recorder', 'boom_roll_bringup', 'boom_roll_study']
# Gaps in packages other engineers are changing now: to be declared there (then drop the entry).
KNOWN_GAPS: dict[str, set[str]] = {}


def test_the_table_knows_every_import() -> None:
    unknown = set().union(*(unknown_imports(REPO / 'src' / p) for p in PYTHON_PACKAGES))
    assert not unknown, f'add a rosdep key for {sorted(unknown)} to ROSDEP_KEY'


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_the_stdlib_manifest_reader_agrees_with_catkin_pkg(package: str) -> None:
    from catkin_pkg.package import parse_package

    manifest = parse_package(str(REPO / 'src' / package / 'package.xml'))
    expected = {d.name for d in manifest.exec_depends + manifest.build_export_depends}
    assert declared_run_depends(REPO / 'src' / package) == expected


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_every_third_party_import_is_declared(package: str) -> None:
    missing = undeclared_imports(REPO / 'src' / package)
    assert missing == KNOWN_GAPS.get(package, set()), (
        f'src/{package}/package.xml lacks <exec_depend> {sorted(missing)}')
