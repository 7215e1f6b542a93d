#!/usr/bin/env bash
# Says plainly what this machine lacks before the set-up tries to use it.
set -u
python=${1:-python3.11}
missing=()
if ! command -v "$python" >/dev/null 2>&1; then
  missing+=("Python 3.11 ('$python' not found; the ROS 2 Jazzy wheels on PyPI are cp311 only: apt install python3.11 python3.11-venv, or make PYTHON=/path/to/python3.11)")
elif ! "$python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  missing+=("Python 3.11 ('$python' is $("$python" -c 'import platform; print(platform.python_version())'); the ROS 2 Jazzy wheels are cp311 only: make PYTHON=/path/to/python3.11)")
elif ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
  missing+=("the venv module for $python (apt install python3.11-venv)")
fi
for tool in cmake make gcc g++; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool (apt install cmake build-essential), needed to build boom_roll_msgs")
done
if [ "$(uname -m)" != x86_64 ]; then
  missing+=("an x86_64 machine (the ROS 2 Jazzy wheels on PyPI are manylinux x86_64; on $(uname -m) use ROS 2 from apt, see README)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "boom_roll set-up cannot run on this machine. Missing:" >&2
  printf '  - %s\n' "${missing[@]}" >&2
  exit 1
fi
