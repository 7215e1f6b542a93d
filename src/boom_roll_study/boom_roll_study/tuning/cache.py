"""Per-case results on disk, so an interrupted study continues where it stopped.

One JSON-lines file: every line is {"key": ..., "case": ..., "metrics": ...}. Lines are appended
and flushed after each batch chunk; a line cut off by a kill is skipped on reading. The key is
a SHA-256 over the scenario, every controller parameter, seed, the machine's parameter values,
duration and the model version (a hash of the sources of the batch simulator, the controller
core and every module of the sim, controller and common packages they import, and
config/scenarios.yaml), so a change to the model or the machine file misses the cache instead
of returning stale numbers.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

from boom_roll_sim.batch import Case
from boom_roll_sim.machine import config_dir, load_machine
from boom_roll_study.tuning.errors import CacheError

CACHE_FILE = 'cases.jsonl'
# The code that decides a case's numbers: the batch simulator and the controller core, and
# every module of these packages they import, found by reading their imports (not a list kept
# by hand, which silently stops covering a module when it moves). The ROS edges, reports and
# this package are not imported by them, so editing those does not throw the cache away.
MODEL_ROOTS = ('boom_roll_sim.batch', 'boom_roll_controller.core')
MODEL_PACKAGES = ('boom_roll_sim', 'boom_roll_controller', 'boom_roll_common')


def _source(name: str) -> Path:
    """The source file of module `name`; CacheError if it cannot be found."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError) as e:
        raise CacheError(f'model module {name!r} cannot be found: {e}') from None
    if spec is None or not spec.origin or not os.path.isfile(spec.origin):
        raise CacheError(f'model module {name!r} has no source file to hash')
    return Path(spec.origin)


def _is_module(name: str) -> bool:
    """Whether `name` (a.b.c) is a module, not a name defined in module a.b."""
    parent = importlib.util.find_spec(name.rpartition('.')[0])
    if parent is None or parent.submodule_search_locations is None:
        return False  # a.b is a plain module: c is a name in it
    return importlib.util.find_spec(name) is not None


def _imports(name: str, path: Path) -> set[str]:
    """The modules of MODEL_PACKAGES that module `name` imports anywhere in its source (also
    inside functions), with their parent packages."""
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = '.'.join(package.split('.')[:len(package.split('.')) - node.level + 1])
                base = f'{base}.{node.module}' if node.module else base
            else:
                base = node.module or ''
            if base.split('.')[0] not in MODEL_PACKAGES:
                continue
            # `from pkg import mod` imports a module, `from mod import name` a name.
            targets = [base] + [f'{base}.{a.name}' for a in node.names if _is_module(f'{base}.{a.name}')]
        else:
            continue
        for t in targets:
            parts = t.split('.')
            if parts[0] in MODEL_PACKAGES:
                out.update('.'.join(parts[:k]) for k in range(1, len(parts) + 1))
    return out


@functools.cache
def model_modules() -> tuple[str, ...]:
    """The MODEL_ROOTS and every module of MODEL_PACKAGES they import, directly or through
    each other, sorted. CacheError names a module that cannot be found."""
    found: set[str] = set()
    todo = [m for root in MODEL_ROOTS
            for m in ('.'.join(root.split('.')[:k]) for k in range(1, root.count('.') + 2))]
    while todo:
        name = todo.pop()
        if name in found:
            continue
        found.add(name)
        todo.extend(_imports(name, _source(name)) - found)
    return tuple(sorted(found))


@functools.cache
def model_version() -> str:
    """16 hex digits of SHA-256 over the model_modules() sources and config/scenarios.yaml."""
    h = hashlib.sha256()
    for name in model_modules():
        h.update(name.encode())
        h.update(_source(name).read_bytes())
    scenarios = config_dir() / 'scenarios.yaml'
    if scenarios.is_file():
        h.update(scenarios.read_bytes())
    return h.hexdigest()[:16]


@functools.cache
def _machine_digest(machine: str) -> str:
    return hashlib.sha256(repr(load_machine(machine)).encode()).hexdigest()[:16]


def _drive_digest(scenario: str) -> str:
    if not scenario.startswith('drive_file:'):
        return ''
    path = Path(scenario[len('drive_file:'):])
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16] if path.is_file() else ''


def case_record(case: Case) -> dict[str, Any]:
    """What identifies a case, as plain JSON values."""
    params = asdict(case.controller)
    if not params['law_values']:  # no registered law's own parameters: the key as before them
        del params['law_values']
    return {'scenario': case.scenario, 'params': params, 'seed': case.seed,
            'machine': case.machine, 'duration': case.duration}


def case_key(case: Case) -> str:
    """The cache key of a case (hex SHA-256)."""
    doc = dict(case_record(case), machine_digest=_machine_digest(case.machine),
               drive_digest=_drive_digest(case.scenario), model=model_version())
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


class CaseCache:
    """Metrics by case key, loaded from and appended to `directory`/cases.jsonl
    (directory None: in memory only)."""

    def __init__(self, directory: str | Path | None = None) -> None:
        self._data: dict[str, dict[str, float]] = {}
        self.path: Path | None = None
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

    def get(self, key: str) -> dict[str, float] | None:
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
