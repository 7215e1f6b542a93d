"""The controller's parameter spec (`ParamSpec`, the one every node's table uses) and the live
views of the law registry (style names, parameter specs).

Kept apart from params.py so that the control laws, which declare their own parameter groups,
and params.py, which assembles the groups, import it without importing each other.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TypeVar, overload

from boom_roll_common.param_specs import ParamSpec as ParamSpec

K_NS_M = 'kN*s/m'
T = TypeVar('T')
K = TypeVar('K')
V = TypeVar('V')


class LiveSequence(Sequence[T]):
    """A sequence read from a function at every use: the style names or the parameter specs
    of the law registry, so a law registered after import (a plug-in, a test's) counts at once."""

    def __init__(self, items: Callable[[], Sequence[T]]) -> None:
        self._items = items

    @overload
    def __getitem__(self, i: int) -> T: ...
    @overload
    def __getitem__(self, i: slice) -> Sequence[T]: ...

    def __getitem__(self, i: int | slice) -> T | Sequence[T]:
        return tuple(self._items())[i]

    def __len__(self) -> int:
        return len(self._items())

    def __iter__(self) -> Iterator[T]:
        return iter(tuple(self._items()))

    def __contains__(self, value: object) -> bool:
        return value in self._items()

    def __repr__(self) -> str:
        return repr(tuple(self._items()))


class LiveNames(LiveSequence[str]):
    """The style names of the law registry, read at every use."""


class LiveMapping(Mapping[K, V]):
    """A mapping read from a function at every use (see LiveSequence)."""

    def __init__(self, items: Callable[[], Mapping[K, V]]) -> None:
        self._items = items

    def __getitem__(self, key: K) -> V:
        return self._items()[key]

    def __len__(self) -> int:
        return len(self._items())

    def __iter__(self) -> Iterator[K]:
        return iter(self._items())

    def __contains__(self, key: object) -> bool:
        return key in self._items()

    def __repr__(self) -> str:
        return repr(dict(self._items()))
