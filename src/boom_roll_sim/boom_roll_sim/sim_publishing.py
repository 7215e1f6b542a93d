"""Sim samples -> the sensor topics, exactly as the CAN bridge publishes them; /sim/truth."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from rclpy.node import Node

from boom_roll_common.conversions import boom_to_msg, chassis_to_msg, heights_to_msg, stamp_to_msg
from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample, SensorSample
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, SimTruth

SENSOR_QOS_DEPTH = 50  # a lock-step period at 100 Hz pots and IMU carries two samples each


class SampleTransport(Protocol):
    """How the sim node's sensor samples leave it and its damper current comes back.

    Topics (`TopicTransport`, the default) or CAN through the bridge
    (`boom_roll_bridge.damper_ecu.CanTransport`, bench --through-can).
    """

    published: int  # samples handed over so far
    acked_publishers: Sequence[Any]  # whose subscribers must have the samples before /clock

    def publish(self, sample: SensorSample) -> None: ...

    def delivered(self) -> bool:
        """Every sample handed over is out on the sensor topics."""
        ...

    def command(self, answer: float | None) -> float | None:
        """The current (A) to apply, given the controller's `answer` (None: none known);
        None: not here yet (poll again)."""
        ...


class TopicTransport:
    """Each sample straight onto its topic; the current is the controller's answer."""

    def __init__(self, node: Node) -> None:
        self._publishers = {
            ChassisSample: (node.create_publisher(ChassisState, 'chassis/state',
                                                  SENSOR_QOS_DEPTH), chassis_to_msg),
            BoomSample: (node.create_publisher(BoomState, 'boom/state', SENSOR_QOS_DEPTH),
                         boom_to_msg),
            HeightsSample: (node.create_publisher(BoomHeights, 'boom/heights',
                                                  SENSOR_QOS_DEPTH), heights_to_msg),
        }
        self.acked_publishers = [pub for pub, _ in self._publishers.values()]
        self.published = 0

    def publish(self, sample: SensorSample) -> None:
        publisher, to_msg = self._publishers[type(sample)]
        publisher.publish(to_msg(sample))
        self.published += 1

    def delivered(self) -> bool:
        return True

    def command(self, answer: float | None) -> float | None:
        return answer


def truth_message(truth: Any, stamp: float) -> SimTruth:
    """SimTruthSample (one case) -> /sim/truth."""
    msg = SimTruth()
    msg.header.stamp = stamp_to_msg(stamp)
    for field in msg.get_fields_and_field_types():
        if field == 'header':
            continue
        value = getattr(truth, field)
        if field == 'sensor_names':
            msg.sensor_names = list(value)
        elif field == 'heights':
            msg.heights = [float(h) for h in value]
        else:
            setattr(msg, field, float(value))
    return msg
