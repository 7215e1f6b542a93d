"""Cached, chunked evaluation of cases with the vectorised batch simulator.

The batch's cost per case falls steeply with the number of cases run together (the per-tick
Python overhead is shared), so every pending case of one scenario family goes into as few
run_batch calls as the chunk size allows; each finished chunk goes to the cache at once.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

from boom_roll_sim.batch import Case, RunResult, run_batch
from boom_roll_study.tuning.cache import CaseCache, case_key

BatchFn = Callable[[Sequence[Case]], list[RunResult]]
# cases per run_batch call: one call of 1,000 x 30 s takes 12.5 s against 28 s in chunks of 250
# (the per-tick overhead is shared); ~320 MB of recorded streams at 60 s runs, and an
# interrupted run loses at most the chunk in flight.
DEFAULT_CHUNK = 1000


def _family(c: Case) -> str:
    # Scenarios of a family share duration, stops and ground model: one vectorised group.
    return c.scenario.split('_', 1)[0]


class Evaluator:
    """Metrics of cases: from the cache, else simulated in chunks and cached.

    `evaluated` counts the cases simulated by this evaluator, `reused` those found cached."""

    def __init__(self, cache: CaseCache | None = None, chunk_size: int = DEFAULT_CHUNK,
                 progress: bool = False, batch: BatchFn | None = None) -> None:
        self.cache = cache if cache is not None else CaseCache(None)
        self.chunk_size = max(1, int(chunk_size))
        self.progress = progress
        self._batch: BatchFn = batch or (lambda cases: run_batch(cases, progress=False))
        self.evaluated = 0
        self.reused = 0

    def metrics(self, cases: Sequence[Case], desc: str = 'tune') -> list[dict[str, float]]:
        """The study metrics of every case, in order."""
        keys = [case_key(c) for c in cases]
        pending: dict[str, Case] = {}
        for k, c in zip(keys, cases):
            if self.cache.get(k) is None:
                pending.setdefault(k, c)
        self.reused += len(cases) - sum(1 for k in keys if k in pending)
        if pending:
            self._run(pending, desc)
        out = []
        for k in keys:
            m = self.cache.get(k)
            assert m is not None
            out.append(m)
        return out

    def _run(self, pending: dict[str, Case], desc: str) -> None:
        order = sorted(pending.items(), key=lambda kv: (_family(kv[1]), kv[1].scenario,
                                                        kv[1].seed))
        chunks: list[list[tuple[str, Case]]] = []
        for kv in order:
            if not chunks or len(chunks[-1]) >= self.chunk_size or \
                    _family(chunks[-1][-1][1]) != _family(kv[1]):
                chunks.append([])
            chunks[-1].append(kv)
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=len(order), unit='case', desc=desc, dynamic_ncols=True)
        try:
            for chunk in chunks:
                results = self._batch([c for _, c in chunk])
                self.cache.put_many((k, c, r.metrics) for (k, c), r in zip(chunk, results))
                self.evaluated += len(chunk)
                if bar is not None:
                    bar.update(len(chunk))
        finally:
            if bar is not None:
                bar.close()
