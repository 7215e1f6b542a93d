"""The choice between a numpy path and its numba-compiled twin (the simulator's plant, the
controller core's kernels): its name from an argument or an environment variable; and what both
compiled paths need of numba: the Python functions a kernel calls made callable from compiled
code, and a cache key over the sources of the code it calls. numba itself is the caller's
argument (it is imported where a compiled path runs, never here).
"""
from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

BACKENDS = ('numpy', 'compiled', 'auto')


def backend_name(choice: str | None, env_var: str, what: str) -> str:
    """'numpy', 'compiled' or 'auto' from `choice`, case and blanks ignored (None: $env_var,
    else auto). ValueError for anything else, naming the variable or, for an argument, `what`."""
    raw = choice if choice is not None else os.environ.get(env_var, 'auto')
    name = raw.strip().lower() or 'auto'
    if name not in BACKENDS:
        where = f'${env_var}' if choice is None else what
        raise ValueError(f'{where} = {raw!r} must be one of {", ".join(BACKENDS)}')
    return name


def source_stamp(modules: Sequence[ModuleType]) -> str:
    """SHA-256 over the source files of `modules`, in order: a kernel's cache key for the code
    it calls (numba's own cache key covers only the kernel's file)."""
    return hashlib.sha256(b''.join(Path(str(m.__file__)).read_bytes() for m in modules)).hexdigest()


# ids of the functions made callable from compiled code in this process, whoever asked
_registered: set[int] = set()


def register_reachable(numba: Any, roots: Sequence[Callable[..., Any]], error_model: str,
                       modules: Collection[str] | None = None) -> None:
    """Make `roots` and every Python function they reach callable from compiled code (numba's
    register_jitable with `error_model`), each once per process: closure cells, and the
    globals a function names that belong to `modules` (module names; None: the roots' own
    modules). Builtins (math's) numba knows itself."""
    allowed = {getattr(f, '__module__', '') for f in roots} if modules is None else set(modules)
    todo = list(roots)
    while todo:
        f = todo.pop()
        if id(f) in _registered or not hasattr(f, '__code__'):
            continue
        _registered.add(id(f))
        numba.extending.register_jitable(error_model=error_model)(f)
        todo += [c.cell_contents for c in f.__closure__ or () if callable(c.cell_contents)]
        todo += [v for k, v in f.__globals__.items() if k in f.__code__.co_names and callable(v)
                 and getattr(v, '__module__', '') in allowed]
