"""The workspace layout and package manifests other tools rely on."""
from __future__ import annotations

import configparser
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
INTERFACE_PACKAGES = ['boom_roll_msgs', 'can_msgs', 'tf2_msgs']  # can_msgs: ros2_socketcan's, tf2_msgs: tf2's; see their READMEs
PYTHON_PACKAGES = ['boom_roll_common', 'boom_roll_controller', 'boom_roll_bridge', 'boom_roll_sim',
                   'boom_roll_recorder', 'boom_roll_bringup', 'boom_roll_study']
PACKAGES = INTERFACE_PACKAGES + PYTHON_PACKAGES


def test_top_level_is_exactly_the_workspace() -> None:
    import subprocess

    tracked = subprocess.run(['git', 'ls-files'], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.split()
    top = {path.split('/')[0] for path in tracked}
    assert top <= {'src', 'config', 'tests', 'docs', 'README.md', 'Makefile', '.ci', 'pyproject.toml',
                   '.gitignore', 'requirements.lock', 'requirements-noble.lock', 'LICENSE'}, top
    assert {'src', 'config', 'tests', 'README.md'} <= top
    assert sorted(p.name for p in (REPO / 'src').iterdir()) == sorted(PACKAGES)


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_is_format_3_and_valid(package: str) -> None:
    from catkin_pkg.package import parse_package

    manifest = parse_package(str(REPO / 'src' / package / 'package.xml'))
    manifest.validate()
    assert manifest.package_format == 3
    assert manifest.name == package


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_python_package_installs_executables_to_lib_package(package: str) -> None:
    cfg = configparser.ConfigParser()
    cfg.read(REPO / 'src' / package / 'setup.cfg')
    assert cfg['install']['install_scripts'] == f'$base/lib/{package}'
    assert cfg['develop']['script_dir'] == f'$base/lib/{package}'
    assert (REPO / 'src' / package / 'resource' / package).is_file()


def test_packages_carry_no_venv_plumbing() -> None:
    # The same packages must build with apt-installed ROS 2: nothing may point at the venv.
    for path in (REPO / 'src').rglob('*'):
        if path.is_file() and path.suffix in {'.py', '.xml', '.txt', '.cfg', '.cmake'}:
            text = path.read_text(errors='replace')
            assert '.venv' not in text and 'ros_env.sh' not in text, path


def test_license_file_is_the_license_every_package_xml_names() -> None:
    from catkin_pkg.package import parse_package

    text = (REPO / 'LICENSE').read_text()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    for package in PACKAGES:
        assert parse_package(str(REPO / 'src' / package / 'package.xml')).licenses == ['Apache-2.0'], package


def test_code_and_docs_refer_to_nothing_outside_the_repository() -> None:
    # The project stands alone: a figure cites the study (docs/field_figures.md), never a
    # brief or a path outside this repository.
    import subprocess

    found = subprocess.run(['git', 'grep', '-n', '-I', '-E', r'DOMAIN\.md|\.\./shared/|ROS_ON_PYPI|STYLE\.md',
                            '--', '.', ':!tests/workspace/test_layout.py',
                            ':!tests/study/experiments/test_experiments_text.py'],
                           cwd=REPO, capture_output=True, text=True)
    assert found.stdout == '', found.stdout


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_colcon_test_runs_the_package_own_tests(package: str) -> None:
    # colcon picks its pytest step only for a package whose setup.py names pytest as a test
    # dependency; pytest then runs in the package directory, on its test/ (setup.cfg).
    from boom_roll_common.package_checks import setup_arguments

    assert 'pytest' in (setup_arguments(REPO / 'src' / package)['extras_require'] or {}).get('test', [])
    cfg = configparser.ConfigParser()
    cfg.read(REPO / 'src' / package / 'setup.cfg')
    assert cfg['tool:pytest']['testpaths'] == 'test'
    assert list((REPO / 'src' / package / 'test').glob('test_*.py'))


def test_colcon_test_runs_the_interfaces_ctest() -> None:
    cmake = (REPO / 'src' / 'boom_roll_msgs' / 'CMakeLists.txt').read_text()
    testing = cmake[cmake.index('if(BUILD_TESTING)'):]
    assert 'ament_add_pytest_test(test_interfaces test/test_interfaces.py' in testing
    assert (REPO / 'src' / 'boom_roll_msgs' / 'test' / 'test_interfaces.py').is_file()
