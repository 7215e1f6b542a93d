"""A private rclpy context on a given ROS domain, for fixtures (shut down on the way out)."""
from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

# pytest-xdist workers are gw0, gw1, ...; a plain run is worker 0.
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
WORKER_INDEX = int(_WORKER[2:] or 0) if _WORKER.startswith('gw') else 0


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
