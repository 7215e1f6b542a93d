"""Shared test plumbing: DDS on loopback, one ROS domain per pytest worker, bounded spins."""
from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from support.pure_tests import is_ros_module
from support.ros import WORKER_DOMAIN_ID, lease_worker_domains, ros_context_on, subprocess_env

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config'
FASTDDS_PROFILE = CONFIG / 'fastdds_localhost.xml'

# Before any rclpy import: every participant in a test binds 127.0.0.1 only.
os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(FASTDDS_PROFILE)
os.environ['FASTDDS_DEFAULT_PROFILES_FILE'] = str(FASTDDS_PROFILE)
# ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST makes rmw_fastrtps add a transport bound to the LAN
# address on top of the profile (seen with `ss`): the profile alone keeps everything on loopback.
os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)

# pytest-xdist workers (gw0, gw1, ...) each get their own domain so parallel test
# processes never see each other's topics. Domains 100+ (the default base) keep clear of a
# developer's graph.
DOMAIN_ID = WORKER_DOMAIN_ID
os.environ['ROS_DOMAIN_ID'] = str(DOMAIN_ID)


@pytest.fixture(scope='session', autouse=True)
def worker_domains_leased() -> Iterator[None]:
    """This worker's ROS domains held for the session (support.ros.lease_worker_domains): no
    bench and no other suite on the machine runs a graph in them meanwhile. Without ROS (make
    test-noble) no test runs a graph: nothing to hold."""
    leases = lease_worker_domains() if ROS_HERE else []
    yield
    for lease in leases:
        lease.release()


@pytest.fixture
def ros_context() -> Iterator[object]:
    """A private rclpy context on this worker's domain, shut down after the test."""
    with ros_context_on(DOMAIN_ID) as context:
        yield context


def spin_until(executor: object, condition: Callable[[], bool], timeout_s: float = 10.0) -> bool:
    """Spin `executor` until `condition()` is true or `timeout_s` of wall time passes."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)  # type: ignore[attr-defined]
    return True


@pytest.fixture
def ros_subprocess_env() -> Callable[[int], dict[str, str]]:
    """Environment for a ROS subprocess of this test: loopback DDS, its own domain id."""

    return subprocess_env


@pytest.fixture
def spin() -> Callable[..., bool]:
    return spin_until


ROS_HERE = importlib.util.find_spec('rclpy') is not None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """Without the ROS wheels (make test-noble), a pure-core test that reaches for a ROS module
    at run time (a bag's message types from the ament index, say) is skipped, not failed."""
    outcome = yield
    if ROS_HERE or call.excinfo is None or not isinstance(call.excinfo.value, ModuleNotFoundError):
        return
    name = call.excinfo.value.name or ''
    if is_ros_module(name):
        report = outcome.get_result()  # type: ignore[attr-defined]
        report.outcome = 'skipped'
        report.longrepr = (str(item.path), item.location[1] or 0, f'Skipped: needs {name} (ROS), absent here')


@pytest.fixture(scope='session', autouse=True)
def compiled_plant_ready() -> None:
    """Compile (or load from numba's cache) the compiled plant once per test process, before
    the first test, so no test's time holds it; nothing where numba is absent (noble)."""
    from boom_roll_sim import compiled_plant

    if compiled_plant.available() and os.environ.get(compiled_plant.ENV_VAR, 'auto') != 'numpy':
        compiled_plant.warm_up()
