"""ImuAdapterNode in-process: a synthetic sensor_msgs/Imu publisher (best effort, as IMU drivers
publish) and a tilted mounting -> chassis/state equal to the chassis truth; unusable messages
counted as invalid, never fatal; bad parameters refused in one line; the executable."""
from __future__ import annotations

import math
import subprocess
from pathlib import Path
from typing import Any

import pytest

from boom_roll_bridge.errors import BridgeConfigError
from boom_roll_bridge.imu_math import body_rates_from_euler_rates, quaternion_from_rotation, rotation_rpy
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process
from support.ros import subprocess_env

REPO = Path(__file__).resolve().parents[2]
EXE = REPO / 'install' / 'boom_roll_bridge' / 'lib' / 'boom_roll_bridge' / 'imu_adapter'
CONTROLLER_PRESET = REPO / 'config' / 'controller_tuned.yaml'
D = math.pi / 180.0


class Rig:
    def __init__(self, context: Any, ns: str = '/', **params: Any) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import Imu

        from boom_roll_bridge.imu_adapter import ImuAdapterNode
        from boom_roll_msgs.msg import ChassisState
        self.adapter = ImuAdapterNode(context=context, namespace=ns, start_parameter_services=False,
                                      parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        self.io = Node('imu_probe', namespace=ns, context=context, start_parameter_services=False)
        self.pub = self.io.create_publisher(Imu, 'imu/data', qos_profile_sensor_data)
        self.got: list[Any] = []
        self.io.create_subscription(ChassisState, 'chassis/state', self.got.append, 50)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.adapter)
        self.executor.add_node(self.io)
        self.mounting = (params.get('mounting_roll', 0.0), params.get('mounting_pitch', 0.0),
                         params.get('mounting_yaw', 0.0))

    def imu(self, truth: dict[str, float] | None = None, q: tuple | None = None, w: tuple = (0.0, 0.0, 0.0),
            stamp: float = 12.5) -> Any:
        from sensor_msgs.msg import Imu
        msg = Imu()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), int(round((stamp % 1) * 1e9))
        msg.header.frame_id = 'imu_link'
        if truth is not None:
            m = rotation_rpy(*self.mounting)
            r_world_chassis = rotation_rpy(truth['roll'], truth['pitch'], truth['yaw'])
            q = quaternion_from_rotation(r_world_chassis @ m)
            w = tuple(m.T @ body_rates_from_euler_rates(truth['roll'], truth['pitch'], truth['roll_rate'],
                                                        0.0, truth['yaw_rate']))
        assert q is not None
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = w
        return msg

    def send_until(self, spin: Any, msg: Any, n: int) -> bool:
        def step() -> bool:
            if len(self.got) < n:
                self.pub.publish(msg)
            return len(self.got) >= n
        return spin(self.executor, step, 10.0)

    def close(self) -> None:
        self.executor.shutdown()
        self.io.destroy_node()
        self.adapter.destroy_node()


@pytest.fixture
def rig(ros_context: Any) -> Any:
    made: list[Rig] = []

    def make(**kw: Any) -> Rig:
        made.append(Rig(ros_context, **kw))
        return made[-1]
    yield make
    for r in made:
        r.close()


@pytest.mark.parametrize('mounting', [dict(mounting_roll=math.pi / 2), dict(mounting_yaw=math.pi),
                                      dict(mounting_roll=math.pi / 2, mounting_yaw=math.pi)])
def test_tilted_mounting_gives_the_chassis_truth(rig: Any, spin: Any, mounting: dict) -> None:
    from boom_roll_msgs.msg import ChassisState
    r = rig(**mounting)
    truth = dict(roll=3.5 * D, pitch=1.5 * D, yaw=40 * D, roll_rate=-5.5 * D, yaw_rate=2.0 * D)
    assert r.send_until(spin, r.imu(truth), 1)
    out = r.got[-1]
    assert out.valid and out.source == ChassisState.SOURCE_IMU
    assert out.roll == pytest.approx(truth['roll'], abs=1e-9)
    assert out.roll_rate == pytest.approx(truth['roll_rate'], abs=1e-9)
    assert out.pitch == pytest.approx(truth['pitch'], abs=1e-9)
    assert out.yaw_rate == pytest.approx(truth['yaw_rate'], abs=1e-9)
    assert math.isnan(out.speed)
    assert out.header.frame_id == 'base_link'
    assert (out.header.stamp.sec, out.header.stamp.nanosec) == (12, 500_000_000)


def test_unusable_messages_invalid_counted_never_fatal(rig: Any, spin: Any) -> None:
    r = rig(frame_id='chassis')
    bad = [r.imu(q=(0.0, 0.0, 0.0, 0.0)), r.imu(q=(math.nan, 0.0, 0.0, 1.0)),
           r.imu(q=(0.0, 0.0, 0.0, 1.0), w=(math.nan, 0.0, 0.0))]
    no_orientation = r.imu(q=(0.0, 0.0, 0.0, 1.0))
    no_orientation.orientation_covariance[0] = -1.0
    for i, msg in enumerate([*bad, no_orientation], start=1):
        assert r.send_until(spin, msg, i)
        assert not r.got[-1].valid and math.isnan(r.got[-1].roll)
    # (send_until may have had more than one copy in flight: every one of them is counted)
    assert r.adapter.invalid == r.adapter.received >= 4
    good = r.imu(q=(0.0, 0.0, 0.0, 1.0))
    assert spin(r.executor, lambda: r.pub.publish(good) or r.got[-1].valid, 10.0)
    assert r.got[-1].valid and r.got[-1].roll == 0.0 and r.got[-1].header.frame_id == 'chassis'


def test_namespace_moves_both_topics(ros_context: Any, spin: Any) -> None:
    r = Rig(ros_context, ns='/sprayer1')
    try:
        assert r.adapter._sub.topic_name == '/sprayer1/imu/data'
        assert r.adapter._pub.topic_name == '/sprayer1/chassis/state'
        assert r.send_until(spin, r.imu(q=(0.0, 0.0, 0.0, 1.0)), 1)
    finally:
        r.close()


BAD_PARAMETERS = [
    ('mounting_roll', 4.0, r"parameter 'mounting_roll' = 4.0 invalid: allowed \[-3.14159, 3.14159\] rad"),
    ('mounting_roll', 1, r"parameter 'mounting_roll' = 1 invalid: an integer where ROS needs a double: "
                         r"write 1.0 \(allowed \[-3.14159, 3.14159\] rad\)"),
    ('mounting_yaw', 'x', r"parameter 'mounting_yaw' = 'x' invalid: allowed \[-3.14159"),
    ('bogus', 1, r"unknown parameter 'bogus'; known: .*mounting_roll.* \(node /imu_adapter\)"),
    ('frame_id', '/base link', r"parameter 'frame_id' = '/base link' invalid: allowed a non-empty tf2 frame"),
    ('qos_overrides./imu/data.subscription.depht', 3, r"parameter 'qos_overrides./imu/data.subscription.depht' "
                                                      r"overrides no QoS of node /imu_adapter"),
]


@pytest.fixture(scope='module')
def refused() -> Refusals:
    """Each bad parameter's adapter, constructed in one process of its own (support.refused_nodes)."""
    return refuse_in_a_process({f'{name}={value!r}': Refusal('imu_adapter', {name: value})
                                for name, value, _ in BAD_PARAMETERS}, subprocess_env(5))


@pytest.mark.parametrize('name,value,match', BAD_PARAMETERS)
def test_bad_parameters_refused(refused: Refusals, name: str, value: Any, match: str) -> None:
    with pytest.raises(BridgeConfigError, match=match):
        refused.raise_for(f'{name}={value!r}')


def test_executable_help_and_refusal(ros_subprocess_env: Any) -> None:
    if not EXE.exists():
        pytest.skip('not built: run make build')
    env = ros_subprocess_env(5)
    ok = subprocess.run([str(EXE), '--help'], capture_output=True, text=True, env=env, timeout=60)
    assert ok.returncode == 0 and 'mounting_roll' in ok.stdout
    bad = subprocess.run([str(EXE), '--ros-args', '-p', 'mounting_pitch:=9.0'], capture_output=True, text=True,
                         env=env, timeout=60)
    assert bad.returncode == 2 and 'Traceback' not in bad.stderr
    assert "refusing to start: parameter 'mounting_pitch' = 9.0 invalid" in bad.stderr
    for args in (['-p', 'bogus:=1'], ['--params-file', str(CONTROLLER_PRESET)]):
        bad = subprocess.run([str(EXE), '--ros-args', *args], capture_output=True, text=True, env=env, timeout=60)
        assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1, bad.stderr
        assert ("unknown parameter 'bogus'" if args[0] == '-p' else 'no entry for node /imu_adapter') in bad.stderr
