"""CAN logs made by the simulator through the project's DBC, for tests and benchmarks."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

# The topic the bridge publishes each sample type on (the vehicle's sensor topics).
SAMPLE_TOPICS = {'ChassisSample': '/chassis/state', 'BoomSample': '/boom/state',
                 'HeightsSample': '/boom/heights'}


@dataclass
class LogContents:
    """What a written log holds: samples per sensor topic, the first and last frame's stamp."""

    samples: Counter[str] = field(default_factory=Counter)
    first_s: float = math.nan
    last_s: float = math.nan


def write_sim_can_log(path: Path, scenario: str = 'wing_raise', seconds: float = 3.0,
                      epoch: float = 1.7e9, seed: int = 0, machine_name: str = '30m',
                      contents: LogContents | None = None) -> int:
    """Frames of an open-loop (0 A) sim run, stamped like a live log; returns the frame count.
    `contents`, if given, is filled with what the log holds."""
    import can
    from ament_index_python.packages import get_package_share_directory

    from boom_roll_bridge.damper_ecu import load_ecu_codec
    from boom_roll_sim.machine import load_machine
    from boom_roll_sim.scenarios import load_scenario
    from boom_roll_sim.simulation import Simulation

    codec = load_ecu_codec(str(Path(get_package_share_directory('boom_roll_bridge')) / 'config'
                           / 'bridge.yaml'))
    machine = load_machine(machine_name)
    sim = Simulation(machine, load_scenario(scenario, machine), seed=seed)
    frames = 0
    with can.Logger(str(path)) as log:
        for k in range(1, round(seconds / 0.02) + 1):
            for sample in sim.advance(k * 0.02, 0.0):
                for frame in codec.encode_samples(sample):
                    frame.timestamp = epoch + sample.stamp
                    log.on_message_received(frame)
                    frames += 1
                    if contents is not None:
                        if frames == 1:
                            contents.first_s = frame.timestamp
                        contents.last_s = frame.timestamp
                if contents is not None:
                    contents.samples[SAMPLE_TOPICS[type(sample).__name__]] += 1
    return frames
