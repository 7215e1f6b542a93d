"""The controller core's choice between its numpy path (the reference) and numba-compiled
kernels that do the same float operations in the same order (estimator_kernels,
filter_kernels): $BOOM_ROLL_CONTROLLER_CORE (`numpy`, `compiled`, `auto`), else `auto` =
compiled when numba imports, numpy (said once, as a warning) when it does not (the noble lock
has no numba). numba is imported on first use only. Compiled code is cached on disk (numba's
cache=True): the first process compiles, the next ones load it; a kernel that calls code of
other modules (the suspension physics) carries a hash of their sources in its cache key, so a
change there compiles anew.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

from boom_roll_common.backends import backend_name, register_reachable
from boom_roll_common.backends import source_stamp as source_stamp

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


_kernels: list[Kernel] = []  # every kernel made, in the order their modules made them


def compiled_signatures() -> dict[str, tuple[str, ...]]:
    """Each kernel's compiled signatures so far, by kernel name (module.function): what a
    warm-up compiled, and what a later call would still compile."""
    return {k.name: k.signatures for k in _kernels}


class Kernel:
    """A Python function compiled by numba on its first call (or loaded from numba's cache).
    `uses`: the Python functions it calls (made callable from compiled code first);
    `error_model`: numba's ('python' raises on a division by zero, 'numpy' gives inf/NaN as
    numpy does)."""

    def __init__(self, fn: Callable[..., Any], uses: Sequence[Callable[..., Any]] = (),
                 error_model: str = 'python') -> None:
        self._fn = fn
        self._uses = tuple(uses)
        self._error_model = error_model
        self._compiled: Any = None
        _kernels.append(self)

    @property
    def name(self) -> str:
        return f'{self._fn.__module__}.{self._fn.__qualname__}'

    @property
    def signatures(self) -> tuple[str, ...]:
        """The argument types it is compiled (or loaded from the cache) for so far: one per set
        of types it was called with; () before its first call."""
        return () if self._compiled is None else tuple(str(s) for s in self._compiled.signatures)

    def __call__(self, *args: Any) -> Any:
        if self._compiled is None:
            numba = _import_numba()
            if numba is None:
                raise ParameterError('the compiled controller core needs numba, which does not import here')
            if self._uses:
                import numba.extending
                register_reachable(numba, self._uses, self._error_model)
            self._compiled = numba.njit(cache=True, error_model=self._error_model)(self._fn)
        return self._compiled(*args)
