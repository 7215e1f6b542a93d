"""The vehicle's lock-step replay (`vehicle --replay LOG --replay-rate 0`) in-process: every
/clock tick is answered by one controller tick, wherever the log's time line starts
(issue 12: a log starting on the controller timer's grid near 1.7e9 s lost ticks to float
seconds)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from rclpy.parameter import Parameter

from support.can_logs import write_sim_can_log

pytestmark = pytest.mark.slow

SECONDS = 1.0


def _replay(ros_context: Any, spin: Any, log: Path) -> tuple[Any, list[int], list[int]]:
    """Bridge + controller + ReplayLockstep on one executor; the /clock and
    /controller/status stamps (ns) seen."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from boom_roll_bridge.node import BridgeNode
    from boom_roll_bringup.vehicle import ReplayLockstep
    from boom_roll_common.stamps import stamp_ns
    from boom_roll_controller.node import ControllerNode
    from boom_roll_msgs.msg import ControllerStatus

    bridge = BridgeNode(context=ros_context, autostart_replay=False, parameter_overrides=[
        Parameter('replay_file', value=str(log)), Parameter('replay_rate', value=0.0)])
    controller = ControllerNode(context=ros_context, start_parameter_services=False,
                                parameter_overrides=[Parameter('use_sim_time', value=True)])
    lockstep = ReplayLockstep(bridge, log, controller.controller.control_period,
                              context=ros_context)
    probe = Node('probe', context=ros_context, start_parameter_services=False)
    clocks: list[int] = []
    statuses: list[int] = []
    probe.create_subscription(Clock, '/clock', lambda m: clocks.append(stamp_ns(m.clock)), 1000)
    probe.create_subscription(ControllerStatus, '/controller/status',
                              lambda m: statuses.append(stamp_ns(m.header.stamp)), 1000)
    nodes = (bridge, controller, lockstep, probe)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in nodes:
        executor.add_node(node)
    try:
        assert spin(executor, lambda: all(
            p.get_subscription_count() >= 1 for p in bridge.sensor_publishers)
            and lockstep.count_subscribers('/clock') >= 2
            and controller.count_subscribers('/controller/status') >= 2, 10.0)
        lockstep.start()
        assert spin(executor, lambda: lockstep.finished, 60.0), 'the replay did not finish'
        assert spin(executor, lambda: len(clocks) >= lockstep.driver.ticks
                    and len(statuses) >= lockstep.driver.ticks, 5.0)
        spin(executor, lambda: False, 0.3)  # anything late
    finally:
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
    return lockstep.driver, clocks, statuses


@pytest.mark.parametrize('first_frame_s', [0.0, 1700000000.09, 1700000000.5])
def test_every_clock_tick_gets_one_controller_tick(ros_context: Any, spin: Any, tmp_path: Path,
                                                   first_frame_s: float) -> None:
    import can

    probe_log = tmp_path / 'probe.log'
    write_sim_can_log(probe_log, seconds=0.02, epoch=0.0)
    first_sample_s = next(iter(can.LogReader(str(probe_log)))).timestamp
    log = tmp_path / 'drive.log'
    write_sim_can_log(log, seconds=SECONDS, epoch=first_frame_s - first_sample_s)
    assert next(iter(can.LogReader(str(log)))).timestamp == pytest.approx(first_frame_s, abs=1e-6)

    driver, clocks, statuses = _replay(ros_context, spin, log)
    assert driver.misses == 0
    assert driver.ticks == len(clocks) >= round(SECONDS / 0.02)
    assert len(statuses) == len(clocks), (len(statuses), len(clocks))
    assert sorted(set(statuses)) == statuses, 'one status per tick, in order'
