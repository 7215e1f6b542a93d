"""Fixtures for the program tests: a CAN log made by the simulator through the project's DBC."""
from __future__ import annotations

from pathlib import Path

import pytest


def write_sim_can_log(path: Path, scenario: str = 'wing_raise', seconds: float = 3.0,
                      epoch: float = 1.7e9) -> int:
    """Frames of an open-loop (0 A) sim run, stamped like a live log; returns the frame count."""
    import can
    from ament_index_python.packages import get_package_share_directory

    from boom_roll_bridge.damper_ecu import load_ecu_codec
    from boom_roll_sim.machine import load_machine
    from boom_roll_sim.scenarios import load_scenario
    from boom_roll_sim.simulation import Simulation

    codec = load_ecu_codec(str(Path(get_package_share_directory('boom_roll_bridge')) / 'config'
                           / 'bridge.yaml'))
    machine = load_machine('30m')
    sim = Simulation(machine, load_scenario(scenario, machine), seed=0)
    frames = 0
    with can.Logger(str(path)) as log:
        for k in range(1, round(seconds / 0.02) + 1):
            for sample in sim.advance(k * 0.02, 0.0):
                for frame in codec.encode_samples(sample):
                    frame.timestamp = epoch + sample.stamp
                    log.on_message_received(frame)
                    frames += 1
    return frames


@pytest.fixture(scope='session')
def sim_can_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('canlog') / 'wing_raise.blf'
    assert write_sim_can_log(path) > 0
    return path
