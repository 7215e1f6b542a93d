"""backends: the backend name, the sources' cache key and the registration walk the compiled
plant and the controller core's kernels share (numba stood in for by a recorder; no numba)."""
from __future__ import annotations

import hashlib
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from boom_roll_common import backends, samples, suspension
from boom_roll_common.backends import backend_name, register_reachable, source_stamp


class FakeNumba:
    """numba.extending.register_jitable, recording what it was given with which error model."""

    def __init__(self) -> None:
        self.registered: list[tuple[str, str]] = []
        self.extending = SimpleNamespace(register_jitable=self._register_jitable)

    def _register_jitable(self, error_model: str) -> Any:
        def register(f: Any) -> Any:
            self.registered.append((f.__name__, error_model))
            return f
        return register


def _leaf(x: float) -> float:
    return math.sqrt(x)


def _helper(x: float) -> float:
    return _leaf(x) + 1.0


def _made(scale: float) -> Any:
    def inner(x: float) -> float:
        return scale * _helper(x)
    return inner


def test_source_stamp_is_the_sha256_of_the_sources_in_order() -> None:
    files = [Path(str(suspension.__file__)), Path(str(samples.__file__))]
    assert source_stamp([suspension, samples]) == hashlib.sha256(b''.join(f.read_bytes() for f in files)).hexdigest()
    assert source_stamp([samples, suspension]) != source_stamp([suspension, samples])


def test_the_walk_follows_closures_and_named_globals_of_the_allowed_modules(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(backends, '_registered', set())
    numba = FakeNumba()
    root = _made(2.0)
    register_reachable(numba, [root], 'numpy')  # the roots' own module: this one
    assert sorted(numba.registered) == [('_helper', 'numpy'), ('_leaf', 'numpy'), ('inner', 'numpy')]
    # each function once per process, whoever asks and with whichever error model
    register_reachable(numba, [_helper, root], 'python')
    assert len(numba.registered) == 3


def test_the_walk_stops_at_modules_not_allowed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(backends, '_registered', set())
    numba = FakeNumba()
    register_reachable(numba, [_helper], 'python', modules=())
    assert numba.registered == [('_helper', 'python')]  # _leaf is a global of a module not named


def test_backend_names() -> None:
    assert backend_name(' Compiled ', 'X', 'plant') == 'compiled'
    with pytest.raises(ValueError, match=r"plant = 'fast' must be one of numpy, compiled, auto"):
        backend_name('fast', 'X', 'plant')
