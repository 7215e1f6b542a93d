"""A private rclpy context on a given ROS domain, for fixtures (shut down on the way out)."""
from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

# pytest-xdist workers are gw0, gw1, ...; a plain run is worker 0.
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
WORKER_INDEX = int(_WORKER[2:] or 0) if _WORKER.startswith('gw') else 0

# The first of the test run's ROS domains: worker k uses BASE + 10 k (+ 1..9 for its
# subprocesses), and BASE + 20 + k for the tests that own a whole domain. Two checkouts whose
# suites run at once on one machine need bases 22 or more apart (DDS domains are machine-wide).
DOMAIN_BASE_ENV = 'BOOM_ROLL_TEST_DOMAIN_BASE'
DOMAIN_BASE = int(os.environ.get(DOMAIN_BASE_ENV) or 100)
if not 0 <= DOMAIN_BASE <= 232 - 22:
    raise ValueError(f'{DOMAIN_BASE_ENV}={DOMAIN_BASE} must be in [0, {232 - 22}]')

# This worker's domain; its subprocesses take the next nine.
WORKER_DOMAIN_ID = DOMAIN_BASE + WORKER_INDEX * 10


def subprocess_domain_id(offset: int) -> int:
    """A domain id for a subprocess of this worker (offset 1-9), distinct across workers."""
    if not 1 <= offset <= 9:
        raise ValueError(f'offset must be in [1, 9], got {offset}')
    return WORKER_DOMAIN_ID + offset


def subprocess_env(offset: int) -> dict[str, str]:
    """Environment for a ROS subprocess of this worker: this environment (loopback DDS), the
    domain of `offset`, and the wheels' re-exec bootstrap to run again in the child."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(subprocess_domain_id(offset))
    env.pop('_ROS_WHEELS_BOOTSTRAP_COMPLETE', None)
    return env


@contextmanager
def ros_context_on(domain_id: int) -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
