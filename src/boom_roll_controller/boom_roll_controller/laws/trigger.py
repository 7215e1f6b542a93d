"""The study's trigger family: chassis styles '2'..'6' (an event raises the damping to the
triggered rate, then hold and ramp), style 'wing' (the wing trigger alone), and the wing
trigger as an overlay beside any other law (`wing_trigger: true`). Parameter group 'trigger'.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from .. import triggers as tr
from ..inputs import Input
from ..param_spec import K_NS_M, ParamSpec
from ..state_machine import MachineState, TriggerStateMachine
from .base import B, ControlLaw, F, Ints, LawStep, Overlay, TickInputs

if TYPE_CHECKING:
    from ..params import ControllerParams

CHASSIS_STYLES = ('2', '3', '4', '5', '6')
_NEEDS = {'2': (Input.CHASSIS,), '3': (Input.CHASSIS, Input.BOOM_ROLL),
          '4': (Input.CHASSIS, Input.BOOM_ROLL), '5': (Input.CHASSIS, Input.BOOM_ROLL),
          '6': (Input.CHASSIS, Input.HEIGHTS), 'wing': ()}
_CH, _BR, _CY, _HE = int(Input.CHASSIS), int(Input.BOOM_ROLL), int(Input.CYLINDERS), int(Input.HEIGHTS)

TRIGGER_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('hold_time', float, 0.5, 0.0, 10.0, 's',
              'chassis trigger: time the triggered rate is held after the event ends'),
    ParamSpec('ramp_time', float, 0.1, 0.0, 10.0, 's',
              'chassis trigger: linear ramp from triggered to default rate after the hold'),
    ParamSpec('chassis_rate_deadband', float, 0.0, 0.0, 0.2, 'rad/s',
              'chassis styles 2-6 fire only while |filtered chassis roll rate| exceeds this '
              '(field style 5: 0.5 deg/s = 0.008727 rad/s)'),
    ParamSpec('wing_trigger', bool, False, unit='',
              description="run the wing trigger alongside the chassis style (style 'wing' is the "
              'wing trigger alone); the higher rate wins'),
    ParamSpec('wing_triggered_current', float, 1.0, 0.0, 2.0, 'A',
              'current per damper while the wing trigger fires (study: 1.0 A = 64 kN*s/m)'),
    ParamSpec('wing_triggered_rate_kNs_m', float, 0.0, 0.0, 123.0, K_NS_M,
              'wing triggered total damping rate; 0 = use wing_triggered_current, else 5-123 and it wins'),
    ParamSpec('wing_hold_time', float, 0.5, 0.0, 10.0, 's',
              'wing trigger: hold after the wing cylinders stop'),
    ParamSpec('wing_ramp_time', float, 0.5, 0.0, 10.0, 's',
              'wing trigger: linear ramp down after the hold'),
    ParamSpec('wing_rate_threshold', float, 0.02, 0.001, 1.0, 'm/s',
              'a wing is moving while |filtered cylinder extension rate| exceeds this'),
    ParamSpec('left_sensor', str, 'L2', description='boom height sensor for the left wing (style 6)'),
    ParamSpec('right_sensor', str, 'R2', description='boom height sensor for the right wing (style 6)'),
)


def _arr(plist: Sequence[ControllerParams], name: str) -> F:
    return np.array([getattr(p, name) for p in plist], dtype=np.float64)


class TriggerState(NamedTuple):
    """The chassis trigger's timing and style 2's last chassis direction outside the dead
    band (n,)."""

    chassis: MachineState
    last_dir: npt.NDArray[np.int8]


class TriggerLaw(ControlLaw):
    """Styles '2'..'6' and 'wing': each case's style's event drives one trigger state machine."""

    key = 'trigger'
    chassis_styles = CHASSIS_STYLES
    parameter_groups = (('trigger', TRIGGER_PARAMETERS),)
    _sm: TriggerStateMachine

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        return frozenset(_NEEDS[p.style])

    @classmethod
    def trigger(cls, p: ControllerParams) -> str:
        return 'wing' if p.style == 'wing' else f'style{p.style}'

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self.n = len(plist)
        styles = np.array([p.style for p in plist])
        # only the styles some case runs are computed at a tick
        self._style = {s: mask & (styles == s) for s in CHASSIS_STYLES if (mask & (styles == s)).any()}
        self._deadband = _arr(plist, 'chassis_rate_deadband')
        rates = (np.array([p.default_rate for p in plist]), np.array([p.triggered_rate for p in plist]),
                 _arr(plist, 'hold_time'), _arr(plist, 'ramp_time'))
        if hasattr(self, '_sm'):
            self._sm.set_rates(*rates)
        else:
            self._sm = TriggerStateMachine(*rates)

    def initial(self) -> TriggerState:
        return TriggerState(self._sm.initial(), np.zeros(self.n, dtype=np.int8))

    def rate(self, state: TriggerState, inp: TickInputs) -> LawStep:
        cr, db, usable = inp.chassis_rate, self._deadband, inp.usable
        event = np.zeros(self.n, dtype=bool)
        last_dir = state.last_dir
        m = self._style
        if '2' in m:
            direction = tr.chassis_direction(cr, db)
            e = tr.style2_event(direction, last_dir)
            last_dir = np.where(inp.failsafe, 0, np.where(direction != 0, direction, last_dir)).astype(np.int8)
            event |= e & m['2']
        if '3' in m:
            event |= tr.style3_event(cr, inp.boom_rate, db) & m['3']
        if '4' in m:
            ca = np.where(usable[_CH], inp.chassis.angle, np.nan)
            ba = np.where(usable[_BR], inp.boom_angle, np.nan)
            event |= tr.style4_event(ca, ba, cr, db) & m['4']
        if '5' in m:
            event |= tr.style5_event(cr, inp.boom_rate_to_ground, db) & m['5']
        if '6' in m:
            hmask = usable[_HE]
            e = tr.style6_event(cr, np.where(hmask, inp.left_error, np.nan),
                                np.where(hmask, inp.right_error, np.nan), db)
            event |= e & m['6']
        event &= inp.gate_open & ~inp.failsafe
        rate, mode, chassis = self._sm.step(state.chassis, inp.now, event, inp.failsafe)
        return LawStep(rate, mode, TriggerState(chassis, last_dir))


class WingTrigger(Overlay):
    """The wing trigger: a wing cylinder moving raises the damping to the wing triggered rate,
    with its own hold and ramp; beside another law the higher rate wins."""

    key = 'wing'
    _sm: TriggerStateMachine

    @classmethod
    def active(cls, p: ControllerParams) -> bool:
        return p.uses_wing

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        return frozenset((Input.CYLINDERS,))

    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self._uses = mask
        self._threshold = _arr(plist, 'wing_rate_threshold')
        rates = (np.array([p.default_rate for p in plist]),
                 np.array([p.wing_triggered_rate for p in plist]),
                 _arr(plist, 'wing_hold_time'), _arr(plist, 'wing_ramp_time'))
        if hasattr(self, '_sm'):
            self._sm.set_rates(*rates)
        else:
            self._sm = TriggerStateMachine(*rates)

    def initial(self) -> MachineState:
        return self._sm.initial()

    def apply(self, state: Any, inp: TickInputs, rate: F, mode: Ints) -> tuple[F, Ints, B, Any]:
        usable = inp.usable[_CY]
        event = self._uses & ~inp.failsafe & tr.wing_event(
            np.where(usable, inp.left_cylinder.rate, np.nan),
            np.where(usable, inp.right_cylinder.rate, np.nan), self._threshold)
        rate_w, mode_w, sm = self._sm.step(state, inp.now, event, inp.failsafe)
        wins = rate_w > rate
        return np.where(wins, rate_w, rate), np.where(wins, mode_w, mode), wins, sm
