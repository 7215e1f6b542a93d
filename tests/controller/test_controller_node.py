"""ControllerNode in-process (private context, bounded spins): messages in -> commands out,
fail-safe on stale input, parameters refused or validated at runtime, bad messages survived,
sim time; and the installed executable's exit codes."""
from __future__ import annotations

import math
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from boom_roll_common import conversions as conv  # noqa: E402
from boom_roll_common.samples import DamperMode  # noqa: E402
from boom_roll_controller.errors import ParameterError  # noqa: E402
from boom_roll_controller.node import ControllerNode  # noqa: E402
from boom_roll_msgs.msg import BoomHeights, BoomState, ChassisState, ControllerStatus, DamperCommand  # noqa: E402
from support import synthetic as syn  # noqa: E402
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process  # noqa: E402
from support.ros import subprocess_env  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
EXE = REPO / 'install' / 'boom_roll_controller' / 'lib' / 'boom_roll_controller' / 'controller'


class Harness:
    def __init__(self, context: Any, **overrides: Any) -> None:
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        self.ctl = ControllerNode(context=context, parameter_overrides=params, start_parameter_services=False)
        self.io = Node('controller_test_io', context=context, start_parameter_services=False)
        self.pub_chassis = self.io.create_publisher(ChassisState, '/chassis/state', 10)
        self.pub_boom = self.io.create_publisher(BoomState, '/boom/state', 10)
        self.pub_heights = self.io.create_publisher(BoomHeights, '/boom/heights', 10)
        self.pub_clock = self.io.create_publisher(Clock, '/clock', 10)
        self.commands: list[DamperCommand] = []
        self.status: list[ControllerStatus] = []
        self.diag: list[DiagnosticArray] = []
        self.io.create_subscription(DamperCommand, '/damper/command', self.commands.append, 50)
        self.io.create_subscription(ControllerStatus, '/controller/status', self.status.append, 50)
        self.io.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 50)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.ctl)
        self.executor.add_node(self.io)

    def status_for(self, spin: Callable[..., bool], cmd: DamperCommand) -> ControllerStatus:
        """The status of the same tick as `cmd` (same stamp; the two topics are not ordered)."""
        assert spin(self.executor, lambda: any(s.header.stamp == cmd.header.stamp for s in self.status), 2.0)
        return next(s for s in reversed(self.status) if s.header.stamp == cmd.header.stamp)

    def now(self) -> float:
        return self.io.get_clock().now().nanoseconds * 1e-9

    def matched(self, spin: Callable[..., bool]) -> None:
        assert spin(self.executor, lambda: all(p.get_subscription_count() > 0 for p in
                                               (self.pub_chassis, self.pub_boom, self.pub_heights))
                    and self.commands and self.status, 10.0)

    def send(self, cr: float, br: float, t: float | None = None, **chassis: Any) -> None:
        t = self.now() if t is None else t
        self.last_chassis_stamp = t
        self.pub_chassis.publish(conv.chassis_to_msg(syn.chassis(t, roll=chassis.get('roll', 0.0), roll_rate=cr,
                                                                 valid=chassis.get('valid', True))))
        self.pub_boom.publish(conv.boom_to_msg(syn.boom(t, roll=0.0, roll_rate=br)))

    def close(self) -> None:
        self.executor.shutdown()
        self.io.destroy_node()
        self.ctl.destroy_node()


@pytest.fixture
def harness(ros_context: Any) -> Iterator[Callable[..., Harness]]:
    made: list[Harness] = []

    def make(**overrides: Any) -> Harness:
        h = Harness(ros_context, **overrides)
        made.append(h)
        return h

    yield make
    for h in reversed(made):
        h.close()


def pump(h: Harness, spin: Callable[..., bool], publish: Callable[[], None],
         cond: Callable[[], bool], timeout: float = 5.0, rate_hz: float = 100.0) -> bool:
    """Publish at `rate_hz` (wall clock) while spinning, until `cond()` or `timeout`."""
    next_pub = [0.0]

    def step() -> bool:
        now = time.monotonic()
        if now >= next_pub[0]:
            publish()
            next_pub[0] = now + 1.0 / rate_hz
        return cond()
    return spin(h.executor, step, timeout)


def _feed_until(h: Harness, spin: Callable[..., bool], cr: float, br: float,
                cond: Callable[[], bool], timeout: float = 5.0) -> bool:
    return pump(h, spin, lambda: h.send(cr, br), cond, timeout)


def test_messages_in_commands_out(harness: Callable[..., Harness], spin: Callable[..., bool]) -> None:
    h = harness(style='5', filter='lowlag', hold_time=0.2, ramp_time=0.1)
    h.matched(spin)
    assert h.commands[-1].mode == DamperMode.FAILSAFE  # nothing received yet
    assert 'no sample received yet' in h.status[-1].failsafe_reason
    assert _feed_until(h, spin, 0.05, 0.02, lambda: h.commands[-1].mode == DamperMode.TRIGGERED), h.status[-1]
    cmd = h.commands[-1]
    assert list(cmd.currents) == [2.0] * 4 and cmd.trigger == 'style5'
    assert cmd.damping_rate == pytest.approx(123e3)
    st = h.status_for(spin, cmd)
    assert st.style == '5' and st.active_trigger == 'style5' and not st.failsafe
    assert st.chassis_roll_rate_filtered == pytest.approx(0.05)
    assert st.boom_rate_to_ground_filtered == pytest.approx(0.07)
    assert st.messages_received > 0 and st.trigger_count >= 1
    assert _feed_until(h, spin, 0.05, -0.02, lambda: h.commands[-1].mode == DamperMode.DEFAULT)
    modes = [c.mode for c in h.commands]
    last_trig = max(i for i, m in enumerate(modes) if m == DamperMode.TRIGGERED)
    assert DamperMode.HOLD in modes[last_trig:] and h.commands[-1].currents[0] == 0.0
    assert h.diag and h.diag[-1].status[0].hardware_id == 'mr_dampers'


def test_fails_safe_on_stale_input_and_recovers(harness: Callable[..., Harness], spin: Callable[..., bool]) -> None:
    h = harness(style='5', filter='lowlag', stale_timeout=0.2)
    h.matched(spin)
    assert _feed_until(h, spin, 0.05, 0.02, lambda: h.commands[-1].mode == DamperMode.TRIGGERED)
    # Only the boom keeps talking: the chassis goes stale.

    assert pump(h, spin, lambda: h.pub_boom.publish(conv.boom_to_msg(syn.boom(h.now(), roll_rate=0.02))),
                lambda: h.commands[-1].mode == DamperMode.FAILSAFE)
    cmd = h.commands[-1]
    age = conv.stamp_from_msg(cmd.header.stamp) - h.last_chassis_stamp
    assert 0.2 < age < 0.2 + 0.1  # the tick after the timeout (wall clock: some slack)
    st = h.status_for(spin, cmd)
    assert 'chassis state (/chassis/state): stale' in st.failsafe_reason
    assert cmd.currents[0] == 0.0 and st.failsafe_count >= 1
    assert any(d.status[0].level == d.status[0].WARN for d in h.diag)
    assert _feed_until(h, spin, 0.05, 0.02, lambda: h.commands[-1].mode == DamperMode.TRIGGERED)
    assert h.status_for(spin, h.commands[-1]).failsafe_reason == ''


def test_bad_messages_survived_and_counted(harness: Callable[..., Harness], spin: Callable[..., bool]) -> None:
    h = harness(style='6', filter='lowlag')
    h.matched(spin)
    bad = BoomHeights(names=['L2', 'R2'], positions=[1.0], heights=[1.0, 2.0, 3.0], valid=[True])
    bad.header.stamp = conv.stamp_to_msg(h.now())
    h.pub_heights.publish(bad)
    h.send(math.nan, 0.0, roll=math.nan)
    assert spin(h.executor, lambda: h.status[-1].messages_rejected >= 2, 5.0)
    assert h.status[-1].failsafe
    assert 'invalid' in h.status[-1].failsafe_reason
    # Healthy traffic afterwards: the node is alive and style 6 fires on a height error.
    def good() -> None:
        t = h.now()
        h.send(0.05, 0.0, t=t)
        h.pub_heights.publish(conv.heights_to_msg(syn.heights(t, (0.8, 1.0, 1.0, 1.2))))
    assert pump(h, spin, good, lambda: h.commands[-1].mode == DamperMode.TRIGGERED)
    assert h.commands[-1].trigger == 'style6'


INVALID_PARAMETERS = [
    ('hold_time', 20.0, r"parameter 'hold_time' = 20.0 out of range: allowed \[0, 10\] s"),
    ('style', '9', r"parameter 'style' = '9' invalid: allowed one of 'constant'"),
    ('triggered_current', 2, r"parameter 'triggered_current' = 2 is an integer; ROS needs a double: write 2.0"),
    ('holdtime', 1.0, r"unknown parameter 'holdtime'; known: style, default_current"),
    ('triggered_rate_kNs_m', 3.0, r"'triggered_rate_kNs_m' = 3.0 out of range: allowed 0 \(use the current\) or \[5, 123\]"),
]


@pytest.fixture(scope='module')
def refused() -> Refusals:
    """Each invalid parameter's controller, constructed in one process of its own
    (support.refused_nodes: a refused node's teardown has hung a pytest worker)."""
    return refuse_in_a_process({name: Refusal('controller', {name: value}) for name, value, _ in INVALID_PARAMETERS},
                               subprocess_env(5))


@pytest.mark.parametrize('name, value, match', INVALID_PARAMETERS)
def test_invalid_parameter_refused(refused: Refusals, name: str, value: Any, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        refused.raise_for(name)


def test_descriptors_carry_units_ranges_read_only(ros_context: Any) -> None:
    node = ControllerNode(context=ros_context, start_parameter_services=False)
    try:
        d = node.describe_parameter('hold_time')
        assert '[s]' in d.description and d.floating_point_range[0].to_value == 10.0
        assert node.describe_parameter('control_rate').read_only
        assert 'one of: constant' in node.describe_parameter('style').additional_constraints
    finally:
        node.destroy_node()


@pytest.mark.parametrize('changes, ok, reason', [
    ({'hold_time': 20.0}, False, 'hold_time'),                        # rclpy's range check
    ({'control_rate': 100.0}, False, 'read-only'),                    # read-only
    ({'style': 'seven'}, False, "'style' = 'seven' invalid"),          # our callback
    ({'default_current': 1.5, 'triggered_current': 1.0}, False, 'below the default rate'),  # cross-parameter
    ({'triggered_current': 1.0, 'hold_time': 0.3}, True, ''),
    ({'style': 'skyhook'}, True, ''),
])
def test_runtime_parameter_change_validated(ros_context: Any, changes: dict, ok: bool, reason: str) -> None:
    node = ControllerNode(context=ros_context, parameter_overrides=[Parameter('style', value='5')],
                          start_parameter_services=False)
    try:
        before = node.controller.params[0]
        result = node.set_parameters_atomically([Parameter(k, value=v) for k, v in changes.items()])
        assert result.successful == ok, result.reason
        assert reason in result.reason
        after = node.controller.params[0]
        if ok:
            for k, v in changes.items():
                assert getattr(after, k) == v
                assert node.get_parameter(k).value == v
        else:
            assert after == before
    finally:
        node.destroy_node()


def test_sim_time_ticks_and_stamps(harness: Callable[..., Harness], spin: Callable[..., bool]) -> None:
    h = harness(style='5', filter='lowlag', use_sim_time=True)
    assert spin(h.executor, lambda: h.pub_clock.get_subscription_count() > 0
                and h.pub_chassis.get_subscription_count() > 0, 10.0)
    period = 0.02
    stamps: list[float] = []
    for k in range(1, 40):
        t = 100.0 + k * period
        h.send(0.05, 0.02, t=t)
        h.pub_clock.publish(Clock(clock=conv.stamp_to_msg(t)))
        n = len(h.commands)
        spin(h.executor, lambda t=t, n=n: any(conv.stamp_from_msg(c.header.stamp) >= t - 1e-9
                                               for c in h.commands[n:]), 2.0)
    stamps = [conv.stamp_from_msg(c.header.stamp) for c in h.commands]
    tick_stamps = [s for s in stamps if s >= 100.0]
    assert len(tick_stamps) >= 30
    # Each command is stamped with a tick of the sim clock (multiples of the period).
    assert all(abs((s - 100.0) / period - round((s - 100.0) / period)) < 1e-6 for s in tick_stamps)
    assert h.commands[-1].mode == DamperMode.TRIGGERED


def test_executable_exit_codes(ros_subprocess_env: Callable[[int], dict]) -> None:
    if not EXE.exists():
        pytest.skip('not built: run make build')
    env = ros_subprocess_env(1)
    ok = subprocess.run([str(EXE), '--help'], capture_output=True, text=True, env=env, timeout=60)
    assert ok.returncode == 0 and 'usage: controller' in ok.stdout and 'hold_time' in ok.stdout
    bad = subprocess.run([str(EXE), '--ros-args', '-p', 'hold_time:=20.0'], capture_output=True,
                         text=True, env=env, timeout=60)
    assert bad.returncode == 2
    assert "refusing to start: parameter 'hold_time' = 20.0 out of range: allowed [0, 10] s" in bad.stderr
    assert 'Traceback' not in bad.stderr
    yaml_bad = subprocess.run([str(EXE), '--ros-args', '--params-file', str(REPO / 'config' / 'nope.yaml')],
                              capture_output=True, text=True, env=env, timeout=60)
    assert yaml_bad.returncode == 2 and 'cannot start ROS' in yaml_bad.stderr and 'Traceback' not in yaml_bad.stderr


@pytest.mark.parametrize('preset', ['controller_constant.yaml', 'controller_wing.yaml',
                                    'controller_style5_field.yaml', 'controller_skyhook.yaml'])
def test_presets_start_the_node_as_the_core_reads_them(preset: str) -> None:
    """--params-file through rclpy gives the same parameters as load_params_file."""
    import os

    from rclpy.context import Context

    from boom_roll_controller.params import load_params_file
    path = REPO / 'config' / preset
    ctx = Context()
    rclpy.init(args=['controller', '--ros-args', '--params-file', str(path)], context=ctx,
               domain_id=int(os.environ['ROS_DOMAIN_ID']))
    try:
        node = ControllerNode(context=ctx, start_parameter_services=False)
        try:
            assert node.controller.params[0] == load_params_file(path)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
