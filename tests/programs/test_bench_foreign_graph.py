"""Every lock-step driver refuses to run with another graph in its ROS domain (a foreign
/clock, status or command publisher), naming what it found."""
from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from boom_roll_common.domains import LOCK_DIR_ENV
from boom_roll_sim.errors import SimError
from support.refused_nodes import Refusal, Refusals, refuse_in_a_process
from support.ros import ros_context_on, subprocess_env

pytestmark = pytest.mark.slow

OFFSET = 5  # the subprocess domain of this module's foreign graph and benches
# Long enough to be stopped: a foreign graph in another process is discovered after the bench's
# own graph is ready, so its check before the first tick passes, and a 4 s run (0.5 s of wall
# time) ended beside it in 12 runs of 12; the guard's periodic check stops a longer run.
DURATION_S = 60


@pytest.fixture
def foreign_domain() -> Iterator[Any]:
    """A context in the benches' domain (ROS_DOMAIN_ID of their process, for --ros-domain env)."""
    with ros_context_on(int(subprocess_env(OFFSET)['ROS_DOMAIN_ID'])) as context:
        yield context


@pytest.fixture
def bench_env(tmp_path: Path) -> dict[str, str]:
    """The benches' environment: this worker's subprocess domain, whose lock file the worker
    holds in the machine-wide lock dir (so no other bench comes in), and a lock dir of the
    test's own, where the bench under test takes its --ros-domain env lease."""
    return {**subprocess_env(OFFSET), LOCK_DIR_ENV: str(tmp_path / 'locks')}


def _beside_a_foreign_publisher(context: Any, env: dict[str, str], topic: str, case: Refusal) -> Refusals:
    """`case` run while a node of `context` publishes `topic`. The bench runs in a process of
    its own (support.refused_nodes): refused at its start, it tears its fresh graph down, and
    in a long-lived pytest worker such a teardown has hung it (README, Tests). The foreign
    node here lives through the bench's whole process, and goes after it, as any test's node."""
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from boom_roll_msgs.msg import ControllerStatus, DamperCommand

    kind = {'/clock': Clock, '/controller/status': ControllerStatus,
            '/damper/command': DamperCommand}[topic]
    node = Node('intruder', context=context, start_parameter_services=False)
    try:
        node.create_publisher(kind, topic, 10)
        return refuse_in_a_process({'case': case}, env, timeout_s=180.0)
    finally:
        node.destroy_node()


@pytest.mark.parametrize('topic', ['/clock', '/controller/status', '/damper/command'])
def test_a_foreign_publisher_in_the_domain_is_refused_naming_it(foreign_domain: Any, bench_env: dict[str, str],
                                                                topic: str) -> None:
    refused = _beside_a_foreign_publisher(foreign_domain, bench_env, topic, Refusal(
        'bench', {'duration': float(DURATION_S), 'ros_domain': 'env'}))
    with pytest.raises(SimError, match=rf'another graph shares ROS domain \d+: {topic}: 2 '
                       r'publishers \(.*\), at most 1'):
        refused.raise_for('case')


def test_bench_with_a_foreign_clock_exits_2_with_one_line(foreign_domain: Any, bench_env: dict[str, str]) -> None:
    refused = _beside_a_foreign_publisher(foreign_domain, bench_env, '/clock', Refusal(
        'bench_cli', cli_args=('--duration', str(DURATION_S), '--ros-domain', 'env')))
    with pytest.raises(SystemExit) as exit_code:
        refused.raise_for('case')
    assert exit_code.value.code == 2
    err = [line for line in refused.stderr.splitlines() if line.startswith('bench:')]
    assert len(err) == 1 and 'another graph shares ROS domain' in err[0]
    assert '--ros-domain auto' in err[0]
