"""The report subpackage's errors: one base, below the simulator's SimError."""
from __future__ import annotations

from boom_roll_sim.errors import SimError


class ReportError(SimError):
    """Base of every error raised by boom_roll_study.report."""


class BagReadError(ReportError, ValueError):
    """A bag cannot be opened, has no usable topics, or a message cannot be decoded."""


class StatsError(ReportError, ValueError):
    """Too few replicates or groups for a statistic (the message names the group)."""
