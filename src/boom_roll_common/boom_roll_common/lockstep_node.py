"""The ROS edge of a lock-step driver: /clock out, /controller/status in, a wall watchdog.

Shared by the sim node and the vehicle's replay; the protocol's logic is `lockstep`. The
watchdog also looks for another graph in the domain (graph_guard): a second /clock, status
or command publisher raises LockstepConflict out of the spin instead of mixing two runs.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from boom_roll_common.graph_guard import check_own_graph
from boom_roll_common.lockstep import LockstepDriver
from boom_roll_common.stamps import ns_to_seconds, split_ns, stamp_ns
from boom_roll_msgs.msg import ControllerStatus

WATCHDOG_PERIOD_S = 0.05
GUARD_PERIOD_S = 0.25  # wall s between looks for a foreign publisher (3 graph queries)


def wait_acked(publishers: Sequence[Any], timeout_s: float) -> bool:
    """Every reliable subscriber of every publisher acknowledged what it was sent."""
    timeout = Duration(nanoseconds=int(timeout_s * 1e9))
    return all(pub.wait_for_all_acked(timeout) for pub in publishers)


class LockstepEdge:
    """Drives `driver` on `node`.

    `published()`: the samples published to the controller so far; `on_answer(current)`:
    the controller's status answered the awaited tick (the current it carries, NaN -> 0 A);
    `on_miss()`: it did not within the timeout, or `controller_present()` turned false.
    The owner calls `driver.advance()` and `publish_clock()` for the next tick.
    """

    def __init__(self, node: Node, driver: LockstepDriver, *, published: Callable[[], int],
                 on_answer: Callable[[float], None], on_miss: Callable[[], None],
                 controller_present: Callable[[], bool] | None = None) -> None:
        self.node, self.driver = node, driver
        self._published, self._on_answer, self._on_miss = published, on_answer, on_miss
        self._present = controller_present
        self._clock_pub = node.create_publisher(Clock, '/clock', 10)
        node.create_subscription(ControllerStatus, 'controller/status', self._on_status, 10)
        self._watchdog = node.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog)
        self._guard_due = 0.0

    def publish_clock(self, t_ns: int, acked: Sequence[Any] = ()) -> None:
        """/clock = t_ns, once the subscribers of `acked` have every sample of the period:
        the sensor topics and /clock are separate DDS topics with no order between them."""
        if not wait_acked(acked, self.driver.answer_timeout_s):
            self.node.get_logger().warning(
                'lock-step: sensor samples not acknowledged by every subscriber within '
                f'{self.driver.answer_timeout_s:g} s', throttle_duration_sec=5.0)
        sec, nanosec = split_ns(t_ns)
        self._clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))
        self.driver.clock_published()

    def finish(self) -> None:
        """The run's last look at its graph (LockstepConflict): discovery is not instant, and a
        graph that shared the domain during a short run may show only now; it invalidates the
        run all the same."""
        check_own_graph(self.node)

    def _on_status(self, msg: ControllerStatus) -> None:
        # The first status stamped >= t_k that has consumed every sample published so far: the
        # controller may publish at once when a sample changes its command, before the rest
        # of the period's samples are in. The status carries the current itself, so no order
        # between /damper/command and the status matters.
        if self.driver.answers(stamp_ns(msg.header.stamp), msg.messages_received,
                               self._published()):
            current = float(msg.current)
            self._on_answer(current if math.isfinite(current) else 0.0)

    def _on_watchdog(self) -> None:
        now = time.monotonic()
        if now >= self._guard_due:  # LockstepConflict: another graph shares the domain
            self._guard_due = now + GUARD_PERIOD_S
            check_own_graph(self.node)
        awaiting = self.driver.awaiting_ns
        if awaiting is None:
            return
        absent = self._present is not None and not self._present()
        if absent:
            self.driver.miss()
        elif not self.driver.overdue():
            return
        self.node.get_logger().warning(
            f'lock-step: no controller answer for t={ns_to_seconds(awaiting):.3f} s '
            + ('(no controller on the graph)' if absent else
               f'within {self.driver.answer_timeout_s:g} s') + '; going on',
            throttle_duration_sec=5.0)
        self._on_miss()
