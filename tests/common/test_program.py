"""Stop signals end the spin loops through a flag, never by shutting ROS down under them."""
from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from boom_roll_common.program import Interrupted, spin_once, spin_or_raise, stop_on_signals, stop_requested


class CountingExecutor:
    def __init__(self) -> None:
        self.cycles = 0

    def spin_once(self, timeout_sec: float) -> None:
        self.cycles += 1


class Context:
    def __init__(self, ok: bool = True) -> None:
        self._ok = ok

    def ok(self) -> bool:
        return self._ok


def run_bytecode_until(condition, timeout_s: float = 5.0) -> None:
    """Keep this thread in Python code (where signal handlers run) until `condition()`."""
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        pass


def deliver(signum: int) -> None:
    """Send `signum` to this process and let Python run its handler."""
    os.kill(os.getpid(), signum)
    run_bytecode_until(stop_requested)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_loop_and_leaves_the_context_alone(signum: int) -> None:
    executor, context = CountingExecutor(), Context()
    with stop_on_signals():
        assert spin_once(executor, context)
        deliver(signum)
        assert stop_requested()
        assert not spin_once(executor, context)
        with pytest.raises(Interrupted):
            spin_or_raise(executor, context, 0.01)
    assert executor.cycles == 1  # nothing spun once the stop was requested
    assert context.ok()
    assert not stop_requested()  # the next program run in this process starts unstopped


def test_the_previous_handlers_come_back() -> None:
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with stop_on_signals():
        assert signal.getsignal(signal.SIGINT) is not before[signal.SIGINT]
    assert {s: signal.getsignal(s) for s in before} == before


def test_a_second_signal_during_teardown_interrupts_it() -> None:
    with pytest.raises(KeyboardInterrupt):
        with stop_on_signals():
            deliver(signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            run_bytecode_until(lambda: False)  # the handler raises in here
    assert not stop_requested()


def test_nested_blocks_share_the_outer_flag() -> None:
    with stop_on_signals():
        with stop_on_signals():
            deliver(signal.SIGTERM)
        assert stop_requested()  # the inner block's end does not clear the outer run's stop
        assert not spin_once(CountingExecutor(), Context())


def test_a_shut_down_context_ends_the_loop_and_a_callback_error_while_up_is_raised() -> None:
    class Raising(CountingExecutor):
        def spin_once(self, timeout_sec: float) -> None:
            raise RuntimeError("publisher's context is invalid")

    assert not spin_once(Raising(), Context(ok=False))
    with pytest.raises(RuntimeError):
        spin_once(Raising(), Context(ok=True))


def test_off_the_main_thread_the_block_only_manages_the_flag() -> None:
    seen: list[object] = []

    def run() -> None:
        with stop_on_signals():
            seen.append(signal.getsignal(signal.SIGINT))
            seen.append(spin_once(CountingExecutor(), Context()))

    before = signal.getsignal(signal.SIGINT)
    worker = threading.Thread(target=run)
    worker.start()
    worker.join(timeout=5.0)
    assert seen == [before, True]
