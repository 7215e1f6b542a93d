"""The tuning subpackage's errors: one base, below the simulator's SimError."""
from __future__ import annotations

from boom_roll_sim.errors import SimError


class TuningError(SimError):
    """Base of every error raised by boom_roll_study.tuning."""


class SearchSpaceError(TuningError, ValueError):
    """A search range outside a parameter's allowed range, or an unknown dimension or style."""


class CacheError(TuningError, OSError):
    """The case cache directory or file cannot be created, read or written."""


class SuiteError(TuningError, ValueError):
    """An unknown suite name, or a suite run that produced no usable score."""
