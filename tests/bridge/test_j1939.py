"""J1939-81 address claim (boom_roll_bridge.j1939): NAME, claim, request, contention."""
from __future__ import annotations

from pathlib import Path

import can
import pytest
import yaml

from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_bridge.j1939 import (
    CLAIM_HOLDOFF_S,
    NULL_ADDRESS,
    AddressClaimer,
    ClaimState,
    J1939Config,
    J1939Name,
    request_for_address_claimed,
    with_source,
)
from boom_roll_bridge.mapping import load_bridge_config

BRIDGE_YAML = Path(__file__).resolve().parents[2] / 'config' / 'bridge.yaml'

NAME = J1939Name(arbitrary_address_capable=True, industry_group=2, vehicle_system_instance=1,
                 vehicle_system=3, function=130, function_instance=4, ecu_instance=1,
                 manufacturer_code=0x3FF, identity_number=0x12345)


def claim_from(source: int, name: int) -> can.Message:
    return can.Message(arbitration_id=0x18EEFF00 | source, is_extended_id=True,
                       data=name.to_bytes(8, 'little'))


def started(config: J1939Config | None = None, now: float = 0.0) -> AddressClaimer:
    ac = AddressClaimer(config or J1939Config(NAME))
    ac.start(now)
    return ac


def test_name_encoding_bit_layout() -> None:
    # J1939-81 4.1.1: AAC 63, industry group 60-62, VS instance 56-59, VS 49-55, reserved 48,
    # function 40-47, function instance 35-39, ECU instance 32-34, mfr 21-31, identity 0-20.
    expected = (1 << 63 | 2 << 60 | 1 << 56 | 3 << 49 | 130 << 40 | 4 << 35 | 1 << 32
                | 0x3FF << 21 | 0x12345)
    assert NAME.value == expected
    assert NAME.to_bytes() == expected.to_bytes(8, 'little')
    assert J1939Name.from_value(expected) == NAME


@pytest.mark.parametrize('key, value, match', [
    ('industry_group', 8, r'j1939\.industry_group: 8 not an integer in \[0, 7\]'),
    ('vehicle_system', 128, r'j1939\.vehicle_system: 128 not an integer in \[0, 127\]'),
    ('function', -1, r'j1939\.function: -1 not an integer in \[0, 255\]'),
    ('manufacturer_code', 2048, r'j1939\.manufacturer_code: 2048 not an integer in \[0, 2047\]'),
    ('identity_number', 1 << 21, r'j1939\.identity_number: 2097152 not an integer in '
                                 r'\[0, 2097151\]'),
    ('ecu_instance', 'one', r"j1939\.ecu_instance: 'one' not an integer in \[0, 7\]"),
    ('arbitrary_address_capable', 1, r'j1939\.arbitrary_address_capable: must be true or false'),
    ('preferred_address', 254, r'j1939\.preferred_address: 254 not an integer in \[0, 253\]'),
    ('bogus', 1, r'j1939\.bogus: unknown key'),
])
def test_config_refused_naming_key_and_range(key: str, value: object, match: str) -> None:
    with pytest.raises(BridgeConfigError, match=match):
        J1939Config.from_mapping({key: value})


def test_config_from_mapping() -> None:
    config = J1939Config.from_mapping({'preferred_address': 0x30, 'function': 130})
    assert config.preferred_address == 0x30 and config.name.function == 130
    assert J1939Config.from_mapping(None) == J1939Config()
    assert J1939Config().preferred_address == 0x27


def test_claim_sequence_and_250ms_holdoff() -> None:
    ac = AddressClaimer(J1939Config(NAME))
    assert ac.state is ClaimState.IDLE and not ac.can_transmit
    frames = ac.start(10.0)
    assert [(f.arbitration_id, bytes(f.data)) for f in frames] == [(0x18EEFF27, NAME.to_bytes())]
    assert frames[0].is_extended_id
    assert ac.state is ClaimState.CLAIMING and ac.address == 0x27
    assert ac.poll(10.0 + CLAIM_HOLDOFF_S - 0.001) == [] and not ac.can_transmit
    ac.poll(10.0 + CLAIM_HOLDOFF_S)
    assert ac.can_transmit and ac.state is ClaimState.CLAIMED and ac.error == ''


@pytest.mark.parametrize('destination, answered', [(0xFF, True), (0x27, True), (0x53, False)])
def test_request_for_address_claimed_answered(destination: int, answered: bool) -> None:
    ac = started()
    out = ac.on_frame(request_for_address_claimed(destination=destination), 0.1)
    assert [(f.arbitration_id, bytes(f.data)) for f in out] == (
        [(0x18EEFF27, NAME.to_bytes())] if answered else [])


def test_request_for_another_pgn_ignored() -> None:
    ac = started()
    req = can.Message(arbitration_id=0x18EAFF80, is_extended_id=True, data=b'\xca\xfe\x00')
    assert ac.on_frame(req, 0.1) == []


def test_contention_won_keeps_address_and_restarts_holdoff() -> None:
    ac = started()
    out = ac.on_frame(claim_from(0x27, NAME.value + 1), 0.2)
    assert [f.arbitration_id for f in out] == [0x18EEFF27]  # defended
    assert ac.address == 0x27 and ac.contentions_won == 1
    ac.poll(0.3)
    assert not ac.can_transmit  # 250 ms from the defence, not the first claim
    ac.poll(0.45)
    assert ac.can_transmit


def test_contention_won_while_claimed_keeps_transmitting() -> None:
    ac = started()
    ac.poll(1.0)
    assert ac.on_frame(claim_from(0x27, NAME.value + 1), 1.1)[0].arbitration_id == 0x18EEFF27
    assert ac.can_transmit


def test_contention_lost_moves_to_self_configurable_range() -> None:
    ac = started()
    ac.on_frame(claim_from(0x80, 1), 0.01)  # 128 is already someone else's
    ac.poll(1.0)
    out = ac.on_frame(claim_from(0x27, NAME.value - 1), 1.0)
    assert [(f.arbitration_id, bytes(f.data)) for f in out] == [(0x18EEFF81, NAME.to_bytes())]
    assert ac.address == 0x81 and ac.state is ClaimState.CLAIMING and not ac.can_transmit
    ac.poll(1.0 + CLAIM_HOLDOFF_S)
    assert ac.can_transmit and ac.contentions_lost == 1


def test_contention_lost_not_arbitrary_capable_sends_cannot_claim() -> None:
    name = J1939Name(arbitrary_address_capable=False, identity_number=5)
    ac = started(J1939Config(name))
    out = ac.on_frame(claim_from(0x27, 1), 0.1)
    assert [(f.arbitration_id, bytes(f.data)) for f in out] == [(0x18EEFFFE, name.to_bytes())]
    assert ac.state is ClaimState.CANNOT_CLAIM and ac.address == NULL_ADDRESS
    ac.poll(5.0)
    assert not ac.can_transmit
    assert ac.error == ('address 0x27 lost to NAME 0x0000000000000001; not arbitrary address '
                        'capable: cannot claim')
    # a request is answered with Cannot Claim, after the pseudo-random 0-153 ms delay
    delay = ac.cannot_claim_delay_s
    assert 0.0 <= delay <= 0.153
    assert ac.on_frame(request_for_address_claimed(), 5.1) == []
    if delay > 0:
        assert ac.poll(5.1 + delay * 0.5) == []
    assert [f.arbitration_id for f in ac.poll(5.1 + delay)] == [0x18EEFFFE]
    assert ac.poll(5.2 + delay) == []  # once per request


def test_cannot_claim_delays_differ_between_names() -> None:
    delays = {AddressClaimer(J1939Config(J1939Name(identity_number=i))).cannot_claim_delay_s
              for i in range(20)}
    assert len(delays) > 10 and max(delays) <= 0.153


def test_no_free_address_cannot_claim() -> None:
    ac = started()
    for i, address in enumerate(range(128, 248)):
        ac.on_frame(claim_from(address, 10 + i), 0.01)
    ac.on_frame(claim_from(0x27, 1), 0.02)
    assert ac.state is ClaimState.CANNOT_CLAIM and 'no free address in 128-247' in ac.error


def test_own_echo_and_other_traffic_ignored() -> None:
    ac = started()
    assert ac.on_frame(claim_from(0x27, NAME.value), 0.1) == []  # receive_own_messages
    assert ac.on_frame(can.Message(arbitration_id=0x0CF01380, data=bytes(8)), 0.1) == []
    assert ac.on_frame(can.Message(arbitration_id=0x7EE, is_extended_id=False, data=bytes(8)),
                       0.1) == []
    ac.poll(0.3)
    assert ac.can_transmit


def test_with_source_rewrites_the_source_address() -> None:
    frame = can.Message(arbitration_id=0x0CEF5327, data=b'\x01\x02')
    assert with_source(frame, 0x81).arbitration_id == 0x0CEF5381


def test_two_ecus_on_a_virtual_bus_resolve_to_different_addresses(channel: str) -> None:
    low = AddressClaimer(J1939Config(J1939Name(identity_number=1)))
    high = AddressClaimer(J1939Config(J1939Name(identity_number=2)))
    buses = [can.Bus(interface='virtual', channel=channel) for _ in range(2)]
    try:
        now = 0.0
        for ac, bus in zip((low, high), buses):
            for frame in ac.start(now):
                bus.send(frame)
        while now < 1.0:  # simulated time: 10 ms steps, no sleeping
            now += 0.01
            for ac, bus in zip((low, high), buses):
                out = ac.poll(now)
                while (msg := bus.recv(timeout=0.0)) is not None:
                    out += ac.on_frame(msg, now)
                for frame in out:
                    bus.send(frame)
        assert (low.address, high.address) == (0x27, 0x80)
        assert low.can_transmit and high.can_transmit
        assert (low.contentions_won, high.contentions_lost) == (1, 1)
    finally:
        for bus in buses:
            bus.shutdown()


def test_bridge_yaml_j1939_section_loaded_and_checked(tmp_path: Path) -> None:
    config, _ = load_bridge_config(BRIDGE_YAML)
    assert config.j1939.preferred_address == 0x27
    assert config.j1939.name.arbitrary_address_capable
    data = yaml.safe_load(BRIDGE_YAML.read_text())
    data['dbc'] = str(BRIDGE_YAML.parent / 'boom_roll.dbc')
    data['j1939']['vehicle_system_instance'] = 16
    bad = tmp_path / 'bad_bridge.yaml'
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(BridgeConfigError, match=r'bad_bridge\.yaml: j1939\.vehicle_system_instance: '
                                                 r'16 not an integer in \[0, 15\]'):
        load_bridge_config(bad)
