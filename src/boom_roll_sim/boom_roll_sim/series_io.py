"""Topics -> RunSeries: one conversion for live messages (rclpy) and bag messages (rosbags).

Both kinds of message objects carry the same field names, so the builder reads attributes
only and never imports rclpy or a message package: the bench feeds it what its collector
subscription receives, the report feeds it what rosbags deserializes.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from boom_roll_common.stamps import header_seconds
from boom_roll_sim.metrics import RunSeries

SERIES_TOPICS = ('/chassis/state', '/boom/state', '/boom/heights', '/damper/command',
                 '/sim/truth')
NAN = float('nan')


def stamp_seconds(msg: Any) -> float:
    return header_seconds(msg)


class SeriesBuilder:
    """Accumulates the messages of one run; `series()` gives the arrays metrics work on."""

    def __init__(self) -> None:
        self._chassis: list[tuple[float, float, float]] = []
        self._boom: list[tuple[float, float, float, float, float]] = []
        self._heights_t: list[float] = []
        self._heights: list[list[float]] = []
        self._names: tuple[str, ...] = ()
        self._target = NAN
        self._command: list[tuple[float, float, int]] = []
        self._truth: list[tuple[float, float, float, float]] = []
        self._truth_heights: list[list[float]] = []
        self.ignored = 0  # messages of a topic we do not use, or invalid shapes

    def add(self, topic: str, msg: Any) -> None:
        t = stamp_seconds(msg) if topic != '/clock' else NAN
        if topic == '/chassis/state':
            valid = bool(msg.valid)
            self._chassis.append((t, float(msg.roll) if valid else NAN,
                                  float(msg.roll_rate) if valid else NAN))
        elif topic == '/boom/state':
            roll_ok, cyl_ok = bool(msg.roll_valid), bool(msg.cylinders_valid)
            self._boom.append((t, float(msg.roll) if roll_ok else NAN,
                               float(msg.roll_rate) if roll_ok else NAN,
                               float(msg.left_cylinder_extension) if cyl_ok else NAN,
                               float(msg.right_cylinder_extension) if cyl_ok else NAN))
        elif topic == '/boom/heights':
            names = tuple(str(n) for n in msg.names)
            if self._names and names != self._names:
                self.ignored += 1
                return
            self._names = names
            self._target = float(msg.target_height)
            # REP 117 codes (+inf no echo, -inf too close, NaN error) are kept as they are; a
            # finite height flagged not valid is NaN. Metrics exclude every non-finite sample.
            heights = [float(h) if bool(ok) or not math.isfinite(h) else NAN
                       for h, ok in zip(msg.heights, msg.valid, strict=False)]
            if len(heights) != len(names):
                self.ignored += 1
                return
            self._heights_t.append(t)
            self._heights.append(heights)
        elif topic == '/damper/command':
            currents = [float(c) for c in msg.currents]
            self._command.append((t, float(np.mean(currents)) if currents else NAN,
                                  int(msg.mode)))
        elif topic == '/sim/truth':
            self._truth.append((t, float(msg.chassis_roll), float(msg.boom_roll),
                                float(msg.boom_angle_to_ground)))
            self._truth_heights.append([float(h) for h in msg.heights])
        else:
            self.ignored += 1

    def add_all(self, messages: Iterable[tuple[str, Any]]) -> SeriesBuilder:
        for topic, msg in messages:
            self.add(topic, msg)
        return self

    @property
    def empty(self) -> bool:
        return not (self._chassis or self._boom or self._heights)

    def series(self) -> RunSeries:
        def cols(rows: list[tuple[Any, ...]], width: int) -> list[np.ndarray]:
            a = np.array(rows, dtype=float).reshape(-1, width)
            order = np.argsort(a[:, 0], kind='stable')
            return [a[order, j] for j in range(width)]

        c = cols(self._chassis, 3)
        b = cols(self._boom, 5)
        k = len(self._names)
        ht = np.array(self._heights_t, dtype=float)
        h = np.array(self._heights, dtype=float).reshape(ht.size, k)  # (0, k) before any heights
        hord = np.argsort(ht, kind='stable')
        cmd = cols(self._command, 3)
        truth: dict[str, np.ndarray | None] = {}
        if self._truth:
            tr = cols(self._truth, 4)
            th = np.array(self._truth_heights, dtype=float)
            th = th[np.argsort(np.array([r[0] for r in self._truth]), kind='stable')]
            truth = dict(truth_t=tr[0], truth_chassis_roll=tr[1], truth_boom_roll=tr[2],
                         truth_boom_angle_to_ground=tr[3],
                         truth_heights=th if th.ndim == 2 and th.shape[1] == k else None)
        return RunSeries(
            chassis_t=c[0], chassis_roll=c[1], chassis_roll_rate=c[2],
            boom_t=b[0], boom_roll=b[1], boom_roll_rate=b[2],
            left_cylinder_extension=b[3], right_cylinder_extension=b[4],
            heights_t=ht[hord], heights=h[hord], height_names=self._names,
            target_height=self._target,
            command_t=cmd[0], current=cmd[1], mode=cmd[2].astype(np.int64), **truth)
