"""The bridge's cores never import rclpy (they run in the sim and in batch without ROS)."""
from __future__ import annotations

import subprocess
import sys

import pytest

CORES = ['codec', 'mapping', 'bus', 'replay', 'sim_can', 'command', 'diagnostics', 'errors']


@pytest.mark.parametrize('module', CORES)
def test_core_module_does_not_import_rclpy(module):
    code = (f'import sys, boom_roll_bridge.{module}; '
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rosidl_runtime_py"));'
            'print(bad); sys.exit(1 if bad else 0)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, f'boom_roll_bridge.{module} imports {result.stdout}{result.stderr}'
