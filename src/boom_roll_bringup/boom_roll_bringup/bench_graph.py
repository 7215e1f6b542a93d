"""The bench graph: sim + controller (+ bridge over a virtual CAN bus) (+ recorder) on one
executor in a private context, run to the end of the scenario or to SIGINT/SIGTERM."""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any, Optional

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from boom_roll_controller.errors import ControllerError
from boom_roll_common.stamps import header_seconds
from boom_roll_controller.ros_conversions import params_to_ros
from boom_roll_common.program import Interrupted, spin_once, spin_or_raise, stop_on_signals
from boom_roll_sim.errors import SimError
from boom_roll_controller.presets import controller_params
from boom_roll_sim.metrics import study_metrics

START_TIMEOUT_S = 20.0  # wall time for the graph's endpoints to find each other
from boom_roll_sim.series_io import SERIES_TOPICS, SeriesBuilder

class SeriesCollector(Node):
    """Keeps what the metrics need from the run's topics, in memory."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('bench_collector', **kwargs)
        from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, DamperCommand, SimTruth

        self.builder = SeriesBuilder()
        self.last_command_stamp = -1.0
        types = {'/chassis/state': ChassisState, '/boom/state': BoomState,
                 '/boom/heights': BoomHeights, '/damper/command': DamperCommand,
                 '/sim/truth': SimTruth}
        for topic in SERIES_TOPICS:
            self.create_subscription(types[topic], topic,
                                     lambda msg, topic=topic: self._on_msg(topic, msg), 1000)

    def _on_msg(self, topic: str, msg: Any) -> None:
        self.builder.add(topic, msg)
        if topic == '/damper/command':
            self.last_command_stamp = header_seconds(msg)


def run_bench(style: str, opts: argparse.Namespace, bag: Optional[Path]) -> Any:
    """One bench run; returns a bench.BenchRun (metrics['interrupted'] after SIGINT/SIGTERM)."""
    with stop_on_signals():
        return _run_bench(style, opts, bag)


def _run_bench(style: str, opts: argparse.Namespace, bag: Optional[Path]) -> Any:
    from boom_roll_controller.node import ControllerNode
    from boom_roll_bringup.bench_cli import BenchRun
    from boom_roll_sim.node import SimNode

    try:
        params, preset = controller_params(style, opts.params, opts.overrides)
    except ControllerError as error:
        raise SimError(str(error)) from error
    context = Context()
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    rclpy.init(context=context, domain_id=domain,
               signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    nodes: list[Node] = []
    buses: list[Any] = []
    recorder = None
    interrupted = False
    started = time.monotonic()
    sim_node: Optional[SimNode] = None
    try:
        controller = ControllerNode(context=context, parameter_overrides=[
            Parameter('use_sim_time', value=True), *params_to_ros(params)])
        nodes.append(controller)
        sim_kwargs: dict[str, Any] = {}
        expected_subscribers = 2  # controller + collector
        if opts.through_can:
            sim_kwargs, bridge = _through_can(context, buses)
            nodes.append(bridge)
        collector = SeriesCollector(context=context)
        nodes.append(collector)
        if bag is not None:
            recorder = _recorder(context, bag, opts.storage)
            nodes.append(recorder)
            expected_subscribers += 1
        sim_parameters = [
            Parameter('scenario', value=opts.scenario), Parameter('seed', value=int(opts.seed)),
            Parameter('machine', value=str(opts.machine)),
            Parameter('duration', value=float(opts.duration or 0.0)),
            Parameter('step_period', value=float(params.control_period)),
            Parameter('realtime', value=bool(opts.realtime))]
        sim_node = SimNode(context=context, parameter_overrides=sim_parameters, autostart=False,
                           **sim_kwargs)
        nodes.append(sim_node)
        for node in nodes:
            executor.add_node(node)
        _wait_for_graph(executor, context, sim_node, controller, expected_subscribers, recorder)
        sim_node.start()
        wall_start = time.monotonic()
        while not sim_node.finished and spin_once(executor, context):
            pass
        interrupted = not sim_node.finished  # SIGINT/SIGTERM
        if not interrupted:
            _drain_final_period(executor, context, nodes, collector, sim_node.sim.t)
        wall = time.monotonic() - wall_start
    except Interrupted:
        interrupted = True
        wall = time.monotonic() - started
    finally:
        executor.shutdown(timeout_sec=1.0)
        for node in reversed(nodes):
            node.destroy_node()  # the recorder closes its bag here
        for bus in buses:
            bus.shutdown()
        rclpy.try_shutdown(context=context)
    sim_seconds = sim_node.sim.t if sim_node is not None else 0.0
    metrics: dict[str, float] = {}
    series = None
    if sim_node is not None and not collector.builder.empty:
        series = collector.builder.series()
        metrics = study_metrics(series, sim_node.metric_window)
    if interrupted:
        metrics['interrupted'] = 1.0
    return BenchRun(style=style, scenario=opts.scenario, bag=bag, metrics=metrics,
                    sim_seconds=sim_seconds, wall_seconds=wall, preset=preset,
                    series=series)


def _drain_final_period(executor: SingleThreadedExecutor, context: Context, nodes: list[Node],
                        collector: 'SeriesCollector', t_end: float) -> None:
    """The command of the last tick, and everything in flight, reach the collector and the
    bag before the graph is torn down."""
    from rclpy.duration import Duration

    deadline = time.monotonic() + 2.0
    while collector.last_command_stamp < t_end - 1e-9 and time.monotonic() < deadline:
        spin_or_raise(executor, context, 0.01)
    for node in nodes:
        for publisher in node.publishers:
            publisher.wait_for_all_acked(Duration(seconds=1.0))
    for _ in range(10):
        spin_or_raise(executor, context, 0.01)


def _recorder(context: Context, bag: Path, storage: str) -> Any:
    from boom_roll_recorder.node import RecorderConfig, RecorderNode

    config = RecorderConfig(output=bag, storage=storage)
    try:
        return RecorderNode(config, context=context,
                            parameter_overrides=[Parameter('use_sim_time', value=True)])
    except Exception as error:  # BagOpenError: unwritable path, full disk
        raise SimError(f'cannot record to {bag}: {error}') from error


def _through_can(context: Context, buses: list[Any]) -> tuple[dict[str, Any], Node]:
    """A virtual CAN channel with the bridge on one end and the sim's encoder on the other."""
    import can

    from boom_roll_bridge.node import BridgeNode
    from boom_roll_bridge.damper_ecu import SimCanEncoder, open_sim_bus

    channel = f'boom_roll_bench_{os.getpid()}_{time.monotonic_ns()}'
    bridge_bus = can.Bus(interface='virtual', channel=channel, preserve_timestamps=True)
    buses.append(bridge_bus)
    bridge = BridgeNode(context=context, bus=bridge_bus)
    sim_bus = open_sim_bus(channel, bridge.codec)
    buses.append(sim_bus)
    encoder = SimCanEncoder(sim_bus, bridge.codec)

    received: list[float] = []

    def latest_command(expected: Optional[float]) -> Optional[float]:
        """The current of the newest command frame, once it carries the controller's answer
        (1 mA resolution on the bus); None: not on the bus yet."""
        while True:
            command = encoder.poll_command(0.0)
            if command is None:
                break
            received.append(float(sum(command.currents) / len(command.currents)))
        if not received:
            return None
        if expected is not None and abs(received[-1] - expected) > 1.5e-3:
            return None
        return received[-1]

    from boom_roll_sim.sim_publishing import flush_publishers

    # The bridge's sensor publishers, so the sim can wait until the controller has them.
    bridge_publishers = [p for p in bridge.publishers if p.topic_name in
                         ('/chassis/state', '/boom/state', '/boom/heights')]

    def flush_forwarded() -> None:
        flush_publishers(bridge_publishers, 2.0)

    return {'sample_sink': encoder.send, 'command_source': latest_command,
            'count_forwarded': True, 'flush_forwarded': flush_forwarded}, bridge


def _wait_for_graph(executor: SingleThreadedExecutor, context: Context, sim_node: Any,
                    controller: Node, expected_subscribers: int, recorder: Any) -> None:
    """Every endpoint matched before the first sample, so nothing of the run is lost."""
    deadline = time.monotonic() + START_TIMEOUT_S

    def ready() -> bool:
        if not sim_node.graph_ready(expected_subscribers):
            return False
        if controller.count_subscribers('/damper/command') < 1 + (recorder is not None):
            return False
        if recorder is not None:
            recorded = set(recorder.recorded_topics)
            if not set(SERIES_TOPICS) <= recorded:
                return False
        return True

    while not ready():
        if time.monotonic() > deadline:
            raise SimError(f'bench: the graph did not connect within {START_TIMEOUT_S:.0f} s')
        spin_or_raise(executor, context, 0.05)
