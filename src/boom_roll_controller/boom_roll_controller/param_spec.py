"""The controller's parameter spec (`ParamSpec`, the one every node's table uses) and the live list of
style names.

Kept apart from params.py so that the control laws, which declare their own parameter groups,
and params.py, which assembles the groups, import it without importing each other.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import overload

from boom_roll_common.param_specs import ParamSpec as ParamSpec

K_NS_M = 'kN*s/m'


class LiveNames(Sequence[str]):
    """A sequence read from a function at every use: the style names of the law registry, so a
    law registered after import (a plug-in, a test's) is a valid choice at once."""

    def __init__(self, names: Callable[[], Sequence[str]]) -> None:
        self._names = names

    @overload
    def __getitem__(self, i: int) -> str: ...
    @overload
    def __getitem__(self, i: slice) -> Sequence[str]: ...

    def __getitem__(self, i: int | slice) -> str | Sequence[str]:
        return tuple(self._names())[i]

    def __len__(self) -> int:
        return len(self._names())

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._names()))

    def __contains__(self, value: object) -> bool:
        return value in self._names()

    def __repr__(self) -> str:
        return repr(tuple(self._names()))
