"""Controller parameters for sim runs: a style's preset, a params file, --set overrides.

No rclpy here: the bench, the reports and the batch tools share it.
"""
from __future__ import annotations

import re
from pathlib import Path

from boom_roll_common.config_files import ConfigNotFoundError
from boom_roll_common.config_files import config_file as shared_config_file
from boom_roll_controller.errors import ParameterError
from boom_roll_controller.params import ControllerParams, check_value, load_params_file, parse_assignments

# The preset each style starts from; styles without their own take the study's chassis
# trigger settings of the style 5 field preset with the style replaced.
STYLE_PRESETS = {'constant': 'controller_constant.yaml', 'wing': 'controller_wing.yaml',
                 '5': 'controller_style5_field.yaml', 'skyhook': 'controller_skyhook.yaml',
                 'estimated': 'controller_estimated.yaml'}
CHASSIS_PRESET = 'controller_style5_field.yaml'
# Styles whose preset is also generated per machine (controller_<style>_<machine>.yaml: the
# estimator's plant constants and sensor latency from that machine file); a run on a shipped
# machine takes that one.
MACHINE_PRESETS = ('estimated',)


def config_file(name: str) -> Path:
    """A controller preset file (boom_roll_common.config_files precedence)."""
    try:
        return shared_config_file('boom_roll_controller', name)
    except ConfigNotFoundError as error:
        raise ParameterError(str(error)) from error


def style_preset(style: str, machine: str | None = None) -> Path:
    """The preset file a style starts from; on `machine` (a shipped machine's name) its own
    where the style has one per machine."""
    if machine is not None and style in MACHINE_PRESETS and re.fullmatch(r'[\w-]+', machine):
        try:
            return shared_config_file('boom_roll_controller', f'controller_{style}_{machine}.yaml')
        except ConfigNotFoundError:  # a machine file of the user's: the style's general preset
            pass
    return config_file(STYLE_PRESETS.get(style, CHASSIS_PRESET))


def controller_params(style: str, params_file: Path | None, overrides: list[str],
                      machine: str | None = None) -> tuple[ControllerParams, Path]:
    """The controller parameters of a bench run on `machine`, validated (ParameterError names
    the field)."""
    values = parse_assignments(overrides)
    for name, value in values.items():  # a range error names --set, not the preset file
        check_value(name, value, '--set')
    if params_file is not None:
        path = params_file
    else:
        path = style_preset(style, machine)
        values = {'style': style, **values}
    return load_params_file(path, values), path
