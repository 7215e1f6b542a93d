"""CAN log files: replay frames (at recorded timing or as fast as possible) and log traffic.

Reading and writing are python-can's (``can.LogReader`` / ``can.Logger``), so every format
python-can knows works: Vector ``.asc`` and ``.blf``, candump ``.log``, PCAN ``.trc``, ``.csv``.
A rosbag2 bag (its directory, or its ``.mcap``/``.db3`` file) replays like a log too: the
frames the bridge published on ``can/rx`` (can_msgs/Frame, read with rosbags), in bag order.
No rclpy here.

A log never disappears silently: the readers of the text formats stop for good at the first
line they cannot parse, so the file is fed to them through a line counter that records the
line, skips it and starts the reader again where it was. Every line that gave no frame and
is not header or comment is listed as skipped; a binary (.blf) log that turns corrupt ends
there, named with the frame count. A log cut short is a loss too, named: a .blf smaller than
its header says (python-can's reader ends quietly there), a text log whose last line has no
line end, an .asc without its "End TriggerBlock". Frames out of time order by up to
REORDER_WINDOW_S are replayed sorted (noted); one older than a frame already replayed stops
the replay there, the rest counted as lost. `ReplayReport` holds all of it for the one-line
summary, and `losses()` the counts by name.
Stamps outside ROS time (int32 seconds from 1970, to 2038) are moved by whole seconds so the
first frame lands at `SHIFTED_ORIGIN_S`; relative timing stays exact.
"""
from __future__ import annotations

import bisect
import io
import math
import re
import sqlite3
import struct
import threading
import time
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import can

from boom_roll_bridge.errors import ReplayError
from boom_roll_bridge.raw_frames import FRAME_TYPE, RX_TOPIC, from_frame

LOG_SUFFIXES = ('.asc', '.blf', '.log', '.trc', '.csv')
BAG_SUFFIXES = ('.mcap', '.db3')  # a bag's storage file; a bag's directory works as well
ROS_TIME_END_S = 2**31  # builtin_interfaces/Time.sec is int32 (and rclpy refuses negative times)
# A log whose first frame is this close to 2038 (or past it, or before 1970) is shifted, so
# even a year-long log stays inside ROS time.
SHIFT_MARGIN_S = 366 * 86400
SHIFTED_ORIGIN_S = 1_000_000_000  # 2001-09-09T01:46:40Z: an obviously synthetic date
MAX_LISTED = 10  # line numbers named in a summary; the counts are complete
# Frames out of time order by at most this much log time are replayed sorted (several
# channels or writers in one log); one older than a frame already replayed stops the replay.
REORDER_WINDOW_S = 1.0
REORDER_MAX_FRAMES = 100_000  # and at most this many frames held for it (memory)
_COMPACT_AT = 4096  # frames handed on before the reorder buffer drops them
_ASC_BLOCK_BEGIN = re.compile(r'^\s*begin\s+triggerblock', re.IGNORECASE)
_ASC_BLOCK_END = re.compile(r'^\s*end\s+triggerblock', re.IGNORECASE)
_TEXT_READERS: dict[str, Any] = {'.asc': can.ASCReader, '.log': can.CanutilsLogReader,
                                 '.trc': can.TRCReader, '.csv': can.CSVReader}
# What python-can's readers raise on a file they cannot parse. Text: ValueError (int(),
# bytes.fromhex, a date, UnicodeDecodeError), IndexError (too few columns), KeyError (a TRC
# column or .asc type it does not know), TypeError, NotImplementedError (a TRC version), and
# ArithmeticError (a huge or NaN stamp). BLF adds BLFParseError, struct.error (a short
# object), zlib.error (a corrupt container) and MemoryError (an absurd object size).
_TEXT_ERRORS = (ValueError, IndexError, KeyError, TypeError, NotImplementedError, ArithmeticError,
                can.CanError)
_BLF_ERRORS = (*_TEXT_ERRORS, can.io.blf.BLFParseError, struct.error, zlib.error, OSError, MemoryError)
# A rosbag2 bag: rosbags' ReaderError / AnyReaderError / SerdeError (all Exception subclasses,
# imported only with the bag), sqlite3's errors of a corrupt .db3, OSError, and what a
# damaged CDR message or MCAP record gives its decoders (MemoryError: an absurd length).
_BAG_ERRORS: tuple[type[Exception], ...] = (sqlite3.Error, OSError, struct.error, zlib.error, ValueError,
                                            IndexError, KeyError, TypeError, ArithmeticError, MemoryError)


def bag_errors() -> tuple[type[Exception], ...]:
    """What reading a damaged rosbag2 bag raises: the above, with rosbags' own and its chunk
    decompressors' (zstd's ZstdError, lz4's RuntimeError) and its sqlite driver's (apsw)."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag2 import ReaderError
    from rosbags.rosbag2.storage_mcap import zstd
    from rosbags.rosbag2.storage_sqlite3 import apsw  # rosbags' own dependencies, as it loads them
    from rosbags.serde import SerdeError

    return (AnyReaderError, ReaderError, SerdeError, zstd.ZstdError, RuntimeError, apsw.Error, *_BAG_ERRORS)

# Lines of the text formats that carry no frame by design (header, comments, markers).
_BENIGN = {
    '.asc': re.compile(r'^\s*($|//|date\s|base\s|(no\s+)?internal\s+events|begin\s+triggerblock|'
                       r'end\s+triggerblock|\d+(\.\d+)?\s+start\s+of\s+measurement)', re.IGNORECASE),
    '.log': re.compile(r'^\s*$'),
    '.trc': re.compile(r'^\s*(;|$)'),
    '.csv': re.compile(r'^\s*($|timestamp,)'),
}


@dataclass
class ReplayReport:
    """What a replay read from its log. Written by the reading thread, read by anyone."""

    path: Path
    frames: int = 0  # frames handed on
    bad: list[tuple[str, str]] = field(default_factory=list)  # (where, why): line that raised
    skipped: list[int] = field(default_factory=list)  # line numbers that gave no frame
    truncated: str = ''  # a binary log that turned corrupt: where and why
    offset_s: int = 0  # subtracted from every stamp (0: the log's own time base)
    missing: int = 0  # frames a truncated binary log's header counts but the file lacks
    out_of_order: int = 0  # frames not replayed: stamped before one already replayed
    sorted_frames: int = 0  # frames out of time order within the window, replayed sorted
    notes: list[str] = field(default_factory=list)
    finished: bool = False

    def losses(self) -> dict[str, int]:
        """What did not reach the replay, by name: bad and skipped lines, a corrupt or
        truncated tail (1), frames out of time order."""
        return {'bad': len(self.bad), 'skipped': len(self.skipped),
                'truncated': int(bool(self.truncated)), 'missing': self.missing,
                'out_of_order': self.out_of_order}

    @property
    def lost(self) -> bool:
        """Something of the log could not be replayed (bad lines, a corrupt or truncated
        tail, frames out of time order beyond the reorder window)."""
        return bool(self.bad or self.truncated or self.out_of_order)

    def summary(self, decoded: int | None = None, unknown: int | None = None,
                undecodable: int | None = None) -> str:
        """One line: frames read (and, given the codec's counters, decoded/unknown/undecodable),
        bad and skipped lines with their numbers."""
        parts = [f'{self.frames} frames read']
        for name, value in (('decoded', decoded), ('unknown id', unknown),
                            ('undecodable', undecodable)):
            if value is not None:
                parts.append(f'{value} {name}')
        parts.append(f'{len(self.bad)} bad' + (' (' + '; '.join(
            f'{where}: {why}' for where, why in self.bad[:MAX_LISTED]) + _more(self.bad) + ')'
            if self.bad else ''))
        parts.append(f'{len(self.skipped)} skipped lines' + (' (' + ', '.join(
            str(n) for n in self.skipped[:MAX_LISTED]) + _more(self.skipped) + ')'
            if self.skipped else ''))
        if self.truncated:
            parts.append(f'log corrupt after that: {self.truncated}')
        if self.out_of_order:
            parts.append(f'{self.out_of_order} frames out of time order not replayed')
        if self.sorted_frames:
            parts.append(f'{self.sorted_frames} frames out of time order sorted')
        if self.offset_s:
            parts.append(f'stamps shifted by {-self.offset_s:+d} s')
        return f'replay {self.path}: ' + ', '.join(parts)


def _more(items: list[Any]) -> str:
    return f', ... {len(items) - MAX_LISTED} more' if len(items) > MAX_LISTED else ''


def _check_suffix(path: Path, or_bag: bool = False) -> None:
    if path.suffix.lower() not in LOG_SUFFIXES:
        bag = f', or a rosbag2 bag (directory, {", ".join(BAG_SUFFIXES)})' if or_bag else ''
        raise ReplayError(f'{path}: unsupported CAN log format {path.suffix!r}; use one of '
                          f'{", ".join(LOG_SUFFIXES)}{bag}')


def is_bag(path: Path) -> bool:
    """A rosbag2 bag to replay (a directory, or a .mcap/.db3 file), not a CAN log file."""
    return path.is_dir() or path.suffix.lower() in BAG_SUFFIXES


def _check_file(path: Path, topic: str = '') -> None:
    if is_bag(path):
        _check_bag(path, topic)
        return
    _check_suffix(path, or_bag=True)
    if not path.is_file():
        raise ReplayError(f'{path}: CAN log file not found')


class _Lines:
    """A text file as the reader's ``file``: counts lines, and lists each line that gave
    neither a frame nor an error and is not benign as skipped."""

    def __init__(self, file: TextIO, report: ReplayReport, benign: re.Pattern[str]) -> None:
        self._file, self._report, self._benign = file, report, benign
        self.lineno = 0
        self._text = ''
        self._settled = True
        self.pushed: list[str] = []  # lines handed out before the file's (a restart's header)
        self.last_line = ''  # the file's last line read, as read (with its line end, if any)
        self.blocks_open = 0  # .asc: Begin TriggerBlock lines not yet ended

    def __iter__(self) -> _Lines:
        return self

    def __next__(self) -> str:
        if self.pushed:
            return self.pushed.pop()
        self.settle()
        line = self._file.readline()
        if not line:
            raise StopIteration
        self.lineno += 1
        self._text, self._settled, self.last_line = line, False, line
        if _ASC_BLOCK_BEGIN.match(line):
            self.blocks_open += 1
        elif _ASC_BLOCK_END.match(line):
            self.blocks_open = max(0, self.blocks_open - 1)
        return line

    # python-can before 4.6 (Ubuntu 24.04 ships 4.3.1) takes an object for an open file only
    # when it has both read and write, and otherwise open()s it as a path; its readers only
    # iterate over it, so these two are never called.
    def read(self, size: int = -1) -> str:
        raise io.UnsupportedOperation('a CAN log is read line by line')

    def write(self, text: str) -> int:
        raise io.UnsupportedOperation('a CAN log being replayed is read-only')

    def used(self) -> None:
        """The current line gave a frame or an error: not a skipped line."""
        self._settled = True

    def settle(self) -> None:
        if not self._settled:
            self._settled = True
            if not self._benign.match(self._text):
                self._report.skipped.append(self.lineno)

    def close(self) -> None:
        self._file.close()


def _text_frames(path: Path, report: ReplayReport) -> Iterator[tuple[str, can.Message]]:
    suffix = path.suffix.lower()
    try:
        file = path.open('r', encoding='utf-8', errors='replace', newline=None)
    except OSError as exc:
        raise ReplayError(f'{path}: cannot open CAN log: {exc.strerror or exc}') from exc
    lines = _Lines(file, report, _BENIGN[suffix])
    try:
        # .asc stores times relative to a "date" header; absolute ones are what a ROS stamp needs.
        kwargs = {'relative_timestamp': False} if suffix == '.asc' else {}
        reader = _TEXT_READERS[suffix](lines, **kwargs)
    except _TEXT_ERRORS as exc:
        lines.close()
        raise ReplayError(f'{path}: cannot open CAN log: {exc}') from exc
    try:
        while True:
            at = lines.lineno
            try:
                for msg in reader:
                    lines.used()
                    yield f'line {lines.lineno}', msg
                lines.settle()
                _check_text_end(lines, suffix, report)
                return
            except _TEXT_ERRORS as exc:  # the reader is done for: note the line, start it again
                lines.used()
                report.bad.append((f'line {lines.lineno}', _reason(exc)))
                if lines.lineno == at:
                    return  # failed without reading a line: nothing more to get
                # Header state (base, start time, columns) is kept on the reader; only the
                # header scan must not run again (it would eat data lines).
                reader._extract_header = lambda: None  # type: ignore[method-assign]
                if suffix == '.csv':
                    lines.pushed.append('header\n')  # CSVReader skips one header line per run
    finally:
        lines.close()


def _check_text_end(lines: _Lines, suffix: str, report: ReplayReport) -> None:
    """A text log cut short (``head -c``, a copy that stopped) ends mid-line, or, for .asc,
    inside its trigger block: that is a loss, named."""
    if lines.last_line and not lines.last_line.endswith(('\n', '\r')):
        report.truncated = (f'line {lines.lineno} has no line end: the log ends mid-line '
                            '(cut short)')
    elif suffix == '.asc' and lines.blocks_open:
        report.truncated = (f'no "End TriggerBlock" after line {lines.lineno}: the log ends '
                            'mid-block (cut short)')


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0][:80] if str(exc).strip() else ''
    return f'{type(exc).__name__}: {text}' if text else type(exc).__name__


def _blf_frames(path: Path, report: ReplayReport) -> Iterator[tuple[str, can.Message]]:
    try:
        reader = can.BLFReader(str(path))
    except _BLF_ERRORS as exc:
        raise ReplayError(f'{path}: cannot open CAN log: {_reason(exc)}') from exc
    n = 0
    try:
        for msg in reader:
            n += 1
            yield f'frame {n}', msg
        _check_blf_end(path, reader, n, report)
    except _BLF_ERRORS as exc:  # binary: no line to resume at; the rest of the file is lost
        report.truncated = f'after frame {n}: {_reason(exc)}'
        report.missing = max(int(getattr(reader, 'object_count', 0)) - n, 0)
    finally:
        reader.stop()


def _check_blf_end(path: Path, reader: Any, n: int, report: ReplayReport) -> None:
    """python-can's BLFReader ends quietly in a container cut short (``head -c``): the file
    header's size and object count say what the file should have held."""
    size, expected = path.stat().st_size, int(getattr(reader, 'file_size', 0) or 0)
    if expected > size:
        report.missing = max(int(getattr(reader, 'object_count', 0) or 0) - n, 0)
        report.truncated = (f'after frame {n}: the file is {size} of the {expected} bytes its '
                            f'header gives, the log ends mid-block (cut short; {report.missing} '
                            'frames of its header\'s count missing)')


def _open_bag(path: Path) -> Any:
    """An open rosbags AnyReader of `path`; ReplayError names the bag."""
    from rosbags.highlevel import AnyReader

    if path.is_dir() and not (path / 'metadata.yaml').is_file():
        raise ReplayError(f'{path}: neither a CAN log file nor a rosbag2 bag (a directory '
                          'without metadata.yaml)')
    if not path.exists():
        raise ReplayError(f'{path}: rosbag2 bag not found')
    try:
        reader = AnyReader([path], default_typestore=_frame_typestore())
        reader.open()
    except bag_errors() as exc:
        raise ReplayError(f'{path}: cannot open rosbag2 bag: {_reason(exc)}') from None
    return reader


def _frame_typestore() -> Any:
    """Jazzy's types plus can_msgs/Frame, for a bag that stores no definitions of its own."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    # The field list of can_msgs/Frame (ros2_socketcan's type): the bridge depends on can_msgs.
    try:
        from ament_index_python.packages import get_package_share_directory

        text = (Path(get_package_share_directory('can_msgs')) / 'msg' / 'Frame.msg').read_text()
    except (ImportError, LookupError, OSError):  # not installed (PackageNotFoundError is a
        # KeyError): a bag without definitions then fails to decode, named
        return store
    store.register(get_types_from_msg(text, FRAME_TYPE))
    return store


def bag_raw_topics(topics: dict[str, str]) -> list[str]:
    """Of a bag's topics (name -> type), those the bridge's raw received frames are on:
    ``can/rx`` under any namespace."""
    return sorted(t for t in topics if t == f'/{RX_TOPIC}' or t.endswith(f'/{RX_TOPIC}'))


def _bag_topic(path: Path, reader: Any, topic: str = '') -> str:
    """The topic of the open bag whose frames to replay (``topic``, or the bag's one can/rx
    topic); ReplayError names the bag and the topic looked for."""
    topics = {c.topic: c.msgtype for c in reader.connections}
    if topic:
        wanted = [topic] if topic in topics else []
    else:
        wanted = bag_raw_topics(topics)
    if not wanted:
        have = ', '.join(f'{t} [{m}]' for t, m in sorted(topics.items())) or 'no topics'
        raise ReplayError(f'bag {path}: no raw CAN frames to replay: no topic '
                          f'{topic or RX_TOPIC + " (any namespace)"} of type {FRAME_TYPE} (the '
                          f'bag has {have}); record the bridge with publish_raw_frames true')
    if len(wanted) > 1:
        raise ReplayError(f'bag {path}: {len(wanted)} raw-frame topics ({", ".join(wanted)}): '
                          'name one with the bridge parameter replay_topic')
    if topics[wanted[0]] != FRAME_TYPE:
        raise ReplayError(f'bag {path}: topic {wanted[0]} is {topics[wanted[0]]}, not {FRAME_TYPE}')
    return wanted[0]


def _check_bag(path: Path, topic: str = '') -> None:
    reader = _open_bag(path)
    try:
        _bag_topic(path, reader, topic)
    finally:
        reader.close()


def _bag_frames(path: Path, report: ReplayReport, topic: str = '') -> Iterator[tuple[str, can.Message]]:
    """The frames of the bag's raw-frame topic in bag order; a message that does not decode
    or is no CAN 2.0 frame is listed as bad and skipped, a corrupt storage file ends there."""
    reader = _open_bag(path)
    n = 0
    errors = bag_errors()
    try:
        topic = _bag_topic(path, reader, topic)
        connections = [c for c in reader.connections if c.topic == topic]
        try:
            for connection, _, raw in reader.messages(connections=connections):
                n += 1
                where = f'{topic} message {n}'
                try:
                    frame = from_frame(reader.deserialize(raw, connection.msgtype))
                except errors as exc:  # a bad CDR message; no CAN 2.0 frame (FrameError)
                    report.bad.append((where, _reason(exc)))
                    continue
                yield where, frame
        except errors as exc:  # a corrupt chunk or page: nothing after it can be read
            report.truncated = f'after {topic} message {n}: {_reason(exc)}'
    finally:
        reader.close()


def read_log(path: str | Path, report: ReplayReport | None = None, *,
             topic: str = '') -> Iterator[can.Message]:
    """Frames of a log file (or of a bag's raw-frame topic: `topic`, default its can/rx) in
    time order (see _in_time_order), on a valid ROS time base (see the module doc).

    ReplayError (naming the file) only when the file cannot be read at all; everything else
    (bad lines, skipped lines, a corrupt or cut-short tail, frames out of time order, a
    shifted time base) goes into ``report``.
    """
    path = Path(path)
    report = report if report is not None else ReplayReport(path)
    if is_bag(path):  # checked as it is opened
        source: Iterator[tuple[str, can.Message]] = _bag_frames(path, report, topic)
    else:
        _check_file(path)
        source = (_blf_frames if path.suffix.lower() == '.blf' else _text_frames)(path, report)
    try:
        for msg in _in_time_order(_on_ros_time(source, path, report), path, report):
            report.frames += 1
            yield msg
    finally:
        report.finished = True


def _on_ros_time(source: Iterator[tuple[str, can.Message]], path: Path,
                 report: ReplayReport) -> Iterator[can.Message]:
    """The frames whose stamps are times, moved onto ROS time when the log is outside it."""
    shift: int | None = None
    for where, msg in source:
        t = msg.timestamp
        if not math.isfinite(t):
            report.bad.append((where, f'timestamp {t!r} is not a time'))
            continue
        if shift is None:
            shift = 0
            if not 0 <= t < ROS_TIME_END_S - SHIFT_MARGIN_S:
                shift = math.floor(t) - SHIFTED_ORIGIN_S
                report.offset_s = shift
                report.notes.append(
                    f'replay {path}: stamps from {t:.6f} s are outside ROS time (int32 s, '
                    f'1970-2038): shifted by {-shift:+d} s, first frame at {t - shift:.6f} s, '
                    'relative timing unchanged')
        # Whole seconds off a float of larger magnitude: exact, so frame gaps stay exact.
        t -= shift
        if not 0 <= t < ROS_TIME_END_S:
            report.bad.append((where, f'timestamp {msg.timestamp:.6f} s outside ROS time'))
            continue
        msg.timestamp = t
        yield msg


def _in_time_order(frames: Iterator[can.Message], path: Path, report: ReplayReport,
                   window_s: float = REORDER_WINDOW_S) -> Iterator[can.Message]:
    """The frames in time order: those out of order by at most ``window_s`` of log time (and
    REORDER_MAX_FRAMES frames) are sorted (counted, noted); the first one older than a frame
    already handed on stops the replay there (it and every later frame counted as out of
    order, noted). Equal stamps keep their file order. The frames held back are a list sorted
    by (time, file position) from `head` on: one in order appended, one out of order inserted."""
    held: list[tuple[float, int, can.Message]] = []
    head = 0
    newest = handed = -math.inf
    back = 0.0
    for seq, msg in enumerate(frames):
        t = msg.timestamp
        if report.out_of_order or t < handed:
            if not report.out_of_order:  # what was read before it still goes out, in order
                yield from [m for _, _, m in held[head:]]
                held, head = [], 0
                report.notes.append(
                    f'replay {path}: a frame at {t:.6f} s comes after one at {handed:.6f} s '
                    f'already replayed (more than {window_s:g} s out of time order): the '
                    'replay stops there; the frames from there on are counted as lost')
            report.out_of_order += 1
            continue
        if t >= newest:
            newest = t
            held.append((t, seq, msg))
        else:
            report.sorted_frames += 1
            back = max(back, newest - t)
            bisect.insort(held, (t, seq, msg), lo=head)
        limit = newest - window_s
        while head < len(held) and (held[head][0] <= limit or len(held) - head > REORDER_MAX_FRAMES):
            handed = held[head][0]
            yield held[head][2]
            head += 1
        if head >= _COMPACT_AT:
            held, head = held[head:], 0
    yield from [m for _, _, m in held[head:]]
    if report.sorted_frames:
        report.notes.append(f'replay {path}: {report.sorted_frames} frames out of time order by '
                            f'up to {back:.6f} s: replayed sorted')


def probe(path: str | Path, topic: str = '') -> None:
    """ReplayError now, naming the file, when it cannot be read at all (not a log of its
    format, a bag without the topic), instead of later from the replay thread. Reads up to
    the first frame."""
    frames = read_log(path, ReplayReport(Path(path)), topic=topic)
    try:
        next(frames, None)
    finally:
        frames.close()


def paced(frames: Iterator[can.Message], rate: float, *,
          clock: Callable[[], float] = time.monotonic,
          wait: Callable[[float], object] = time.sleep) -> Iterator[can.Message]:
    """Yield each frame when it is due: at ``(t - t_first) / rate`` after the first frame.

    ``rate`` 1.0 is recorded timing, 2.0 twice as fast; 0 yields as fast as possible.
    ``clock``/``wait`` are arguments so tests can run on a fake clock.
    """
    if not rate >= 0 or not math.isfinite(rate):
        raise ValueError(f'replay rate must be a finite number >= 0 (0 = as fast as possible), got {rate}')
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
    """A thread that feeds the frames of a log file (or bag) to ``sink`` at the given rate.

    ``sink`` may block (a full queue: a file can wait, unlike a bus); ``stop()`` ends the
    thread promptly. ``report`` says what was read; ``error`` holds a ReplayError if the file
    turned out unreadable.
    """

    def __init__(self, path: str | Path, rate: float, sink: Callable[[can.Message], None], *,
                 on_done: Callable[[], None] | None = None, topic: str = '') -> None:
        self.path, self.topic = Path(path), topic
        _check_file(self.path, topic)
        if not rate >= 0 or not math.isfinite(rate):
            raise ReplayError(f'{self.path}: replay rate must be a finite number >= 0, got {rate}')
        self.rate, self._sink, self._on_done = rate, sink, on_done
        self._stop = threading.Event()
        self.frames = 0
        self.report = ReplayReport(self.path)
        self.error: ReplayError | None = None
        self.done = False
        self._thread = threading.Thread(target=self._run, name=f'replay {self.path.name}',
                                        daemon=True)

    @property
    def started(self) -> bool:
        return self._thread.is_alive() or self.done

    def start(self) -> None:
        self._thread.start()

    def frames_of_log(self) -> Iterator[can.Message]:
        """The log's frames for a caller that paces them itself (lock-step), into ``report``."""
        return read_log(self.path, self.report, topic=self.topic)

    def _run(self) -> None:
        try:
            for msg in paced(self.frames_of_log(), self.rate, wait=self._stop.wait):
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
    except (OSError, ValueError, ImportError) as exc:  # unwritable; a suffix without a writer
        raise ReplayError(f'{path}: cannot open CAN log for writing: {exc}') from exc
