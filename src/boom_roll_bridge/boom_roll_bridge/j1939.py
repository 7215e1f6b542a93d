"""J1939-81 address claim: the bridge's 64-bit NAME and the claim of its source address.

A pure state machine (no rclpy, no threads, no sleeps): the owner feeds it every received
frame (``on_frame(msg, now)``), calls ``poll(now)`` periodically and sends the frames both
return; ``can_transmit`` tells whether the application may transmit from ``address``.
Time ``now`` is in seconds on any monotonic clock.

Sequence (J1939-81 4.5): ``start`` sends Address Claimed (PGN 0xEE00, to global, data = NAME
little endian) for the preferred address; the claim must stand 250 ms without contention
before anything else is sent. An Address Claimed for our address from another NAME is decided
by the NAMEs: the lower one wins. The winner re-sends its claim; the loser, if arbitrary
address capable, claims the next free address of the self-configurable range 128-247 (one
no other ECU has claimed or sent from), otherwise sends Cannot Claim (source 0xFE) and stays
silent. A Request (PGN 0xEA00) for PGN 0xEE00, to global or to us, is answered with our
claim at once, or with Cannot Claim after a pseudo-random 0-153 ms (from ``poll``).
"""
from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import can

from boom_roll_bridge.errors import BridgeConfigError

PGN_ADDRESS_CLAIMED = 0xEE00
PGN_REQUEST = 0xEA00
GLOBAL_ADDRESS = 0xFF
NULL_ADDRESS = 0xFE  # the source of Cannot Claim, and of a node without an address
CLAIM_HOLDOFF_S = 0.25  # a claim must stand this long before other traffic (J1939-81)
SELF_CONFIGURABLE = range(128, 248)  # addresses an arbitrary-address-capable ECU may take
PRIORITY = 6  # default priority of Address Claimed / Request

# NAME fields: (name, bit offset, bit width), J1939-81 4.1.1; bit 48 is reserved (0).
NAME_LAYOUT: tuple[tuple[str, int, int], ...] = (
    ('identity_number', 0, 21),
    ('manufacturer_code', 21, 11),
    ('ecu_instance', 32, 3),
    ('function_instance', 35, 5),
    ('function', 40, 8),
    ('vehicle_system', 49, 7),
    ('vehicle_system_instance', 56, 4),
    ('industry_group', 60, 3),
    ('arbitrary_address_capable', 63, 1),
)


@dataclass(frozen=True)
class J1939Name:
    """The 64-bit J1939 NAME; lower value = higher priority in address contention."""

    arbitrary_address_capable: bool = True
    industry_group: int = 2  # 2: agricultural and forestry equipment
    vehicle_system_instance: int = 0
    vehicle_system: int = 0
    function: int = 255  # 255: not available / unspecified
    function_instance: int = 0
    ecu_instance: int = 0
    manufacturer_code: int = 0
    identity_number: int = 0

    def __post_init__(self) -> None:
        for name, _, width in NAME_LAYOUT:
            value = getattr(self, name)
            if name == 'arbitrary_address_capable':
                if not isinstance(value, bool):
                    raise ValueError(f'NAME {name}: must be true or false, got {value!r}')
            elif isinstance(value, bool) or not isinstance(value, int) or \
                    not 0 <= value < 1 << width:
                raise ValueError(f'NAME {name}: {value!r} not an integer in '
                                 f'[0, {(1 << width) - 1}]')

    @property
    def value(self) -> int:
        """The NAME as a 64-bit integer."""
        return sum(int(getattr(self, name)) << offset for name, offset, _ in NAME_LAYOUT)

    def to_bytes(self) -> bytes:
        """The 8 data bytes of Address Claimed (little endian)."""
        return self.value.to_bytes(8, 'little')

    @classmethod
    def from_value(cls, value: int) -> J1939Name:
        if not 0 <= value < 1 << 64:
            raise ValueError(f'NAME: {value!r} not a 64-bit unsigned integer')
        kwargs: dict[str, Any] = {name: (value >> offset) & ((1 << width) - 1)
                                  for name, offset, width in NAME_LAYOUT}
        kwargs['arbitrary_address_capable'] = bool(kwargs['arbitrary_address_capable'])
        return cls(**kwargs)


@dataclass(frozen=True)
class J1939Config:
    """The ``j1939:`` section of bridge.yaml: our NAME and the address we claim first."""

    name: J1939Name = field(default_factory=J1939Name)
    preferred_address: int = 0x27

    def __post_init__(self) -> None:
        a = self.preferred_address
        if isinstance(a, bool) or not isinstance(a, int) or not 0 <= a <= 253:
            raise ValueError(f'preferred_address: {a!r} not an integer in [0, 253]')

    @classmethod
    def from_mapping(cls, data: Any, where: str = 'j1939') -> J1939Config:
        """From the parsed YAML section; BridgeConfigError naming ``where.<key>`` and the range.

        Keys: ``preferred_address`` and the J1939Name fields; every key is optional.
        """
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise BridgeConfigError(f'{where}: must be a mapping, got {data!r}')
        name_keys = [f.name for f in fields(J1939Name)]
        allowed = ['preferred_address', *name_keys]
        for key in data:
            if key not in allowed:
                raise BridgeConfigError(f'{where}.{key}: unknown key; allowed: '
                                        f'{", ".join(allowed)}')
        try:
            name = J1939Name(**{k: data[k] for k in name_keys if k in data})
        except ValueError as exc:
            key = str(exc).split(':')[0].removeprefix('NAME ')
            raise BridgeConfigError(f'{where}.{key}: {str(exc).split(": ", 1)[1]}') from None
        try:
            return cls(name, data.get('preferred_address', 0x27))
        except ValueError as exc:
            raise BridgeConfigError(f'{where}.{exc}') from None


class ClaimState(enum.Enum):
    IDLE = 'idle'  # start() not called yet, or stop(): silent
    CLAIMING = 'claiming'  # claim sent, not yet 250 ms without contention
    CLAIMED = 'claimed'  # the address is ours: the application may transmit
    CANNOT_CLAIM = 'cannot claim'  # lost and not arbitrary address capable: silent


def frame_id(pgn: int, source: int, destination: int = GLOBAL_ADDRESS,
             priority: int = PRIORITY) -> int:
    """A 29-bit J1939 identifier; for PDU1 PGNs (PF < 240) ``destination`` goes into PS."""
    pf = (pgn >> 8) & 0xFF
    ps = destination if pf < 240 else pgn & 0xFF
    return (priority << 26) | ((pgn & 0x30000) | (pf << 8) | ps) << 8 | source


def with_source(msg: can.Message, address: int) -> can.Message:
    """A copy of a 29-bit frame sent from ``address`` (the DBC's IDs carry 0x27)."""
    return can.Message(arbitration_id=(msg.arbitration_id & ~0xFF) | address,
                       is_extended_id=True, data=msg.data, dlc=msg.dlc,
                       timestamp=msg.timestamp)


def request_for_address_claimed(source: int = NULL_ADDRESS,
                                destination: int = GLOBAL_ADDRESS) -> can.Message:
    """Request (PGN 0xEA00) for PGN 0xEE00: every ECU (or ``destination``) answers its claim."""
    return can.Message(arbitration_id=frame_id(PGN_REQUEST, source, destination),
                       is_extended_id=True, data=PGN_ADDRESS_CLAIMED.to_bytes(3, 'little'))


class AddressClaimer:
    """The J1939-81 address-claim state machine of one ECU (see the module docstring)."""

    def __init__(self, config: J1939Config | None = None) -> None:
        self.config = config or J1939Config()
        self.name = self.config.name
        self._name_value = self.name.value
        self._state = ClaimState.IDLE
        self._address = self.config.preferred_address
        self._claimed_at = 0.0
        self._others: dict[int, int] = {}  # address -> NAME value of other ECUs' claims
        self._in_use: set[int] = set()  # source addresses seen in traffic (claimed or not)
        self._error = ''
        self._cannot_claim_due: float | None = None
        # 0.6 ms x a byte of the NAME: 0-153 ms, fixed per ECU, different between ECUs.
        self.cannot_claim_delay_s = 0.0006 * (self._name_value * 0x9E3779B97F4A7C15 >> 56 & 0xFF)
        self.contentions_won = 0
        self.contentions_lost = 0

    @property
    def state(self) -> ClaimState:
        return self._state

    @property
    def address(self) -> int:
        """The address claimed (or being claimed); NULL_ADDRESS (0xFE) after Cannot Claim."""
        return self._address

    @property
    def can_transmit(self) -> bool:
        """True once the claim has stood CLAIM_HOLDOFF_S without contention."""
        return self._state is ClaimState.CLAIMED

    @property
    def error(self) -> str:
        """Why we cannot transmit, for /diagnostics ('' while claiming normally or claimed)."""
        return self._error

    def start(self, now: float) -> list[can.Message]:
        """Claim the preferred address (again, e.g. after a bus reconnect); frames to send."""
        self._others.clear()
        self._in_use.clear()
        self._error = ''
        self._cannot_claim_due = None
        return self._claim(self.config.preferred_address, now)

    def stop(self) -> None:
        """Leave the bus (the owner deactivated): silent, ignoring frames until ``start``."""
        self._state, self._address = ClaimState.IDLE, self.config.preferred_address
        self._cannot_claim_due = None

    def poll(self, now: float) -> list[can.Message]:
        """Advance the clock: a claim that stood CLAIM_HOLDOFF_S becomes CLAIMED."""
        if self._state is ClaimState.CLAIMING and now - self._claimed_at >= CLAIM_HOLDOFF_S:
            self._state = ClaimState.CLAIMED
        if self._cannot_claim_due is not None and now >= self._cannot_claim_due:
            self._cannot_claim_due = None
            if self._state is ClaimState.CANNOT_CLAIM:
                return [self._claim_frame()]
        return []

    def on_frame(self, msg: can.Message, now: float) -> list[can.Message]:
        """Handle one received frame; returns the frames to send in answer (often none)."""
        if not msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame:
            return []
        can_id = msg.arbitration_id
        pf, ps, source = (can_id >> 16) & 0xFF, (can_id >> 8) & 0xFF, can_id & 0xFF
        page = (can_id >> 8) & 0x30000
        if page or self._state is ClaimState.IDLE:
            return []
        if source < NULL_ADDRESS and source != self._address:
            # An ECU that sent before we came (its claim unseen), or one that never claims:
            # moving onto its address would put two senders behind one source address.
            self._in_use.add(source)
        if pf == PGN_ADDRESS_CLAIMED >> 8 and len(msg.data) >= 8:
            return self._on_claim(source, int.from_bytes(bytes(msg.data[:8]), 'little'), now)
        if pf == PGN_REQUEST >> 8 and bytes(msg.data[:3]) == PGN_ADDRESS_CLAIMED.to_bytes(3, 'little') \
                and (ps == GLOBAL_ADDRESS or ps == self._address):
            if self._state is ClaimState.CANNOT_CLAIM:
                # J1939-81: Cannot Claim answers a request after a pseudo-random 0-153 ms, so
                # several unclaimed ECUs do not collide; sent by poll().
                self._cannot_claim_due = now + self.cannot_claim_delay_s
                return []
            return [self._claim_frame()]
        return []

    # --- internals ---------------------------------------------------------------------------

    def _on_claim(self, source: int, name: int, now: float) -> list[can.Message]:
        if name == self._name_value:
            return []  # our own frame echoed back (receive_own_messages)
        for address in [a for a, n in self._others.items() if n == name]:
            del self._others[address]  # that ECU moved
        if source == NULL_ADDRESS:
            return []  # someone else's Cannot Claim
        self._others[source] = name
        if source != self._address or self._state is ClaimState.CANNOT_CLAIM:
            return []
        if self._name_value < name:  # we win: defend the address
            self.contentions_won += 1
            if self._state is ClaimState.CLAIMING:
                self._claimed_at = now  # the claim must stand 250 ms uncontested
            return [self._claim_frame()]
        self.contentions_lost += 1
        lost = f'address 0x{source:02X} lost to NAME 0x{name:016X}'
        if self.name.arbitrary_address_capable:
            nxt = self._next_free(source)
            if nxt is not None:
                return self._claim(nxt, now)
            self._error = f'{lost}; no free address in 128-247: cannot claim'
        else:
            self._error = f'{lost}; not arbitrary address capable: cannot claim'
        self._state, self._address = ClaimState.CANNOT_CLAIM, NULL_ADDRESS
        return [self._claim_frame()]

    def _next_free(self, lost: int) -> int | None:
        lo, n = SELF_CONFIGURABLE.start, len(SELF_CONFIGURABLE)
        first = lost + 1 if lost in SELF_CONFIGURABLE else lo
        for i in range(n):
            candidate = lo + (first - lo + i) % n
            if candidate not in self._others and candidate not in self._in_use:
                return candidate
        return None

    def _claim(self, address: int, now: float) -> list[can.Message]:
        self._state, self._address, self._claimed_at = ClaimState.CLAIMING, address, now
        return [self._claim_frame()]

    def _claim_frame(self) -> can.Message:
        # In CANNOT_CLAIM the address is NULL_ADDRESS: the same frame is Cannot Claim.
        return can.Message(arbitration_id=frame_id(PGN_ADDRESS_CLAIMED, self._address),
                           is_extended_id=True, data=self.name.to_bytes())
