"""Each package installs its own config/ from inside the package (issue 12/14: setup.py used to
glob the workspace's ../../config, and a package copied into another workspace built with an
empty share/<package>/config, silently). The top-level config/ is a view of symlinks into the
packages, so the commands of the README (`--params-file config/...`) keep working."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from boom_roll_common import config_files
from boom_roll_common.package_checks import SetupPyError, config_install_problems, setup_data_files

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / 'src'
VIEW = REPO / 'config'
OWNERS = sorted(p.parent.name for p in SRC.glob('*/config') if p.is_dir())
OWNED = [(p.parent.parent.name, p.name) for p in sorted(SRC.glob('*/config/*'))]


def test_the_packages_that_read_config_own_it() -> None:
    assert OWNERS == ['boom_roll_bridge', 'boom_roll_bringup', 'boom_roll_controller', 'boom_roll_sim']
    assert {name for _, name in OWNED} >= {'machine_30m.yaml', 'scenarios.yaml', 'controller_constant.yaml',
                                           'bridge.yaml', 'boom_roll.dbc', 'fastdds_localhost.xml'}


@pytest.mark.parametrize('package', OWNERS)
def test_a_copy_of_the_package_alone_installs_all_its_config(package: str) -> None:
    assert config_install_problems(SRC / package) == []


@pytest.mark.parametrize('package', OWNERS)
def test_a_copy_without_its_config_dir_fails_loudly(package: str, tmp_path: Path) -> None:
    copy = Path(shutil.copytree(SRC / package, tmp_path / package, symlinks=True))
    shutil.rmtree(copy / 'config')
    with pytest.raises(SetupPyError, match=re.escape(f'{package}: {copy}/config is missing or empty')):
        setup_data_files(copy)


@pytest.mark.slow
def test_colcon_builds_a_package_alone_with_its_config(tmp_path: Path) -> None:
    # The real thing once (about 10 s): colcon in a workspace holding only this package.
    package = 'boom_roll_controller'
    shutil.copytree(SRC / package, tmp_path / 'src' / package, symlinks=True)
    done = subprocess.run([sys.executable, '-m', 'colcon', '--log-base', 'log', 'build', '--base-paths', 'src',
                           '--build-base', 'build', '--install-base', 'install'],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    installed = tmp_path / 'install' / package / 'share' / package / 'config'
    assert sorted(p.name for p in installed.iterdir()) == sorted(p.name for p in (SRC / package / 'config').iterdir())
    assert (installed / 'controller_constant.yaml').read_bytes() == (
        SRC / package / 'config' / 'controller_constant.yaml').read_bytes()


def test_the_check_catches_a_setup_py_that_reaches_out_of_the_package(tmp_path: Path) -> None:
    # The old setup.py: in the workspace it found ../../config, alone it installed nothing.
    package = tmp_path / 'ws' / 'src' / 'pkg'
    (package / 'config').mkdir(parents=True)
    (package / 'config' / 'a.yaml').write_text('a: 1\n')
    (tmp_path / 'ws' / 'config').mkdir()
    (tmp_path / 'ws' / 'config' / 'a.yaml').write_text('a: 1\n')
    (package / 'setup.py').write_text(textwrap.dedent('''\
        import os
        from glob import glob
        from setuptools import setup
        here = os.path.dirname(os.path.abspath(__file__))
        files = sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, '..', '..', 'config', '*')))
        setup(name='pkg', data_files=[('share/pkg/config', files)] if files else [])
        '''))
    assert setup_data_files(package) == [('share/pkg/config', ['../../config/a.yaml'])]
    assert config_install_problems(package) == ['pkg: config/a.yaml is not installed to share/pkg/config']


def test_the_top_level_config_is_a_view_of_relative_symlinks_into_the_packages() -> None:
    entries = sorted(VIEW.iterdir())
    assert [p.name for p in entries] == sorted(name for _, name in OWNED)
    for path in entries:
        assert path.is_symlink(), f'{path} must be a symlink into src/<package>/config'
        target = os.readlink(path)
        assert not os.path.isabs(target), f'{path} -> {target}: relative, so a clone anywhere works'
        assert path.resolve().parent.parent.parent == SRC and path.resolve().parent.name == 'config', target
    staged = subprocess.run(['git', 'ls-files', '-s', '--', 'config'], cwd=REPO, capture_output=True,
                            text=True, check=True).stdout.splitlines()
    assert staged and all(line.startswith('120000 ') for line in staged), 'git must hold config/* as symlinks'


@pytest.mark.parametrize(('package', 'name'), OWNED)
def test_the_lookup_finds_each_file_of_its_package(package: str, name: str) -> None:
    found = config_files.config_file(package, name)
    assert found.read_bytes() == (SRC / package / 'config' / name).read_bytes()


@pytest.mark.parametrize(('package', 'name'), OWNED)
def test_the_source_tree_fallback_is_the_package_own_config(package: str, name: str,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(config_files.ENV_VAR, raising=False)
    monkeypatch.setattr(config_files, '_share_config', lambda _package: None)
    assert config_files.config_file(package, name) == SRC / package / 'config' / name
    other = next(o for o in OWNERS if o != package)
    with pytest.raises(config_files.ConfigNotFoundError, match=f'config file {name} of {other} not found'):
        config_files.config_file(other, name)


def test_the_package_lint_fails_clearly_without_ruff(monkeypatch: pytest.MonkeyPatch) -> None:
    from boom_roll_common import package_checks

    monkeypatch.setattr(package_checks.importlib.util, 'find_spec', lambda _name: None)
    monkeypatch.setattr(package_checks.shutil, 'which', lambda _name: None)
    with pytest.raises(RuntimeError, match='ruff not found'):
        package_checks.ruff_findings(SRC / 'boom_roll_common')


def test_the_experiments_text_is_package_data_and_docs_links_to_it() -> None:
    # The study reads it at run time: outside the package (../../docs, as before) a copy of the
    # package alone installed no text, silently.
    from boom_roll_study.experiments import common

    text = SRC / 'boom_roll_study' / 'boom_roll_study' / 'experiments' / common.TEXT_FILE
    assert [p.resolve() for p in common._text_files()] == [text] and text.is_file() and not text.is_symlink()
    assert "'experiments/experiments.md'" in (SRC / 'boom_roll_study' / 'setup.py').read_text()
    view = REPO / 'docs' / common.TEXT_FILE
    assert view.is_symlink() and not os.path.isabs(os.readlink(view)) and view.resolve() == text
