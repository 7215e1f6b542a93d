"""Model speed, the numpy plant (the reference) beside the compiled one in the same run:
simulated seconds per wall second for one open-loop run, one closed-loop run, the 48-case batch
(12 sinusoids x 4 controller settings, 30 s) and 200 cases, and the open-loop run on the
held-current path (open_loop; the open-loop rows take the machine loaded once); the compiled path's first call
(compilation, or loading numba's cache) is timed apart. Prints numbers only.

    python tests/benchmarks/bench_sim.py [--paths numpy,compiled] [--repeat N]
"""
from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim import compiled_plant
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.machine import load_machine
from boom_roll_sim.open_loop import open_loop as held_run
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation

SINES = [f'sine_{a}deg_{p}s' for a in (1.0, 2.0, 3.5) for p in (2, 3, 4, 5)]
CTL = [P(), P(default_current=1.0, triggered_current=1.0), P(style='5'),
       P(style='5', triggered_current=1.5, hold_time=0.5, ramp_time=0.5)]


_M30 = load_machine('30m')  # the open-loop rows time the run, not the YAML parse (~0.2 s)


def open_loop() -> None:
    m = _M30
    sim = Simulation(m, load_scenario('sine_3.5deg_4s', m))
    for k in range(1, 1501):
        sim.advance(k * 0.02, 0.0)


def open_loop_fast() -> None:
    # the held-current fast path (one compiled run, sensors afterwards); on the numpy plant the
    # stepping loop it stands for
    m = _M30
    held_run(Simulation(m, load_scenario('sine_3.5deg_4s', m)), 30.0, 0.0)


def parts() -> list[tuple[str, float, Callable[[], object]]]:
    """(label, simulated seconds, run)."""
    return [
        ('one run open loop (sim only, 30 s)', 30.0, open_loop),
        ('one run open loop, held-current path', 30.0, open_loop_fast),
        ('one run closed loop (+controller)', 30.0, lambda: run_batch([Case('sine_3.5deg_4s', P(style='5'))])),
        ('batch 48 cases x 30 s closed loop', 48 * 30.0,
         lambda: run_batch([Case(s, c) for s in SINES for c in CTL])),
        ('batch 200 cases x 30 s closed loop', 200 * 30.0,
         lambda: run_batch([Case(SINES[i % 12], CTL[i % 4]) for i in range(200)])),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--paths', default='numpy,compiled')
    ap.add_argument('--repeat', type=int, default=1, help='runs of each part per path (the best is kept)')
    a = ap.parse_args()
    paths = a.paths.split(',')
    if 'compiled' in paths:
        t0 = time.perf_counter()
        compiled_plant.rk4_kernel()
        compiled_plant.warm_up()
        m = load_machine('30m')
        Simulation(m, load_scenario('wing_raise', m), plant='compiled').advance(0.02, 0.0)
        print(f'compiled plant, first call in this process (compile or cache load): '
              f'{time.perf_counter() - t0:.2f} s')
    best: dict[tuple[str, str], float] = {}
    for _ in range(a.repeat):
        for label, _sim_s, run in parts():
            for path in paths:  # interleaved: the machine's load hits both alike
                os.environ[compiled_plant.ENV_VAR] = path
                t0 = time.perf_counter()
                run()
                wall = time.perf_counter() - t0
                best[(label, path)] = min(wall, best.get((label, path), wall))
    for label, sim_s, _ in parts():
        cells = []
        for path in paths:
            wall = best[(label, path)]
            cells.append(f'{path} {wall:.3f} s ({sim_s / wall:.0f}x real time)')
        ratio = (f', compiled {best[(label, "numpy")] / best[(label, "compiled")]:.1f}x faster'
                 if {'numpy', 'compiled'} <= set(paths) else '')
        print(f'{label:<38} ' + ', '.join(cells) + ratio)
    if 'compiled' in paths:
        print(f'1000 cases extrapolated from 200 (linear, upper bound): compiled '
              f'{best[("batch 200 cases x 30 s closed loop", "compiled")] * 5:.0f} s')


if __name__ == '__main__':
    main()
