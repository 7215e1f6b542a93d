"""What a control law is to the core: the inputs it needs, its parameter groups, and one rate
function over all cases; and what the core hands it at a tick.

A law object serves the cases of a Controller that run it (`mask`), but computes over all
cases at once (arrays (n,)): the core keeps its rate and mode where `mask` is true. It holds
only parameters; everything a tick changes is its state value, which `rate` takes and
returns, so `Controller.peek` can evaluate a tick without committing it.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np
import numpy.typing as npt

from ..filters import AngleRateFilter
from ..inputs import Input
from ..param_spec import ParamSpec

if TYPE_CHECKING:
    from ..params import ControllerParams

F = npt.NDArray[np.float64]
B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]
Group = tuple[str, tuple[ParamSpec, ...]]


class TickInputs(NamedTuple):
    """The signals of one tick, arrays (n,) (the filters: their latest outputs)."""

    now: float  # s
    dt: float  # s since the last tick; 0 at the first and when the clock went back
    usable: B  # (n_inputs, n): Health OK of every Input
    failsafe: B  # a needed input is not usable: the law's rate is overridden
    gate_open: B  # the terrain severity gate (common parameter severity_gate)
    chassis_rate: F  # rad/s, filtered chassis roll rate, NaN where not usable
    boom_rate: F  # rad/s, filtered relative boom roll rate (lag-matched), NaN where not usable
    boom_rate_to_ground: F  # rad/s, chassis_rate + boom_rate
    boom_angle: F  # rad, filtered relative boom roll (lag-matched), not masked
    chassis: AngleRateFilter  # chassis roll
    boom: AngleRateFilter  # relative boom roll, not lag-matched: the freshest
    left_cylinder: AngleRateFilter  # m, m/s
    right_cylinder: AngleRateFilter
    left_error: F  # m, height - target at the left sensor, NaN = none
    right_error: F
    default_rate: F  # N*s/m
    triggered_rate: F  # N*s/m, the chassis triggered rate (the raised rate of every law)


class LawStep(NamedTuple):
    """A law's tick: rate N*s/m and DamperMode (n,), its state after the tick, and the values
    it adds to ControlOutput (names in the law's `outputs`)."""

    rate: F
    mode: Ints
    state: Any
    values: Mapping[str, Any] | None = None


class Plugin(ABC):
    """What laws and overlays share: a key (its state's name), parameter groups, the inputs a
    case needs, its trigger name, its state's start and adaptation."""

    key: ClassVar[str]
    parameter_groups: ClassVar[tuple[Group, ...]] = ()

    @classmethod
    def inputs(cls, p: ControllerParams) -> frozenset[Input]:
        """The inputs a case with parameters `p` needs: without one, fail-safe."""
        return frozenset()

    @classmethod
    def trigger(cls, p: ControllerParams) -> str:
        """DamperCommand.trigger while it raises the rate of a case with parameters `p`."""
        return cls.key

    def initial(self) -> Any:
        """The state before the first tick."""
        return None

    def adapt(self, state: Any) -> Any:
        """The state to continue from after `configure` changed parameters."""
        return state


class ControlLaw(Plugin):
    """A control law plug-in (see the module docstring). Subclasses set `key`,
    `parameter_groups` and `outputs`, and implement `configure` and `rate`."""

    outputs: ClassVar[tuple[str, ...]] = ()  # ControlOutput values it adds (None without it)
    # its styles that raise the damping on the chassis' motion up to the triggered rate
    chassis_styles: ClassVar[tuple[str, ...]] = ()

    def __init__(self, plist: Sequence[ControllerParams], mask: B) -> None:
        self.configure(plist, mask)

    @abstractmethod
    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        """Take the parameters of every case; `mask` (n,) the cases that run this law."""

    @abstractmethod
    def rate(self, state: Any, inp: TickInputs) -> LawStep:
        """The tick from `state`; changes nothing in the law."""

    def on_chassis(self, stamp: float, roll: F, good: B, stale: F) -> None:  # noqa: B027 (a hook: a law overrides what it uses)
        """A chassis sample (rad; `good` the valid cases) after the core took it."""

    def on_boom(self, stamp: float, roll: F, rate: F, good: B, stale: F) -> None:  # noqa: B027 (a hook: a law overrides what it uses)
        """A boom pot sample (rad, rad/s or NaN) after the core took it."""

    def on_command(self, current: F) -> None:  # noqa: B027 (a hook: a law overrides what it uses)
        """The current (A) a committed tick commanded."""


class Overlay(Plugin):
    """A trigger that runs beside a case's law (the wing trigger): where it gives a higher
    rate, it wins."""

    @classmethod
    @abstractmethod
    def active(cls, p: ControllerParams) -> bool:
        """Whether a case with parameters `p` runs it."""

    @abstractmethod
    def configure(self, plist: Sequence[ControllerParams], mask: B) -> None:
        """Take the parameters of every case; `mask` (n,) the cases that run it."""

    @abstractmethod
    def apply(self, state: Any, inp: TickInputs, rate: F, mode: Ints) -> tuple[F, Ints, B, Any]:
        """(rate, mode, where it won (n,), its state after the tick) over the law's rate/mode."""
