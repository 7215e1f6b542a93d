"""tune's evaluation speed: cases per second for a Latin hypercube study of N cases x 30 s
(default 1,000: the target is under 2 minutes), through the tuning Evaluator (chunked
run_batch, no cache), beside a reference measured in the same run (one run_batch call of 50
cases), and where the time goes (cProfile of one 250-case chunk: plant vs controller core vs
recording and metrics). Times each chunk size given (default the tuning default and 250), on
each plant path given (default the numpy reference, then the compiled plant). Prints numbers
only."""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time

from boom_roll_sim import compiled_plant
from boom_roll_sim.batch import Case, run_batch
from boom_roll_study.tuning.design import latin_hypercube, search_space
from boom_roll_study.tuning.evaluate import DEFAULT_CHUNK, Evaluator

SINES = [f'sine_{a}deg_{p}s' for a in ('1.0', '2.0', '3.5') for p in ('2', '4')]
# (label, module path fragment, function name): cumulative times read from the profile.
PARTS = (
    ('machine file loading (load_machine)', 'machine.py', 'load_machine'),
    ('scenario loading (load_scenario)', 'scenarios.py', 'load_scenario'),
    ('Simulation set-up (ground tables, equilibrium)', 'simulation.py', '__init__'),
    ('plant stepping (Simulation.advance)', 'simulation.py', 'advance'),
    ('  of it: RK4 of the model (Plant.step_array)', 'model.py', 'step_array'),
    ('  of it: RK4 of the model (compiled)', 'compiled_plant.py', 'step'),
    ('controller core (on_* + step, every entry)', 'core.py', None),
    ('recording (_Recorder.add)', 'batch.py', 'add'),
    ('per-case series (_Recorder.series)', 'batch.py', 'series'),
    ('study metrics', 'metrics.py', 'study_metrics'),
)


def study_cases(n: int, duration: float, seed: int = 0) -> list[Case]:
    settings = latin_hypercube(search_space(), n, seed)
    return [Case(SINES[i % len(SINES)], s.params(), duration=duration)
            for i, s in enumerate(settings)]


def profile(cases: list[Case]) -> None:
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    run_batch(cases)
    prof.disable()
    wall = time.perf_counter() - t0
    st = pstats.Stats(prof)
    total = sum(v[3] for k, v in st.stats.items() if k[2] == 'run_batch')  # type: ignore[attr-defined]
    print(f'profile of one {len(cases)}-case chunk ({wall:.1f} s wall under cProfile, '
          f'run_batch {total:.1f} s):')
    for label, path, func in PARTS:
        if func is not None:
            t = sum(v[3] for k, v in st.stats.items()  # type: ignore[attr-defined]
                    if k[0].endswith(path) and k[2] == func)
        else:
            # Every top-level entry into the module: functions called from outside it.
            t = 0.0
            for k, v in st.stats.items():  # type: ignore[attr-defined]
                if not k[0].endswith(path):
                    continue
                t += sum(c[3] for ck, c in v[4].items() if not ck[0].endswith(path))
        print(f'  {label:<44} {t:6.2f} s  {100 * t / total:5.1f} %')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--cases', type=int, default=1000)
    ap.add_argument('--duration', type=float, default=30.0, help='s of simulated time per case')
    ap.add_argument('--chunks', default=f'{DEFAULT_CHUNK},250',
                    help=f'comma-separated chunk sizes to time (default {DEFAULT_CHUNK},250)')
    ap.add_argument('--no-profile', action='store_true')
    ap.add_argument('--paths', default='numpy,compiled', help='plant paths, in this order')
    ns = ap.parse_args()
    paths = ns.paths.split(',')
    if 'compiled' in paths:
        t0 = time.perf_counter()
        compiled_plant.rk4_kernel()
        print(f'compiled plant kernel ready (compile or cache load): {time.perf_counter() - t0:.1f} s')
    cases = study_cases(ns.cases, ns.duration)
    chunks = [int(c) for c in ns.chunks.split(',') if c]
    for path in paths:
        os.environ[compiled_plant.ENV_VAR] = path
        ref = study_cases(50, ns.duration, seed=99)
        t0 = time.perf_counter()
        run_batch(ref)
        ref_wall = time.perf_counter() - t0
        print(f'[{path}] reference: run_batch of 50 cases x {ns.duration:g} s: {ref_wall:.1f} s, '
              f'{50 / ref_wall:.1f} cases/s')
        for chunk in chunks:
            ev = Evaluator(chunk_size=chunk)
            t0 = time.perf_counter()
            ev.metrics(cases)
            wall = time.perf_counter() - t0
            print(f'[{path}] study: {ev.evaluated} cases x {ns.duration:g} s in chunks of {chunk}: '
                  f'{wall:.1f} s, {ev.evaluated / wall:.1f} cases/s, '
                  f'{ev.evaluated * ns.duration / wall:.0f} sim-s/s '
                  '(target 1,000 x 30 s in 120 s = 8.3 cases/s)')
        if not ns.no_profile:
            profile(cases[:min(chunks)])


if __name__ == '__main__':
    main()
