"""CAN frames <-> sample values through the DBC and the mapping file. No rclpy here.

``decode(frame)`` turns sensor frames into ChassisSample / BoomSample / HeightsSample (a sample
is completed by its ``publish_on`` message, with the latest values of the other messages),
``encode_command`` turns a DamperCommandSample into the command frame. The other end of the
bus (sensor frames out, command frames checked in) is ``damper_ecu``. All bit packing is
cantools'; values are SI in samples, DBC units on the wire.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import can
import numpy as np
from cantools.database import DecodeError

from boom_roll_bridge.errors import BridgeError
from boom_roll_bridge.mapping import (
    BOOM_FIELDS,
    BOOM_FLAGS,
    CHASSIS_FIELDS,
    CHASSIS_FLAGS,
    BridgeConfig,
    HeightsSpec,
    SampleSpec,
    SignalRef,
)
from boom_roll_common.samples import (
    BoomSample,
    ChassisSample,
    DamperCommandSample,
    HeightsSample,
    SensorSample,
)

NAN = math.nan
# J1939: identity of a parameter group is DP + PF + PS (PS = destination for PDU1); the
# priority (top 3 bits) and source address (low 8 bits) vary between machines.
J1939_KEY_MASK = 0x03FFFF00
SOURCE_ADDRESS_MASK = 0xFF  # the low byte of a 29-bit J1939 identifier
EFF_MASK = 0x1FFFFFFF
SFF_MASK = 0x7FF
MAX_ROUTES = 4096  # identifiers whose decoding a codec keeps prepared


def j1939_key(arbitration_id: int) -> int:
    """The part of a 29-bit identifier that names the parameter group (and destination)."""
    return arbitration_id & J1939_KEY_MASK


def _crc8_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return table


_CRC8 = _crc8_table()


def crc8_sae_j1850(data: bytes) -> int:
    """CRC-8 SAE J1850: polynomial 0x1D, init 0xFF, final xor 0xFF (AUTOSAR E2E profile 1)."""
    crc = 0xFF
    for byte in data:
        crc = _CRC8[crc ^ byte]
    return crc ^ 0xFF


def sum8(data: bytes) -> int:
    return sum(data) & 0xFF


CHECKSUMS = {'crc8_sae_j1850': crc8_sae_j1850, 'sum8': sum8}


@dataclass
class DecodeStats:
    """Counters of what the codec saw; every frame lands in exactly one of the first five."""

    decoded: int = 0  # frames of a mapped message, decoded
    unknown_id: int = 0  # no DBC message for the identifier: ignored
    wrong_length: int = 0  # DLC differs from the DBC length
    undecodable: int = 0  # cantools failed on the payload
    ignored: int = 0  # remote/error frames, or DBC messages the mapping does not use
    samples: int = 0  # samples completed (ChassisSample, BoomSample, HeightsSample)
    special_values: int = 0  # signal raws that were not-available/error/out-of-range/too-close codes


@dataclass(frozen=True)
class SignalCodec:
    """One mapped signal, precomputed for the per-frame path."""

    name: str
    scale: float
    offset: float
    minimum: float
    maximum: float
    specials: frozenset[int]  # raw values listed in the VAL_ table
    specials_si: dict[int, float]  # REP 117 codes: OutOfRange -> +inf, TooClose -> -inf (others NaN)
    to_si: float  # includes the mapping's sign
    raw_not_available: int
    raw_error: int
    raw_out_of_range: int
    raw_too_close: int


def _special_raw(sig: Any, names: Sequence[str]) -> int:
    choices = sig.choices or {}
    for raw, label in choices.items():
        if str(label).replace('_', '').lower() in names:
            return int(raw)
    return (1 << sig.length) - 1  # J1939 not available: all ones


def _label(label: Any) -> str:
    return str(label).replace('_', '').lower()


def _signal_codec(sig: Any, ref: SignalRef) -> SignalCodec:
    na = _special_raw(sig, ('notavailable',))
    rep117 = {'outofrange': math.inf, 'tooclose': -math.inf}
    specials_si = {int(raw): rep117[_label(label)] for raw, label in (sig.choices or {}).items()
                   if _label(label) in rep117}
    return SignalCodec(
        name=sig.name, scale=float(sig.scale), offset=float(sig.offset),
        minimum=-math.inf if sig.minimum is None else float(sig.minimum),
        maximum=math.inf if sig.maximum is None else float(sig.maximum),
        specials=frozenset(int(k) for k in (sig.choices or {})), specials_si=specials_si,
        to_si=ref.to_si * ref.sign, raw_not_available=na,
        raw_error=_special_raw(sig, ('error',)) if sig.choices else na,
        raw_out_of_range=_special_raw(sig, ('outofrange', 'parameterspecific', 'notavailable')),
        # no TooClose code in the DBC: too close goes out as not available (decoded NaN)
        raw_too_close=_special_raw(sig, ('tooclose', 'notavailable')),
    )


# struct codes of a whole-byte little-endian integer signal: (length in bits, signed) -> code
_STRUCT_CODES = {(8, False): 'B', (8, True): 'b', (16, False): 'H', (16, True): 'h',
                 (32, False): 'I', (32, True): 'i', (64, False): 'Q', (64, True): 'q'}


def _byte_aligned_unpack(message: Any, names: Sequence[str]) -> struct.Struct | None:
    """One ``struct`` that unpacks the raw values of signals `names` (in order of their start
    bit) of a frame of `message`, when each is a whole-byte little-endian integer and the
    message has no multiplexer: what cantools decodes with ``scaling=False`` there, without its
    bit-level machinery. None otherwise (cantools decodes those)."""
    if message.is_multiplexed():
        return None
    parts, pos = ['<'], 0
    for name in names:
        sig = message.get_signal_by_name(name)
        code = _STRUCT_CODES.get((sig.length, bool(sig.is_signed)))
        offset = sig.start // 8
        if (code is None or sig.is_float or sig.byte_order != 'little_endian' or sig.start % 8
                or offset < pos or offset + sig.length // 8 > message.length):
            return None
        parts.append(f'{offset - pos}x{code}' if offset > pos else code)
        pos = offset + sig.length // 8
    return struct.Struct(''.join(parts))


class MessageCodec:
    """One DBC message with its mapped signals."""

    def __init__(self, message: Any) -> None:
        self.message = message
        self.name: str = message.name
        self.length: int = message.length
        self.signals: dict[str, SignalCodec] = {}  # mapped signals only
        self.completes: list[str] = []  # sample kinds this message publishes
        self._unpack: struct.Struct | None = None
        self._unpack_names: tuple[str, ...] = ()

    def compile(self) -> None:
        """Prepare ``raws`` once every mapped signal is known."""
        self._unpack_names = tuple(sorted(self.signals, key=lambda n: (
            self.message.get_signal_by_name(n).start)))
        self._unpack = _byte_aligned_unpack(self.message, self._unpack_names) if self.signals else None

    @property
    def unpacker(self) -> struct.Struct | None:
        """The struct of ``raws`` (None: cantools decodes this message)."""
        return self._unpack

    @property
    def unpack_names(self) -> tuple[str, ...]:
        """The mapped signals in the order ``unpacker`` unpacks them."""
        return self._unpack_names

    def raws(self, data: bytes) -> Mapping[str, int | float]:
        """Raw (unscaled) values of a frame's signals, at least the mapped ones (cantools'
        DecodeError for a payload it cannot decode)."""
        if self._unpack is not None:
            return dict(zip(self._unpack_names, self._unpack.unpack_from(data), strict=True))
        result: Mapping[str, int | float] = self.message.decode(data, decode_choices=False,
                                                                scaling=False)
        return result

    def value(self, sc: SignalCodec, raw: int | float) -> float:
        """SI value of a raw signal; REP 117 for special codes: +inf for an OutOfRange code
        (no echo), -inf for TooClose, NaN for every other code (error, not available) and for a
        raw outside the DBC range."""
        if raw in sc.specials:
            return sc.specials_si.get(int(raw), NAN)
        scaled = raw * sc.scale + sc.offset
        if not sc.minimum - 1e-9 <= scaled <= sc.maximum + 1e-9:
            return NAN
        return scaled * sc.to_si

    def raw(self, sc: SignalCodec, value_si: float, code: str = 'not_available') -> int:
        if not math.isfinite(value_si):
            return {'error': sc.raw_error, 'out_of_range': sc.raw_out_of_range,
                    'too_close': sc.raw_too_close}.get(code, sc.raw_not_available)
        scaled = min(max(value_si / sc.to_si, sc.minimum), sc.maximum)
        return int(round((scaled - sc.offset) / sc.scale))


class Codec:
    """Decode sensor frames and encode command frames as the mapping file says.

    One instance per bus endpoint: it keeps the latest value of every mapped signal (to
    assemble samples) and the rolling counter of the command frames it encodes.
    """

    def __init__(self, config: BridgeConfig, db: Any) -> None:
        self.config = config
        self.stats = DecodeStats()
        self._exact: dict[tuple[int, bool], MessageCodec] = {}
        self._by_key: dict[int, MessageCodec] = {}
        self._by_name: dict[str, MessageCodec] = {}
        for message in db.messages:
            mc = MessageCodec(message)
            self._by_name[mc.name] = mc
            self._exact[(message.frame_id, bool(message.is_extended_frame))] = mc
            if message.is_extended_frame and config.match_j1939_by_pgn:
                self._by_key.setdefault(j1939_key(message.frame_id), mc)
        for kind, spec in (('chassis', config.chassis), ('boom', config.boom)):
            if spec is not None:
                for ref in spec.fields.values():
                    self._add_signal(ref)
                self._by_name[spec.publish_on].completes.append(kind)
        if config.heights is not None:
            for sensor in config.heights.sensors:
                self._add_signal(sensor.ref)
            self._by_name[config.heights.publish_on].completes.append('heights')
        cmd = config.command
        self._cmd = self._by_name[cmd.message]
        for ref in cmd.currents:
            self._add_signal(ref)
        for mc in self._by_name.values():
            mc.compile()
        self._cmd_checksum = CHECKSUMS[cmd.checksum_algorithm]
        sig = self._cmd.message.get_signal_by_name(cmd.checksum_signal)
        self._cmd_checksum_byte = sig.start // 8
        self._cmd_counter_modulo = 1 << self._cmd.message.get_signal_by_name(
            cmd.counter_signal).length
        self._tx_counter = 0
        # The latest value of every mapped signal and the frame time it came at, one slot
        # per (message, signal); a signal never seen is NaN from -inf (always too old).
        self._slots: dict[tuple[str, str], int] = {}
        self._values: list[float] = []
        self._times: list[float] = []
        self._assemblers = {kind: self._assembler(kind) for kind in ('chassis', 'boom', 'heights')
                            if getattr(config, kind) is not None}
        self._routes: dict[tuple[int, bool], Callable[[bytes | bytearray, float, float],
                                                      list[SensorSample]]] = {}

    def _add_signal(self, ref: SignalRef) -> None:
        mc = self._by_name[ref.message]
        mc.signals[ref.signal] = _signal_codec(mc.message.get_signal_by_name(ref.signal), ref)

    # --- the DBC tables (the damper ECU's end of the bus uses them too) ---------------

    def message(self, name: str) -> MessageCodec:
        """The mapped DBC message `name` (KeyError if the DBC has none)."""
        return self._by_name[name]

    @property
    def command_message(self) -> MessageCodec:
        return self._cmd

    @property
    def command_counter_modulo(self) -> int:
        return self._cmd_counter_modulo

    @property
    def command_checksum_byte(self) -> int:
        return self._cmd_checksum_byte

    def command_checksum(self, data: bytes | bytearray) -> int:
        """The checksum of a command payload (every byte but the checksum's own)."""
        i = self._cmd_checksum_byte
        return self._cmd_checksum(bytes(data[:i]) + bytes(data[i + 1:]))

    # --- identifiers -----------------------------------------------------------------

    def lookup(self, arbitration_id: int, is_extended: bool) -> MessageCodec | None:
        mc = self._exact.get((arbitration_id, is_extended))
        if mc is None and is_extended:
            mc = self._by_key.get(j1939_key(arbitration_id))
        return mc

    @property
    def command_frame_id(self) -> tuple[int, bool]:
        """(arbitration id, is_extended) of the command frame: the only frame the bridge sends."""
        return self._cmd.message.frame_id, bool(self._cmd.message.is_extended_frame)

    def is_command_id(self, arbitration_id: int, is_extended: bool) -> bool:
        """A frame of the command message from any source address: a 29-bit command goes out
        from the address the bridge claimed (J1939-81), not necessarily the DBC's."""
        cmd_id, cmd_extended = self.command_frame_id
        if is_extended != cmd_extended:
            return False
        if is_extended:
            return (arbitration_id & ~SOURCE_ADDRESS_MASK) == (cmd_id & ~SOURCE_ADDRESS_MASK)
        return arbitration_id == cmd_id

    def frame_filter(self, mc: MessageCodec) -> dict[str, Any]:
        """python-can ``can_filters`` entry for one message (J1939 by PGN if so mapped)."""
        message = mc.message
        if message.is_extended_frame and self.config.match_j1939_by_pgn:
            return {'can_id': j1939_key(message.frame_id), 'can_mask': J1939_KEY_MASK,
                    'extended': True}
        mask = EFF_MASK if message.is_extended_frame else SFF_MASK
        return {'can_id': message.frame_id, 'can_mask': mask,
                'extended': bool(message.is_extended_frame)}

    def receive_filters(self) -> list[dict[str, Any]]:
        """python-can ``can_filters`` for the sensor messages the mapping uses."""
        return [self.frame_filter(mc) for mc in self._by_name.values()
                if mc.signals and mc is not self._cmd]

    # --- bridge side: sensor frames -> samples ------------------------------------------

    def decode(self, frame: can.Message) -> SensorSample | None:
        """The sample a frame completes, or None (stored for later, ignored, or counted bad).

        Never raises for frame content: unknown IDs, wrong lengths and undecodable payloads
        are counted in ``stats``. A message that completes two samples (a mapping may do
        that): use ``decode_all``.
        """
        samples = self.decode_all(frame)
        return samples[0] if samples else None

    def decode_all(self, frame: can.Message, stamp: float | None = None) -> list[SensorSample]:
        """Every sample a frame completes (usually none or one), stamped `stamp` (default:
        the frame's time; the age of the other messages' values is judged by the frame's)."""
        if frame.is_error_frame or frame.is_remote_frame:
            self.stats.ignored += 1
            return []
        key = (frame.arbitration_id, frame.is_extended_id)
        route = self._routes.get(key)
        if route is None:
            route = self._route(*key)
        t = float(frame.timestamp)
        return route(frame.data, t, t if stamp is None else stamp)

    def _route(self, arbitration_id: int, is_extended: bool) -> Callable[
            [bytes | bytearray, float, float], list[SensorSample]]:
        """What a data frame of this identifier does, prepared once per identifier (up to
        MAX_ROUTES of them: a bus full of foreign identifiers costs no memory)."""
        mc = self.lookup(arbitration_id, is_extended)
        route: Callable[[bytes | bytearray, float, float], list[SensorSample]]
        if mc is None and not self.is_command_id(arbitration_id, is_extended):
            route = self._unknown
        elif mc is None or mc is self._cmd or not mc.signals:  # None: a command from another SA
            route = self._ignored
        else:
            route = _MessageRoute(self, mc)
        if len(self._routes) < MAX_ROUTES:
            self._routes[(arbitration_id, is_extended)] = route
        return route

    def _unknown(self, data: bytes | bytearray, t: float, stamp: float) -> list[SensorSample]:
        self.stats.unknown_id += 1
        return []

    def _ignored(self, data: bytes | bytearray, t: float, stamp: float) -> list[SensorSample]:
        self.stats.ignored += 1
        return []

    def slot(self, message: str, signal: str) -> int:
        """The index of a mapped signal's latest value and time in the codec's tables."""
        key = (message, signal)
        if key not in self._slots:
            self._slots[key] = len(self._values)
            self._values.append(NAN)
            self._times.append(-math.inf)
        return self._slots[key]

    def _assembler(self, kind: str) -> Callable[[float, float], SensorSample]:
        if kind == 'heights':
            spec_h = self.config.heights
            assert spec_h is not None
            return _HeightsAssembler(self, spec_h)
        spec = self.config.chassis if kind == 'chassis' else self.config.boom
        assert spec is not None
        return _SampleAssembler(self, kind, spec)

    # --- bridge side: command -> frame ------------------------------------------------------

    def encode_command(self, command: DamperCommandSample,
                       timestamp: float | None = None) -> can.Message:
        """The command frame: currents clamped to [0, max_current_a] (NaN -> 0 A, the passive
        fail-safe), the mode, the next rolling counter and the checksum.

        Raises BridgeError when the command is not one case of 4 currents.
        """
        spec = self.config.command
        currents = np.asarray(command.currents, dtype=np.float64)
        if currents.shape != (len(spec.currents),):
            raise BridgeError(f'damper command: currents must have shape ({len(spec.currents)},), '
                              f'got {currents.shape}')
        currents = np.clip(np.nan_to_num(currents, nan=0.0), 0.0, spec.max_current_a)
        mc = self._cmd
        raws: dict[str, int] = {}
        for ref, amps in zip(spec.currents, currents, strict=True):
            raws[ref.signal] = mc.raw(mc.signals[ref.signal], float(amps))
        mode_sig = mc.message.get_signal_by_name(spec.mode_signal)
        raws[spec.mode_signal] = min(max(int(np.asarray(command.mode).item()), 0),
                                     (1 << mode_sig.length) - 1)
        raws[spec.counter_signal] = self._tx_counter
        raws[spec.checksum_signal] = 0
        self._tx_counter = (self._tx_counter + 1) % self._cmd_counter_modulo
        frame = build_frame(mc, raws, command.stamp if timestamp is None else timestamp)
        frame.data[self._cmd_checksum_byte] = self.command_checksum(frame.data)
        return frame


class _MessageRoute:
    """A data frame of one mapped DBC message: its length checked, its raw values unpacked,
    each mapped signal's SI value and the frame's time stored in its slot, then the samples
    it completes assembled. Every frame counted in the codec's stats."""

    def __init__(self, codec: Codec, mc: MessageCodec) -> None:
        self._codec, self._mc = codec, mc
        self._length = mc.length
        self._unpack = mc.unpacker
        order = mc.unpack_names if self._unpack is not None else tuple(mc.signals)
        # (position in the raw values, slot, signal) in mc.signals' order
        self._signals = tuple((order.index(name), codec.slot(mc.name, name), sc)
                              for name, sc in mc.signals.items())
        self._completes = tuple(codec._assemblers[kind] for kind in mc.completes)

    def __call__(self, data: bytes | bytearray, t: float, stamp: float) -> list[SensorSample]:
        codec = self._codec
        stats = codec.stats
        if len(data) != self._length:
            stats.wrong_length += 1
            return []
        if self._unpack is not None:
            raws: Sequence[int | float] = self._unpack.unpack_from(data)
        else:
            try:
                decoded = self._mc.raws(bytes(data))
            except DecodeError:  # e.g. an unknown multiplexer value
                stats.undecodable += 1
                return []
            raws = [decoded[name] for name in self._mc.signals]
        stats.decoded += 1
        values, times, value = codec._values, codec._times, self._mc.value
        for at, slot, sc in self._signals:
            v = value(sc, raws[at])
            if not math.isfinite(v):
                stats.special_values += 1
            values[slot] = v
            times[slot] = t
        samples = [assemble(t, stamp) for assemble in self._completes]
        stats.samples += len(samples)
        return samples


class _SampleAssembler:
    """A ChassisSample or BoomSample from the latest values: a field whose value is older than
    max_age_s at the completing frame's time `t` (or unmapped) is NaN; a flag is true when
    all of its fields are finite."""

    def __init__(self, codec: Codec, kind: str, spec: SampleSpec) -> None:
        self._codec, self._max_age = codec, spec.max_age_s
        fields, flags = (CHASSIS_FIELDS, CHASSIS_FLAGS) if kind == 'chassis' else (BOOM_FIELDS, BOOM_FLAGS)
        refs = spec.fields
        # per sample field its signal's slot; an unmapped one a slot never set (always NaN)
        self._slots = tuple(codec.slot(refs[f].message, refs[f].signal) if f in refs else
                            codec.slot('', f'unmapped {kind} {f}') for f in fields)
        self._flags = tuple(tuple(fields.index(f) for f in spec.flags[flag]) for flag in flags)
        self._chassis = kind == 'chassis'
        self._source = spec.source

    def __call__(self, t: float, stamp: float) -> SensorSample:
        values, times, age = self._codec._values, self._codec._times, self._max_age
        p = [values[s] if t - times[s] <= age else NAN for s in self._slots]
        flags = [all([math.isfinite(p[i]) for i in names]) for names in self._flags]
        if self._chassis:
            return ChassisSample(stamp, p[0], p[1], p[2], p[3], p[4], self._source, flags[0])
        return BoomSample(stamp, p[0], p[1], p[2], p[3], p[4], p[5], flags[0], flags[1])


class _HeightsAssembler:
    """A HeightsSample from the latest value of each sensor (NaN when older than max_age_s)."""

    def __init__(self, codec: Codec, spec: HeightsSpec) -> None:
        self._codec, self._max_age = codec, spec.max_age_s
        self._slots = tuple(codec.slot(s.ref.message, s.ref.signal) for s in spec.sensors)
        self._names = tuple(s.name for s in spec.sensors)
        self._positions = [s.position_m for s in spec.sensors]
        self._target = spec.target_height_m

    def __call__(self, t: float, stamp: float) -> HeightsSample:
        values, times, age = self._codec._values, self._codec._times, self._max_age
        heights = np.array([values[s] if t - times[s] <= age else NAN for s in self._slots])
        return HeightsSample(stamp=stamp, names=self._names, positions=np.array(self._positions),
                             heights=heights, valid=np.isfinite(heights),
                             target_height=self._target)


def build_frame(mc: MessageCodec, raws: dict[str, int], timestamp: float) -> can.Message:
    """A frame of message `mc` from raw signal values (unlisted signals: padding)."""
    data = mc.message.encode(raws, scaling=False, padding=True, strict=False)
    return can.Message(arbitration_id=mc.message.frame_id, data=data,
                       is_extended_id=bool(mc.message.is_extended_frame), timestamp=timestamp)


def load_codec(config_path: str, dbc_path: str | None = None) -> Codec:
    """Codec for a mapping file (and optionally another DBC); raises BridgeConfigError."""
    from boom_roll_bridge.mapping import load_bridge_config

    config, db = load_bridge_config(config_path, dbc_path)
    return Codec(config, db)
