"""identify's checkpoint: the figures of every evaluation, keyed by all that changes them.

A figure depends on the whole machine (the base machine file's every value and the free
parameters set on it), the terrain seeds and the terrain run length; the key is a hash of all
of them (and of FIGURES_VERSION, the way figures are measured), so a run with other settings
never reads another run's figures, and a file can hold several runs side by side. Only
successful evaluations are written: a machine that cannot exist is remembered for this
process only, so a later run (other code, other settings) evaluates it again. The file is
replaced atomically (a temporary file in its own directory, then rename), never left half
written.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boom_roll_common.cli_args import check_regular_file

from .errors import SimError
from .machine import MachineParams

FORMAT = 'boom_roll_sim.identify cache 2'
FIGURES_VERSION = 1  # bump when the way a figure is measured changes


class CacheError(SimError, ValueError):
    """A --cache path that is no identify cache (a directory, garbage, an older format)."""


def machine_hash(machine: MachineParams) -> str:
    """A digest of every value of `machine` (its name included)."""
    text = json.dumps(dataclasses.asdict(machine), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Settings:
    """What the figures of one evaluation depend on besides the free parameters' values."""

    base: str  # machine_hash of the base machine
    terrain_seeds: tuple[int, ...]
    terrain_duration: float | None

    @classmethod
    def of(cls, base: MachineParams, seeds: Sequence[int],
           terrain_duration: float | None) -> Settings:
        return cls(machine_hash(base), tuple(int(s) for s in seeds),
                   None if terrain_duration is None else float(terrain_duration))

    def as_json(self) -> dict[str, Any]:
        return {'base_machine': self.base, 'terrain_seeds': list(self.terrain_seeds),
                'terrain_duration': self.terrain_duration, 'figures_version': FIGURES_VERSION}


def _read(path: Path) -> dict[str, dict[str, Any]]:
    if path.is_dir():
        raise CacheError(f'--cache {path}: a directory; allowed a JSON file (new or written by identify)')
    if not path.exists():
        return {}
    try:
        check_regular_file(path)  # a FIFO or a device would block or never end
    except ValueError as error:
        raise CacheError(f'--cache {error}') from None
    try:
        doc = json.loads(path.read_bytes())
    except (OSError, ValueError) as error:
        raise CacheError(f'--cache {path}: not an identify cache ({error})') from None
    if isinstance(doc, dict) and doc.get('format') == FORMAT and isinstance(doc.get('rows'), dict):
        rows: dict[str, dict[str, Any]] = doc['rows']
        if all(isinstance(r, dict) and isinstance(r.get('values'), dict)
               and isinstance(r.get('model'), dict) and isinstance(r.get('settings'), dict)
               for r in rows.values()):
            return rows
    if isinstance(doc, dict) and doc and all(isinstance(r, dict) and 'values' in r for r in doc.values()):
        raise CacheError(f'--cache {path}: an older identify cache, its figures not keyed by the '
                         'machine and terrain settings they came from; give a new file')
    raise CacheError(f'--cache {path}: not an identify cache (expected {{"format": "{FORMAT}", '
                     '"rows": {...}}})')


def write_atomic(path: Path, text: str) -> None:
    """`text` into `path` through a temporary file beside it and a rename: a reader sees the
    old content or the new, never a part; nothing is left behind when it fails."""
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', suffix='.tmp', dir=path.parent)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as out:
            out.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class Cache:
    """Evaluations by settings and parameter vector, in a JSON file written after each one."""

    def __init__(self, path: Path | None, exclude: Sequence[str] = (),
                 weights: dict[str, float] | None = None) -> None:
        self.path = path
        self.exclude = tuple(exclude)
        self.weights = dict(weights or {})  # figure group -> factor in the objective
        self.rows: dict[str, dict[str, Any]] = {} if path is None else _read(path)
        self.failures: dict[str, str] = {}  # this process only, never written

    @staticmethod
    def key(settings: Settings, values: dict[str, float]) -> str:
        # 6 significant digits: a point the optimiser revisits up to rounding is one evaluation
        doc = {**settings.as_json(), 'values': {k: float(f'{values[k]:.6g}') for k in sorted(values)}}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def get(self, settings: Settings, values: dict[str, float]) -> dict[str, Any] | None:
        return self.rows.get(self.key(settings, values))

    def failure(self, settings: Settings, values: dict[str, float]) -> str | None:
        return self.failures.get(self.key(settings, values))

    def put(self, settings: Settings, values: dict[str, float], model: dict[str, float],
            obj: float) -> None:
        self.rows[self.key(settings, values)] = {'values': dict(values), 'model': model,
                                                 'objective': obj, 'settings': settings.as_json()}
        if self.path is not None:
            self._write(self.path)

    def put_failure(self, settings: Settings, values: dict[str, float], reason: str) -> None:
        self.failures[self.key(settings, values)] = reason

    def _write(self, path: Path) -> None:
        write_atomic(path, json.dumps({'format': FORMAT, 'rows': self.rows}, indent=1, sort_keys=True))

    def best(self, settings: Settings, names: Sequence[str],
             objective: Callable[[dict[str, float], Sequence[str]], float]) -> dict[str, Any] | None:
        """The row of the lowest objective among those of `settings` over exactly the free
        parameters `names`; None when there is none."""
        want = settings.as_json()
        mine = [r for r in self.rows.values()
                if r['settings'] == want and set(r['values']) == set(names)]
        scored = [(objective(r['model'], self.exclude), r) for r in mine]
        scored = [(o, r) for o, r in scored if math.isfinite(o)]
        if not scored:
            return None
        obj, row = min(scored, key=lambda pair: pair[0])
        return {**row, 'objective': obj}
