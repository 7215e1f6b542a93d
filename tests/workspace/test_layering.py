"""The package layering, in one table: who may import whom, and which modules are pure.

A package may import only the packages below it (boom_roll_msgs is an interface, open to
all); a pure core module never loads rclpy, its message bindings or a package outside its
layer, not even transitively. Replaces the per-package purity tests.
"""
from __future__ import annotations

import ast
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

from support.pure_tests import is_ros_module

SRC = Path(__file__).resolve().parents[2] / 'src'

MAY_IMPORT: dict[str, frozenset[str]] = {
    'boom_roll_common': frozenset(),
    'boom_roll_controller': frozenset({'boom_roll_common'}),
    'boom_roll_bridge': frozenset({'boom_roll_common'}),
    'boom_roll_sim': frozenset({'boom_roll_common', 'boom_roll_controller'}),
    'boom_roll_recorder': frozenset({'boom_roll_common'}),
    'boom_roll_bringup': frozenset({'boom_roll_common', 'boom_roll_controller', 'boom_roll_bridge',
                                    'boom_roll_sim', 'boom_roll_recorder'}),
    'boom_roll_study': frozenset({'boom_roll_common', 'boom_roll_controller', 'boom_roll_sim',
                                  'boom_roll_recorder', 'boom_roll_bringup'}),
}

ROS_HERE = importlib.util.find_spec('rclpy') is not None
ROS = frozenset({'rclpy', 'rosidl_runtime_py', 'rpyutils', 'boom_roll_msgs', 'can_msgs', 'tf2_msgs'})
# module -> top-level modules it must never load (ROS, plus CAN outside the bridge)
PURE: dict[str, frozenset[str]] = {
    **{f'boom_roll_common.{m}': ROS | {'can'} for m in (
        'samples', 'damper', 'stamps', 'config_files', 'backends', 'lockstep', 'domains', 'failsafe_tally',
        'graph_guard', 'package_checks', 'param_specs', 'suspension', 'cli_args', 'guard')},
    **{f'boom_roll_controller.{m}': ROS | {'can'} for m in (
        'errors', 'params', 'filters', 'triggers', 'state_machine', 'inputs', 'core', 'presets', 'estimator', 'estimator_kernels', 'filter_kernels', 'compiled',
        'law_kernels', 'pendulum_kernels', 'core_warmup',
        'pendulum_estimator', 'param_spec', 'output', 'estimator_params', 'laws', 'laws.base', 'laws.constant',
        'laws.trigger', 'laws.skyhook', 'laws.estimated')},
    **{f'boom_roll_bridge.{m}': ROS for m in (
        'codec', 'mapping', 'bus', 'replay', 'damper_ecu', 'command', 'diagnostics', 'errors', 'imu_math',
        'j1939', 'j1939_link', 'j1939_params', 'bridge_params', 'raw_frames', 'pipeline', 'frame_source',
        'replay_feed', 'sources')},
    **{f'boom_roll_sim.{m}': ROS | {'can'} for m in (
        'simulation', 'batch', 'batch_cli', 'metrics', 'model', 'plant_rhs', 'compiled_plant', 'machine',
        'scenarios', 'terrain', 'sensors', 'series_io', 'series_columns', 'errors', 'sweep', 'identify',
        'identify_cache', 'model_card', 'estimator_plant', 'frames', 'open_loop')},
    **{f'boom_roll_recorder.{m}': ROS for m in ('typestore', 'writer', 'background', 'recover', 'errors',
                                                  'mcap_records', 'metadata_yaml')},
    **{f'boom_roll_bringup.{m}': ROS | {'can'} for m in ('bench_report', 'ros_args', 'urdf_cli', 'replay_cdr',
                                                           'bag_accounting')},
    # The study's analysis; experiments.graph runs the bench graph (rclpy) when called.
    **{f'boom_roll_study.{m}': ROS | {'can'} for m in (
        'stationary', 'validate', 'experiments', 'experiments.cli', 'experiments.common',
        'experiments.bracket', 'experiments.bracket_plants', 'experiments.bracket_table',
        'experiments.constant_current', 'experiments.estimated', 'experiments.field_plan',
        'experiments.model_structure', 'experiments.power', 'experiments.ramp', 'experiments.skyhook',
        'experiments.styles', 'experiments.terrain_damping', 'experiments.timing', 'experiments.verdicts', 'experiments.wing_trigger',
        'report', 'report.analysis', 'report.bagio', 'report.cli', 'report.errors', 'report.events',
        'report.plots', 'report.provenance', 'report.render', 'report.settings', 'report.stats', 'report.tables',
        'tuning', 'tuning.cache', 'tuning.cli', 'tuning.design', 'tuning.errors', 'tuning.evaluate',
        'tuning.optimise', 'tuning.pareto', 'tuning.preset', 'tuning.report', 'tuning.study', 'tuning.suites')},
}


def _imported_packages(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name.split('.')[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split('.')[0])
    return {name for name in found if name.startswith('boom_roll_') and name != 'boom_roll_msgs'}


def test_the_table_names_every_python_package() -> None:
    on_disk = {p.parent.name for p in SRC.glob('*/setup.py')}
    assert on_disk == set(MAY_IMPORT)


@pytest.mark.parametrize('package', sorted(MAY_IMPORT))
def test_package_imports_only_the_layers_below(package: str) -> None:
    allowed = MAY_IMPORT[package] | {package}
    offences = {str(path.relative_to(SRC)): sorted(_imported_packages(path) - allowed)
                for path in (SRC / package / package).rglob('*.py')}
    assert {k: v for k, v in offences.items() if v} == {}


def test_the_layers_have_no_cycle() -> None:
    done: set[str] = set()

    def visit(package: str, stack: tuple[str, ...]) -> None:
        assert package not in stack, ' -> '.join((*stack, package))
        if package not in done:
            for dep in MAY_IMPORT[package]:
                visit(dep, (*stack, package))
            done.add(package)

    for package in MAY_IMPORT:
        visit(package, ())


@pytest.mark.parametrize('module', sorted(PURE))
def test_pure_core_loads_no_ros_and_stays_in_its_layer(module: str) -> None:
    package = module.split('.')[0]
    outside = sorted(set(MAY_IMPORT) - MAY_IMPORT[package] - {package})
    banned = sorted(PURE[module] | set(outside))
    code = (f'import sys, {module}; '
            f'bad = sorted({{m.split(".")[0] for m in sys.modules}} & set({banned!r})); '
            'print(bad); sys.exit(1 if bad else 0)')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    missing = re.search(r"ModuleNotFoundError: No module named '([\w.]+)'", proc.stderr)
    if missing and is_ros_module(missing[1]) and not ROS_HERE:
        pytest.skip(f'{module} loads {missing[1]}, absent without the ROS wheels')
    assert proc.returncode == 0, f'{module} loads {proc.stdout}{proc.stderr}'


@pytest.mark.skipif(not ROS_HERE, reason='needs rclpy (absent in the noble venv)')
def test_the_purity_check_would_see_rclpy() -> None:
    code = "import sys, boom_roll_controller.node; print('rclpy' in sys.modules)"
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == 'True'
