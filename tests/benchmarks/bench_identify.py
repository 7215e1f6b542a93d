"""One identification evaluation (identify.figures: the wing raise at every table current and
the terrain passes, every seed, as identify evaluates one parameter vector) on each plant path
in the same run, best of --repeat. Prints numbers only.

    python tests/benchmarks/bench_identify.py [--paths numpy,compiled] [--repeat 2]
"""
from __future__ import annotations

import argparse
import os
import time

from boom_roll_sim import compiled_plant
from boom_roll_sim.identify import figures
from boom_roll_sim.machine import load_machine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--paths', default='numpy,compiled')
    ap.add_argument('--repeat', type=int, default=2)
    a = ap.parse_args()
    paths = a.paths.split(',')
    m = load_machine('30m')
    if 'compiled' in paths:
        compiled_plant.rk4_kernel()
    best: dict[str, float] = {}
    for _ in range(a.repeat):
        for path in paths:
            os.environ[compiled_plant.ENV_VAR] = path
            t0 = time.perf_counter()
            figures(m)
            wall = time.perf_counter() - t0
            best[path] = min(wall, best.get(path, wall))
    print('one identification evaluation (identify.figures, 30m): ' + ', '.join(
        f'{p} {best[p]:.2f} s' for p in paths) + (
        f', compiled {best["numpy"] / best["compiled"]:.1f}x faster' if {'numpy', 'compiled'} <= set(paths) else ''))


if __name__ == '__main__':
    main()
