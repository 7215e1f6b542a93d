"""Model speed: simulated seconds per wall second for one open-loop run, one closed-loop run,
and the 48-case batch (12 sinusoids x 4 controller settings, 30 s). Prints numbers only."""
from __future__ import annotations

import time

from boom_roll_controller.params import ControllerParams as P
from boom_roll_sim.batch import Case, run_batch
from boom_roll_sim.machine import load_machine
from boom_roll_sim.scenarios import load_scenario
from boom_roll_sim.simulation import Simulation


def main() -> None:
    m = load_machine('30m')
    s = load_scenario('sine_3.5deg_4s', m)
    t0 = time.perf_counter()
    sim = Simulation(m, s)
    for k in range(1, 1501):
        sim.advance(k * 0.02, 0.0)
    wall = time.perf_counter() - t0
    print(f'one run open loop (sim only, 30 s):  {wall:.3f} s wall, {30 / wall:.0f}x real time')
    t0 = time.perf_counter()
    run_batch([Case('sine_3.5deg_4s', P(style='5'))])
    wall = time.perf_counter() - t0
    print(f'one run closed loop (+controller):   {wall:.3f} s wall, {30 / wall:.0f}x real time')
    sines = [f'sine_{a}deg_{p}s' for a in (1.0, 2.0, 3.5) for p in (2, 3, 4, 5)]
    ctl = [P(), P(default_current=1.0, triggered_current=1.0), P(style='5'),
           P(style='5', triggered_current=1.5, hold_time=0.5, ramp_time=0.5)]
    cases = [Case(s_, c) for s_ in sines for c in ctl]
    t0 = time.perf_counter()
    run_batch(cases)
    wall = time.perf_counter() - t0
    print(f'batch 48 cases x 30 s closed loop:   {wall:.3f} s wall, {48 * 30 / wall:.0f} sim-s/s')
    t0 = time.perf_counter()
    run_batch([Case(sines[i % 12], ctl[i % 4]) for i in range(200)])
    wall = time.perf_counter() - t0
    print(f'batch 200 cases x 30 s closed loop:  {wall:.3f} s wall, extrapolated 1000 cases '
          f'{wall * 5:.0f} s (linear, upper bound)')


if __name__ == '__main__':
    main()
