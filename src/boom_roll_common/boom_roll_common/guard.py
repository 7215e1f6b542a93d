"""The one place a blind catch lives: boundaries that must outlive whatever fails inside them.

Everywhere else a handler names the exceptions that can come (python-can's CanError family,
rcl's RuntimeErrors, rosbags' ReaderError, OSError, ...). A few boundaries must survive
anything, a bug in our own code included:

- a node's message callback and its control tick: a bad message or a failed tick is counted
  and logged, the node keeps running and the controller falls back to 0 A;
- a recorder thread: it must report its failure to the program, never die silently;
- a program's teardown: one node's failed stop must not leave the others running;
- the parser of a file someone else wrote (a DBC): cantools raises many unrelated types on a
  malformed file, and the user must get one line naming the file instead of a traceback.

Those boundaries go through the helpers below. Each catches ``Exception`` (never
KeyboardInterrupt or SystemExit) and hands the error to the caller, which decides the
fall-back: ``contained`` logs/counts it and the block ends there, ``converted`` raises the
caller's own error (chained), ``noted`` records it and lets it go on. ruff's BLE001 is in the
lint gate with this module its only exemption, so a blind catch anywhere else fails the gate.
"""
from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator


@contextlib.contextmanager
def contained(report: Callable[[Exception], None]) -> Iterator[None]:
    """Run the block; any Exception from it goes to `report` (which logs or counts it and may
    raise something else) and is not raised again."""
    try:
        yield
    except Exception as error:
        report(error)


@contextlib.contextmanager
def converted(make: Callable[[Exception], Exception],
              keep: tuple[type[Exception], ...] = ()) -> Iterator[None]:
    """Run the block; an Exception from it is raised as `make(error)` (chained to it), except
    those of the `keep` types (the caller's own errors), raised unchanged."""
    try:
        yield
    except keep:
        raise
    except Exception as error:
        raise make(error) from error


@contextlib.contextmanager
def noted(record: Callable[[Exception], None]) -> Iterator[None]:
    """Run the block; any Exception from it is handed to `record`, then raised unchanged."""
    try:
        yield
    except Exception as error:
        record(error)
        raise
