"""Sim samples -> the sensor topics, exactly as the CAN bridge publishes them."""
from __future__ import annotations

from typing import Any, Callable, Optional

from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, SimTruth
from rclpy.node import Node

from boom_roll_common.conversions import (boom_to_msg, chassis_to_msg, heights_to_msg,
                                                  stamp_to_msg)
from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample

SENSOR_QOS_DEPTH = 50  # a lock-step period at 100 Hz pots and IMU carries two samples each


class SamplePublisher:
    """Publishes each sample on its topic, or hands it to `sink` (the CAN encoder) instead."""

    def __init__(self, node: Node, sink: Optional[Callable[[Any], Any]] = None) -> None:
        self._sink = sink
        if sink is None:
            self._publishers = {
                ChassisSample: (node.create_publisher(ChassisState, '/chassis/state',
                                                      SENSOR_QOS_DEPTH), chassis_to_msg),
                BoomSample: (node.create_publisher(BoomState, '/boom/state', SENSOR_QOS_DEPTH),
                             boom_to_msg),
                HeightsSample: (node.create_publisher(BoomHeights, '/boom/heights',
                                                      SENSOR_QOS_DEPTH), heights_to_msg),
            }
        self.published = 0

    def publish(self, sample: Any) -> None:
        if self._sink is not None:
            self._sink(sample)
        else:
            publisher, to_msg = self._publishers[type(sample)]
            publisher.publish(to_msg(sample))
        self.published += 1

    def flush(self, timeout_s: float) -> bool:
        """Wait until every reliable subscriber acknowledged what was published."""
        if self._sink is not None:
            return True
        return flush_publishers([pub for pub, _ in self._publishers.values()], timeout_s)

    def subscriber_counts(self) -> list[int]:
        if self._sink is not None:
            return []
        return [pub.get_subscription_count() for pub, _ in self._publishers.values()]


def flush_publishers(publishers: list[Any], timeout_s: float) -> bool:
    from rclpy.duration import Duration

    timeout = Duration(nanoseconds=int(timeout_s * 1e9))
    return all(pub.wait_for_all_acked(timeout) for pub in publishers)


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
