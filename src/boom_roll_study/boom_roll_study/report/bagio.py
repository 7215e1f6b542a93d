"""Bags in and out, through rosbags (no rclpy): a bag -> RunSeries with the project's
SeriesBuilder, and a RunSeries -> bag (simulated runs made readable by `report`).

The typestore comes from the installed .msg files (boom_roll_recorder.typestore), so a
bag is read with the interfaces this machine was built with.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from boom_roll_common.guard import converted
from boom_roll_common.stamps import seconds_to_ns, split_ns
from boom_roll_sim.metrics import RunSeries
from boom_roll_sim.series_io import SERIES_TOPICS, SeriesBuilder
from boom_roll_study.report.errors import BagReadError, ReportError

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

# Stamps above this are wall-clock (a field bag); below, sim time with t = 0 the event start.
EPOCH_THRESHOLD_S = 1e6
TIME_FIELDS = ('chassis_t', 'boom_t', 'heights_t', 'command_t', 'truth_t')


@dataclass(frozen=True)
class BagRun:
    """One bag's streams. `origin` (s) was subtracted from every stamp; `counts` are messages
    per topic read; `ignored` counts messages the builder could not use."""

    path: Path
    series: RunSeries
    origin: float
    counts: dict[str, int]
    ignored: int

    @property
    def name(self) -> str:
        return self.path.name


_TYPES: Typestore | None = None


def project_typestore() -> Typestore:
    """The typestore of the installed interfaces (built once per process)."""
    global _TYPES
    if _TYPES is None:
        from boom_roll_recorder.typestore import MessageTypes

        _TYPES = MessageTypes().typestore
    return _TYPES


def shift_series(s: RunSeries, origin: float) -> RunSeries:
    """`s` with `origin` (s) subtracted from every time array."""
    if origin == 0.0:
        return s
    changes = {f: getattr(s, f) - origin for f in TIME_FIELDS if getattr(s, f) is not None}
    return dataclasses.replace(s, **changes)


def first_stamp(s: RunSeries) -> float:
    """The earliest stamp of the sensor streams (NaN when there are none)."""
    firsts = [float(a[0]) for a in (s.chassis_t, s.boom_t, s.heights_t) if a.size]
    return min(firsts) if firsts else math.nan


def read_bag(path: str | Path, time_origin: str = 'auto') -> BagRun:
    """Read the series topics of a rosbag2 bag (a directory, or its .mcap/.db3 file).

    time_origin: 'auto' (wall-clock stamps -> seconds from the first sensor sample; sim-time
    stamps kept, so t = 0 stays the scenario's event start), 'first' (always from the first
    sensor sample) or 'stamp' (stamps as recorded). Raises BagReadError naming the bag."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    p = Path(path)
    if time_origin not in ('auto', 'first', 'stamp'):
        raise BagReadError(f'time_origin = {time_origin!r} must be auto, first or stamp')
    if not p.exists():
        raise BagReadError(f'bag {p}: does not exist')
    builder = SeriesBuilder()
    counts: dict[str, int] = {}
    # A corrupt chunk or record: the MCAP/sqlite parsers raise ReaderError, OverflowError,
    # UnicodeDecodeError, MemoryError (an absurd length), ... Every one names the bag here.
    with converted(lambda e: BagReadError(f'bag {p}: corrupt, cannot read it: {type(e).__name__}: '
                                          f'{str(e)[:200] or "(no detail)"}'), keep=(BagReadError,)):
        _read_series(p, builder, counts, AnyReader, AnyReaderError)
    if builder.empty:
        raise BagReadError(f'bag {p}: no /chassis/state, /boom/state or /boom/heights messages')
    series = builder.series()
    t_first = first_stamp(series)
    origin = 0.0
    if time_origin == 'first' or (time_origin == 'auto' and t_first > EPOCH_THRESHOLD_S):
        origin = t_first
    return BagRun(path=p, series=shift_series(series, origin), origin=origin, counts=counts,
                  ignored=builder.ignored)


def _read_series(p: Path, builder: SeriesBuilder, counts: dict[str, int], any_reader: Any,
                 any_reader_error: type[Exception]) -> None:
    """Feed the bag's series topics to `builder`, counting them; BagReadError names the bag."""
    try:
        with any_reader([p], default_typestore=project_typestore()) as reader:
            conns = [c for c in reader.connections if c.topic in SERIES_TOPICS]
            if not conns:
                have = sorted({c.topic for c in reader.connections})
                raise BagReadError(f'bag {p}: none of the topics {", ".join(SERIES_TOPICS)} '
                                   f'(has {", ".join(have) or "no topics"})')
            for conn, _, raw in reader.messages(connections=conns):
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except any_reader_error as e:  # a bad CDR buffer (rosbags' SerdeError, converted)
                    raise BagReadError(f'bag {p}: topic {conn.topic} ({conn.msgtype}): cannot '
                                       f'decode a message: {e}') from None
                builder.add(conn.topic, msg)
                counts[conn.topic] = counts.get(conn.topic, 0) + 1
    except any_reader_error as e:
        raise BagReadError(f'bag {p}: cannot open: {e}') from None
    except FileNotFoundError as e:  # a directory without metadata.yaml, or a non-bag file
        raise BagReadError(f'bag {p}: not a rosbag2 bag ({e})') from None


def check_sensor(sensor: str, runs: Iterable[BagRun]) -> None:
    """The height sensor asked for is one every bag has (ReportError naming the allowed ones)."""
    for r in runs:
        names = r.series.height_names
        if sensor not in names:
            raise ReportError(f'--sensor {sensor!r}: not a height sensor of bag {r.path}; allowed: '
                              f'{", ".join(names) or "none (no /boom/heights)"}')


def _stamp(msg_cls: Any, t: float) -> Any:
    sec, nanosec = split_ns(seconds_to_ns(t))
    return msg_cls(sec=sec, nanosec=nanosec)


def write_series_bag(path: str | Path, s: RunSeries, storage: str = 'mcap',
                     positions: np.ndarray | None = None) -> Path:
    """Write `s` as /chassis/state, /boom/state, /boom/heights, /damper/command (and
    /sim/truth when it has truth) into a new bag at `path` (must not exist). Stamps are the
    series' times; NaN heights become valid = false, as the bridge publishes them."""
    from rosbags.rosbag2 import Writer, WriterError
    from rosbags.rosbag2.enums import StoragePlugin

    ts = project_typestore()
    p = Path(path)
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    T = ts.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    k = len(s.height_names)
    pos = np.zeros(k) if positions is None else np.asarray(positions, dtype=float)

    def header(t: float) -> Any:
        return Header(stamp=_stamp(Time, t), frame_id='')

    def num(x: Any) -> float:
        return float(x)

    rows: list[tuple[float, str, Any]] = []
    CS = T['boom_roll_msgs/msg/ChassisState']
    for t, r, rr in zip(s.chassis_t, s.chassis_roll, s.chassis_roll_rate, strict=True):
        rows.append((t, '/chassis/state', CS(header=header(t), roll=num(r), roll_rate=num(rr),
                                               pitch=0.0, yaw_rate=0.0, speed=0.0, source=1,
                                               valid=bool(np.isfinite(r)))))
    BS = T['boom_roll_msgs/msg/BoomState']
    for t, r, rr, xl, xr in zip(s.boom_t, s.boom_roll, s.boom_roll_rate,
                                s.left_cylinder_extension, s.right_cylinder_extension, strict=True):
        rows.append((t, '/boom/state', BS(
            header=header(t), roll=num(r), roll_rate=num(rr), left_cylinder_extension=num(xl),
            left_cylinder_rate=math.nan, right_cylinder_extension=num(xr),
            right_cylinder_rate=math.nan, roll_valid=bool(np.isfinite(r)),
            cylinders_valid=bool(np.isfinite(xl) and np.isfinite(xr)))))
    BH = T['boom_roll_msgs/msg/BoomHeights']
    for t, h in zip(s.heights_t, s.heights, strict=True):
        h = np.asarray(h, dtype=float).reshape(k)
        rows.append((t, '/boom/heights', BH(
            header=header(t), names=list(s.height_names), positions=pos.copy(), heights=h.copy(),
            valid=np.isfinite(h), target_height=float(s.target_height))))
    DC = T['boom_roll_msgs/msg/DamperCommand']
    for t, c, m in zip(s.command_t, s.current, s.mode, strict=True):
        rows.append((t, '/damper/command', DC(header=header(t), currents=np.full(4, float(c)),
                                                damping_rate=math.nan, mode=int(m), trigger='')))
    if s.truth_t is not None and s.truth_chassis_roll is not None:
        ST = T['boom_roll_msgs/msg/SimTruth']
        th = s.truth_heights if s.truth_heights is not None else np.zeros((len(s.truth_t), k))
        for i, t in enumerate(s.truth_t):
            cr, br = float(s.truth_chassis_roll[i]), float(s.truth_boom_roll[i])  # type: ignore[index]
            rows.append((t, '/sim/truth', ST(
                header=header(t), chassis_roll=cr, chassis_roll_rate=math.nan, boom_roll=br,
                boom_roll_rate=math.nan, boom_angle_to_ground=cr + br,
                boom_rate_to_ground=math.nan, sensor_names=list(s.height_names),
                heights=np.asarray(th[i], dtype=float), target_height=float(s.target_height),
                left_wing_angle=0.0, right_wing_angle=0.0, left_cylinder_extension=0.0,
                right_cylinder_extension=0.0, damper_current=0.0, damping_rate=0.0,
                damper_force=0.0, roll_stop_torque=0.0, ground_left_wheel=0.0,
                ground_right_wheel=0.0)))
    rows.sort(key=lambda r: r[0])
    types = {'/chassis/state': 'boom_roll_msgs/msg/ChassisState',
             '/boom/state': 'boom_roll_msgs/msg/BoomState',
             '/boom/heights': 'boom_roll_msgs/msg/BoomHeights',
             '/damper/command': 'boom_roll_msgs/msg/DamperCommand',
             '/sim/truth': 'boom_roll_msgs/msg/SimTruth'}
    try:
        with Writer(p, version=9, storage_plugin=plugin) as w:
            conns = {topic: w.add_connection(topic, mt, typestore=ts)
                     for topic, mt in types.items() if any(r[1] == topic for r in rows)}
            for t, topic, msg in rows:
                w.write(conns[topic], seconds_to_ns(t),
                        ts.serialize_cdr(msg, types[topic]))
    except (WriterError, OSError) as e:
        raise BagReadError(f'bag {p}: cannot write: {e}') from None
    return p
