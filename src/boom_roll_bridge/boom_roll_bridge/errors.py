"""The one exception hierarchy of boom_roll_bridge."""
from __future__ import annotations


class BridgeError(Exception):
    """Base of every error raised by boom_roll_bridge."""


class BridgeConfigError(BridgeError, ValueError):
    """A DBC file, mapping file or parameter that cannot be used; names the file and item."""


class BusOpenError(BridgeError):
    """The configured CAN interface could not be opened (names interface and channel)."""


class ReplayError(BridgeError, ValueError):
    """A CAN log file that cannot be read at all (names the file)."""
