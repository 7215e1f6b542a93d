"""A composer loads the controller core's compiled kernels before the graph's first sample:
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
    from boom_roll_bringup.core_warmup import warm_up
    from boom_roll_common.config_files import config_file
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
from boom_roll_bringup.core_warmup import warm_up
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
