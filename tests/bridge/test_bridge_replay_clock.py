"""In a replay the bridge's command timeout counts the log's seconds, not the wall clock's: a
replay that stalls (a slow disk, a loaded machine, a lock-step controller taking its time) must
not time out between two of the log's frames and write 0 A frames no controller decided, and a
log whose time runs on past the timeout without a command still times out."""
from __future__ import annotations

import time

import numpy as np
from tests.bridge.test_bridge_replay import T0, recorded, write_log


def test_a_replays_command_timeout_runs_on_the_logs_time(ros_context, spin, tmp_path, sim_codec):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from boom_roll_bridge.node import BridgeNode
    from boom_roll_common import conversions as conv
    from boom_roll_common.samples import DamperCommandSample, DamperMode
    from boom_roll_msgs.msg import DamperCommand

    frames = recorded(sim_codec)
    path = tmp_path / 'drive.blf'
    write_log(path, frames)
    bridge = BridgeNode(context=ros_context, autostart_replay=False, parameter_overrides=[
        Parameter('replay_file', value=str(path)), Parameter('replay_rate', value=0.0)])
    pub = bridge.create_publisher(DamperCommand, 'damper/command', 1)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(bridge)
    try:
        for frame in frames:
            bridge.feed(frame)
        command = DamperCommandSample(stamp=frames[-1].timestamp, currents=np.full(4, 1.5),
                                      damping_rate=50e3, mode=DamperMode.TRIGGERED, trigger='test')
        def received() -> bool:
            pub.publish(conv.command_to_msg(command))
            return not bridge.scheduler.timed_out  # timed out ("none yet") until a command arrives

        assert spin(executor, received, 5.0)
        timeout_s = bridge.scheduler.timeout_s
        wall_end = time.monotonic() + 3 * timeout_s + 0.3  # several timeouts of wall time
        while time.monotonic() < wall_end:
            executor.spin_once(timeout_sec=0.02)
        assert not bridge.scheduler.timed_out and bridge.scheduler.timeouts == 0

        later = recorded(sim_codec, 1)[0]
        later.timestamp = T0 + 10 * timeout_s + 1.0  # the log runs on, no command comes
        bridge.feed(later)
        assert spin(executor, lambda: bridge.scheduler.timed_out, 5.0)
        assert bridge.scheduler.timeouts == 1
    finally:
        executor.shutdown(timeout_sec=1.0)
        bridge.destroy_node()
