"""The choice between a numpy path and its numba-compiled twin (the simulator's plant, the
pendulum estimator): its name from an argument or an environment variable."""
from __future__ import annotations

import os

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
