"""One public controller parameter (`ParamSpec`) and the live list of style names.

Kept apart from params.py so that the control laws, which declare their own parameter groups,
and params.py, which assembles the groups, import it without importing each other.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, overload

K_NS_M = 'kN*s/m'


@dataclass(frozen=True)
class ParamSpec:
    """One public parameter: its ROS type, default, allowed range or choices, unit, meaning."""

    name: str
    type: type
    default: Any
    min: float | None = None
    max: float | None = None
    unit: str = ''
    description: str = ''
    choices: Sequence[str] = ()
    read_only: bool = False

    def allowed(self) -> str:
        """The allowed values in words, for error messages."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.type is bool:
            return 'true or false'
        if self.min is not None and self.max is not None:
            return f'[{self.min:g}, {self.max:g}]{(" " + self.unit) if self.unit else ""}'
        return f'a {self.type.__name__}'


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
