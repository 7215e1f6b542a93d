"""The bridge mapping file (config/bridge.yaml): DBC signals -> sample fields, with units.

A user with another sprayer's DBC edits this file, not code. ``load_bridge_config`` parses the
YAML, loads the DBC it names and checks every reference against it, so a bad file is refused at
start with the file, message and signal named (``BridgeConfigError``). No rclpy here.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_bridge.j1939 import J1939Config
from boom_roll_common.samples import ChassisSource

if TYPE_CHECKING:
    import cantools.database

# Factor from the unit a DBC signal is scaled in to the SI unit of the sample field.
UNIT_TO_SI: dict[str, float] = {
    'rad': 1.0,
    'deg': math.pi / 180.0,
    'rad/s': 1.0,
    'deg/s': math.pi / 180.0,
    'm': 1.0,
    'cm': 0.01,
    'mm': 0.001,
    'm/s': 1.0,
    'mm/s': 0.001,
    'km/h': 1.0 / 3.6,
    'A': 1.0,
    'mA': 0.001,
}

CHASSIS_FIELDS = ('roll', 'roll_rate', 'pitch', 'yaw_rate', 'speed')
CHASSIS_FLAGS = ('valid',)
BOOM_FIELDS = (
    'roll', 'roll_rate', 'left_cylinder_extension', 'left_cylinder_rate',
    'right_cylinder_extension', 'right_cylinder_rate',
)
BOOM_FLAGS = ('roll_valid', 'cylinders_valid')
CHECKSUM_ALGORITHMS = ('crc8_sae_j1850', 'sum8')
N_DAMPERS = 4


@dataclass(frozen=True)
class SignalRef:
    """One DBC signal feeding one sample field: SI value = sign * to_si * (DBC-scaled value)."""

    message: str
    signal: str
    unit: str
    to_si: float
    sign: float = 1.0


@dataclass(frozen=True)
class SampleSpec:
    """How one sample type (chassis or boom) is assembled from DBC signals."""

    publish_on: str  # message whose arrival completes and publishes a sample
    max_age_s: float  # values from other messages older than this are NaN
    fields: Mapping[str, SignalRef]
    flags: Mapping[str, tuple[str, ...]]  # flag -> fields that must all be available
    source: ChassisSource = ChassisSource.UNKNOWN


@dataclass(frozen=True)
class HeightSensorSpec:
    name: str
    position_m: float  # lateral, left positive
    ref: SignalRef
    range_m: tuple[float, float] | None = None  # the sensor's measuring range (datasheet)


@dataclass(frozen=True)
class HeightsSpec:
    publish_on: str
    max_age_s: float
    target_height_m: float
    sensors: tuple[HeightSensorSpec, ...]


@dataclass(frozen=True)
class CommandSpec:
    """The damper command frame: currents in DamperCommand order, mode, counter, checksum."""

    message: str
    currents: tuple[SignalRef, ...]
    max_current_a: float
    mode_signal: str
    counter_signal: str
    checksum_signal: str
    checksum_algorithm: str
    rate_hz: float
    timeout_s: float


@dataclass(frozen=True)
class BusSpec:
    interface: str
    channel: str
    bitrate: int
    receive_queue_size: int
    receive_filters: bool  # True: kernel filters for the mapped messages only
    reconnect_initial_s: float
    reconnect_max_s: float
    send_failures_before_reconnect: int
    idle_warn_s: float
    options: Mapping[str, Any] = field(default_factory=dict)  # extra python-can bus kwargs


@dataclass(frozen=True)
class BridgeConfig:
    path: Path  # the mapping file
    dbc_path: Path
    match_j1939_by_pgn: bool
    bus: BusSpec
    chassis: SampleSpec | None
    boom: SampleSpec | None
    heights: HeightsSpec | None
    command: CommandSpec
    j1939: J1939Config = field(default_factory=J1939Config)  # address claim (NAME, address)


class _Reader:
    """Typed access to one YAML mapping that names the file and key path in every error."""

    def __init__(self, path: Path, data: Any, where: str) -> None:
        if not isinstance(data, dict):
            raise BridgeConfigError(f'{path}: {where or "top level"} must be a mapping, got {data!r}')
        self.path, self.data, self.where = path, data, where

    def _name(self, key: str) -> str:
        return f'{self.where}.{key}' if self.where else key

    def error(self, key: str, text: str) -> BridgeConfigError:
        return BridgeConfigError(f'{self.path}: {self._name(key)}: {text}')

    def has(self, key: str) -> bool:
        return key in self.data

    def sub(self, key: str) -> _Reader:
        if key not in self.data:
            raise self.error(key, 'missing')
        return _Reader(self.path, self.data[key], self._name(key))

    def str(self, key: str, default: str | None = None) -> str:
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value:
            raise self.error(key, f'must be a non-empty string, got {value!r}')
        return value

    def num(self, key: str, default: float | None = None, *, lo: float = -math.inf,
            hi: float = math.inf) -> float:
        value = self.data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
            raise self.error(key, f'must be a number in [{lo}, {hi}], got {value!r}')
        return float(value)

    def boolean(self, key: str, default: bool) -> bool:
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f'must be true or false, got {value!r}')
        return value

    def check_keys(self, allowed: tuple[str, ...]) -> None:
        for key in self.data:
            if key not in allowed:
                raise self.error(str(key), f'unknown key; allowed: {", ".join(allowed)}')


def load_dbc(path: Path) -> cantools.database.can.Database:
    """Load a DBC file strictly (overlapping or out-of-frame signals are errors)."""
    import cantools

    try:
        db = cantools.database.load_file(str(path), database_format='dbc', strict=True)
    except FileNotFoundError as exc:
        raise BridgeConfigError(f'{path}: DBC file not found') from exc
    # With a format given, cantools wraps every parse failure in UnsupportedDatabaseFormatError
    # (a cantools Error); reading the file raises OSError, decoding it UnicodeDecodeError.
    except (cantools.errors.Error, OSError, ValueError) as exc:
        raise BridgeConfigError(f'{path}: malformed DBC: {exc}') from exc
    return db  # type: ignore[return-value]


def _signal_ref(r: _Reader, db: Any, dbc_path: Path, *, message: str | None = None) -> SignalRef:
    r.check_keys(('message', 'signal', 'unit', 'sign'))
    msg_name = message if message is not None else r.str('message')
    sig_name = r.str('signal')
    try:
        msg = db.get_message_by_name(msg_name)
    except KeyError:
        raise r.error('message', f'message {msg_name} not in {dbc_path}') from None
    try:
        sig = msg.get_signal_by_name(sig_name)
    except KeyError:
        raise r.error('signal', f'signal {sig_name} not in message {msg_name} of {dbc_path}') from None
    unit = r.str('unit', sig.unit or None)
    if unit not in UNIT_TO_SI:
        raise r.error('unit', f'unit {unit!r} of {msg_name}.{sig_name} unknown; allowed: '
                      f'{", ".join(UNIT_TO_SI)}')
    if sig.unit and sig.unit != unit:
        raise r.error('unit', f'unit {unit!r} differs from the DBC unit {sig.unit!r} of '
                      f'{msg_name}.{sig_name} in {dbc_path}')
    sign = r.num('sign', 1.0)
    if sign not in (1.0, -1.0):
        raise r.error('sign', f'must be 1 or -1 (for {msg_name}.{sig_name}), got {sign}')
    return SignalRef(msg_name, sig_name, unit, UNIT_TO_SI[unit], sign)


def _message_exists(r: _Reader, key: str, db: Any, dbc_path: Path) -> str:
    name = r.str(key)
    try:
        db.get_message_by_name(name)
    except KeyError:
        raise r.error(key, f'message {name} not in {dbc_path}') from None
    return name


def _sample_spec(r: _Reader, db: Any, dbc_path: Path, names: tuple[str, ...],
                 flags: tuple[str, ...], *, chassis: bool) -> SampleSpec:
    r.check_keys(('publish_on', 'max_age_s', 'fields', 'valid') + (('source',) if chassis else ()))
    publish_on = _message_exists(r, 'publish_on', db, dbc_path)
    fr = r.sub('fields')
    fields = {}
    for name in fr.data:
        if name not in names:
            raise fr.error(str(name), f'unknown field; allowed: {", ".join(names)}')
        fields[name] = _signal_ref(fr.sub(name), db, dbc_path)
    if 'roll' not in fields:
        raise fr.error('roll', 'missing: roll must be mapped')
    if not any(ref.message == publish_on for ref in fields.values()):
        raise r.error('publish_on', f'message {publish_on} feeds none of the fields')
    vr = r.sub('valid')
    flag_fields: dict[str, tuple[str, ...]] = {}
    for flag in flags:
        listed = vr.data.get(flag)
        if (not isinstance(listed, list) or not listed
                or any(not isinstance(f, str) or f not in fields for f in listed)):
            raise vr.error(flag, f'must list mapped fields ({", ".join(fields)}), got {listed!r}')
        flag_fields[flag] = tuple(listed)
    vr.check_keys(flags)
    source = ChassisSource.UNKNOWN
    if chassis:
        text = r.str('source', 'UNKNOWN').upper()
        if text not in ChassisSource.__members__:
            raise r.error('source', f'{text!r} not one of {", ".join(ChassisSource.__members__)}')
        source = ChassisSource[text]
    return SampleSpec(publish_on, r.num('max_age_s', 0.5, lo=0.0), fields, flag_fields, source)


def _heights_spec(r: _Reader, db: Any, dbc_path: Path) -> HeightsSpec:
    r.check_keys(('publish_on', 'max_age_s', 'target_height_m', 'sensor_range_m', 'sensors'))
    publish_on = _message_exists(r, 'publish_on', db, dbc_path)
    raw = r.data.get('sensors')
    if not isinstance(raw, list) or not raw:
        raise r.error('sensors', f'must be a non-empty list, got {raw!r}')
    every = _range_pair(r, 'sensor_range_m')
    sensors = []
    for i, item in enumerate(raw):
        sr = _Reader(r.path, item, f'{r._name("sensors")}[{i}]')
        name, position = sr.str('name'), sr.num('position_m')
        ref_data = {k: v for k, v in item.items() if k not in ('name', 'position_m', 'range_m')}
        sensors.append(HeightSensorSpec(name, position, _signal_ref(
            _Reader(r.path, ref_data, sr.where), db, dbc_path), _range_pair(sr, 'range_m') or every))
    names = [s.name for s in sensors]
    if len(set(names)) != len(names):
        raise r.error('sensors', f'sensor names must be unique, got {names}')
    if not any(s.ref.message == publish_on for s in sensors):
        raise r.error('publish_on', f'message {publish_on} feeds none of the sensors')
    return HeightsSpec(publish_on, r.num('max_age_s', 0.5, lo=0.0),
                       r.num('target_height_m', 1.0, lo=0.0), tuple(sensors))


def _range_pair(r: _Reader, key: str) -> tuple[float, float] | None:
    """[min, max] in metres, 0 <= min < max, finite; None when the key is absent."""
    value = r.data.get(key)
    if value is None:
        return None
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
          and 0 <= value[0] < value[1])
    if not ok:
        raise r.error(key, f'must be [min, max] in metres with 0 <= min < max, got {value!r}')
    return float(value[0]), float(value[1])


def _command_spec(r: _Reader, db: Any, dbc_path: Path) -> CommandSpec:
    r.check_keys(('message', 'currents', 'max_current_a', 'mode', 'counter', 'checksum',
                  'rate_hz', 'timeout_s'))
    name = _message_exists(r, 'message', db, dbc_path)
    msg = db.get_message_by_name(name)
    raw = r.data.get('currents')
    if not isinstance(raw, list) or len(raw) != N_DAMPERS:
        raise r.error('currents', f'must list {N_DAMPERS} signals (DamperCommand.currents order), '
                      f'got {raw!r}')
    currents = tuple(_signal_ref(_Reader(r.path, item, f'{r._name("currents")}[{i}]'), db,
                                 dbc_path, message=name) for i, item in enumerate(raw))
    max_current = r.num('max_current_a', 2.0, lo=0.0)
    for ref in currents:
        sig = msg.get_signal_by_name(ref.signal)
        top = sig.conversion.raw_to_scaled((1 << sig.length) - 1, decode_choices=False)
        if top * ref.to_si < max_current:
            raise r.error('currents', f'signal {name}.{ref.signal} cannot hold max_current_a '
                          f'{max_current} A (its top is {top} {ref.unit})')
    signals = {}
    for key in ('mode', 'counter'):
        signals[key] = r.str(key)
        if signals[key] not in [s.name for s in msg.signals]:
            raise r.error(key, f'signal {signals[key]} not in message {name} of {dbc_path}')
    cr = r.sub('checksum')
    cr.check_keys(('signal', 'algorithm'))
    checksum = cr.str('signal')
    try:
        sig = msg.get_signal_by_name(checksum)
    except KeyError:
        raise cr.error('signal', f'signal {checksum} not in message {name} of {dbc_path}') from None
    if sig.length != 8 or sig.start % 8 or sig.byte_order != 'little_endian':
        raise cr.error('signal', f'signal {name}.{checksum} must be one whole byte '
                       f'(8 bits at a multiple of 8, little endian), got start {sig.start} '
                       f'length {sig.length}')
    algorithm = cr.str('algorithm')
    if algorithm not in CHECKSUM_ALGORITHMS:
        raise cr.error('algorithm', f'{algorithm!r} not one of {", ".join(CHECKSUM_ALGORITHMS)}')
    return CommandSpec(name, currents, max_current, signals['mode'], signals['counter'], checksum,
                       algorithm, r.num('rate_hz', 50.0, lo=1.0, hi=1000.0),
                       r.num('timeout_s', 0.2, lo=0.01, hi=10.0))


def _bus_spec(r: _Reader) -> BusSpec:
    r.check_keys(('interface', 'channel', 'bitrate', 'receive_queue_size', 'receive_filters',
                  'reconnect_initial_s', 'reconnect_max_s', 'send_failures_before_reconnect',
                  'idle_warn_s', 'options'))
    filters = r.str('receive_filters', 'auto')
    if filters not in ('auto', 'none'):
        raise r.error('receive_filters', f'must be auto or none, got {filters!r}')
    options = r.data.get('options', {})
    if not isinstance(options, dict):
        raise r.error('options', f'must be a mapping of python-can bus arguments, got {options!r}')
    initial = r.num('reconnect_initial_s', 0.1, lo=0.001, hi=60.0)
    return BusSpec(
        interface=r.str('interface', 'socketcan'), channel=str(r.data.get('channel', 'can0')),
        bitrate=int(r.num('bitrate', 250000, lo=10000, hi=8000000)),
        receive_queue_size=int(r.num('receive_queue_size', 4096, lo=1, hi=1 << 20)),
        receive_filters=filters == 'auto', reconnect_initial_s=initial,
        reconnect_max_s=r.num('reconnect_max_s', 5.0, lo=initial, hi=600.0),
        send_failures_before_reconnect=int(r.num('send_failures_before_reconnect', 25, lo=1)),
        idle_warn_s=r.num('idle_warn_s', 1.0, lo=0.01), options=dict(options))


def load_bridge_config(path: str | Path, dbc_path: str | Path | None = None) -> tuple[
        BridgeConfig, Any]:
    """Read a mapping file and its DBC; returns (config, cantools database).

    ``dbc_path`` overrides the file's ``dbc:`` entry (relative entries are relative to the
    mapping file). Raises BridgeConfigError naming the file, message and signal at fault.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise BridgeConfigError(f'{path}: cannot read mapping file: {exc}') from exc
    except UnicodeDecodeError as exc:
        raise BridgeConfigError(f'{path}: not a UTF-8 text file (byte {exc.start}): a YAML '
                                'mapping file is expected') from exc
    except yaml.YAMLError as exc:
        raise BridgeConfigError(f'{path}: malformed YAML: {exc}') from exc
    r = _Reader(path, data, '')
    r.check_keys(('dbc', 'match_j1939_by_pgn', 'bus', 'chassis', 'boom', 'heights', 'command',
                  'j1939'))
    dbc = Path(dbc_path) if dbc_path else path.parent / r.str('dbc')
    try:
        db = load_dbc(dbc)
    except BridgeConfigError as exc:  # the DBC's own error, named from the mapping that points at it
        raise BridgeConfigError(f'{path}: dbc: {exc}') from exc
    config = BridgeConfig(
        path=path, dbc_path=dbc,
        match_j1939_by_pgn=r.boolean('match_j1939_by_pgn', True),
        bus=_bus_spec(r.sub('bus') if r.has('bus') else _Reader(path, {}, 'bus')),
        chassis=_sample_spec(r.sub('chassis'), db, dbc, CHASSIS_FIELDS, CHASSIS_FLAGS,
                             chassis=True) if r.has('chassis') else None,
        boom=_sample_spec(r.sub('boom'), db, dbc, BOOM_FIELDS, BOOM_FLAGS, chassis=False)
        if r.has('boom') else None,
        heights=_heights_spec(r.sub('heights'), db, dbc) if r.has('heights') else None,
        command=_command_spec(r.sub('command'), db, dbc),
        j1939=J1939Config.from_mapping(r.data.get('j1939'), f'{path}: j1939'),
    )
    return config, db
