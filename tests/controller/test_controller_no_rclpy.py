"""The controller core never imports rclpy (or the boom_roll_msgs Python bindings)."""
from __future__ import annotations

import subprocess
import sys

CORE_MODULES = ['samples', 'errors', 'damper', 'params', 'filters', 'triggers', 'state_machine',
                'inputs', 'core', 'synthetic']


def test_core_modules_do_not_import_rclpy() -> None:
    imports = '; '.join(f'import boom_roll_controller.{m}' for m in CORE_MODULES)
    code = (f'import sys; {imports}; '
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'boom_roll_msgs', 'can')); "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == '[]'


def test_the_check_would_see_rclpy() -> None:
    code = "import sys, boom_roll_controller.node; print('rclpy' in sys.modules)"
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == 'True'
