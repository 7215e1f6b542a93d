"""The virtual damper ECU: the other end of the bridge's CAN bus, for the simulator.

It sends the sensor samples as the machine's frames and takes the bridge's command frames
back, checking them as the damper ECU does (checksum, rolling counter). With the bridge on
the same python-can virtual channel (one process) a bench closes the loop through CAN:
sim -> frames -> bridge -> controller -> bridge -> frames -> sim. `CanTransport` is the sim
node's transport for that. No rclpy here.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import can
import numpy as np
from cantools.database import DecodeError

from boom_roll_bridge.codec import SOURCE_ADDRESS_MASK, Codec, build_frame, load_codec
from boom_roll_bridge.errors import BridgeError
from boom_roll_bridge.mapping import SampleSpec
from boom_roll_common.samples import (
    BoomSample,
    ChassisSample,
    DamperCommandSample,
    DamperMode,
    HeightsSample,
    SensorSample,
)

NAN = math.nan
COMMAND_RESOLUTION_A = 1e-3  # the DBC's current signals: 1 mA per bit


@dataclass
class EcuStats:
    """Command frames the ECU saw; every frame lands in exactly one of the first six."""

    decoded: int = 0  # checked and taken
    unknown_id: int = 0  # not the command frame (or an error/remote frame)
    wrong_length: int = 0  # DLC differs from the DBC length
    commands_rejected_checksum: int = 0  # checksum failed
    commands_rejected_counter: int = 0  # rolling counter did not change (a frozen sender)
    undecodable: int = 0  # cantools failed on the payload
    command_counter_gaps: int = 0  # counter skipped (frames lost), accepted anyway


def _height_code(h: float, ok: bool) -> tuple[float, str]:
    """(value, special code) of one height for MessageCodec.raw (REP 117 -> the DBC's codes)."""
    if ok and math.isfinite(h):
        return h, 'not_available'
    if h == math.inf:
        return NAN, 'out_of_range'
    if h == -math.inf:
        return NAN, 'too_close'
    return NAN, 'error'


class EcuCodec:
    """Sensor samples -> frames and command frames -> DamperCommandSample, through the same
    DBC and mapping file as the bridge's `Codec` (whose tables it reads, not its state)."""

    def __init__(self, tables: Codec) -> None:
        self.tables = tables
        self.stats = EcuStats()
        self._rx_counter: int | None = None

    @property
    def config(self) -> Any:
        return self.tables.config

    def command_filters(self) -> list[dict[str, Any]]:
        """python-can ``can_filters`` for the command frame: all the ECU listens to."""
        f = self.tables.frame_filter(self.tables.command_message)
        if f['extended']:  # from whichever source address the bridge claimed
            f['can_mask'] &= ~SOURCE_ADDRESS_MASK
            f['can_id'] &= f['can_mask']
        return [f]

    # --- samples -> frames ---------------------------------------------------------------

    def encode_samples(self, sample: SensorSample) -> list[can.Message]:
        """The frames that carry one sample (one case), the completing message last.

        NaN values and fields whose flag is false go out as J1939 not-available / error raws;
        heights not valid by their REP 117 value: +inf as the out-of-range code (no echo), -inf
        as too close, NaN (or a finite height flagged not valid) as error. Unmapped signals go
        out as not available.
        """
        config = self.tables.config
        stamp = float(sample.stamp)
        if isinstance(sample, HeightsSample):
            spec_h = config.heights
            if spec_h is None:
                return []
            heights = np.asarray(sample.heights, dtype=np.float64)
            if heights.ndim != 1:
                raise BridgeError(f'encode_samples: heights must be one case (n_sensors,), got '
                                  f'shape {heights.shape}')
            by_name = {n: (float(h), bool(v)) for n, h, v in
                       zip(sample.names, heights, np.asarray(sample.valid), strict=False)}
            values = {}
            for s in spec_h.sensors:
                h, ok = by_name.get(s.name, (NAN, False))
                values[(s.ref.message, s.ref.signal)] = _height_code(h, ok)
            return self._frames(values, spec_h.publish_on, stamp)
        spec: SampleSpec | None
        if isinstance(sample, ChassisSample):
            spec, flag_values = config.chassis, {'valid': sample.valid}
        elif isinstance(sample, BoomSample):
            spec = config.boom
            flag_values = {'roll_valid': sample.roll_valid,
                           'cylinders_valid': sample.cylinders_valid}
        else:
            raise BridgeError(f'encode_samples: not a sensor sample: {type(sample).__name__}')
        if spec is None:
            return []
        bad = {f for flag, names in spec.flags.items() if not bool(np.all(flag_values[flag]))
               for f in names}
        values = {}
        for name, ref in spec.fields.items():
            value = np.asarray(getattr(sample, name), dtype=np.float64)
            if value.ndim != 0:
                raise BridgeError(f'encode_samples: {name} must be one case (a float), got shape '
                                  f'{value.shape}')
            values[(ref.message, ref.signal)] = (NAN, 'error') if name in bad else (
                float(value), 'not_available')
        return self._frames(values, spec.publish_on, stamp)

    def _frames(self, values: dict[tuple[str, str], tuple[float, str]], last: str,
                stamp: float) -> list[can.Message]:
        names = sorted({m for m, _ in values}, key=lambda m: m == last)
        frames = []
        for name in names:
            mc = self.tables.message(name)
            raws = {s.name: (1 << s.length) - 1 for s in mc.message.signals}
            for sig_name, sc in mc.signals.items():
                if (name, sig_name) in values:
                    value, code = values[(name, sig_name)]
                    raws[sig_name] = mc.raw(sc, value, code)
            frames.append(build_frame(mc, raws, stamp))
        return frames

    # --- command frame -> command ----------------------------------------------------------

    def decode_command(self, frame: can.Message) -> DamperCommandSample | None:
        """The command a frame carries, as a damper ECU checks it: None (counted) unless the
        identifier and length are right, the checksum verifies and the counter changed."""
        tables = self.tables
        mc = tables.command_message
        if not tables.is_command_id(frame.arbitration_id, frame.is_extended_id) or \
                frame.is_error_frame or frame.is_remote_frame:
            self.stats.unknown_id += 1
            return None
        if len(frame.data) != mc.length:
            self.stats.wrong_length += 1
            return None
        spec = tables.config.command
        if tables.command_checksum(frame.data) != frame.data[tables.command_checksum_byte]:
            self.stats.commands_rejected_checksum += 1
            return None
        try:
            raws = mc.message.decode(bytes(frame.data), decode_choices=False, scaling=False)
        except DecodeError:
            self.stats.undecodable += 1
            return None
        counter = int(raws[spec.counter_signal])
        if self._rx_counter is not None:
            if counter == self._rx_counter:
                self.stats.commands_rejected_counter += 1
                return None
            if counter != (self._rx_counter + 1) % tables.command_counter_modulo:
                self.stats.command_counter_gaps += 1
        self._rx_counter = counter
        self.stats.decoded += 1
        currents = np.array([mc.value(mc.signals[r.signal], raws[r.signal])
                             for r in spec.currents])
        mode_raw = int(raws[spec.mode_signal])
        mode = DamperMode(mode_raw) if mode_raw in DamperMode._value2member_map_ else DamperMode.FAILSAFE
        return DamperCommandSample(stamp=float(frame.timestamp),
                                   currents=np.nan_to_num(currents, nan=0.0),
                                   damping_rate=NAN, mode=mode, trigger='')


def load_ecu_codec(config_path: str, dbc_path: str | None = None) -> EcuCodec:
    """EcuCodec for a mapping file (and optionally another DBC); raises BridgeConfigError."""
    return EcuCodec(load_codec(config_path, dbc_path))


def open_ecu_bus(channel: str, codec: EcuCodec) -> can.BusABC:
    """A virtual bus endpoint for the ECU: receives only the command frame, and keeps the
    frame timestamps it sends (the samples' sim-time stamps) instead of wall time."""
    return can.Bus(interface='virtual', channel=channel, preserve_timestamps=True,
                   can_filters=codec.command_filters())


class DamperEcu:
    """Send sim samples as frames on ``bus``; read the bridge's command frames back.

    Rejected command frames are counted in ``codec.stats``; send failures are counted, not
    raised.
    """

    def __init__(self, bus: can.BusABC, codec: EcuCodec,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.bus, self.codec, self._clock = bus, codec, clock
        self.send_failures = 0

    def send(self, sample: SensorSample) -> int:
        """Put the frames of one sample on the bus, stamped sample.stamp; returns frames sent."""
        sent = 0
        for frame in self.codec.encode_samples(sample):
            try:
                self.bus.send(frame)
            except can.CanError:
                self.send_failures += 1
                continue
            sent += 1
        return sent

    def poll_command(self, timeout: float) -> DamperCommandSample | None:
        """The next valid command frame within ``timeout`` s (0: only what is queued), or None."""
        deadline = self._clock() + timeout
        while True:
            frame = self.bus.recv(max(0.0, deadline - self._clock()))
            if frame is None:
                return None
            command = self.codec.decode_command(frame)
            if command is not None:
                return command
            if self._clock() >= deadline:
                return None


class CanTransport:
    """The sim node's transport through CAN (boom_roll_sim.sim_publishing.SampleTransport).

    Samples go out as frames through `ecu`; the bridge republishes them on the sensor topics
    (`forwarded()`: how many so far, on `forwarded_publishers`); the current applied is the
    one in the newest command frame, not the one the controller reported.
    """

    def __init__(self, ecu: DamperEcu, forwarded: Callable[[], int],
                 forwarded_publishers: Sequence[Any]) -> None:
        self.ecu = ecu
        self._forwarded = forwarded
        self.acked_publishers = list(forwarded_publishers)
        self.published = 0
        self._latest: float | None = None

    def publish(self, sample: SensorSample) -> None:
        self.ecu.send(sample)
        self.published += 1

    def delivered(self) -> bool:
        """The bridge has republished every sample sent."""
        return self._forwarded() >= self.published

    def command(self, answer: float | None) -> float | None:
        """The mean current of the newest command frame, once it carries `answer` (the
        controller's current, to the bus resolution; None: whatever it carries); None: that
        frame is not on the bus yet."""
        while (command := self.ecu.poll_command(0.0)) is not None:
            self._latest = float(sum(command.currents) / len(command.currents))
        if self._latest is None:
            return None
        if answer is not None and abs(self._latest - answer) > 1.5 * COMMAND_RESOLUTION_A:
            return None
        return self._latest
