"""Time stamps: float seconds, integer nanoseconds and (sec, nanosec) pairs, converted one way.

Lock-step drivers count in integer nanoseconds (floats near 1.7e9 s carry only ~0.2 us);
samples and metrics use float seconds. Any object with ``.sec`` and ``.nanosec`` works as a
stamp (builtin_interfaces/Time from rclpy or from rosbags), so this module imports neither.
"""
from __future__ import annotations

import math
from typing import Any

NS_PER_S = 1_000_000_000


def seconds_to_ns(t: float) -> int:
    """Float seconds -> integer nanoseconds, rounded to the nearest (ValueError if not finite)."""
    if not math.isfinite(t):
        raise ValueError(f'stamp {t!r} s is not a finite time')
    sec = math.floor(t)
    return int(sec) * NS_PER_S + int(round((t - sec) * NS_PER_S))


def ns_to_seconds(ns: int) -> float:
    return ns / NS_PER_S


def split_ns(ns: int) -> tuple[int, int]:
    """Integer nanoseconds -> (sec, nanosec) with 0 <= nanosec < 1e9."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return sec, nanosec


def stamp_ns(stamp: Any) -> int:
    """A (sec, nanosec) stamp object -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_seconds(stamp: Any) -> float:
    """A (sec, nanosec) stamp object -> float seconds."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def header_seconds(msg: Any) -> float:
    """``msg.header.stamp`` in float seconds."""
    return stamp_seconds(msg.header.stamp)
