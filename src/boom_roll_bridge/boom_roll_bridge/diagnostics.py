"""The bridge's health as diagnostic status reports (pure: the node turns them into
diagnostic_msgs/DiagnosticStatus). No rclpy here."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import IntEnum

from boom_roll_bridge.bus import BusHealth, BusStats
from boom_roll_bridge.codec import DecodeStats
from boom_roll_bridge.j1939 import CLAIM_HOLDOFF_S, ClaimState
from boom_roll_bridge.j1939_link import ClaimStatus

HARDWARE_ID = 'boom_roll_bridge'


class Level(IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class StatusReport:
    level: Level
    name: str
    message: str
    values: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class CommandState:
    timed_out: bool
    since_last_command_s: float  # inf when none has arrived
    timeout_s: float
    frames_sent: int
    timeouts: int
    rejected: int  # /damper/command messages that could not be encoded


def _values(obj: object) -> tuple[tuple[str, str], ...]:
    return tuple((k, v.value if hasattr(v, 'value') else str(v)) for k, v in asdict(obj).items())


def bus_report(stats: BusStats | None, source: str) -> StatusReport:
    name = 'bridge: CAN bus'
    if stats is None:
        return StatusReport(Level.OK, name, f'replaying {source}', (('source', source),))
    values = (('source', source),) + _values(stats)
    if stats.health in (BusHealth.BUS_OFF, BusHealth.CONNECTING, BusHealth.CLOSED):
        text = stats.health.value + (f': {stats.last_error}' if stats.last_error else '')
        return StatusReport(Level.ERROR, name, text, values)
    if stats.health in (BusHealth.PASSIVE, BusHealth.WARNING):
        return StatusReport(Level.WARN, name, stats.health.value, values)
    if stats.idle:
        return StatusReport(Level.WARN, name, 'no frames received', values)
    if stats.frames_dropped:
        return StatusReport(Level.WARN, name, f'{stats.frames_dropped} frames dropped '
                            '(receive queue full)', values)
    return StatusReport(Level.OK, name, 'active', values)


def decode_report(stats: DecodeStats) -> StatusReport:
    bad = stats.wrong_length + stats.undecodable
    level = Level.WARN if bad else Level.OK
    text = f'{bad} bad frames' if bad else 'ok'
    if stats.unknown_id:
        text += f', {stats.unknown_id} unknown ids ignored'
    return StatusReport(level, 'bridge: decoding', text, _values(stats))


def command_report(state: CommandState) -> StatusReport:
    name = 'bridge: damper command'
    since = state.since_last_command_s
    values = _values(state)
    if state.timed_out:
        why = ('no /damper/command received yet' if math.isinf(since) else
               f'no /damper/command for {since:.3f} s (timeout {state.timeout_s:g} s)')
        return StatusReport(Level.ERROR, name, f'{why}: transmitting 0 A (passive)', values)
    return StatusReport(Level.OK, name, 'forwarding /damper/command', values)


def claim_report(status: ClaimStatus) -> StatusReport:
    """The J1939 address: OK claimed, WARN claiming (or inactive), ERROR cannot claim."""
    name = 'bridge: J1939 address'
    who = f'NAME 0x{status.name:016X}'
    values = (('state', status.state.value), ('address', f'0x{status.address:02X}'),
              ('preferred_address', f'0x{status.preferred_address:02X}'),
              ('name', f'0x{status.name:016X}'), ('error', status.error),
              ('contentions_won', str(status.contentions_won)),
              ('contentions_lost', str(status.contentions_lost)),
              ('claim_frames_sent', str(status.claim_frames_sent)),
              ('command_frames_held', str(status.frames_held)),
              ('samples_withheld', str(status.samples_withheld)))
    if status.state is ClaimState.CLAIMED:
        return StatusReport(Level.OK, name, f'claimed 0x{status.address:02X} ({who})', values)
    if status.state is ClaimState.CANNOT_CLAIM:
        return StatusReport(Level.ERROR, name, f'{status.error} ({who}): no damper frames sent, '
                            'sensor topics withheld', values)
    if status.state is ClaimState.CLAIMING:
        return StatusReport(Level.WARN, name, f'claiming 0x{status.address:02X} ({who}): no '
                            f'damper frames until the claim stands {CLAIM_HOLDOFF_S * 1e3:g} ms', values)
    return StatusReport(Level.WARN, name, f'not claimed ({who}): bus not connected', values)
