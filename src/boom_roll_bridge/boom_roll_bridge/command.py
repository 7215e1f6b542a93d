"""When the bridge transmits the damper command frame, and what it holds. No rclpy here.

A received command goes out at once. Between commands the last one is repeated so the damper
ECU sees a frame every period (it expects 50 Hz). No command for ``timeout_s`` (or none yet)
means the controller is gone: the bridge itself sends 0 A, the MR dampers' passive fail-safe.
Times are steady-clock seconds passed in by the caller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boom_roll_common.samples import DamperCommandSample, DamperMode

N_DAMPERS = 4


def passive_command(stamp: float) -> DamperCommandSample:
    """0 A on every damper: unpowered MR dampers are passive (about 5 kN*s/m)."""
    return DamperCommandSample(stamp=stamp, currents=np.zeros(N_DAMPERS), damping_rate=math.nan,
                               mode=DamperMode.FAILSAFE, trigger='')


@dataclass(frozen=True)
class Transmission:
    command: DamperCommandSample
    timed_out: bool  # True: the bridge's own 0 A, no fresh command


class CommandScheduler:
    """Decides, per event, which command frame (if any) to transmit now."""

    # A repeat goes out once the last frame is this share of a period old: ticks run faster
    # than the rate, and a controller publishing at the same rate must not get doubled frames.
    REPEAT_AT = 0.95

    def __init__(self, rate_hz: float, timeout_s: float) -> None:
        if not rate_hz > 0:
            raise ValueError(f'command rate must be > 0 Hz, got {rate_hz}')
        if not timeout_s > 0:
            raise ValueError(f'command timeout must be > 0 s, got {timeout_s}')
        self.period_s = 1.0 / rate_hz
        self.timeout_s = timeout_s
        self._last: DamperCommandSample | None = None
        self._last_received = -math.inf
        self._last_sent = -math.inf
        self.timed_out = True
        self.timeouts = 0  # entries into the timed-out state after a command had arrived

    @property
    def tick_period_s(self) -> float:
        """How often to call ``on_tick``: a quarter period keeps the frame spacing near 1 period."""
        return self.period_s / 4.0

    def on_command(self, command: DamperCommandSample, now: float) -> Transmission:
        self._last, self._last_received, self._last_sent = command, now, now
        self.timed_out = False
        return Transmission(command, False)

    def on_tick(self, now: float) -> Transmission | None:
        if now - self._last_received > self.timeout_s:
            if not self.timed_out:
                self.timed_out = True
                self.timeouts += 1
        if now - self._last_sent < self.REPEAT_AT * self.period_s:
            return None
        self._last_sent = now
        if self.timed_out or self._last is None:
            return Transmission(passive_command(now), True)
        return Transmission(self._last, False)

    def since_last_command(self, now: float) -> float:
        return now - self._last_received
