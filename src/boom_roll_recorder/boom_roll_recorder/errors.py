"""Errors of the recorder: every one names the bag path, topic or type it is about."""
from __future__ import annotations


class RecordingError(Exception):
    """Base of every error raised by boom_roll_recorder."""


class TypeNotFoundError(RecordingError, LookupError):
    """A message type whose installed interface definition (.msg) cannot be found or parsed."""


class BagOpenError(RecordingError):
    """A bag that cannot be created: path exists, not writable, or too little free space."""


class BagWriteError(RecordingError):
    """Writing to an open bag failed (disk full, I/O error); what was checkpointed is kept."""


class BagRecoverError(RecordingError):
    """A bag whose storage file is damaged beyond what recover_bag can repair."""
