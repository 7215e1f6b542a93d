"""The sim node's contract with whatever controller answers it (in-process, private context)."""
from __future__ import annotations

import math
from typing import Any

import pytest
from rclpy.parameter import Parameter


def _run(ros_context: Any, spin: Any, current: float, seconds: float = 0.4) -> list[Any]:
    """Lock-step the sim against a bare responder that answers every /clock with `current`."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from boom_roll_msgs.msg import DamperCommand, SimTruth
    from boom_roll_sim.node import SimNode

    sim = SimNode(context=ros_context, autostart=False, parameter_overrides=[
        Parameter('scenario', value='sine_3.5deg_4s'), Parameter('duration', value=seconds)])
    responder = Node('responder', context=ros_context, start_parameter_services=False)
    command_pub = responder.create_publisher(DamperCommand, '/damper/command', 10)

    def answer(clock: Clock) -> None:
        msg = DamperCommand(currents=[current] * 4)
        msg.header.stamp = clock.clock
        command_pub.publish(msg)

    truths: list[Any] = []
    responder.create_subscription(Clock, '/clock', answer, 10)
    responder.create_subscription(SimTruth, '/sim/truth', truths.append, 100)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sim, responder):
        executor.add_node(node)
    try:
        assert spin(executor, lambda: sim.count_publishers('/damper/command') > 0
                    and sim.count_subscribers('/clock') > 0, 10.0)
        sim.start()
        assert spin(executor, lambda: sim.finished, 30.0), 'the sim did not finish'
        assert spin(executor, lambda: len(truths) >= round(seconds / 0.02), 5.0)
    finally:
        executor.shutdown()
        sim.destroy_node()
        responder.destroy_node()
    return truths


def test_a_nan_command_means_the_passive_damper(ros_context: Any, spin: Any) -> None:
    truths = _run(ros_context, spin, float('nan'))
    assert all(t.damper_current == 0.0 for t in truths)
    assert all(math.isfinite(t.boom_roll) for t in truths)


def test_an_answered_command_is_applied_from_the_next_period(ros_context: Any, spin: Any) -> None:
    truths = _run(ros_context, spin, 1.5)
    # The first period runs before any answer (0 A); every later one at the commanded current.
    assert truths[0].damper_current == 0.0
    assert truths[-1].damper_current == pytest.approx(1.5, abs=1e-9)
    assert truths[-1].damping_rate == pytest.approx(93e3, rel=0.01)  # the MR table at 1.5 A


def test_a_second_clock_in_the_domain_stops_the_sim_naming_it(ros_subprocess_env: Any) -> None:
    import subprocess

    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from support.programs import exe
    from support.ros import ros_context_on

    env = ros_subprocess_env(4)
    # The sim as a process, as ros2 run starts it: stopped at once, it tears its fresh graph down,
    # and in a long-lived pytest worker such a teardown has hung it (README, Tests). The intruder
    # here lives through the sim's whole process and goes after it, as any test's node.
    with ros_context_on(int(env['ROS_DOMAIN_ID'])) as context:
        intruder = Node('intruder', context=context, start_parameter_services=False)
        try:
            intruder.create_publisher(Clock, '/clock', 10)
            # On the wall clock, so the run outlasts DDS discovery and the periodic guard must stop it.
            done = subprocess.run([exe('boom_roll_sim', 'sim'), '--ros-args', '-p', 'duration:=30.0',
                                   '-p', 'realtime:=true'], env=env, capture_output=True, text=True, timeout=120)
        finally:
            intruder.destroy_node()
    assert done.returncode == 2, done.stderr[-2000:]
    assert 'sim: stopped: lock-step: another graph shares ROS domain ' in done.stderr
    assert '/clock: 2 publishers (' in done.stderr


def test_a_refused_sim_node_leaves_the_graph(ros_context: Any, spin: Any) -> None:
    # The refusal's traceback holds the half-built node: it must not keep an rcl node alive
    # (in the graph, and finalised whenever the traceback happens to be collected).
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from boom_roll_sim.errors import SimError
    from boom_roll_sim.node import SimNode

    # The observer first, destroyed last: the context's DDS participant outlives the refused
    # node, whose destruction then never tears it down (README, Tests).
    observer = Node('observer', context=ros_context, start_parameter_services=False)
    with pytest.raises(SimError, match="unknown parameter 'bogus'") as refused:
        SimNode(context=ros_context, autostart=False, parameter_overrides=[Parameter('bogus', value=1)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(observer)
    try:
        assert refused.value is not None  # the traceback is still held here
        assert spin(executor, lambda: 'sim' not in observer.get_node_names(), 5.0), observer.get_node_names()
    finally:
        executor.shutdown()
        observer.destroy_node()
