"""Repair the PyPI ROS 2 wheels' exported CMake files in a venv.

The wheels were built in a manylinux container and their CMake targets name that
container's Python and numpy include dirs; CMake then refuses to configure
("includes non-existent path"). We rewrite those two strings to this venv's real dirs.
Idempotent: a second run finds nothing to change.
"""
from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

BUILD_HOST_PYTHON_INCLUDE = '/opt/python/cp311-cp311/include/python3.11'
BUILD_HOST_NUMPY_INCLUDE = '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include'


def main() -> int:
    import numpy

    replacements = {
        BUILD_HOST_NUMPY_INCLUDE: numpy.get_include(),
        BUILD_HOST_PYTHON_INCLUDE: sysconfig.get_paths()['include'],
    }
    share = Path(sys.prefix) / 'share'
    changed = 0
    for cmake_file in share.rglob('*.cmake'):
        text = cmake_file.read_text(errors='surrogateescape')
        fixed = text
        for wrong, right in replacements.items():
            fixed = fixed.replace(wrong, right)
        if fixed != text:
            cmake_file.write_text(fixed, errors='surrogateescape')
            changed += 1
    print(f'fix_ros_wheels: {changed} CMake file(s) repaired under {share}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
