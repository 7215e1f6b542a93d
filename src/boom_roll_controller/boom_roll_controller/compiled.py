"""The controller core's choice between its numpy path (the reference) and numba-compiled
kernels that do the same float operations in the same order (estimator_kernels,
filter_kernels): $BOOM_ROLL_CONTROLLER_CORE (`numpy`, `compiled`, `auto`), else `auto` =
compiled when numba imports, numpy (said once, as a warning) when it does not (the noble lock
has no numba). numba is imported on first use only. Compiled code is cached on disk (numba's
cache=True): the first process compiles, the next ones load it.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

from boom_roll_common.backends import backend_name

from .errors import ParameterError

ENV_VAR = 'BOOM_ROLL_CONTROLLER_CORE'

_numba: Any = None
_tried = False
_warned = False


def _import_numba() -> Any:
    global _numba, _tried
    if not _tried:
        _tried = True
        try:
            import numba
        except ImportError:  # the noble lock has no numba: the numpy path runs
            numba = None
        _numba = numba
    return _numba


def available() -> bool:
    """Whether numba imports here (the compiled path can run)."""
    return _import_numba() is not None


def resolve_backend(choice: str | None = None) -> str:
    """'numpy' or 'compiled' for `choice` (None: $BOOM_ROLL_CONTROLLER_CORE, else auto)."""
    global _warned
    try:
        name = backend_name(choice, ENV_VAR, 'controller core backend')
    except ValueError as e:
        raise ParameterError(str(e)) from e
    if name == 'numpy':
        return name
    if not available():
        if name == 'compiled':
            raise ParameterError('controller core backend compiled needs numba, which does not '
                                 'import here (use numpy, or auto to fall back)')
        if not _warned:
            warnings.warn("numba does not import: the controller core's kernels run on the numpy "
                          'path (slower)', RuntimeWarning, stacklevel=2)
            _warned = True
        return 'numpy'
    return 'compiled'


class Kernel:
    """A Python function compiled by numba on its first call (or loaded from numba's cache)."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        self._fn = fn
        self._compiled: Any = None

    def __call__(self, *args: Any) -> Any:
        if self._compiled is None:
            numba = _import_numba()
            if numba is None:
                raise ParameterError('the compiled controller core needs numba, which does not import here')
            self._compiled = numba.njit(cache=True)(self._fn)
        return self._compiled(*args)
