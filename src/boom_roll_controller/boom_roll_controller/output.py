"""The output of one control tick (ControlOutput), for one case or a batch."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_common.samples import DamperCommandSample, DamperMode

from .laws import output_names

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


@dataclass(frozen=True)
class ControlOutput:
    """One control tick, arrays (n_cases,). Currents in A (per damper, finite, in [0, 2]),
    rates N*s/m, angular rates rad/s."""

    stamp: float
    current: F
    damping_rate: F
    mode: Ints  # DamperMode values
    failsafe: B
    terrain_severity: F
    gate_open: B
    chassis_rate_filtered: F
    boom_rate_to_ground_filtered: F
    duty_cycle: F
    trigger: tuple[str, ...]
    failsafe_reason: tuple[str, ...]
    trigger_count: Ints
    failsafe_count: Ints
    messages_received: Ints
    messages_rejected: Ints
    # The values the cases' laws add (laws/: each law's `outputs`), arrays (n_cases,); read
    # them as attributes (out.<name>): None when no case runs a law that adds them.
    law_values: Mapping[str, Any] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        # only for names that are no field: the laws' values
        values = self.__dict__.get('law_values')
        if values is not None and name in values:
            return values[name]
        if name in output_names():
            return None
        raise AttributeError(f'{type(self).__name__!r} object has no attribute {name!r}')

    @property
    def n_cases(self) -> int:
        return int(self.current.shape[0])

    def command(self, i: int = 0) -> DamperCommandSample:
        """The damper command of case `i`: the same current on all four dampers."""
        return DamperCommandSample(
            stamp=self.stamp, currents=np.full(4, float(self.current[i])),
            damping_rate=float(self.damping_rate[i]), mode=DamperMode(int(self.mode[i])),
            trigger=self.trigger[i])

    def commands(self) -> DamperCommandSample:
        """All cases' commands as one batch sample: currents (n_cases, 4)."""
        return DamperCommandSample(
            stamp=self.stamp, currents=np.repeat(self.current[:, None], 4, axis=1),
            damping_rate=self.damping_rate.copy(), mode=self.mode.copy(), trigger=self.trigger)
