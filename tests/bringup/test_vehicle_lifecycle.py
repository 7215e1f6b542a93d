"""The vehicle drives its managed nodes: configure and activate before the run, deactivate and
cleanup on stop (one 0 A frame last on the bus); a failed transition refuses in one line."""
from __future__ import annotations

import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from boom_roll_common.samples import DamperMode
from support.programs import exe

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'


def labels(nodes) -> list[str]:
    return [node._state_machine.current_state[1] for node in nodes]


def test_vehicle_activates_then_deactivates_and_cleans_up(monkeypatch, capsys):
    import can.interfaces.virtual as virtual

    from boom_roll_bridge.damper_ecu import DamperEcu, load_ecu_codec, open_ecu_bus
    from boom_roll_bringup import vehicle
    from boom_roll_common import program

    channel = f'vehicle-lifecycle-{time.monotonic_ns()}'
    codec = load_ecu_codec(str(BRIDGE_YAML))
    bus = open_ecu_bus(channel, codec)
    ecu = DamperEcu(bus, codec)
    seen: dict[str, list[str]] = {}
    stop = vehicle.stop_managed

    def recording_stop(managed):
        seen['before'] = labels(managed)
        stop(managed)
        seen['after'] = labels(managed)

    monkeypatch.setattr(vehicle, 'stop_managed', recording_stop)
    received: list = []

    def stop_when_transmitting() -> None:  # the vehicle's own stop path: a SIGINT's flag
        deadline = time.monotonic() + 30.0
        while len(received) < 5 and time.monotonic() < deadline:
            if (cmd := ecu.poll_command(0.05)) is not None:
                received.append(cmd)
        program._on_signal(2, None)

    stopper = threading.Thread(target=stop_when_transmitting)
    try:
        stopper.start()
        rc = vehicle.main(['--bridge-config', str(BRIDGE_YAML), '--interface', 'virtual',
                           '--channel', channel])
        stopper.join(10.0)
        assert rc == 0, capsys.readouterr().err[-2000:]
        assert len(received) >= 5
        assert seen == {'before': ['active', 'active'], 'after': ['unconfigured', 'unconfigured']}
        tail = []
        while (cmd := ecu.poll_command(0.0)) is not None:
            tail.append(cmd)
        assert tail, 'the 0 A frame of the deactivate'
        assert tail[-1].mode is DamperMode.FAILSAFE and np.all(tail[-1].currents == 0.0)
        assert len(virtual.channels[channel]) == 1  # the bridge's bus is closed: only the ECU's
    finally:
        stopper.join(10.0)
        bus.shutdown()


def test_a_failed_configure_refuses_in_one_line(ros_subprocess_env):
    # As a process, as ros2 run starts it: the graph's nodes go on a failed configure, and in a
    # long-lived pytest worker a failed node's participant teardown has hung it (README, Tests).
    done = subprocess.run([exe('boom_roll_bringup', 'vehicle'), '--bridge-config', str(BRIDGE_YAML),
                           '--interface', 'no_such_bus'], env=ros_subprocess_env(5), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2, done.stderr[-2000:]
    err = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith(
        "vehicle: refusing to start: parameter interface: unknown CAN interface type 'no_such_bus'"), err


def test_transition_or_raise_names_the_node_and_transition():
    from rclpy.lifecycle import TransitionCallbackReturn

    from boom_roll_bridge.errors import BridgeError
    from boom_roll_bringup.vehicle import transition_or_raise

    class Refusing:
        transition_error = None

        def trigger_activate(self):
            return TransitionCallbackReturn.FAILURE

        def get_name(self):
            return 'bridge'

    with pytest.raises(BridgeError, match='^bridge: activate failed$'):
        transition_or_raise(Refusing(), 'activate')
