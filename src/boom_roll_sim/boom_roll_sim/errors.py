"""The simulator package's one error hierarchy: every message names the file, field and value."""
from __future__ import annotations


class SimError(Exception):
    """Base of every error raised by boom_roll_sim."""


class MachineError(SimError, ValueError):
    """A machine parameter file or value is invalid."""


class ScenarioError(SimError, ValueError):
    """An unknown scenario name, or a malformed scenario definition or drive file."""


class SimulationError(SimError, ValueError):
    """A bad call into the simulation (time going backwards, off-grid time, wrong shape)."""
