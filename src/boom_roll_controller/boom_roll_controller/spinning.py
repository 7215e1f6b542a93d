"""One executor cycle that ends quietly when SIGINT/SIGTERM shut the context down.

The signal can land while a callback is publishing: rclpy then raises from inside the
callback ("publisher's context is invalid"). That is a clean stop, not a crash.
"""
from __future__ import annotations

from typing import Any

from rclpy.executors import ExternalShutdownException


def spin_once(executor: Any, context: Any, timeout_sec: float = 0.1) -> bool:
    """Run one cycle; False once `context` is shut down (the program should stop)."""
    try:
        executor.spin_once(timeout_sec=timeout_sec)
    except ExternalShutdownException:
        return False
    except Exception:
        if context.ok():
            raise
        return False
    return context.ok()
