"""Sensor models: sample schedules on the integration grid, seeded noise, ultrasonic geometry."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import SimulationError

F = npt.NDArray[np.float64]
NOISE_CHUNK = 1000  # samples per stream drawn at once; fixed so a case's noise never depends
# on the batch it runs in or on how advance() is called


@dataclass(frozen=True)
class Stream:
    """A sensor sampled every `period` steps; the value is measured `latency` steps before
    the stamp (latency in the value, not the stamp, as on the bus)."""

    name: str
    period: int
    latency: int
    width: int  # noise values per sample

    def measures_at(self, step: int) -> bool:
        return (step + self.latency) % self.period == 0


def make_stream(name: str, rate_hz: float, latency_s: float, dt: float, width: int) -> Stream:
    period = round(1.0 / (rate_hz * dt))
    lat = round(latency_s / dt)
    if period < 1 or abs(period * dt * rate_hz - 1.0) > 1e-6 or abs(lat * dt - latency_s) > 1e-9:
        raise SimulationError(
            f'sensor {name}: rate {rate_hz:g} Hz / latency {latency_s:g} s is not on the '
            f'integration grid dt = {dt:g} s (period and latency must be multiples of dt)')
    return Stream(name, period, lat, width)


class NoiseBank:
    """Standard normal noise per case and stream, drawn in fixed chunks from one generator
    per (case seed, stream): the same seed gives the same numbers, alone or in a batch."""

    def __init__(self, seeds: Sequence[int], streams: Sequence[Stream]) -> None:
        self._rngs = {s.name: [np.random.default_rng([int(seed), 7919, i])
                               for seed in seeds] for i, s in enumerate(streams)}
        self._width = {s.name: s.width for s in streams}
        self._chunks: dict[str, tuple[int, F]] = {}

    def get(self, stream: str, k: int) -> F:
        """Noise of sample k of `stream`: (n_cases, width)."""
        c = k // NOISE_CHUNK
        have = self._chunks.get(stream)
        if have is None or have[0] != c:
            if have is not None and c < have[0]:
                raise SimulationError(f'noise for {stream} sample {k} requested after chunk {have[0]}')
            w = self._width[stream]
            start = 0 if have is None else have[0] + 1
            for _ in range(start, c + 1):  # skip chunks in order: draws stay deterministic
                block = np.stack([r.standard_normal((NOISE_CHUNK, w)) for r in self._rngs[stream]],
                                 axis=1)
            self._chunks[stream] = (c, block)
        return self._chunks[stream][1][k % NOISE_CHUNK]

    def first(self, stream: str, count: int, n_cases: int) -> F:
        """The noise of samples 0 .. count - 1 of `stream` at once: (count, n_cases, width),
        the numbers get() gives (the bank must not have passed its first chunk)."""
        blocks = []
        for c in range(-(-count // NOISE_CHUNK)):
            self.get(stream, c * NOISE_CHUNK)
            blocks.append(self._chunks[stream][1])
        if not blocks:
            return np.zeros((0, n_cases, self._width[stream]))
        return np.concatenate(blocks)[:count]


def ground_under_boom(mode: str, y: F, zgl: Any, zgr: Any, track: float,
                      under_sensors: Any = None) -> F:
    """Ground height (m) under boom points at absolute lateral position y (n, k): 'level' 0,
    'mean' of the wheel tracks, 'plane' through them, 'surface' the scenario's own ground
    under each sensor (`under_sensors`, (n, k); docs/terrain.md)."""
    if mode == 'surface':
        if under_sensors is None:
            raise SimulationError("boom_ground 'surface' needs the ground under the sensors")
        return np.asarray(under_sensors, dtype=float).reshape(y.shape)
    zl = np.asarray(zgl, dtype=float).reshape(-1, 1)
    zr = np.asarray(zgr, dtype=float).reshape(-1, 1)
    if mode == 'level':
        return np.zeros_like(y)
    if mode == 'mean':
        return np.broadcast_to(0.5 * (zl + zr), y.shape)
    return 0.5 * (zl + zr) + (zl - zr) / track * y


def range_limited(heights: F, noise: F, sigma: float, lo: float, hi: float) -> tuple[F, F]:
    """Measured heights and the valid mask, from true heights (n, k). Out of range is coded as
    REP 117 (sensor_msgs/Range) says: +inf above `hi` (no echo), -inf below `lo` (too close);
    NaN (a sensor error) only passes through from a NaN true height."""
    meas = heights + sigma * noise
    valid = (meas >= lo) & (meas <= hi)
    return np.where(valid, meas, np.where(meas > hi, np.inf, np.where(meas < lo, -np.inf, np.nan))), valid
