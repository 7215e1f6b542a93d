"""The chosen setting as a ready ROS params file (the format of config/controller_*.yaml)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from boom_roll_controller.params import SPECS, ControllerParams
from boom_roll_study.tuning.errors import TuningError

# Always written, in this order (the field preset's layout); any other parameter that differs
# from its default follows.
ALWAYS = ('style', 'default_current', 'triggered_current', 'hold_time', 'ramp_time',
          'chassis_rate_deadband', 'severity_gate', 'stale_timeout', 'filter', 'control_rate')
SKYHOOK = ('skyhook_mode', 'skyhook_gain')
# The controller refuses a params file without an entry for its full node name under a
# namespace; the presets in config/ are keyed by the wildcard that matches any namespace.
NODE_KEY = '/**/controller'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return f"'{v}'"
    return repr(float(v))


def _comment(name: str, v: Any, p: ControllerParams) -> str:
    unit = SPECS[name].unit
    if name == 'style':
        return 'trigger style (string)'
    if name == 'triggered_current':
        return f'A per damper ({p.triggered_rate / 1e3:.0f} kN*s/m) while the trigger fires'
    if name == 'default_current':
        return f'A per damper ({p.default_rate / 1e3:.0f} kN*s/m) otherwise; also the fail-safe'
    if unit == 'rad/s' and isinstance(v, float):
        return f'rad/s ({math.degrees(v):.2f} deg/s), {SPECS[name].description.split(";")[0][:60]}'
    return f'{unit + ", " if unit else ""}{SPECS[name].description.split(";")[0][:60]}'


def preset_text(params: ControllerParams, header: Sequence[str], footer: Sequence[str]) -> str:
    """The YAML text: `header` and `footer` lines become comments around the parameters."""
    names = list(ALWAYS) + (list(SKYHOOK) if params.style == 'skyhook' else [])
    defaults = ControllerParams()
    names += [name for name in SPECS if name not in names and params.value(name) != defaults.value(name)]
    lines = [f'# {h}'.rstrip() for h in header]
    lines += [f'{NODE_KEY}:', '  ros__parameters:']
    for name in names:
        v = params.value(name)
        left = f'    {name}: {_value(v)}'
        lines.append(f'{left:<33} # {_comment(name, v, params)}')
    lines += [f'# {f}'.rstrip() for f in footer]
    return '\n'.join(lines) + '\n'


def write_preset(path: str | Path, params: ControllerParams, header: Sequence[str],
                 footer: Sequence[str]) -> Path:
    """Write the preset to `path` (parents created). Raises TuningError naming the path."""
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(preset_text(params, header, footer))
    except OSError as e:
        raise TuningError(f'{p}: cannot write the preset: {e.strerror}') from None
    return p
