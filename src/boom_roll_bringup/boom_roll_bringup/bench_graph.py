"""The bench graph: sim + controller (+ bridge over a virtual CAN bus) (+ recorder) on one
executor in a private context, run to the end of the scenario or to SIGINT/SIGTERM.

The library entry is boom_roll_bringup.bench.run_bench; this module takes its config (any
object with the fields of `GraphSettings`) and the resolved controller parameters.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, NamedTuple, Protocol

from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from boom_roll_bringup.graph_runner import Graph, running_graph
from boom_roll_bringup.run_summary import bag_end_seconds
from boom_roll_common.failsafe_tally import FailsafeTally
from boom_roll_common.graph_guard import LockstepConflict, check_own_graph
from boom_roll_common.program import Interrupted, spin_once, spin_or_raise, stop_on_signals
from boom_roll_common.stamps import header_seconds, ns_to_seconds, stamp_ns
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.ros_conversions import params_to_ros
from boom_roll_sim.errors import SimError
from boom_roll_sim.metrics import RunSeries, study_metrics
from boom_roll_sim.series_io import SERIES_TOPICS, MetricSeriesBuilder, SeriesBuilder

START_TIMEOUT_S = 20.0  # wall time for the graph's endpoints to find each other
TF_TOPICS = ('/tf', '/tf_static')  # a bench bag's frames, as a vehicle bag's


class GraphSettings(Protocol):
    """What the graph reads of a bench.BenchConfig (a Protocol, so this module need not
    import bench, which imports it)."""

    @property
    def scenario(self) -> str: ...
    @property
    def machine(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def duration(self) -> float | None: ...
    @property
    def bag(self) -> Path | None: ...
    @property
    def storage(self) -> str: ...
    @property
    def through_can(self) -> bool: ...
    @property
    def realtime(self) -> bool: ...
    @property
    def keep_series(self) -> bool: ...


class GraphRun(NamedTuple):
    """The raw outcome of one graph run (bench.run_bench makes a BenchResult of it)."""

    metrics: dict[str, float]
    series: RunSeries | None
    sim_seconds: float
    wall_seconds: float
    interrupted: bool
    domain_id: int = 0
    start_seconds: float = 0.0  # sim time of the run's start (t_0)
    failsafe: FailsafeTally | None = None  # /controller/status: share and reasons
    recording_error: str | None = None  # the recorder stopped before the run's end
    recorded_until: float | None = None  # sim time of the bag's last message (s)


class SeriesCollector(Node):
    """Keeps the run's topics in memory: the whole series (keep_series), or only what the
    metrics read."""

    def __init__(self, keep_series: bool = True, **kwargs: Any) -> None:
        super().__init__('bench_collector', **kwargs)
        from boom_roll_msgs.msg import (
            BoomHeights,
            BoomState,
            ChassisState,
            ControllerStatus,
            DamperCommand,
            SimTruth,
        )

        self.builder: SeriesBuilder | MetricSeriesBuilder = (
            SeriesBuilder() if keep_series else MetricSeriesBuilder())
        self.keep_series = keep_series
        self.failsafe = FailsafeTally()
        self.last_command_stamp = -1.0
        self.create_subscription(ControllerStatus, '/controller/status', self._on_status, 1000)
        types = {'/chassis/state': ChassisState, '/boom/state': BoomState,
                 '/boom/heights': BoomHeights, '/damper/command': DamperCommand,
                 '/sim/truth': SimTruth}
        for topic in SERIES_TOPICS:
            self.create_subscription(types[topic], topic,
                                     lambda msg, topic=topic: self._on_msg(topic, msg), 1000)

    def metrics_until(self, window_end: float) -> None:
        """The run's metric window ends at `window_end` (s): without keep_series, what comes
        after it is not kept (MetricSeriesBuilder.keep_until)."""
        if isinstance(self.builder, MetricSeriesBuilder):
            self.builder.keep_until(window_end)

    def _on_status(self, msg: Any) -> None:
        self.failsafe.add(stamp_ns(msg.header.stamp), bool(msg.failsafe), str(msg.failsafe_reason))

    def _on_msg(self, topic: str, msg: Any) -> None:
        self.builder.add(topic, msg)
        if topic == '/damper/command':
            self.last_command_stamp = header_seconds(msg)


def run_graph(config: GraphSettings, params: ControllerParams, domain_id: int,
              preset: Path | None = None) -> GraphRun:
    """One run of the graph in ROS domain `domain_id` with the controller on `params` (from
    the params file `preset`, named on its start line); interrupted after SIGINT/SIGTERM.
    SimError: the graph did not connect, or another graph shares the domain (a foreign /clock,
    status or command publisher)."""
    with stop_on_signals():
        return _run_graph(config, params, domain_id, preset)


class _Nodes(NamedTuple):
    controller: Node
    sim: Any  # SimNode
    collector: SeriesCollector
    recorder: Any  # RecorderNode or None
    bridge: Any  # BridgeNode or None (through CAN)
    subscribers: int  # per sensor topic: controller, collector (+ recorder)


def _build(graph: Graph, config: GraphSettings, params: ControllerParams, preset: Path | None) -> _Nodes:
    from boom_roll_controller.node import PRESET, ControllerNode
    from boom_roll_sim.node import SimNode

    context = graph.context
    named = [Parameter(PRESET, value=str(preset))] if preset is not None else []
    controller = graph.add(ControllerNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), *params_to_ros(params), *named]))
    sim_kwargs: dict[str, Any] = {}
    bridge = None
    if config.through_can:
        sim_kwargs, bridge = _through_can(graph)
    collector = graph.add(SeriesCollector(keep_series=config.keep_series, context=context))
    recorder = None
    if config.bag is not None:  # the bag holds the machine's frames as a vehicle bag does
        recorder = graph.add(_recorder(context, config.bag, config.storage))
        graph.add(_frames(context, config.machine))
    sim_parameters = [
        Parameter('scenario', value=config.scenario), Parameter('seed', value=int(config.seed)),
        Parameter('machine', value=str(config.machine)),
        Parameter('duration', value=float(config.duration or 0.0)),
        Parameter('step_period', value=float(params.control_period)),
        Parameter('realtime', value=bool(config.realtime))]
    sim_node = graph.add(SimNode(context=context, parameter_overrides=sim_parameters,
                                 autostart=False, **sim_kwargs))
    collector.metrics_until(sim_node.metric_window[1])
    return _Nodes(controller, sim_node, collector, recorder, bridge, 2 + (recorder is not None))


def _run_graph(config: GraphSettings, params: ControllerParams, domain: int, preset: Path | None) -> GraphRun:
    interrupted = False
    started = time.monotonic()
    nodes: _Nodes | None = None
    # args given: without them rclpy reads sys.argv, whose --ros-args bench_cli has applied to
    # the controller already (the sim would refuse a controller parameter).
    with running_graph(['bench'], domain_id=domain) as graph:
        context = graph.context
        try:
            nodes = _build(graph, config, params, preset)
            sim_node = nodes.sim
            executor = graph.start()
            _wait_for_graph(executor, context, sim_node, nodes.controller, nodes.subscribers,
                            nodes.recorder, nodes.bridge)
            sim_node.start()
            wall_start = time.monotonic()
            while not sim_node.finished and spin_once(executor, context):
                pass
            interrupted = not sim_node.finished  # SIGINT/SIGTERM
            if not interrupted:
                _drain_final_period(executor, context, graph.nodes, nodes.collector, sim_node.sim.t)
            wall = time.monotonic() - wall_start
        except Interrupted:
            interrupted = True
            wall = time.monotonic() - started
        except LockstepConflict as error:
            raise SimError(f'{error}; run each graph in its own domain (bench --ros-domain auto)') from None
    return _outcome(config, nodes, graph.recorder_error(nodes.recorder if nodes else None),
                    wall, interrupted, domain)


def _outcome(config: GraphSettings, nodes: _Nodes | None, recording_error: str | None,
             wall: float, interrupted: bool, domain: int) -> GraphRun:
    if nodes is None:  # interrupted while the graph was being built
        return GraphRun(metrics={}, series=None, sim_seconds=0.0, wall_seconds=wall,
                        interrupted=interrupted, domain_id=domain)
    sim_node, collector = nodes.sim, nodes.collector
    recorded_until = None
    if nodes.recorder is not None:
        recorded_until = bag_end_seconds(config.bag) if recording_error else sim_node.sim.t
    metrics: dict[str, float] = {}
    series = None
    if not collector.builder.empty:
        collected = collector.builder.series()
        metrics = study_metrics(collected, sim_node.metric_window)
        series = collected if collector.keep_series else None  # metrics-only: not the run's series
    return GraphRun(metrics=metrics, series=series, sim_seconds=sim_node.sim.t, wall_seconds=wall,
                    interrupted=interrupted, domain_id=domain,
                    start_seconds=ns_to_seconds(sim_node.driver.origin_ns),
                    failsafe=collector.failsafe,
                    recording_error=recording_error, recorded_until=recorded_until)


def _drain_final_period(executor: Any, context: Context, nodes: list[Node],
                        collector: SeriesCollector, t_end: float) -> None:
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
    from boom_roll_recorder.errors import RecordingError
    from boom_roll_recorder.node import RecorderConfig, RecorderNode

    config = RecorderConfig(output=bag, storage=storage)
    try:
        return RecorderNode(config, context=context,
                            parameter_overrides=[Parameter('use_sim_time', value=True)])
    except (RecordingError, OSError) as error:  # BagOpenError: unwritable path, full disk
        raise SimError(f'cannot record to {bag}: {error}') from error


def _frames(context: Context, machine: str) -> Node:
    """The TF broadcaster of the machine's frames, on sim time: /tf_static, /tf per boom/state."""
    from boom_roll_bringup.tf_broadcaster import FrameBroadcaster

    return FrameBroadcaster(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('machine', value=str(machine))])


def _through_can(graph: Graph) -> tuple[dict[str, Any], Node]:
    """A virtual CAN channel with the bridge (added to `graph`) on one end and the virtual
    damper ECU on the other, both buses shut down after the graph; returns the SimNode keyword
    arguments for it (its transport) and the bridge."""
    import can

    from boom_roll_bridge.damper_ecu import CanTransport, DamperEcu, EcuCodec, open_ecu_bus
    from boom_roll_bridge.node import BridgeNode

    channel = f'boom_roll_bench_{os.getpid()}_{time.monotonic_ns()}'
    bridge_bus = can.Bus(interface='virtual', channel=channel, preserve_timestamps=True)
    graph.after_stop.append(bridge_bus.shutdown)
    # The bus it is handed is what it reports and stamps raw frames with, not the mapping's
    # can0; on sim time like the rest of the graph: its /diagnostics and can/tx stamps too.
    bridge = graph.add(BridgeNode(context=graph.context, bus=bridge_bus, parameter_overrides=[
        Parameter('interface', value='virtual'), Parameter('channel', value=channel),
        Parameter('use_sim_time', value=True)]))
    ecu_codec = EcuCodec(bridge.codec)
    ecu_bus = open_ecu_bus(channel, ecu_codec)
    graph.after_stop.append(ecu_bus.shutdown)
    transport = CanTransport(DamperEcu(ecu_bus, ecu_codec), lambda: bridge.published,
                             bridge.sensor_publishers)
    return {'transport': transport}, bridge


def _wait_for_graph(executor: Any, context: Context, sim_node: Any,
                    controller: Node, expected_subscribers: int, recorder: Any,
                    bridge: Any = None) -> None:
    """Every endpoint matched before the first sample, so nothing of the run is lost; through
    CAN also the bridge's J1939 address claimed, so the first tick's command frame goes out
    as every other tick's does (the claim stands 250 ms of wall time first)."""
    deadline = time.monotonic() + START_TIMEOUT_S

    def ready() -> bool:
        check_own_graph(sim_node)  # a second bench in this domain: refuse before the first tick
        if not sim_node.graph_ready(expected_subscribers):
            return False
        if controller.count_subscribers('/damper/command') < 1 + (recorder is not None):
            return False
        if bridge is not None and not bridge.can_transmit:
            return False
        if recorder is not None:
            if recorder.error is not None:  # it would never subscribe: say why, not 'no connect'
                raise SimError(f'the recorder stopped before the run began: {recorder.error}')
            recorded = set(recorder.recorded_topics)
            if not {*SERIES_TOPICS, *TF_TOPICS} <= recorded:
                return False
        return True

    while not ready():
        if time.monotonic() > deadline:
            raise SimError(f'bench: the graph did not connect within {START_TIMEOUT_S:.0f} s')
        spin_or_raise(executor, context, 0.05)
