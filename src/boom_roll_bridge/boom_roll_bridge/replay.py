"""CAN log files: replay frames (at recorded timing or as fast as possible) and log traffic.

Reading and writing are python-can's (``can.LogReader`` / ``can.Logger``), so every format
python-can knows works: Vector ``.asc`` and ``.blf``, candump ``.log``, PCAN ``.trc``, ``.csv``.
No rclpy here.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Callable, Iterator

import can

from boom_roll_bridge.errors import ReplayError

LOG_SUFFIXES = ('.asc', '.blf', '.log', '.trc', '.csv')


def _check_suffix(path: Path) -> None:
    if path.suffix.lower() not in LOG_SUFFIXES:
        raise ReplayError(f'{path}: unsupported CAN log format {path.suffix!r}; use one of '
                          f'{", ".join(LOG_SUFFIXES)}')


def read_log(path: str | Path) -> Iterator[can.Message]:
    """Frames of a log file in file order, timestamps as recorded; ReplayError names the file."""
    path = Path(path)
    _check_suffix(path)
    if not path.is_file():
        raise ReplayError(f'{path}: CAN log file not found')
    # .asc stores times relative to a "date" header; absolute ones are what a ROS stamp needs.
    kwargs = {'relative_timestamp': False} if path.suffix.lower() == '.asc' else {}
    try:
        reader = can.LogReader(str(path), **kwargs)
    except Exception as exc:
        raise ReplayError(f'{path}: cannot open CAN log: {exc}') from exc
    try:
        for msg in reader:
            yield msg
    except Exception as exc:  # readers raise ValueError/struct.error on a corrupt line
        raise ReplayError(f'{path}: corrupt CAN log: {exc}') from exc
    finally:
        reader.stop()


def paced(frames: Iterator[can.Message], rate: float, *,
          clock: Callable[[], float] = time.monotonic,
          wait: Callable[[float], object] = time.sleep) -> Iterator[can.Message]:
    """Yield each frame when it is due: at ``(t - t_first) / rate`` after the first frame.

    ``rate`` 1.0 is recorded timing, 2.0 twice as fast; 0 yields as fast as possible.
    ``clock``/``wait`` are arguments so tests can run on a fake clock.
    """
    if rate < 0:
        raise ValueError(f'replay rate must be >= 0 (0 = as fast as possible), got {rate}')
    start = first = None
    for msg in frames:
        if rate > 0:
            if start is None:
                start, first = clock(), msg.timestamp
            else:
                delay = start + (msg.timestamp - first) / rate - clock()
                if delay > 0:
                    wait(delay)
        yield msg


class ReplaySource:
    """A thread that feeds the frames of a log file to ``sink`` at the given rate.

    ``sink`` may block (a full queue: a file can wait, unlike a bus); ``stop()`` ends the
    thread promptly. ``error`` holds a ReplayError if the file turned out unreadable.
    """

    def __init__(self, path: str | Path, rate: float, sink: Callable[[can.Message], None], *,
                 on_done: Callable[[], None] | None = None) -> None:
        self.path = Path(path)
        _check_suffix(self.path)
        if not self.path.is_file():
            raise ReplayError(f'{self.path}: CAN log file not found')
        if rate < 0:
            raise ReplayError(f'{self.path}: replay rate must be >= 0, got {rate}')
        self.rate, self._sink, self._on_done = rate, sink, on_done
        self._stop = threading.Event()
        self.frames = 0
        self.error: ReplayError | None = None
        self.done = False
        self._thread = threading.Thread(target=self._run, name=f'replay {self.path.name}',
                                        daemon=True)

    @property
    def started(self) -> bool:
        return self._thread.is_alive() or self.done

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        try:
            for msg in paced(read_log(self.path), self.rate, wait=self._stop.wait):
                if self._stop.is_set():
                    break
                self._sink(msg)
                self.frames += 1
        except ReplayError as exc:
            self.error = exc
        finally:
            self.done = True
            if self._on_done is not None:
                self._on_done()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)


def open_log_writer(path: str | Path) -> can.Listener:
    """A python-can Logger for ``path`` (format from the suffix); ReplayError names the file."""
    path = Path(path)
    _check_suffix(path)
    try:
        return can.Logger(str(path))
    except Exception as exc:
        raise ReplayError(f'{path}: cannot open CAN log for writing: {exc}') from exc
