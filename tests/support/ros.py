"""A private rclpy context on a given ROS domain, for fixtures (shut down on the way out)."""
from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

# pytest-xdist workers are gw0, gw1, ...; a plain run is worker 0.
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
WORKER_INDEX = int(_WORKER[2:] or 0) if _WORKER.startswith('gw') else 0

# The test run's ROS domains, a block of 11 per worker from the base: worker k uses
# BASE + 11 k, its subprocesses the next nine (offsets 1-9), the tests that own a whole domain
# the last (BASE + 11 k + 10). With two workers a run takes BASE..BASE+21, below the bench's
# own domains (boom_roll_common.domains.AUTO_DOMAINS, 150-230). Each worker holds its block's
# lock files in the machine-wide lock dir the bench reserves from (`lease_worker_domains`), so
# a bench never takes a test's domain and two suites whose blocks overlap stop at the start
# instead of sharing a domain.
DOMAIN_BASE_ENV = 'BOOM_ROLL_TEST_DOMAIN_BASE'
_BLOCK = 11
_RUN_SPAN = 2 * _BLOCK  # `make test`'s two workers
_AUTO_START = 150  # boom_roll_common.domains.AUTO_DOMAINS.start (tests/common/test_domains.py)
_MAX_BASE = _AUTO_START - _RUN_SPAN
DOMAIN_BASE = int(os.environ.get(DOMAIN_BASE_ENV) or 100)
if not 0 <= DOMAIN_BASE <= _MAX_BASE:
    raise ValueError(f'{DOMAIN_BASE_ENV}={DOMAIN_BASE} must be in [0, {_MAX_BASE}]: a run takes '
                     f'base..base+{_RUN_SPAN - 1}, and the bench\'s own domains start at {_AUTO_START}')

# This worker's domain; its subprocesses take the next nine.
WORKER_DOMAIN_ID = DOMAIN_BASE + WORKER_INDEX * _BLOCK
# This worker's domain for the tests that assert on every topic of their domain.
WHOLE_DOMAIN_ID = WORKER_DOMAIN_ID + _BLOCK - 1
WORKER_DOMAINS = range(WORKER_DOMAIN_ID, WORKER_DOMAIN_ID + _BLOCK)


def lease_worker_domains() -> list[Any]:
    """The lock of every domain of this worker's block (boom_roll_common.domains' lock files),
    held until released. DomainError naming the domain when another run holds one."""
    from boom_roll_common.domains import DomainError, reserve_domain

    leases: list[Any] = []
    try:
        for domain_id in WORKER_DOMAINS:
            leases.append(reserve_domain([domain_id]))
    except DomainError as error:
        for lease in leases:
            lease.release()
        raise DomainError(f'{error}: another test run or bench uses this worker\'s domains '
                          f'{WORKER_DOMAINS.start}-{WORKER_DOMAINS.stop - 1}; give this run another '
                          f'{DOMAIN_BASE_ENV} (0-{_MAX_BASE}, {_RUN_SPAN} apart)') from None
    return leases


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
