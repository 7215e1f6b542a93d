"""Every lock-step driver refuses to run with another graph in its ROS domain (a foreign
/clock, status or command publisher), naming what it found."""
from __future__ import annotations

import pytest

from boom_roll_bringup.bench import BenchConfig, run_bench
from boom_roll_bringup.bench_cli import main
from boom_roll_sim.errors import SimError
from support.ros import ros_context_on

pytestmark = pytest.mark.slow


@pytest.fixture
def foreign_domain(monkeypatch: pytest.MonkeyPatch, ros_subprocess_env):
    """A domain of this test (ROS_DOMAIN_ID, for --ros-domain env) and a context in it."""
    domain = int(ros_subprocess_env(5)['ROS_DOMAIN_ID'])
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    with ros_context_on(domain) as context:
        yield context


def _foreign_publisher(context, topic: str):
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from boom_roll_msgs.msg import ControllerStatus, DamperCommand

    kind = {'/clock': Clock, '/controller/status': ControllerStatus,
            '/damper/command': DamperCommand}[topic]
    node = Node('intruder', context=context, start_parameter_services=False)
    node.create_publisher(kind, topic, 10)
    return node


@pytest.mark.parametrize('topic', ['/clock', '/controller/status', '/damper/command'])
def test_a_foreign_publisher_in_the_domain_is_refused_naming_it(foreign_domain, topic: str) -> None:
    node = _foreign_publisher(foreign_domain, topic)
    try:
        with pytest.raises(SimError, match=rf'another graph shares ROS domain \d+: {topic}: 2 '
                           r'publishers \(.*\), at most 1'):
            run_bench(BenchConfig(duration=4.0, ros_domain='env'))
    finally:
        node.destroy_node()


def test_bench_with_a_foreign_clock_exits_2_with_one_line(foreign_domain,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    node = _foreign_publisher(foreign_domain, '/clock')
    try:
        assert main(['--duration', '4', '--ros-domain', 'env']) == 2
    finally:
        node.destroy_node()
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith('bench:')]
    assert len(err) == 1 and 'another graph shares ROS domain' in err[0]
    assert '--ros-domain auto' in err[0]
