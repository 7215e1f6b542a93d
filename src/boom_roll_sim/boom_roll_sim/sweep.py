"""Sweeps that outgrow one process: batch cases on all local cores or on a Dask cluster.

The batch simulator (batch.run_batch) stays the unit of work: the cases are split into chunks
of cases that vectorise together (run_batch's own groups: machine, run length, control rate,
roll stops, ground model, whether the controller holds a constant current), each chunk is one
task, and the results come back in case order.
A case's numbers do not depend on the chunk it runs in (noise and terrain are drawn per case
seed), so every backend and chunking gives the same numbers for the same seeds.

    results = run_cases(cases)                                   # all local cores
    results = run_cases(cases, workers=1)                        # in this process
    results = run_cases(cases, scheduler='tcp://10.0.0.5:8786')  # a Dask cluster
    Evaluator(batch=batch_fn(workers=8))                          # tuning on 8 processes

Backends: `workers=1` runs run_batch in this process; otherwise a
concurrent.futures.ProcessPoolExecutor with `workers` processes (default: os.cpu_count(),
spawned: no state of the caller is inherited); `scheduler` (an address) or `client` (a
dask.distributed.Client) sends each chunk to a Dask cluster, whose workers must import the
same boom_roll_sim / boom_roll_controller (same versions: the numbers are theirs).
"""
from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

import numpy as np

from .batch import Case, RunResult, run_batch
from .errors import SimulationError
from .machine import load_machine
from .metrics import RunSeries
from .open_loop import holds_constant
from .scenarios import load_scenario

MAX_CHUNK = 1000  # cases per task at most (tuning.evaluate: the batch's sweet spot, ~320 MB of
# recorded 60 s streams); below it the cases of a group are spread evenly over the workers

BatchFn = Callable[[Sequence[Case]], list[RunResult]]


def _empty_series(names: tuple[str, ...], target: float) -> RunSeries:
    z = np.zeros(0)
    return RunSeries(chassis_t=z, chassis_roll=z, chassis_roll_rate=z, boom_t=z, boom_roll=z,
                     boom_roll_rate=z, left_cylinder_extension=z, right_cylinder_extension=z,
                     heights_t=z, heights=np.zeros((0, len(names))), height_names=names,
                     target_height=target)


def run_chunk(cases: Sequence[Case], truth: bool = False, dt: float | None = None,
              series: bool = True) -> list[RunResult]:
    """One task: run_batch on a chunk (series=False: metrics only, empty recorded streams,
    which keeps what travels back small).

    A group of one case runs beside a copy of itself: run_batch runs a lone case on Python
    floats (the scalar path), whose last bits differ from the numpy path's, and a sweep's
    numbers must not depend on how its cases were chunked."""
    cases = list(cases)
    cache: dict[tuple[str, str], tuple[Any, ...]] = {}
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(_group_key(c, cache), []).append(i)
    run = list(cases) + [cases[idx[0]] for idx in groups.values() if len(idx) == 1]
    results = run_batch(run, progress=False, truth=truth, dt=dt)[:len(cases)]
    if series:
        return results
    return [RunResult(case=r.case, series=_empty_series(r.series.height_names,
                                                        r.series.target_height),
                      metrics=r.metrics, window=r.window) for r in results]


def _group_key(c: Case, cache: dict[tuple[str, str], tuple[Any, ...]]) -> tuple[Any, ...]:
    """run_batch's vectorisation group of a case."""
    k = (c.machine, c.scenario)
    if k not in cache:
        m = load_machine(c.machine)
        s = load_scenario(c.scenario, m)
        cache[k] = (s.duration, s.roll_stops, s.boom_ground)
    dur, stops, ground = cache[k]
    return (c.machine, float(c.duration if c.duration is not None else dur),
            c.controller.control_rate, stops, ground, holds_constant(c.controller))


def chunks(cases: Sequence[Case], n_workers: int, chunk_size: int | None = None
           ) -> list[list[int]]:
    """Case indices per task: each run_batch group split into pieces of `chunk_size` (default:
    the group spread evenly over n_workers, at most MAX_CHUNK per piece)."""
    cache: dict[tuple[str, str], tuple[Any, ...]] = {}
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(_group_key(c, cache), []).append(i)
    out: list[list[int]] = []
    for idx in groups.values():
        size = chunk_size or min(MAX_CHUNK, math.ceil(len(idx) / max(1, n_workers)))
        if size < 1:
            raise SimulationError(f'chunk_size = {chunk_size!r} must be >= 1')
        out.extend(idx[j:j + size] for j in range(0, len(idx), size))
    # the biggest first: the pool's last tasks are the short ones
    out.sort(key=len, reverse=True)
    return out


def run_cases(cases: Sequence[Case], progress: bool = False, truth: bool = False,
              dt: float | None = None, *, workers: int | None = None,
              scheduler: str | None = None, client: Any = None,
              chunk_size: int | None = None, series: bool = True,
              connect_timeout: float = 30.0) -> list[RunResult]:
    """Every case closed-loop (as batch.run_batch), spread over processes or a Dask cluster;
    results in the order of `cases`.

    workers: local processes (default os.cpu_count(); 1 = in this process); with a Dask
    backend, the number of tasks to spread a group over (default: the cluster's threads).
    scheduler: a Dask scheduler address (tcp://host:port); client: a dask.distributed.Client
    (not closed here); connect_timeout: s to reach the scheduler. chunk_size: cases per task
    (default: see chunks()). series=False returns the metrics with empty recorded streams.
    Raises SimulationError for bad options or an unreachable scheduler; a failing chunk's own
    error (ScenarioError, ...) is raised as it is."""
    cases = list(cases)
    if not cases:
        return []
    if workers is not None and workers < 1:
        raise SimulationError(f'workers = {workers!r} must be >= 1')
    if scheduler is not None or client is not None:
        return _run_dask(cases, progress, truth, dt, scheduler, client, workers, chunk_size,
                         series, connect_timeout)
    n = workers or os.cpu_count() or 1
    if n == 1:  # one run_batch call (it groups the cases itself), or the given chunks in turn
        parts = chunks(cases, 1, chunk_size) if chunk_size else [list(range(len(cases)))]
        return _ordered(cases, parts, progress, lambda part: run_chunk(part, truth, dt, series))
    parts = chunks(cases, n, chunk_size)
    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=min(n, len(parts)), mp_context=ctx) as pool:
        futures = {pool.submit(run_chunk, [cases[i] for i in p], truth, dt, series): p
                   for p in parts}
        return _collect(cases, futures, progress, _wait_local)


def _ordered(cases: Sequence[Case], parts: list[list[int]], progress: bool,
             run: Callable[[list[Case]], list[RunResult]]) -> list[RunResult]:
    out: list[RunResult | None] = [None] * len(cases)
    bar = _bar(progress, len(cases))
    try:
        for p in parts:
            for i, r in zip(p, run([cases[i] for i in p])):
                out[i] = r
            if bar is not None:
                bar.update(len(p))
    finally:
        if bar is not None:
            bar.close()
    return _complete(out)


def _bar(progress: bool, total: int) -> Any:
    if not progress:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit='case', desc='sweep', dynamic_ncols=True)


def _wait_local(pending: set[Any]) -> set[Any]:
    done, _ = wait(pending, return_when=FIRST_COMPLETED)
    return set(done)


def _collect(cases: Sequence[Case], futures: dict[Any, list[int]], progress: bool,
             wait_some: Callable[[set[Any]], set[Any]]) -> list[RunResult]:
    """Results of the chunk futures into case order (as they finish, for the progress bar);
    the first failing chunk's exception is raised, the others cancelled."""
    out: list[RunResult | None] = [None] * len(cases)
    pending = set(futures)
    bar = _bar(progress, len(cases))
    try:
        while pending:
            done = wait_some(pending)
            pending -= done
            for f in done:
                part = futures[f]
                for i, r in zip(part, f.result()):
                    out[i] = r
                if bar is not None:
                    bar.update(len(part))
    except BaseException:
        for f in pending:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
    return _complete(out)


def _complete(out: list[RunResult | None]) -> list[RunResult]:
    if any(r is None for r in out):
        raise SimulationError('internal: a case produced no result')
    return [r for r in out if r is not None]


def _run_dask(cases: list[Case], progress: bool, truth: bool, dt: float | None,
              scheduler: str | None, client: Any, workers: int | None,
              chunk_size: int | None, series: bool, connect_timeout: float) -> list[RunResult]:
    try:
        from distributed import Client
        from distributed import wait as dwait
    except ImportError as e:  # pragma: no cover - distributed is in requirements.lock
        raise SimulationError(f'a Dask scheduler needs the distributed package: {e}') from None
    own = client is None
    if own:
        try:
            client = Client(scheduler, timeout=f'{connect_timeout}s')
        except (OSError, TimeoutError, ValueError) as e:
            raise SimulationError(f'cannot reach the Dask scheduler {scheduler!r}: {e}') from None
    try:
        n = workers or max(1, sum(client.nthreads().values()))
        parts = chunks(cases, n, chunk_size)
        futures = {client.submit(run_chunk, [cases[i] for i in p], truth, dt, series,
                                 pure=False): p for p in parts}

        def wait_some(pending: set[Future]) -> set[Future]:
            done, _ = dwait(list(pending), return_when='FIRST_COMPLETED')
            return set(done)

        return _collect(cases, futures, progress, wait_some)
    finally:
        if own:
            client.close()


def batch_fn(**options: Any) -> BatchFn:
    """A run_batch stand-in with these run_cases options, for callers that take a batch
    function (tuning.evaluate.Evaluator(batch=...))."""
    def run(cases: Sequence[Case]) -> list[RunResult]:
        return run_cases(cases, **options)
    return run
