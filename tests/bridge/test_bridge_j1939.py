"""The bridge node's J1939-81 address claim on python-can's virtual bus (in-process): claim then
transmit, contention won and lost, Cannot Claim (silence, ERROR, the controller fails safe),
requests answered, and the switch that turns it off."""
from __future__ import annotations

import time
from pathlib import Path

import can
import numpy as np
import pytest
from can.interfaces.virtual import VirtualBus

from boom_roll_bridge.j1939 import (
    CLAIM_HOLDOFF_S,
    NULL_ADDRESS,
    AddressClaimer,
    J1939Config,
    J1939Name,
    request_for_address_claimed,
)
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'
CMD_PGN_ID = 0x0CEF5300  # DCMD without its source address
CLAIM_PGN = 0xEE00
# The mapping's NAME (arbitrary address capable, industry group 2, all else 0 but function 255).
BRIDGE_NAME = J1939Name(function=255).value
LOWER = J1939Name(arbitrary_address_capable=False, industry_group=2, function=0, identity_number=7)  # wins
HIGHER = J1939Name(arbitrary_address_capable=True, industry_group=3)  # loses
ERROR, OK = b'\x02', b'\x00'


def is_claim(f: can.Message) -> bool:
    return f.is_extended_id and (f.arbitration_id >> 8) & 0xFF00 == CLAIM_PGN


def is_command(f: can.Message) -> bool:
    return f.is_extended_id and f.arbitration_id & ~0xFF == CMD_PGN_ID


def claim_from(address: int, name: J1939Name) -> can.Message:
    return can.Message(arbitration_id=0x18EEFF00 | address, is_extended_id=True,
                       data=name.to_bytes())


class Tap:
    """Every frame on the channel in bus order (a receive thread of its own). Times are the
    frames' own: the virtual bus stamps each with time.time() as it is sent."""

    def __init__(self, channel: str) -> None:
        self.bus = can.Bus(interface='virtual', channel=channel)
        self.frames: list[can.Message] = []
        self._notifier = can.Notifier(self.bus, [self.frames.append], timeout=0.01)

    def of(self, predicate) -> list[can.Message]:
        return [f for f in list(self.frames) if predicate(f)]

    def close(self) -> None:
        self._notifier.stop()
        self.bus.shutdown()


class Rig:
    """BridgeNode (+ optionally ControllerNode) on one executor, a probe for /diagnostics and
    controller/status, a tap on the bus and the machine's end of it (the damper ECU)."""

    def __init__(self, context, channel: str, *, controller: bool = False, bus_opener=None,
                 **params) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        from boom_roll_bridge.damper_ecu import DamperEcu, load_ecu_codec, open_ecu_bus
        from boom_roll_bridge.node import BridgeNode
        from boom_roll_msgs.msg import ControllerStatus, DamperCommand

        self.tap = Tap(channel)
        ecu_codec = load_ecu_codec(str(BRIDGE_YAML))
        self.ecu = DamperEcu(open_ecu_bus(channel, ecu_codec), ecu_codec)
        values = {'config_file': str(BRIDGE_YAML), 'command_timeout': 5.0, **params}
        if bus_opener is None:
            values.update(interface='virtual', channel=channel)
        self.nodes: list = []
        self.bridge = BridgeNode(context=context, start_parameter_services=False,
                                 bus_opener=bus_opener,
                                 parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        self.nodes.append(self.bridge)
        if controller:
            from boom_roll_controller.node import ControllerNode
            # Style 5 needs the chassis roll rate (the default, constant damping, needs no input).
            self.nodes.append(ControllerNode(context=context, start_parameter_services=False,
                                             parameter_overrides=[Parameter('style', value='5')]))
        self.probe = Node('probe', context=context, start_parameter_services=False)
        self.nodes.append(self.probe)
        self.diags: list = []
        self.status: list = []
        self.probe.create_subscription(DiagnosticArray, '/diagnostics', self.diags.append, 100)
        self.probe.create_subscription(ControllerStatus, '/controller/status', self.status.append, 100)
        self.cmd_pub = self.probe.create_publisher(DamperCommand, '/damper/command', 10)
        self.executor = SingleThreadedExecutor(context=context)
        for node in self.nodes:
            self.executor.add_node(node)

    def command(self, amps: float) -> None:
        from boom_roll_msgs.msg import DamperCommand
        self.cmd_pub.publish(DamperCommand(currents=[amps] * 4, damping_rate=1e4, mode=1))

    def sensors(self) -> None:
        """One fresh sample of every sensor the controller needs, as the machine sends them."""
        t = time.time()
        self.ecu.send(ChassisSample(t, 0.01, 0.0, 0.0, 0.0, 3.0, ChassisSource.GPS, True))
        self.ecu.send(BoomSample(t, 0.0, 0.0, 0.3, 0.0, 0.3, 0.0, True, True))
        self.ecu.send(HeightsSample(t, ('L2', 'L1', 'R1', 'R2'), np.zeros(4), np.ones(4),
                                    np.ones(4, dtype=bool), 1.0))

    def address_status(self):
        for array in reversed(self.diags):
            for s in array.status:
                if s.name == 'bridge: J1939 address':
                    return s
        return None

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.ecu.bus.shutdown()
        self.tap.close()


@pytest.fixture
def rig(ros_context, channel):
    made: list[Rig] = []

    def make(**kwargs) -> Rig:
        made.append(Rig(ros_context, channel, **kwargs))
        return made[-1]

    yield make
    for r in made:
        r.close()


def spin_for(spin, rig: Rig, seconds: float) -> None:
    end = time.monotonic() + seconds
    spin(rig.executor, lambda: time.monotonic() >= end, seconds + 5.0)


def test_claims_first_then_transmits_from_the_claimed_address(rig, spin) -> None:
    r = rig()
    assert spin(r.executor, lambda: r.tap.of(is_command), 10.0)
    claims, commands = r.tap.of(is_claim), r.tap.of(is_command)
    assert claims, 'no Address Claimed on the bus'
    claim = claims[0]
    assert claim.arbitration_id == 0x18EEFF27
    assert int.from_bytes(claim.data, 'little') == BRIDGE_NAME
    # No damper frame before the claim stood its hold-off.
    assert commands[0].timestamp - claim.timestamp >= CLAIM_HOLDOFF_S - 0.005
    assert {f.arbitration_id for f in commands} == {0x0CEF5327}
    assert r.bridge.can_transmit
    assert spin(r.executor, lambda: (s := r.address_status()) is not None and s.level == OK, 10.0)
    assert 'claimed 0x27' in r.address_status().message


def test_a_lower_name_takes_the_address_and_the_bridge_moves(rig, spin) -> None:
    r = rig()
    r.sensors()  # the machine's ECUs send from 0x80 (GPS), 0x51, 0x52: not free to move onto
    assert spin(r.executor, lambda: r.bridge.can_transmit and r.tap.of(is_command), 10.0)
    r.tap.bus.send(claim_from(0x27, LOWER))
    t_lost = time.time()
    assert spin(r.executor, lambda: any(f.arbitration_id == 0x18EEFF81 for f in r.tap.of(is_claim)), 10.0)
    r.command(1.0)
    assert spin(r.executor, lambda: any(f.arbitration_id == 0x0CEF5381 for f in r.tap.of(is_command)), 10.0)
    moved_at = next(f.timestamp for f in r.tap.of(is_claim) if f.arbitration_id == 0x18EEFF81)
    # Nothing more from the lost address once the loss was handled, and 250 ms of silence.
    late = [f for f in r.tap.of(is_command) if f.arbitration_id == 0x0CEF5327
            and f.timestamp > moved_at]
    assert late == []
    first_new = min(f.timestamp for f in r.tap.of(is_command) if f.arbitration_id == 0x0CEF5381)
    assert first_new - moved_at >= CLAIM_HOLDOFF_S - 0.005 and moved_at >= t_lost
    # The damper ECU takes the command from the new address.
    got = []
    assert spin(r.executor, lambda: (c := r.ecu.poll_command(0.0)) is not None and (
        got.append(c) or np.allclose(c.currents, 1.0)), 10.0)
    assert spin(r.executor, lambda: (s := r.address_status()) is not None
                and 'claimed 0x81' in s.message, 10.0)


def test_a_higher_name_loses_and_the_bridge_keeps_its_address(rig, spin) -> None:
    r = rig()
    assert spin(r.executor, lambda: r.bridge.can_transmit, 10.0)
    contender = AddressClaimer(J1939Config(HIGHER, 0x27))
    for frame in contender.start(time.monotonic()):
        r.tap.bus.send(frame)
    n_claims = len(r.tap.of(lambda f: f.arbitration_id == 0x18EEFF27))
    # The bridge defends: its claim again, from 0x27; the contender, hearing it, moves.
    assert spin(r.executor, lambda: len(r.tap.of(lambda f: f.arbitration_id == 0x18EEFF27)) > n_claims, 10.0)
    defence = r.tap.of(lambda f: f.arbitration_id == 0x18EEFF27)[-1]
    for frame in contender.on_frame(defence, time.monotonic()):
        r.tap.bus.send(frame)
    assert contender.address != 0x27
    r.command(0.5)
    assert spin(r.executor, lambda: r.ecu.poll_command(0.0) is not None, 10.0)
    spin_for(spin, r, 0.1)
    assert r.bridge.can_transmit
    assert {f.arbitration_id for f in r.tap.of(is_command)} == {0x0CEF5327}
    assert r.bridge._link.claimer.contentions_won >= 1


class TappedBus(VirtualBus):
    """A virtual bus endpoint that lets a contender hear each frame as it is sent, so the
    contender's answer is on the bus before the bridge's next step (no race with a thread)."""

    def __init__(self, channel: str, hear) -> None:
        super().__init__(channel=channel)
        self._hear = hear

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        super().send(msg, timeout)
        self._hear(msg)


class Contender:
    """Another ECU with a lower NAME that wants 0x27: it defends it against the bridge."""

    def __init__(self, channel: str) -> None:
        self.bus = can.Bus(interface='virtual', channel=channel)
        self.claimer = AddressClaimer(J1939Config(LOWER, 0x27))
        self.claimer.start(time.monotonic())  # its claim went out before the bridge came

    def hear(self, frame: can.Message) -> None:
        for answer in self.claimer.on_frame(frame, time.monotonic()):
            self.bus.send(answer)


@pytest.mark.parametrize('contended', [True, False], ids=['contender', 'alone'])
def test_cannot_claim_is_silent_an_error_and_the_controller_fails_safe(rig, spin, channel,
                                                                       contended) -> None:
    contender = Contender(channel) if contended else None
    opened: list[can.BusABC] = []

    def opener() -> can.BusABC:
        opened.append(TappedBus(channel, contender.hear if contender else lambda f: None))
        return opened[-1]

    try:
        r = rig(controller=True, bus_opener=opener, **{'j1939.arbitrary_address_capable': False})
        end = time.monotonic() + 3 * CLAIM_HOLDOFF_S + 0.5
        while time.monotonic() < end:  # fresh sensor frames and commands throughout
            r.sensors()
            spin_for(spin, r, 0.05)
        assert spin(r.executor, lambda: len(r.status) >= 3 and r.address_status() is not None, 10.0)
        status, diag = r.status[-1], r.address_status()
        commands = r.tap.of(is_command)
        if contended:
            assert commands == [], 'a damper frame went out without an address'
            assert any(f.arbitration_id == 0x18EEFF00 | NULL_ADDRESS for f in r.tap.of(is_claim))
            assert diag.level == ERROR and 'cannot claim' in diag.message
            assert f'{J1939Name(arbitrary_address_capable=False, function=255).value:016X}' \
                in diag.message
            assert status.failsafe, 'the controller steers dampers the bridge cannot reach'
        else:
            assert commands and diag.level == OK
            assert not status.failsafe, status.failsafe_reason
    finally:
        if contender is not None:
            contender.bus.shutdown()
        for bus in opened:
            bus.shutdown()


def test_every_reconnect_claims_again(rig, spin, channel) -> None:
    opened: list[can.BusABC] = []

    def opener() -> can.BusABC:
        opened.append(can.Bus(interface='virtual', channel=channel))
        return opened[-1]

    r = rig(bus_opener=opener)
    assert spin(r.executor, lambda: r.bridge.can_transmit, 10.0)
    assert len(r.tap.of(is_claim)) == 1
    opened[0].shutdown()  # the interface goes away under the node; it reopens
    assert spin(r.executor, lambda: len(opened) >= 2 and r.bridge.bus.connected, 10.0)
    assert spin(r.executor, lambda: len(r.tap.of(is_claim)) == 2, 10.0)
    reclaim = r.tap.of(is_claim)[1]
    assert reclaim.arbitration_id == 0x18EEFF27
    assert spin(r.executor, lambda: any(f.timestamp > reclaim.timestamp for f in r.tap.of(is_command)), 10.0)
    first = min(f.timestamp for f in r.tap.of(is_command) if f.timestamp > reclaim.timestamp)
    assert first - reclaim.timestamp >= CLAIM_HOLDOFF_S - 0.005, 'sent before the new claim stood'


def test_requests_for_address_claimed_are_answered(rig, spin) -> None:
    r = rig()
    assert spin(r.executor, lambda: r.bridge.can_transmit, 10.0)
    for destination in (0xFF, 0x27, 0x30):  # global, to us, to someone else
        before = len(r.tap.of(is_claim))
        r.tap.bus.send(request_for_address_claimed(destination=destination))
        spin_for(spin, r, 0.15)
        answers = r.tap.of(is_claim)[before:]
        if destination == 0x30:
            assert answers == [], 'answered a request addressed to another ECU'
        else:
            assert [f.arbitration_id for f in answers] == [0x18EEFF27], hex(destination)
            assert int.from_bytes(answers[0].data, 'little') == BRIDGE_NAME


def test_claiming_off_sends_from_the_dbc_id_at_once(rig, spin) -> None:
    r = rig(**{'j1939.address_claim': False})
    assert spin(r.executor, lambda: r.tap.of(is_command), 10.0)
    assert r.tap.of(is_claim) == []
    assert r.bridge.reports()[-1].name != 'bridge: J1939 address'


def test_the_name_comes_from_the_parameters(rig, spin) -> None:
    r = rig(**{'j1939.identity_number': 4242, 'j1939.preferred_address': 0x2A})
    assert spin(r.executor, lambda: r.tap.of(is_claim), 10.0)
    claim = r.tap.of(is_claim)[0]
    assert claim.arbitration_id == 0x18EEFF2A
    assert int.from_bytes(claim.data, 'little') == J1939Name(function=255, identity_number=4242).value


BAD_J1939_PARAMETERS = [
    ('j1939.preferred_address', 254, r'allowed an integer in \[0, 253\]'),
    ('j1939.industry_group', 8, r'allowed an integer in \[0, 7\]'),
    ('j1939.identity_number', -1, r'allowed an integer in \[0, 2097151\]'),
    ('j1939.address_claim', 'yes', r'allowed true or false'),
]


@pytest.fixture(scope='module')
def refused() -> Refusals:
    """Each bad parameter's bridge, constructed in one process of its own (support.refused_nodes)."""
    base = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': 'refusals'}
    return refuse_in_a_process({name: Refusal('bridge', {**base, name: value})
                                for name, value, _ in BAD_J1939_PARAMETERS}, subprocess_env(5))


@pytest.mark.parametrize('name, value, why', BAD_J1939_PARAMETERS)
def test_bad_j1939_parameters_refused_in_one_line(refused, name, value, why) -> None:
    from boom_roll_bridge.errors import BridgeConfigError

    with pytest.raises(BridgeConfigError, match=rf"parameter '{name}' = .* invalid: {why}"):
        refused.raise_for(name)


@pytest.mark.parametrize('by_pgn', [True, False], ids=['match by PGN', 'exact IDs'])
def test_the_damper_ecu_takes_the_command_from_any_claimed_address(tmp_path, by_pgn) -> None:
    from boom_roll_bridge.codec import load_codec
    from boom_roll_bridge.damper_ecu import EcuCodec
    from boom_roll_bridge.j1939 import with_source
    from boom_roll_common.samples import DamperCommandSample, DamperMode

    mapping = tmp_path / 'bridge.yaml'
    mapping.write_text(BRIDGE_YAML.read_text().replace(
        'match_j1939_by_pgn: true', f'match_j1939_by_pgn: {str(by_pgn).lower()}').replace(
        'dbc: boom_roll.dbc', f'dbc: {REPO / "config" / "boom_roll.dbc"}'))
    bridge, ecu = load_codec(str(mapping)), EcuCodec(load_codec(str(mapping)))
    frame = with_source(bridge.encode_command(DamperCommandSample(
        0.0, np.full(4, 1.5), 1e5, DamperMode.TRIGGERED, '')), 0x81)
    assert frame.arbitration_id == 0x0CEF5381 and bridge.is_command_id(0x0CEF5381, True)
    assert not bridge.is_command_id(0x0CEF5481, True), 'another PGN is not the command'
    (flt,) = ecu.command_filters()
    assert frame.arbitration_id & flt['can_mask'] == flt['can_id'], 'the ECU filters it out'
    command = ecu.decode_command(frame)
    assert command is not None and np.allclose(command.currents, 1.5)
    # The bridge hearing its command (an echo) ignores it rather than counting an unknown ID.
    bridge.decode_all(frame)
    assert bridge.stats.unknown_id == 0 and bridge.stats.ignored == 1


@pytest.mark.parametrize('mapping, claims', [(BRIDGE_YAML, True),
                                             (REPO / 'tests/bridge/files/other_sprayer.yaml', False)],
                         ids=['29-bit J1939 DBC', '11-bit DBC'])
def test_claiming_is_on_by_default_only_on_a_j1939_bus(ros_context, channel, mapping, claims) -> None:
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    node = BridgeNode(context=ros_context, start_parameter_services=False, parameter_overrides=[
        Parameter('config_file', value=str(mapping)), Parameter('interface', value='virtual'),
        Parameter('channel', value=channel)])
    try:
        assert node.get_parameter('j1939.address_claim').value is claims
        assert (node.reports()[-1].name == 'bridge: J1939 address') is claims
        assert node.can_transmit is not claims  # claiming: not before 250 ms
    finally:
        node.destroy_node()


def test_the_link_reports_each_claim_change_once() -> None:
    from boom_roll_bridge.j1939_link import AddressLink

    now = [0.0]
    sent: list[can.Message] = []
    link = AddressLink(J1939Config(J1939Name(arbitrary_address_capable=True, function=255)),
                       lambda f: sent.append(f) is None, clock=lambda: now[0])
    link.poll(1)
    assert [f.arbitration_id for f in sent] == [0x18EEFF27] and link.pop_events() == []
    now[0] = CLAIM_HOLDOFF_S
    link.poll(1)
    link.poll(1)
    assert link.pop_events() == [(False, f'J1939 address 0x27 claimed (NAME 0x{BRIDGE_NAME:016X})')]
    link.on_frame(claim_from(0x27, LOWER))
    (event,) = link.pop_events()
    assert event[0] and 'claiming 0x80' in event[1]
    link.poll(2)  # a new connection: the preferred address again, not a loss
    assert link.pop_events() == [] and link.status().address == 0x27
    assert link.outgoing(claim_from(0x27, LOWER)) is None and link.status().frames_held == 1


def test_the_placeholder_name_is_refused_on_a_real_bus_in_one_line(ros_subprocess_env) -> None:
    import subprocess

    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix('boom_roll_bridge')) / 'lib' / 'boom_roll_bridge' / 'bridge'
    done = subprocess.run([str(exe), '--ros-args', '-p', 'interface:=socketcan', '-p', 'channel:=can7'],
                          env=ros_subprocess_env(6), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        'bridge: refusing to start: j1939.*: the J1939 NAME is the shipped placeholder (manufacturer_code 0, '
        'identity_number 0): set j1939.identity_number (unique per unit, e.g. its serial number) and '
        'j1939.manufacturer_code, or j1939.address_claim:=false on a bus that is not J1939']


def test_check_identity_passes_a_set_name_and_the_virtual_bus() -> None:
    from boom_roll_bridge.errors import BridgeConfigError
    from boom_roll_bridge.j1939 import J1939Config, J1939Name
    from boom_roll_bridge.j1939_params import check_identity

    placeholder = J1939Config(J1939Name(), 0x27)
    check_identity(placeholder, 'virtual')
    check_identity(None, 'socketcan')  # claiming off
    check_identity(J1939Config(J1939Name(identity_number=1), 0x27), 'socketcan')
    check_identity(J1939Config(J1939Name(manufacturer_code=5), 0x27), 'socketcan')
    with pytest.raises(BridgeConfigError, match=r'set j1939\.identity_number'):
        check_identity(placeholder, 'socketcan')


def test_two_bridges_of_distinct_names_share_one_bus(ros_context, channel, spin) -> None:
    """Both prefer 0x27: the lower NAME keeps it, the other moves to 128-247; each sends its
    command frames from its own address."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode

    def bridge(name: str, identity: int) -> BridgeNode:
        values = {'config_file': str(BRIDGE_YAML), 'interface': 'virtual', 'channel': channel,
                  'j1939.identity_number': identity, 'j1939.manufacturer_code': 1234}
        return BridgeNode(name, context=ros_context, start_parameter_services=False,
                          parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])

    tap = Tap(channel)
    low, high = bridge('bridge_a', 100), bridge('bridge_b', 200)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (low, high):
        executor.add_node(node)
    try:
        assert spin(executor, lambda: low.can_transmit and high.can_transmit, 10.0)
        assert low._link.claimer.name.value < high._link.claimer.name.value
        assert low._link.claimer.address == 0x27 and 128 <= high._link.claimer.address <= 247
        def command_sources() -> set[int]:
            return {f.arbitration_id & 0xFF for f in tap.of(lambda f: f.arbitration_id & 0xFFFF00 == 0xEF5300)}

        assert spin(executor, lambda: {0x27, high._link.claimer.address} <= command_sources(), 10.0)
    finally:
        executor.shutdown()
        low.destroy_node()
        high.destroy_node()
        tap.close()
