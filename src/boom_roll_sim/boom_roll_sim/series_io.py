"""Topics -> RunSeries: one conversion for live messages (rclpy) and bag messages (rosbags).

Both kinds of message objects carry the same field names, so the builders read attributes
only and never imports rclpy or a message package: the bench feeds them what its collector
subscription receives, the report feeds them what rosbags deserializes.

`SeriesBuilder` keeps every field of every sample (the whole RunSeries); `MetricSeriesBuilder`
keeps only what study_metrics reads, for runs of hours whose series nobody looks at (the
`bench` command). Both store numbers in numpy blocks (series_columns), not message objects.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, Self

import numpy as np
import numpy.typing as npt

from boom_roll_common.stamps import header_seconds
from boom_roll_sim.metrics import METRIC_HEIGHTS, RunSeries
from boom_roll_sim.series_columns import Columns, HoldSamples

# s kept after the end of the metric window: the study filter's moving averages reach 0.4 s
# past an instant (metrics.filtered_angle_rate).
TAIL_S = 1.0
SERIES_TOPICS = ('/chassis/state', '/boom/state', '/boom/heights', '/damper/command',
                 '/sim/truth')
NAN = float('nan')


def stamp_seconds(msg: Any) -> float:
    return header_seconds(msg)


class _MessageReader:
    """Reads the series topics' messages into numbers and hands them to the storage hooks;
    messages it cannot use are counted in `ignored`."""

    def __init__(self) -> None:
        self._names: tuple[str, ...] = ()
        self._target = NAN
        self.ignored = 0  # messages of a topic we do not use, or invalid shapes

    def add(self, topic: str, msg: Any) -> None:
        t = stamp_seconds(msg) if topic != '/clock' else NAN
        if topic == '/chassis/state':
            valid = bool(msg.valid)
            self._chassis_row(t, float(msg.roll) if valid else NAN,
                              float(msg.roll_rate) if valid else NAN)
        elif topic == '/boom/state':
            roll_ok, cyl_ok = bool(msg.roll_valid), bool(msg.cylinders_valid)
            self._boom_row(t, float(msg.roll) if roll_ok else NAN,
                           float(msg.roll_rate) if roll_ok else NAN,
                           float(msg.left_cylinder_extension) if cyl_ok else NAN,
                           float(msg.right_cylinder_extension) if cyl_ok else NAN)
        elif topic == '/boom/heights':
            names = tuple(str(n) for n in msg.names)
            if self._names and names != self._names:
                self.ignored += 1
                return
            if not self._names:
                self._names = names
                self._first_names(names)
            self._target = float(msg.target_height)
            # REP 117 codes (+inf no echo, -inf too close, NaN error) are kept as they are; a
            # finite height flagged not valid is NaN. Metrics exclude every non-finite sample.
            heights = [float(h) if bool(ok) or not math.isfinite(h) else NAN
                       for h, ok in zip(msg.heights, msg.valid, strict=False)]
            if len(heights) != len(names):
                self.ignored += 1
                return
            self._heights_row(t, heights)
        elif topic == '/damper/command':
            currents = [float(c) for c in msg.currents]
            self._command_row(t, float(np.mean(currents)) if currents else NAN, int(msg.mode))
        elif topic == '/sim/truth':
            self._truth_row(t, msg)
        else:
            self.ignored += 1

    def add_all(self, messages: Iterable[tuple[str, Any]]) -> Self:
        for topic, msg in messages:
            self.add(topic, msg)
        return self

    def _first_names(self, names: tuple[str, ...]) -> None: ...
    def _chassis_row(self, t: float, roll: float, roll_rate: float) -> None: ...
    def _boom_row(self, t: float, roll: float, roll_rate: float, left: float,
                  right: float) -> None: ...
    def _heights_row(self, t: float, heights: list[float]) -> None: ...
    def _command_row(self, t: float, current: float, mode: int) -> None: ...
    def _truth_row(self, t: float, msg: Any) -> None: ...


def _by_time(rows: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """`rows` (n, w) with column 0 the time, in time order (stable: ties keep arrival order)."""
    return rows[np.argsort(rows[:, 0], kind='stable')]


class SeriesBuilder(_MessageReader):
    """Accumulates the messages of one run; `series()` gives the arrays metrics work on."""

    def __init__(self) -> None:
        super().__init__()
        self._chassis = Columns(3)
        self._boom = Columns(5)
        self._heights = Columns(1)  # (t, heights...): its width is set by the first names
        self._command = Columns(2)
        self._mode = Columns(1, np.int16)  # DamperCommand.mode is a uint8
        self._truth = Columns(4)
        self._truth_heights: Columns | None = None  # its width: the first truth's heights
        self._truth_heights_ok = True  # every truth message had as many heights

    def _first_names(self, names: tuple[str, ...]) -> None:
        self._heights = Columns(1 + len(names))

    def _chassis_row(self, t: float, roll: float, roll_rate: float) -> None:
        self._chassis.append((t, roll, roll_rate))

    def _boom_row(self, t: float, roll: float, roll_rate: float, left: float,
                  right: float) -> None:
        self._boom.append((t, roll, roll_rate, left, right))

    def _heights_row(self, t: float, heights: list[float]) -> None:
        self._heights.append((t, *heights))

    def _command_row(self, t: float, current: float, mode: int) -> None:
        self._command.append((t, current))
        self._mode.append(mode)

    def _truth_row(self, t: float, msg: Any) -> None:
        self._truth.append((t, float(msg.chassis_roll), float(msg.boom_roll),
                            float(msg.boom_angle_to_ground)))
        heights = [float(h) for h in msg.heights]
        if self._truth_heights is None:
            self._truth_heights = Columns(len(heights))
        if len(heights) == self._truth_heights.width and self._truth_heights_ok:
            self._truth_heights.append(heights)
        else:
            self._truth_heights_ok = False

    @property
    def empty(self) -> bool:
        return not (len(self._chassis) or len(self._boom) or len(self._heights))

    @property
    def nbytes(self) -> int:
        """Bytes of the stored samples."""
        parts = [self._chassis, self._boom, self._heights, self._command, self._mode, self._truth,
                 self._truth_heights]
        return sum(p.nbytes for p in parts if p is not None)

    def series(self) -> RunSeries:
        c, b = _by_time(self._chassis.array()).T, _by_time(self._boom.array()).T
        k = len(self._names)
        h = _by_time(self._heights.array().reshape(-1, 1 + k))  # (0, 1 + k) before any heights
        command = self._command.array()
        order = np.argsort(command[:, 0], kind='stable')
        mode = self._mode.array()[:, 0][order].astype(np.int64)
        truth: dict[str, npt.NDArray[Any] | None] = {}
        if len(self._truth):
            tr = self._truth.array()
            order_t = np.argsort(tr[:, 0], kind='stable')
            tr = tr[order_t].T
            th = (self._truth_heights.array()[order_t]
                  if self._truth_heights is not None and self._truth_heights_ok else None)
            truth = dict(truth_t=tr[0], truth_chassis_roll=tr[1], truth_boom_roll=tr[2],
                         truth_boom_angle_to_ground=tr[3],
                         truth_heights=th if th is not None and th.shape[1] == k else None)
        return RunSeries(
            chassis_t=c[0].copy(), chassis_roll=c[1].copy(), chassis_roll_rate=c[2].copy(),
            boom_t=b[0].copy(), boom_roll=b[1].copy(), boom_roll_rate=b[2].copy(),
            left_cylinder_extension=b[3].copy(), right_cylinder_extension=b[4].copy(),
            heights_t=h[:, 0].copy(), heights=h[:, 1:].copy(), height_names=self._names,
            target_height=self._target, command_t=command[order, 0], current=command[order, 1],
            mode=mode, **truth)


class MetricSeriesBuilder(_MessageReader):
    """Keeps of the messages only what study_metrics reads: chassis and boom roll at the
    samples its 10 Hz hold sees (HoldSamples), the metric heights (L2, R2), the commands'
    time, mean current and mode, and the truth's boom angle to ground. `series()` is a
    RunSeries for study_metrics only: the fields it does not read are NaN, the other heights
    and the rest of the truth are left out. The metrics equal those of SeriesBuilder's series.

    `keep_until(t1)`: only the metric windows that end by t1 are asked for; what is stamped
    more than TAIL_S later is not kept (a run of an hour with a 30 s window keeps 31 s), but
    for what their metrics still read of it: the latest chassis and boom sample (where the
    10 Hz grid ends) and the first command after (how long the last one held)."""

    def __init__(self) -> None:
        super().__init__()
        self._until = math.inf
        self._after: tuple[float, float, int] | None = None  # the first command after _until
        self._chassis = HoldSamples()
        self._boom = HoldSamples()
        self._columns: list[int] = []  # of the metric heights in the message's names
        self._heights = Columns(1)
        self._command = Columns(2)
        self._mode = Columns(1, np.int16)
        self._truth = Columns(2)

    def keep_until(self, window_end: float) -> None:
        """Before the first sample: the metric windows end by `window_end` (s)."""
        self._until = window_end + TAIL_S
        self._chassis.until = self._boom.until = self._until

    def _first_names(self, names: tuple[str, ...]) -> None:
        self._columns = [names.index(n) for n in METRIC_HEIGHTS if n in names]
        self._heights = Columns(1 + len(self._columns))

    def _chassis_row(self, t: float, roll: float, roll_rate: float) -> None:
        self._chassis.add(t, roll)

    def _boom_row(self, t: float, roll: float, roll_rate: float, left: float,
                  right: float) -> None:
        self._boom.add(t, roll)

    def _heights_row(self, t: float, heights: list[float]) -> None:
        if t <= self._until:
            self._heights.append((t, *(heights[j] for j in self._columns)))

    def _command_row(self, t: float, current: float, mode: int) -> None:
        if t <= self._until:
            self._command.append((t, current))
            self._mode.append(mode)
        elif self._after is None or t < self._after[0]:
            self._after = (t, current, mode)

    def _truth_row(self, t: float, msg: Any) -> None:
        if t <= self._until:
            self._truth.append((t, float(msg.boom_angle_to_ground)))

    @property
    def empty(self) -> bool:
        return not (len(self._chassis) or len(self._boom) or len(self._heights))

    @property
    def nbytes(self) -> int:
        """Bytes of the stored samples."""
        return sum(p.nbytes for p in (self._chassis, self._boom, self._heights, self._command,
                                      self._mode, self._truth))

    def series(self) -> RunSeries:
        ct, cr = self._chassis.arrays()
        bt, br = self._boom.arrays()
        h = _by_time(self._heights.array())
        command, mode = self._command.array(), self._mode.array()[:, 0]
        if self._after is not None:
            command = np.vstack([command, self._after[:2]])
            mode = np.append(mode, np.int16(self._after[2]))
        order = np.argsort(command[:, 0], kind='stable')
        truth: dict[str, npt.NDArray[Any]] = {}
        if len(self._truth):
            tr = _by_time(self._truth.array())
            truth = dict(truth_t=tr[:, 0].copy(), truth_boom_angle_to_ground=tr[:, 1].copy())
        return RunSeries(
            chassis_t=ct, chassis_roll=cr, chassis_roll_rate=np.full(ct.shape, NAN),
            boom_t=bt, boom_roll=br, boom_roll_rate=np.full(bt.shape, NAN),
            left_cylinder_extension=np.full(bt.shape, NAN),
            right_cylinder_extension=np.full(bt.shape, NAN),
            heights_t=h[:, 0].copy(), heights=h[:, 1:].copy(),
            height_names=tuple(self._names[j] for j in self._columns),
            target_height=self._target, command_t=command[order, 0], current=command[order, 1],
            mode=mode[order].astype(np.int64), **truth)
