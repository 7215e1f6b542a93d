"""The controller package's one error hierarchy."""
from __future__ import annotations


class ControllerError(Exception):
    """Base of every error raised by boom_roll_controller."""


class ParameterError(ControllerError, ValueError):
    """A controller parameter (or parameter file) is invalid; the message names it."""


class InputShapeError(ControllerError, ValueError):
    """A sample does not fit the controller's case count (a programming error, not bad data)."""
