"""Style 'skyhook': the semi-active skyhook law on the boom's rate to ground. Parameter group
'skyhook' (also read by style 'estimated', which runs the same law on its estimates)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from boom_roll_common.samples import DamperMode

from ..inputs import Input
from ..param_spec import ParamSpec
from ..triggers import skyhook_rate
from .base import B, ControlLaw, LawStep, TickInputs

if TYPE_CHECKING:
    from ..params import ControllerParams

SKYHOOK_MODES = ('onoff', 'continuous')
SKYHOOK_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('skyhook_mode', str, 'continuous', choices=SKYHOOK_MODES,
              description="skyhook law: 'onoff' (triggered rate when the boom's motion to ground "
              "and the relative motion agree) or 'continuous' (gain * v_ground / v_rel, clipped)"),
    ParamSpec('skyhook_gain', float, 60e3, 0.0, 1e6, 'N*s/m',
              'continuous skyhook: equivalent sky damping rate'),
)
_TRIGGERED, _DEFAULT = int(DamperMode.TRIGGERED), int(DamperMode.DEFAULT)


class SkyhookLaw(ControlLaw):
    """Triggered (raised) while the skyhook rate exceeds the default and the severity gate is
    open; never in fail-safe."""

    key = 'skyhook'
    chassis_styles = ('skyhook',)
    parameter_groups = (('skyhook', SKYHOOK_PARAMETERS),)

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        return frozenset((Input.CHASSIS, Input.BOOM_ROLL))

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self._mask = mask
        self._gain = np.array([p.skyhook_gain for p in plist], dtype=np.float64)
        self._onoff = np.array([p.skyhook_mode == 'onoff' for p in plist])

    def rate(self, state: None, inp: TickInputs) -> LawStep:
        # The damper's force acts on the relative rate of now: the law takes the freshest one,
        # while the rate to ground is the (lag-matched) best estimate.
        br_now = np.where(inp.usable[int(Input.BOOM_ROLL)], inp.boom.rate, np.nan)
        sky = skyhook_rate(inp.boom_rate_to_ground, br_now, inp.default_rate, inp.triggered_rate,
                           self._gain, self._onoff)
        on = self._mask & inp.gate_open & ~inp.failsafe & (sky > inp.default_rate)
        return LawStep(np.where(on, sky, inp.default_rate), np.where(on, _TRIGGERED, _DEFAULT), None)
