"""TopicSource: the CAN bus behind ros2_socketcan's topics, as the bridge's frame source.

For a vehicle whose CAN is already on ROS (ros2_socketcan's socket_can_receiver_node /
socket_can_sender_node): frames arrive as can_msgs/Frame on ``from_can_bus`` and go out on
``to_can_bus`` (relative names, remappable), instead of the bridge opening the interface. The
rest is the bridge's own: the same codec, command timeout and TX whitelist (only the command
frame, and the J1939 claim's frames, are ever published on ``to_can_bus``).

The subscription is best effort, so it hears both a best-effort and a reliable publisher; the
publisher is reliable, which both kinds of subscriber take. The J1939 address claim waits
until ``to_can_bus`` has a subscriber (a claim published to nobody is lost) and goes out
again when the sender comes back. A message that is no CAN 2.0 frame
is counted and reported once per kind, never fatal.
"""
from __future__ import annotations

import time
from typing import Any

import can
from can_msgs.msg import Frame
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from boom_roll_bridge.bus import BoundedQueueListener, BusHealth, BusStats
from boom_roll_bridge.raw_frames import FrameError, from_frame, to_fields
from boom_roll_bridge.ros_out import frame_msg

FROM_TOPIC = 'from_can_bus'
TO_TOPIC = 'to_can_bus'
FROM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
TO_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class TopicSource:
    """Frames from ``from_can_bus`` into a bounded queue (drained by the node), frames sent to
    ``to_can_bus``; ``channel`` is the frame_id of what it publishes."""

    def __init__(self, node: Node, *, queue_size: int, channel: str, idle_warn_s: float,
                 on_ready: Any) -> None:
        self._node, self._channel, self._idle_warn_s = node, channel, idle_warn_s
        self.listener = BoundedQueueListener(queue_size, on_ready)
        self._sub = node.create_subscription(Frame, FROM_TOPIC, self._on_frame, FROM_QOS)
        self._pub = node.create_publisher(Frame, TO_TOPIC, TO_QOS)
        self.label = f'topics {self._sub.topic_name} / {self._pub.topic_name}'
        self._connection = 0
        self._linked = False
        self.rejected = self.sent = self.send_failures = 0
        self._events: list[str] = []
        self._reasons: set[str] = set()
        self._last_frame = time.monotonic()
        self._closed = False

    def _on_frame(self, msg: Frame) -> None:
        try:
            frame = from_frame(msg)
        except FrameError as exc:
            self.rejected += 1
            kind = str(exc).split(':')[0]
            if kind not in self._reasons:  # once per kind: a flood of one fault is one line
                self._reasons.add(kind)
                self._events.append(f'{FROM_TOPIC}: frame rejected ({exc}); {self.rejected} so far')
            return
        self._last_frame = time.monotonic()
        self.listener.on_message_received(frame)

    @property
    def connection(self) -> int | None:
        """Connected while something (ros2_socketcan's sender) subscribes to ``to_can_bus``; a
        new number each time one appears again, so the J1939 claim goes out only where it is
        heard, and again after the sender restarts."""
        linked = not self._closed and self._pub.get_subscription_count() > 0
        if linked and not self._linked:
            self._connection += 1
        self._linked = linked
        return self._connection if linked else None

    # --- FrameSource ----------------------------------------------------------------------
    def start(self) -> None:
        """The subscription is up from the constructor."""

    def poll(self) -> None:
        """Nothing to reconnect: ros2_socketcan owns the bus."""

    def drain(self, max_frames: int = 1000) -> list[can.Message]:
        return self.listener.drain(max_frames)

    def send(self, frame: can.Message) -> bool:
        if self._closed:
            return False
        try:
            msg = frame_msg(to_fields(frame, self._channel))
        except FrameError as exc:
            self.send_failures += 1
            self._events.append(f'{TO_TOPIC}: frame {frame.arbitration_id:#x} not sent: {exc}')
            return False
        self._pub.publish(msg)
        self.sent += 1
        return True

    def pop_events(self) -> list[str]:
        events, self._events = self._events, []
        return events

    def stats(self) -> BusStats | None:
        idle = time.monotonic() - self._last_frame > self._idle_warn_s
        return BusStats(
            health=BusHealth.CLOSED if self._closed else BusHealth.ACTIVE, idle=idle,
            frames_received=self.listener.received, frames_dropped=self.listener.dropped,
            queue_depth=self.listener.queue.qsize(), error_frames=0, bus_off_events=0,
            receive_errors=self.rejected, frames_sent=self.sent, send_failures=self.send_failures,
            reconnects=0, last_error='')

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._node.destroy_subscription(self._sub)
        self._node.destroy_publisher(self._pub)
