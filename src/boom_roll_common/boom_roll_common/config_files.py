"""Where every program finds its config files: one lookup, one precedence.

1. ``$BOOM_ROLL_CONFIG`` (a directory), when set: the user said so;
2. the owning package's installed share directory, ``share/<package>/config``;
3. the package's own ``src/<package>/config`` in the source tree (running from a checkout
   without a colcon install). The workspace's top-level ``config/`` is only a view of these
   (symlinks, for commands typed by hand) and is not looked in.

No rclpy; ament_index_python is optional (absent on a plain checkout).
"""
from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = 'BOOM_ROLL_CONFIG'


class ConfigNotFoundError(FileNotFoundError):
    """A config file none of the places holds; the message lists the places looked in."""


def _share_config(package: str) -> Path | None:
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(package)) / 'config'
    except (PackageNotFoundError, LookupError, ValueError):
        return None


def _source_config(package: str) -> Path | None:
    for parent in Path(__file__).resolve().parents:
        if (parent / 'src' / package / 'config').is_dir():
            return parent / 'src' / package / 'config'
    return None


def config_dirs(package: str) -> list[Path]:
    """The directories looked in for `package`'s config files, in precedence order."""
    env = os.environ.get(ENV_VAR)
    candidates = [Path(env) if env else None, _share_config(package), _source_config(package)]
    return [c for c in candidates if c is not None]


def config_file(package: str, name: str) -> Path:
    """The config file `name` of `package` (e.g. 'boom_roll_sim', 'machine_30m.yaml')."""
    dirs = config_dirs(package)
    for directory in dirs:
        if (directory / name).is_file():
            return directory / name
    looked = ', '.join(map(str, dirs)) or 'nowhere (no share directory, no source tree)'
    raise ConfigNotFoundError(f'config file {name} of {package} not found (looked in {looked}; '
                              f'set {ENV_VAR} to a directory holding it)')


def config_glob(package: str, pattern: str) -> list[Path]:
    """Every config file of `package` matching `pattern`, the first place holding a name winning."""
    found: dict[str, Path] = {}
    for directory in config_dirs(package):
        for path in sorted(directory.glob(pattern)):
            found.setdefault(path.name, path)
    return [found[name] for name in sorted(found)]
