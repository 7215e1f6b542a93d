"""Per-case results on disk, so an interrupted study continues where it stopped.

One JSON-lines file: every line is {"key": ..., "case": ..., "metrics": ...}. Lines are appended
and flushed after each batch chunk; a line cut off by a kill is skipped on reading. The key is
a SHA-256 over the scenario, every controller parameter, seed, the machine's parameter values,
duration and the model version (a hash of the simulator and controller core sources and
config/scenarios.yaml), so a change to the model or the machine file misses the cache instead
of returning stale numbers.
"""
from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

from boom_roll_sim.batch import Case
from boom_roll_sim.machine import config_dir, load_machine
from boom_roll_study.tuning.errors import CacheError

CACHE_FILE = 'cases.jsonl'
# The modules whose code decides a case's numbers. The ROS edges, reports and this package
# are left out on purpose: editing them must not throw the cache away.
MODEL_MODULES = tuple(f'boom_roll_sim.{m}' for m in (
    'batch', 'errors', 'machine', 'metrics', 'model', 'scenarios', 'sensors', 'simulation',
    'terrain')) + tuple(f'boom_roll_controller.{m}' for m in (
        'core', 'damper', 'errors', 'filters', 'inputs', 'params', 'samples', 'state_machine',
        'triggers'))


@functools.lru_cache(maxsize=None)
def model_version() -> str:
    """16 hex digits of SHA-256 over the MODEL_MODULES sources and config/scenarios.yaml."""
    h = hashlib.sha256()
    for name in MODEL_MODULES:
        spec = importlib.util.find_spec(name)
        origin = spec.origin if spec is not None else None
        h.update(name.encode())
        if origin and os.path.isfile(origin):
            h.update(Path(origin).read_bytes())
    scenarios = config_dir() / 'scenarios.yaml'
    if scenarios.is_file():
        h.update(scenarios.read_bytes())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=None)
def _machine_digest(machine: str) -> str:
    return hashlib.sha256(repr(load_machine(machine)).encode()).hexdigest()[:16]


def _drive_digest(scenario: str) -> str:
    if not scenario.startswith('drive_file:'):
        return ''
    path = Path(scenario[len('drive_file:'):])
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.is_file() else ''


def case_record(case: Case) -> dict[str, Any]:
    """What identifies a case, as plain JSON values."""
    return {'scenario': case.scenario, 'params': asdict(case.controller), 'seed': case.seed,
            'machine': case.machine, 'duration': case.duration}


def case_key(case: Case) -> str:
    """The cache key of a case (hex SHA-256)."""
    doc = dict(case_record(case), machine_digest=_machine_digest(case.machine),
               drive_digest=_drive_digest(case.scenario), model=model_version())
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


class CaseCache:
    """Metrics by case key, loaded from and appended to `directory`/cases.jsonl
    (directory None: in memory only)."""

    def __init__(self, directory: Optional[Union[str, Path]] = None) -> None:
        self._data: dict[str, dict[str, float]] = {}
        self.path: Optional[Path] = None
        self.skipped_lines = 0
        self._open_line = False
        if directory is None:
            return
        d = Path(directory)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise CacheError(f'{d}: cannot create the cache directory: {e.strerror}') from None
        self.path = d / CACHE_FILE
        if self.path.exists():
            self._load(self.path)

    def _load(self, path: Path) -> None:
        try:
            text = path.read_text()
        except OSError as e:
            raise CacheError(f'{path}: cannot read the case cache: {e.strerror}') from None
        # A kill mid-write leaves a last line without its newline: the next append starts a
        # new line so it does not glue onto it.
        self._open_line = bool(text) and not text.endswith('\n')
        for line in text.splitlines():
            try:
                row = json.loads(line)
                self._data[str(row['key'])] = {k: float(v) for k, v in row['metrics'].items()}
            except (ValueError, KeyError, TypeError, AttributeError):
                # A line cut short by an interrupted write: that case is simply run again.
                self.skipped_lines += 1

    def __len__(self) -> int:
        return len(self._data)

    def get(self, key: str) -> Optional[dict[str, float]]:
        return self._data.get(key)

    def put_many(self, rows: Iterable[tuple[str, Case, Mapping[str, float]]]) -> None:
        """Store (key, case, metrics) rows; on disk they are appended and flushed at once."""
        lines = []
        for key, case, metrics in rows:
            self._data[key] = {k: float(v) for k, v in metrics.items()}
            lines.append(json.dumps({'key': key, 'case': case_record(case),
                                     'metrics': self._data[key]}, sort_keys=True))
        if self.path is None or not lines:
            return
        try:
            with self.path.open('a') as f:
                f.write(('\n' if self._open_line else '') + '\n'.join(lines) + '\n')
                f.flush()
                os.fsync(f.fileno())
            self._open_line = False
        except OSError as e:
            raise CacheError(f'{self.path}: cannot append to the case cache: {e.strerror}') from None
