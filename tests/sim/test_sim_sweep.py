"""sweep.run_cases: the same numbers for the same seeds in this process, on local processes and
on a Dask cluster (LocalCluster on 127.0.0.1, 2 worker processes), whatever the chunking."""
from __future__ import annotations

import dataclasses
import importlib.util
import math

import numpy as np
import pytest

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim import batch_cli, sweep
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.errors import ScenarioError, SimulationError

# distributed is optional (no rosdep key; absent from requirements-noble.lock): without it the
# scheduler option must say that it needs the package.
UNREACHABLE = ("cannot reach the Dask scheduler 'tcp://127.0.0.1:9'" if importlib.util.find_spec('distributed')
               else 'a Dask scheduler needs the distributed package')


def _cases() -> list[Case]:
    """Four run_batch groups (run length, ground model, machine), two controllers, 3 seeds."""
    out = []
    for seed in (0, 1, 2):
        for ctl in (P(), P(style='5', triggered_current=2.0)):
            out += [Case('terrain_medium', ctl, seed=seed, duration=3.0),
                    Case('sine_3.5deg_4s', ctl, seed=seed, duration=3.0),
                    Case('wing_raise', ctl, seed=seed, duration=2.0)]
    out += [Case('wing_raise', P(), seed=4, machine='30m_imu', duration=2.0)]
    return out


CASES = _cases()


@pytest.fixture(scope='module')
def reference():
    """All cases in one task in this process."""
    return sweep.run_cases(CASES, workers=1)


def test_sweep_numbers_are_run_batch_numbers(reference):
    """Bit for bit where run_batch vectorises; a lone case (the 30m_imu one), which run_batch
    runs on Python floats, agrees to rounding."""
    batch = run_batch(CASES)
    _same(reference[:-1], batch[:-1])
    for k, v in batch[-1].metrics.items():
        assert reference[-1].metrics[k] == pytest.approx(v, rel=1e-9, abs=1e-15, nan_ok=True), k


def _same(a, b) -> None:
    """Bit-identical results: metrics and every recorded stream."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.case == rb.case and ra.window == rb.window
        assert ra.metrics.keys() == rb.metrics.keys()
        for k in ra.metrics:
            va, vb = ra.metrics[k], rb.metrics[k]
            assert va == vb or (math.isnan(va) and math.isnan(vb)), (ra.case, k, va, vb)
        for f in dataclasses.fields(ra.series):
            xa, xb = getattr(ra.series, f.name), getattr(rb.series, f.name)
            if isinstance(xa, np.ndarray):
                assert np.array_equal(xa, xb, equal_nan=True), (ra.case, f.name)
            else:
                assert xa == xb


@pytest.mark.parametrize('chunk_size', [1, 4])
def test_in_process_any_chunking_same_numbers(reference, chunk_size):
    _same(sweep.run_cases(CASES, workers=1, chunk_size=chunk_size), reference)


def test_local_processes_same_numbers(reference):
    _same(sweep.run_cases(CASES, workers=2, chunk_size=5), reference)


@pytest.fixture(scope='module')
def dask_client():
    distributed = pytest.importorskip('distributed')
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host='127.0.0.1', dashboard_address=None,
                                       worker_dashboard_address=None)
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


@pytest.mark.parametrize('chunk_size', [None, 3])
def test_dask_cluster_same_numbers(reference, dask_client, chunk_size):
    _same(sweep.run_cases(CASES, client=dask_client, chunk_size=chunk_size), reference)


def test_dask_by_scheduler_address(reference, dask_client):
    addr = dask_client.scheduler.address
    assert addr.startswith('tcp://127.0.0.1:')
    _same(sweep.run_cases(CASES[:6], scheduler=addr), reference[:6])


def test_metrics_only_and_batch_fn(reference):
    run = sweep.batch_fn(workers=1, chunk_size=7, series=False)
    got = run(CASES)
    for r, q in zip(got, reference):
        assert r.case == q.case and r.metrics.keys() == q.metrics.keys()
        assert all(r.metrics[k] == v or (math.isnan(v) and math.isnan(r.metrics[k]))
                   for k, v in q.metrics.items())
    assert all(r.series.chassis_t.size == 0 and r.series.height_names == ('L2', 'L1', 'R1', 'R2')
               for r in got)


def test_chunks_keep_groups_and_spread_them():
    parts = sweep.chunks(CASES, n_workers=2)
    assert sorted(i for p in parts for i in p) == list(range(len(CASES)))
    cache: dict = {}
    for p in parts:
        assert len({sweep._group_key(CASES[i], cache) for i in p}) == 1
    # 7 groups (terrain 3 s, sine 3 s, wing raise 2 s on 30m, each with the held-current and
    # the style 5 controller apart; the wing raise on 30m_imu): 3 cases each but the last, each
    # spread over the 2 workers
    assert sorted(len(p) for p in parts) == [1] * 7 + [2] * 6
    assert all(len(p) <= 2 for p in sweep.chunks(CASES, n_workers=8, chunk_size=2))


def test_bad_options_and_errors_are_reported():
    with pytest.raises(SimulationError, match=r'workers = 0 must be >= 1'):
        sweep.run_cases(CASES, workers=0)
    with pytest.raises(SimulationError, match=r'chunk_size = -1 must be >= 1'):
        sweep.run_cases(CASES, workers=2, chunk_size=-1)
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope'"):
        sweep.run_cases([Case('nope', P())], workers=2)
    with pytest.raises(SimulationError, match=UNREACHABLE):
        sweep.run_cases(CASES[:1], scheduler='tcp://127.0.0.1:9', connect_timeout=1.0)
    assert sweep.run_cases([]) == []


def test_sim_batch_workers_option_prints_the_same_table(capsys, monkeypatch):
    args = ['-s', 'wing_raise', '-p', 'style=constant,5', '--seed', '0', '--seed', '1',
            '--duration', '2', '--no-progress']
    assert batch_cli.main(args) == 0
    serial = capsys.readouterr().out
    assert batch_cli.main(args + ['--workers', '2']) == 0
    assert capsys.readouterr().out == serial and serial.count('wing_raise') == 4
    with pytest.raises(SystemExit):
        batch_cli.main(args + ['--workers', '-1'])
    assert '--workers -1: must be >= 0' in capsys.readouterr().err
    monkeypatch.setattr(batch_cli, 'run_cases',
                        lambda *a, **k: sweep.run_cases(*a, connect_timeout=1.0, **k))
    assert batch_cli.main(args + ['--scheduler', 'tcp://127.0.0.1:9']) == 2
    assert f'sim_batch: {UNREACHABLE}' in capsys.readouterr().err
