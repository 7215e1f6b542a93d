"""The controller core's compiled kernels are loaded before its first sample (core_warmup):
after `warm_up` every kernel its parameters use is compiled, for every shipped preset."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

PRESETS = sorted(p.name for p in (Path(__file__).resolve().parents[2] / 'src' / 'boom_roll_controller'
                                  / 'config').glob('controller_*.yaml'))


@pytest.mark.parametrize('preset', PRESETS)
def test_every_preset_warms_up(preset: str) -> None:
    from boom_roll_common.config_files import config_file
    from boom_roll_controller.core_warmup import warm_up
    from boom_roll_controller.params import load_params_file

    warm_up(load_params_file(config_file('boom_roll_controller', preset)), seconds=0.1)


@pytest.mark.parametrize('preset, kernels', [
    ('controller_style5_field.yaml', ['filter_kernels.update']),
    ('controller_estimated_30m.yaml', ['filter_kernels.update', 'estimator_kernels.propagate']),
])
def test_the_kernels_are_compiled_after_it_in_a_new_process(preset: str, kernels: list[str]) -> None:
    pytest.importorskip('numba')
    code = f'''
import importlib
from boom_roll_controller.core_warmup import warm_up
from boom_roll_common.config_files import config_file
from boom_roll_controller.params import load_params_file
names = {kernels!r}
def compiled():
    return [getattr(importlib.import_module('boom_roll_controller.' + n.split('.')[0]), n.split('.')[1])._compiled
            is not None for n in names]
before = compiled()
warm_up(load_params_file(config_file('boom_roll_controller', {preset!r})))
print(before, compiled())
'''
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, 'BOOM_ROLL_CONTROLLER_CORE': 'compiled'})
    assert done.returncode == 0, done.stderr[-2000:]
    flags = ', '.join(['False'] * len(kernels)), ', '.join(['True'] * len(kernels))
    assert done.stdout.strip().splitlines()[-1] == f'[{flags[0]}] [{flags[1]}]'


# A controller node in a process of its own (the kernels fresh): configured, then fed a second of
# moving input through its subscriptions' callbacks and ticked on sim time. What its kernels are
# compiled for is the same before the first sample as after: nothing compiles in a callback.
NODE_FIRST_SAMPLES = '''
import math, sys
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.time import Time
from boom_roll_common import conversions as conv
from boom_roll_common.config_files import config_file
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample
from boom_roll_controller.compiled import compiled_signatures
from boom_roll_controller.node import ControllerNode
import numpy as np

context = Context()
rclpy.init(context=context, domain_id=int(sys.argv[2]))
node = ControllerNode(context=context, start_parameter_services=False,
                      parameter_overrides=[Parameter('use_sim_time', value=True)],
                      cli_args=['--ros-args', '--params-file', str(config_file('boom_roll_controller', sys.argv[1]))])
configured = compiled_signatures()
callbacks = {sub.topic_name.rsplit('/', 2)[-2] + '/' + sub.topic_name.rsplit('/', 1)[-1]: sub.callback
             for sub, _, _ in node._inputs}
names = ('L2', 'L1', 'R1', 'R2')
for k in range(1, 101):
    t = 100.0 + k * 0.01
    roll = 0.06 * math.sin(2 * math.pi * t / 4.0)
    callbacks['boom/state'](conv.boom_to_msg(BoomSample(t, -0.5 * roll, math.nan, 0.5, 0.0, 0.5, 0.0, True, True)))
    if k % 10 == 0:
        callbacks['chassis/state'](conv.chassis_to_msg(ChassisSample(t, roll, math.nan, 0.0, 0.0, 5.0,
                                                                     ChassisSource.GPS, True)))
    if k % 5 == 0:
        callbacks['boom/heights'](conv.heights_to_msg(HeightsSample(
            t, names, np.array([14.0, 7.0, -7.0, -14.0]), 1.0 + np.array([1.0, 0.5, -0.5, -1.0]) * roll * 5,
            np.ones(4, dtype=bool), 1.0)))
    if k % 2 == 0:
        node.get_clock().set_ros_time_override(Time(nanoseconds=round(t * 1e9)))
        node._tick()
fed = compiled_signatures()
print(sum(1 for v in configured.values() if v), node.controller.messages_received[0],
      [name for name in fed if fed[name] != configured[name]])
node.destroy_node()
rclpy.try_shutdown(context=context)
'''


@pytest.mark.parametrize('preset, at_least', [
    ('controller_style5_field.yaml', 2), ('controller_estimated_30m.yaml', 5), ('controller_skyhook.yaml', 1),
])
def test_a_controller_node_has_its_kernels_compiled_before_its_first_sample(preset: str, at_least: int) -> None:
    pytest.importorskip('numba')
    pytest.importorskip('rclpy')
    from support.ros import subprocess_env

    env = {**subprocess_env(5), 'BOOM_ROLL_CONTROLLER_CORE': 'compiled'}
    done = subprocess.run([sys.executable, '-c', NODE_FIRST_SAMPLES, preset, env['ROS_DOMAIN_ID']],
                          capture_output=True, text=True, timeout=180, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    configured, received, compiled_later = done.stdout.strip().splitlines()[-1].split(' ', 2)
    assert int(configured) >= at_least  # kernels compiled when the node was configured
    assert int(received) == 100 + 10 + 20  # every sample reached the core
    assert compiled_later == '[]'  # and none of them compiled anything more
