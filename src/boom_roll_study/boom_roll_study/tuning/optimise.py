"""Local optimisation from several starts at once, with every round evaluated in one batch.

scipy's Nelder-Mead asks for one point at a time, and one setting on the suite alone leaves
the batch simulator mostly idle (its cost per tick is nearly flat in the number of cases).
So each start runs scipy.optimize.minimize in its own thread; the objective calls block until
every live start has asked for its next point, then all of them are evaluated together by
`evaluate_many` on the calling thread. Each start's path depends only on its own values, so
the result is the same as running the starts one after the other.
"""
from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.optimize import minimize

from boom_roll_common.guard import contained

F = npt.NDArray[np.float64]
EvaluateMany = Callable[[list[F]], list[float]]


@dataclass
class StartResult:
    """One start: its x0, the best point and value found, and every (x, value) it evaluated."""

    x0: F
    x: F
    fun: float
    nfev: int
    message: str
    history: list[tuple[F, float]] = field(default_factory=list)


class _Aborted(Exception):
    pass


def initial_simplex(x0: F, step: float) -> F:
    """x0 and one vertex per axis `step` away, stepping inward from the nearer bound of [0, 1]."""
    d = x0.size
    simplex = np.tile(np.clip(x0, 0.0, 1.0), (d + 1, 1))
    for i in range(d):
        simplex[i + 1, i] += step if simplex[0, i] <= 0.5 else -step
    return simplex


def minimise_batched(evaluate_many: EvaluateMany, starts: Sequence[F], max_evals: int,
                     step: float = 0.1, xatol: float = 0.01, fatol: float = 1e-3
                     ) -> list[StartResult]:
    """Nelder-Mead in the unit box from each start, at most `max_evals` evaluations each
    (a point of the unit box per call; `evaluate_many` maps a list of points to values)."""
    starts = [np.clip(np.asarray(s, dtype=float), 0.0, 1.0) for s in starts]
    n = len(starts)
    cond = threading.Condition()
    pending: dict[int, F] = {}
    answers: dict[int, float] = {}
    alive = [n]
    abort = [False]
    results: list[StartResult | None] = [None] * n
    errors: list[Exception] = []

    def keep(error: Exception) -> None:  # handed to the caller's thread, raised there
        if not isinstance(error, _Aborted):
            errors.append(error)

    def objective(k: int, x: F) -> float:
        with cond:
            pending[k] = np.array(x, dtype=float)
            cond.notify_all()
            while k not in answers and not abort[0]:
                cond.wait()
            if abort[0]:
                raise _Aborted()
            value = answers.pop(k)
        assert results[k] is not None
        results[k].history.append((np.array(x, dtype=float), value))  # type: ignore[union-attr]
        return value

    def worker(k: int) -> None:
        x0 = starts[k]
        results[k] = StartResult(x0=x0, x=x0, fun=float('inf'), nfev=0, message='')
        try:
            with contained(keep):
                res = minimize(lambda x: objective(k, x), x0, method='Nelder-Mead',
                               bounds=[(0.0, 1.0)] * x0.size,
                               options={'maxfev': max_evals, 'xatol': xatol, 'fatol': fatol,
                                        'initial_simplex': initial_simplex(x0, step)})
                r = results[k]
                assert r is not None
                r.x, r.fun, r.nfev, r.message = np.asarray(res.x), float(res.fun), int(res.nfev), \
                    str(res.message)
        finally:
            with cond:
                alive[0] -= 1
                cond.notify_all()

    threads = [threading.Thread(target=worker, args=(k,), daemon=True) for k in range(n)]
    for t in threads:
        t.start()
    try:
        while True:
            with cond:
                while alive[0] > 0 and len(pending) < alive[0] and not errors:
                    cond.wait()
                if alive[0] == 0 or errors:
                    break
                batch = sorted(pending.items())
                pending.clear()
            values = evaluate_many([x for _, x in batch])
            with cond:
                answers.update({k: float(v) for (k, _), v in zip(batch, values)})
                cond.notify_all()
    finally:
        with cond:
            if alive[0] > 0:
                abort[0] = True
                cond.notify_all()
        for t in threads:
            t.join(timeout=10.0)
    if errors:
        raise errors[0]
    return [_history_best(r) for r in results if r is not None]


def _history_best(r: StartResult) -> StartResult:
    """r with its history's best point where that is lower than minimize's own best."""
    # minimize reports its own best; the history's best is the same point unless the
    # objective is flat at the rounding resolution, where it is the first one reached.
    if r.history:
        i = int(np.argmin([v for _, v in r.history]))
        if r.history[i][1] < r.fun:
            r.x, r.fun = r.history[i]
    return r
