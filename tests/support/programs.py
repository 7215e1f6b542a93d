"""Helpers for tests that run the installed programs as a user does (subprocesses)."""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path


def exe(package: str, name: str) -> str:
    """The installed executable `ros2 run <package> <name>` would start."""
    from ament_index_python.packages import get_package_prefix

    return str(Path(get_package_prefix(package)) / 'lib' / package / name)


def wait_for(condition: Callable[[], bool], timeout_s: float) -> bool:
    """Poll `condition` (a subprocess's output, a bag) until true or `timeout_s` of wall time."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True
