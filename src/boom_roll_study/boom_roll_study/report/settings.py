"""Controller settings from the command line, as the bench takes them (--style, --params,
--set), plus grid axes (--group-by NAME=v1,v2,...) for comparing conditions."""
from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import SPECS, STYLES, ControllerParams
from boom_roll_study.report.errors import ReportError

# 'current' on a grid axis means the current the style raises (or holds, for constant).
CURRENT_ALIAS = {'constant': 'default_current', 'wing': 'wing_triggered_current'}


@dataclass(frozen=True)
class Condition:
    """One controller setting to run, with the name it has in tables."""

    name: str
    params: ControllerParams


def current_parameter(style: str) -> str:
    """The parameter `current` stands for with `style`."""
    return CURRENT_ALIAS.get(style, 'triggered_current')


def parse_axis(text: str) -> tuple[str, list[str]]:
    """'current=0,0.5,1' -> ('current', ['0', '0.5', '1'])."""
    name, sep, values = text.partition('=')
    name = name.strip()
    vals = [v.strip() for v in values.split(',') if v.strip()]
    if not sep or not name or not vals:
        raise ReportError(f'--group-by {text!r}: expected NAME=VALUE[,VALUE...]')
    if name != 'current' and name not in SPECS:
        raise ReportError(f'--group-by {name!r}: unknown controller parameter; known: current, '
                          f'{", ".join(SPECS)}')
    return name, vals


def resolve(style: str | None, params_file: Path | None,
            overrides: Sequence[str]) -> ControllerParams:
    """The bench's resolution: the style's preset from config/ (or `params_file`, whose style
    `style` replaces when given), then the --set overrides. Raises ReportError naming the
    file and the parameter."""
    if style is None and params_file is None:
        style = 'constant'
    if style is not None and style not in STYLES:
        raise ReportError(f'--style {style!r}: must be one of {", ".join(STYLES)}')
    if params_file is not None and style is not None:
        overrides = [f'style={style}', *overrides]
    # The bench owns the preset rules; its module imports rclpy, so import it only here.
    from boom_roll_controller.presets import controller_params
    from boom_roll_sim.errors import SimError

    try:
        params, _ = controller_params(style or 'constant', params_file, list(overrides))
    except (ControllerError, SimError) as e:
        raise ReportError(str(e)) from None
    return params


def conditions(styles: Sequence[str | None], params_file: Path | None, overrides: Sequence[str],
               group_by: Sequence[str]) -> list[Condition]:
    """Every style x every grid point of the --group-by axes."""
    axes = [parse_axis(a) for a in group_by]
    out: list[Condition] = []
    for style in styles:
        base_style = resolve(style, params_file, overrides).style
        for point in itertools.product(*[[(n, v) for v in vals] for n, vals in axes]):
            sets = list(overrides)
            for n, v in point:
                sets.append(f'{current_parameter(base_style) if n == "current" else n}={v}')
            params = resolve(style, params_file, sets)
            label = ' '.join([f'style={params.style}' if len(styles) > 1 or not point else '']
                             + [f'{n}={v}' for n, v in point]).strip()
            out.append(Condition(label or f'style={params.style}', params))
    names = [c.name for c in out]
    if len(set(names)) != len(names):
        raise ReportError(f'conditions are not distinct: {names}')
    return out
