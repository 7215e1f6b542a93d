"""Compact storage for the samples of a run: numbers in numpy blocks instead of one Python
object per message (an hour of the bench's topics held as tuples and lists took ~200 MB).

`Columns` holds fixed-width rows; `HoldSamples` holds of an angle stream only the samples that
the metrics' 10 Hz zero-order hold (metrics.resample_hold on the LOG_PERIOD grid) reads.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_sim.metrics import HOLD_TOLERANCE_S, LOG_PERIOD

F = npt.NDArray[np.float64]
BLOCK_ROWS = 8192


class Columns:
    """Rows of `width` numbers of one dtype, in blocks of `block_rows` rows: memory grows a
    block at a time and is width * itemsize bytes a row, plus one block not yet full."""

    def __init__(self, width: int, dtype: npt.DTypeLike = np.float64,
                 block_rows: int | None = None) -> None:
        block_rows = BLOCK_ROWS if block_rows is None else block_rows
        if width < 0 or block_rows < 1:
            raise ValueError(f'Columns(width={width}, block_rows={block_rows}): width must be '
                             '>= 0 and block_rows >= 1')
        self.width = width
        self.block_rows = block_rows
        self._dtype = np.dtype(dtype)
        self._full: list[npt.NDArray[Any]] = []
        self._block = np.empty((block_rows, width), self._dtype)
        self._n = 0  # rows used in _block

    def append(self, row: object) -> None:
        if self._n == self.block_rows:
            self._full.append(self._block)
            self._block = np.empty((self.block_rows, self.width), self._dtype)
            self._n = 0
        self._block[self._n] = row
        self._n += 1

    def __len__(self) -> int:
        return len(self._full) * self.block_rows + self._n

    @property
    def nbytes(self) -> int:
        """Bytes of the blocks (the full ones and the one being filled)."""
        return (len(self._full) + 1) * self._block.nbytes

    def array(self) -> npt.NDArray[Any]:
        """The rows so far, (n, width), a new array."""
        return np.concatenate([*self._full, self._block[:self._n]])


def hold_instant(t: float) -> int:
    """The first k whose log instant k * LOG_PERIOD sees a sample stamped t in
    metrics.resample_hold (t <= k * LOG_PERIOD + HOLD_TOLERANCE_S, in the same float steps
    as that grid); it sees it at every later instant too."""
    k = math.ceil((t - HOLD_TOLERANCE_S) / LOG_PERIOD)
    while (k - 1) * LOG_PERIOD + HOLD_TOLERANCE_S >= t:
        k -= 1
    while k * LOG_PERIOD + HOLD_TOLERANCE_S < t:
        k += 1
    return k


class HoldSamples:
    """Of a stream (t, x), only what a zero-order hold on the LOG_PERIOD grid reads: for each
    log instant the latest sample stamped before it (a tie: the one added last, as a stable
    sort by time gives). resample_hold of the kept samples equals resample_hold of them all at
    every grid instant, and the last sample is always kept; a 100 Hz stream shrinks tenfold.
    Samples may come in any order. Samples stamped after `until` are dropped but for the
    latest one: resample_hold of the rest is the same up to `until`, and its grid ends where
    it ended."""

    def __init__(self, until: float = math.inf) -> None:
        self.until = until
        self._beyond: tuple[float, float] | None = None  # the latest sample after `until`
        self._kept = Columns(2)
        self._instant: int | None = None  # the instant of the newest one, still replaceable
        self._t = self._x = math.nan
        self._late: dict[int, tuple[float, float]] = {}  # instants already passed (rare)

    def add(self, t: float, x: float) -> None:
        if t > self.until:
            if self._beyond is None or t >= self._beyond[0]:
                self._beyond = (t, x)
            return
        k = hold_instant(t)
        if self._instant is None or k > self._instant:
            if self._instant is not None:
                self._kept.append((self._t, self._x))
            self._instant, self._t, self._x = k, t, x
        elif k == self._instant:
            if t >= self._t:
                self._t, self._x = t, x
        else:  # a sample older than the newest instant: it arrived after every kept one
            held = self._late.get(k)
            if held is None or t >= held[0]:
                self._late[k] = (t, x)

    def __len__(self) -> int:
        """Samples stored (late ones counted apart: arrays() may give fewer)."""
        return (len(self._kept) + (self._instant is not None) + len(self._late)
                + (self._beyond is not None))

    @property
    def nbytes(self) -> int:
        return self._kept.nbytes + 64 * len(self._late)

    def arrays(self) -> tuple[F, F]:
        """(t, x) of the kept samples, in time order."""
        rows = self._kept.array()
        if self._instant is not None:
            rows = np.vstack([rows, [[self._t, self._x]]])
        if self._late:
            by_instant = {hold_instant(float(t)): (float(t), float(x)) for t, x in rows}
            for k, (t, x) in self._late.items():
                if k not in by_instant or t >= by_instant[k][0]:
                    by_instant[k] = (t, x)
            rows = np.array([by_instant[k] for k in sorted(by_instant)], dtype=float).reshape(-1, 2)
        if self._beyond is not None:
            rows = np.vstack([rows, [self._beyond]])
        return rows[:, 0].copy(), rows[:, 1].copy()
