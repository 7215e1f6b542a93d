"""The suspension structure's cost: one 30 s held-current run (sine 3.5 deg / 4 s) and one
model card's figures (identify.figures, the evaluation of a search) on 30m (the reference), 30m
with a 3 kN*m centring preload, and the bracket's plants, interleaved in one run, best of N;
each as a ratio to 30m's time in the same run. Prints numbers only.

    python tests/benchmarks/bench_structure.py [--repeat N]
"""
from __future__ import annotations

import argparse
import time

from boom_roll_sim.identify import figures
from boom_roll_sim.machine import MachineParams, load_machine
from boom_roll_sim.open_loop import open_loop
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation


def machines() -> dict[str, MachineParams]:
    m30 = load_machine('30m')
    return {'30m': m30, '30m + preload 3 kN*m': m30.replace(centering_preload=3000.0),
            **{n: load_machine(n) for n in ('30m_balanced', '30m_terrain', '30m_wing')}}


def _held(m: MachineParams) -> None:
    open_loop(Simulation(m, load_scenario('sine_3.5deg_4s', m)), 30.0, 0.0)


def _card(m: MachineParams) -> None:
    figures(m)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--repeat', type=int, default=3)
    a = ap.parse_args()
    ms = machines()
    for m in ms.values():  # compile / load the kernels outside the timing
        _held(m)
    for label, fn in (('30 s held run', _held), ('card figures', _card)):
        best = {n: float('inf') for n in ms}
        for _ in range(a.repeat):
            for n, m in ms.items():
                t0 = time.perf_counter()
                fn(m)
                best[n] = min(best[n], time.perf_counter() - t0)
        ref = best['30m']
        for n, t in best.items():
            print(f'{label:14s} {n:22s} {t:7.3f} s  x{t / ref:.2f} of 30m')


if __name__ == '__main__':
    main()
