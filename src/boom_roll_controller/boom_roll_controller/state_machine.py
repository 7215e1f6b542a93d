"""The trigger state machine, vectorised over cases: default -> triggered while the event
lasts -> hold -> linear ramp of the damping rate -> default; an event during hold or ramp
goes straight back to triggered.

The machine holds only its rates and times; its state is a `MachineState` value that `step`
takes and returns, so a caller can evaluate a tick without committing it (Controller.peek).
`step` runs on numpy or on a compiled kernel (law_kernels.machine; compiled.py chooses): the
same floats either way.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from boom_roll_common.samples import DamperMode

from . import compiled
from . import law_kernels as lk

_TRIGGERED, _HOLD, _RAMP, _DEFAULT = (int(DamperMode.TRIGGERED), int(DamperMode.HOLD),
                                      int(DamperMode.RAMP), int(DamperMode.DEFAULT))
F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]
_MODES = np.array([_TRIGGERED, _HOLD, _RAMP, _DEFAULT], dtype=np.int64)


class MachineState(NamedTuple):
    """Per-case timing state, arrays (n,); never changed in place."""

    t_off: F  # s, the first tick without the event after it fired; NaN = not raised
    active: B  # the event was on at the last tick


class TriggerStateMachine:
    """Per-case trigger timing. Rates in N*s/m, times in s (arrays (n,))."""

    def __init__(self, default_rate: F, triggered_rate: F, hold_time: F, ramp_time: F) -> None:
        self.set_rates(default_rate, triggered_rate, hold_time, ramp_time)
        self.backend = compiled.resolve_backend()

    def set_rates(self, default_rate: F, triggered_rate: F, hold_time: F, ramp_time: F) -> None:
        self.default_rate = np.asarray(default_rate, dtype=np.float64)
        self.triggered_rate = np.asarray(triggered_rate, dtype=np.float64)
        self.hold_time = np.asarray(hold_time, dtype=np.float64)
        self.ramp_time = np.asarray(ramp_time, dtype=np.float64)

    def initial(self) -> MachineState:
        """Every case idle at the default rate."""
        n = self.default_rate.shape[0]
        return MachineState(np.full(n, np.nan), np.zeros(n, dtype=bool))

    def step(self, st: MachineState, now: float, event: B,
             reset: B | None = None) -> tuple[F, Ints, MachineState]:
        """Tick `now` with this tick's events, from state `st` (the cases in `reset` first drop
        to default: fail-safe); returns (rate N*s/m, DamperMode, the state after the tick)."""
        t_off, active = st
        if self.backend == 'compiled':
            rate_c, mode_c, t_c, active_c = lk.machine(
                t_off, active, float(now), event, event if reset is None else reset, reset is not None,
                self.hold_time, self.ramp_time, self.default_rate, self.triggered_rate, _MODES)
            return rate_c, mode_c, MachineState(t_c, active_c)
        if reset is not None:
            t_off = np.where(reset, np.nan, t_off)
            active = active & ~reset
        ending = active & ~event
        t_off = np.where(event, np.nan, np.where(ending, now, t_off))
        elapsed = now - t_off  # NaN where never raised or still triggered
        in_hold = elapsed < self.hold_time
        ramp_left = self.hold_time + self.ramp_time - elapsed
        in_ramp = ~in_hold & (ramp_left > 0.0)
        with np.errstate(divide='ignore', invalid='ignore'):
            frac = np.clip(ramp_left / self.ramp_time, 0.0, 1.0)
        span = self.triggered_rate - self.default_rate
        rate = np.where(event | in_hold, self.triggered_rate,
                        np.where(in_ramp, self.default_rate + span * frac, self.default_rate))
        mode = np.where(event, _TRIGGERED, np.where(in_hold, _HOLD, np.where(in_ramp, _RAMP, _DEFAULT)))
        # Once the ramp is over the case is idle again.
        done = ~event & ~in_hold & ~in_ramp
        return rate, mode.astype(np.int64), MachineState(np.where(done, np.nan, t_off), event.copy())
