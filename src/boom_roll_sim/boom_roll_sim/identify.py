"""Identification of the unmeasured plant parameters against all the field figures at once.

    python -m boom_roll_sim.identify [--machine 30m] [--cache FILE] [--lhs 24] [--nm 40] [--seed 1]
        [--free a,b,...] [--bound name=lo:hi] [--exclude figure,...] [--weight group=w] [--write]

The field figures (docs/field_figures.md) and how each is measured here, the way the field measured it
(study_metrics: every stream read at 10 Hz, MA5 angles, rate = difference / 0.1 s, MA5; sample
StDev over the window; R2 from the ultrasonic readings in range):
- stationary wing raise, constant current 0, 0.25, ... 2.0 A: StDev R2 over 6 s (and at 0 A
  StDev boom roll and boom roll rate from the pot);
- terrain passes mild / medium / aggressive, 0 A, height control OFF (the field's boom roll
  rates were measured with it off): StDev chassis roll rate (GPS), StDev boom roll rate (pot);
- terrain medium, 0 A, production height control on: StDev R2.

The search: a seeded Latin hypercube over the free parameters, then Nelder-Mead from the best
point (scipy.optimize), every evaluation cached by its parameter vector in a JSON file
(resumable: a rerun reads the cache and evaluates only what is new). --write puts the best
point into the machine file (source: identified).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from boom_roll_common.cli_args import int_in, positive_float
from boom_roll_common.cli_args import seed as seed_type
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams

from .errors import SimError
from .identify_cache import Cache, Settings, write_atomic
from .machine import MachineParams, config_dir, load_machine
from .metrics import settling_time, study_metrics
from .open_loop import open_loop
from .scenarios import load_scenario
from .simulation import Simulation

DEG = 180.0 / math.pi
CURRENTS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
WING_R2_FIELD_MM = (107.0, 72.0, 65.0, 58.0, 58.0, 60.0, 63.0)  # docs/field_figures.md, 15 raises each
TERRAINS = ('terrain_mild', 'terrain_medium', 'terrain_aggressive')
DEFAULT_SEEDS = (0, 1)
MAX_SEEDS = 100  # terrain seeds per figure: each is 4 cases of a 60 s batch
SETTLE_RUN = 12.0  # s, wing raise run length (metrics over the scenario's 0-6 s window)


class IdentifyError(SimError):
    """The search found no machine whose figures could be measured."""


@dataclass(frozen=True)
class Figure:
    """One field figure: key, what it is, field value (display unit), unit, tolerance
    (relative), and how the field value is compared (value, or 'below' = model < bound)."""

    key: str
    label: str
    field: float
    unit: str
    tol: float = 0.20
    kind: str = 'value'


FIGURES: tuple[Figure, ...] = (
    Figure('wing_r2_0A', 'wing raise 0 A: StDev R2', 115.0, 'mm'),
    Figure('wing_roll_0A', 'wing raise 0 A: StDev boom roll', 0.53, 'deg'),
    Figure('wing_rate_0A', 'wing raise 0 A: StDev boom roll rate', 0.53, 'deg/s'),
    Figure('wing_settling_0A', 'wing raise 0 A: settling after the wing stops (3-4 s)', 3.5, 's'),
    *(Figure(f'wing_r2_{c:.2f}A', f'wing raise {c:.2f} A: StDev R2 (current table)', f, 'mm')
      for c, f in zip(CURRENTS, WING_R2_FIELD_MM)),
    Figure('terrain_chassis_rate_mild', 'terrain mild: StDev chassis roll rate (below medium)',
           0.94, 'deg/s', kind='below'),
    Figure('terrain_chassis_rate_medium', 'terrain medium: StDev chassis roll rate', 0.94, 'deg/s'),
    Figure('terrain_chassis_rate_aggressive', 'terrain aggressive: StDev chassis roll rate',
           1.04, 'deg/s'),
    Figure('terrain_boom_rate_mild', 'terrain mild, height control off: StDev boom roll rate',
           0.15, 'deg/s'),
    Figure('terrain_boom_rate_medium', 'terrain medium, height control off: StDev boom roll rate',
           0.42, 'deg/s'),
    Figure('terrain_r2_medium', 'terrain medium 0 A: StDev R2', 234.0, 'mm'),
)
FIGURE_KEYS = tuple(f.key for f in FIGURES)


def _constant(current: float) -> ControllerParams:
    return ControllerParams(default_current=current, triggered_current=current)


def _run(machine: MachineParams, scenarios: Sequence[Any], seeds: Sequence[int],
         currents: Sequence[float], duration: float, dt: float | None = None,
         keep: list[Any] | None = None) -> list[dict[str, float]]:
    """One vectorised batch at the currents a constant-current controller core commands, open
    loop (open_loop: the closed loop's samples, integrated in one compiled run); metrics (the
    recorded series appended to `keep` if given)."""
    sim = Simulation(machine, list(scenarios), seed=list(seeds), n_cases=len(scenarios), dt=dt)
    ctl = Controller([_constant(c) for c in currents])
    series = open_loop(sim, duration, ctl.peek(0.0).current, ctl.control_period)
    if keep is not None:
        keep.extend(series)
    out = []
    for s, sc in zip(series, scenarios):
        w = sc.metric_window
        out.append(study_metrics(s, (min(w[0], duration), min(w[1], duration))))
    return out


def wing_raise_figures(machine: MachineParams, dt: float | None = None) -> dict[str, float]:
    """The wing raise at every table current (one batch of 7 cases)."""
    s = load_scenario('wing_raise', machine)
    series: list[Any] = []
    ms = _run(machine, [s] * len(CURRENTS), [0] * len(CURRENTS), CURRENTS, SETTLE_RUN, dt, series)
    # settling of the relative roll (pot, 100 Hz) after the wing stops, to 10 % of its peak
    # deviation, over a 12 s run (docs/field_figures.md: it settles in 3-4 s); the StDevs use 0-6 s
    b = series[0]
    out_settle = settling_time(b.boom_t, b.boom_roll, 1.0, 0.1)
    out = {f'wing_r2_{c:.2f}A': m['std_r2_height_m'] * 1e3 for c, m in zip(CURRENTS, ms)}
    out['wing_roll_0A'] = ms[0]['std_boom_roll_rad'] * DEG
    out['wing_rate_0A'] = ms[0]['std_boom_roll_rate_rad_s'] * DEG
    out['wing_r2_0A'] = out['wing_r2_0.00A']
    out['wing_settling_0A'] = out_settle
    return out


def terrain_figures(machine: MachineParams, seeds: Sequence[int] = DEFAULT_SEEDS,
                    duration: float | None = None) -> dict[str, float]:
    """Terrain passes at 0 A: the three terrains with height control off (chassis and boom
    roll rate) and medium with height control on (R2), every seed, one batch; means over
    the seeds."""
    scen, seed_of, tag = [], [], []
    for name in TERRAINS:
        base = load_scenario(name, machine)
        off = dataclasses.replace(base, height_control=False)
        for sd in seeds:
            scen.append(off)
            seed_of.append(sd)
            tag.append((name, False))
        if name == 'terrain_medium':
            for sd in seeds:
                scen.append(base)
                seed_of.append(sd)
                tag.append((name, True))
    dur = float(duration if duration is not None else max(s.duration for s in scen))
    ms = _run(machine, scen, seed_of, [0.0] * len(scen), dur)
    out: dict[str, float] = {}
    for name in TERRAINS:
        short = name.split('_', 1)[1]
        off = [m for m, t in zip(ms, tag) if t == (name, False)]
        out[f'terrain_chassis_rate_{short}'] = float(np.mean(
            [m['std_chassis_roll_rate_rad_s'] for m in off])) * DEG
        out[f'terrain_boom_rate_{short}'] = float(np.mean(
            [m['std_boom_roll_rate_rad_s'] for m in off])) * DEG
        out[f'terrain_r2_off_{short}'] = float(np.mean([m['std_r2_height_m'] for m in off])) * 1e3
        on = [m for m, t in zip(ms, tag) if t == (name, True)]
        if on:
            out[f'terrain_r2_{short}'] = float(np.mean([m['std_r2_height_m'] for m in on])) * 1e3
            out[f'terrain_r2_dropouts_{short}'] = float(np.mean([m['r2_dropouts'] for m in on]))
    return out


def figures(machine: MachineParams, seeds: Sequence[int] = DEFAULT_SEEDS,
            terrain_duration: float | None = None) -> dict[str, float]:
    """Every model figure for `machine` (display units, keys of FIGURES plus extras)."""
    out = wing_raise_figures(machine)
    out.update(terrain_figures(machine, seeds, terrain_duration))
    return out


def figure_error(f: Figure, model: dict[str, float]) -> float:
    """Relative error of the model against the field figure (for 'below': against the
    medium terrain's model value, the field says mild < medium)."""
    v = model[f.key]
    if f.kind == 'below':
        ref = model['terrain_chassis_rate_medium']
        return max(0.0, v / ref - 1.0)
    return v / f.field - 1.0


def shape_ok(model: dict[str, float]) -> tuple[bool, str]:
    """The field's shape of the wing raise vs current: most of the drop by 0.25 A (at least
    half of the 0 -> 0.75 A drop), and flat from 0.75 A (every level within 10 % of 0.75 A's)."""
    r = [model[f'wing_r2_{c:.2f}A'] for c in CURRENTS]
    drop_total = r[0] - r[3]
    drop_025 = r[0] - r[1]
    flat = all(abs(x / r[3] - 1.0) <= 0.10 for x in r[3:])
    first = drop_total > 0 and drop_025 >= 0.5 * drop_total
    return (first and flat), (f'drop by 0.25 A {drop_025:.0f} of {drop_total:.0f} mm to 0.75 A; '
                              f'0.75-2 A within {max(abs(x / r[3] - 1) for x in r[3:]) * 100:.0f} % '
                              'of 0.75 A')


def figure_groups() -> dict[str, tuple[str, ...]]:
    """The figure groups a weight can name: 'terrain' (the terrain passes), 'wing' (the wing
    raise), and every figure key on its own."""
    groups = {'terrain': tuple(k for k in FIGURE_KEYS if k.startswith('terrain_')),
              'wing': tuple(k for k in FIGURE_KEYS if k.startswith('wing_'))}
    groups.update({k: (k,) for k in FIGURE_KEYS})
    return groups


def figure_weights(weights: dict[str, float] | None) -> dict[str, float]:
    """Per figure key, the product of the weights of the groups it is in (1 unless named)."""
    out = {k: 1.0 for k in FIGURE_KEYS}
    groups = figure_groups()
    for name, w in (weights or {}).items():
        for k in groups[name]:
            out[k] *= w
    return out


def objective(model: dict[str, float], exclude: Sequence[str] = (),
              weights: dict[str, float] | None = None) -> float:
    """Robust sum over every figure: a Cauchy loss log(1 + (r / r_tol)^2) of the log-ratio r of
    model to field, scaled to the 20 % tolerance (r_tol = log 1.2): a figure within tolerance
    costs < 0.7, one the physics cannot reach costs only logarithmically more, so it does not
    drag the others out of their tolerance ('below': the relative excess, same scale).
    `weights`: factors per figure group (figure_groups), 1 for the rest."""
    total = 0.0
    r_tol = math.log(1.2)
    wf = figure_weights(weights)
    for f in FIGURES:
        if f.key in exclude:
            continue
        if f.kind == 'below':
            r = figure_error(f, model)
        else:
            r = math.log(max(model[f.key], 1e-9) / f.field)
        w = 0.5 if f.key == 'wing_r2_0A' else 1.0  # the same run as wing_r2_0.00A
        total += w * wf[f.key] * math.log1p((r / r_tol) ** 2)
    return total


def parse_weight(item: str) -> tuple[str, float]:
    """'group=w' -> (group, w) (ValueError naming the option and the rule)."""
    name, eq, text = item.partition('=')
    groups = figure_groups()
    if name not in groups:
        raise ValueError(f'--weight {item!r}: unknown figure group {name!r}; known: terrain, '
                         'wing or a figure key')
    try:
        w = float(text)
    except ValueError:
        w = math.nan
    if not (eq and math.isfinite(w) and w >= 0.0):
        raise ValueError(f'--weight {item!r}: allowed GROUP=W with W a finite number >= 0')
    return name, w


# --- the free parameters ------------------------------------------------------------------

@dataclass(frozen=True)
class Free:
    """A free machine parameter: name, bounds, log-scaled search."""

    name: str
    lo: float
    hi: float
    log: bool = False

    def to_unit(self, v: float) -> float:
        if self.log:
            return (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (v - self.lo) / (self.hi - self.lo)

    def from_unit(self, u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)


FREE: tuple[Free, ...] = (
    Free('mr_yield_fraction_0A', 0.0, 1.0),
    Free('mr_yield_fraction_2A', 0.0, 1.0),
    Free('damper_lever_arm', 0.6, 2.0),
    # the sliding friction's static dead band Tc / (k_c + m_b g d) stays inside the +-2.5 deg
    # stops (30.5 kN*m/rad x 0.0436 rad = 1.33 kN*m) so the pendulum still re-centres the boom
    Free('suspension_friction', 100.0, 1300.0, log=True),
    Free('friction_breakaway', 200.0, 8000.0, log=True),
    Free('bristle_stiffness', 2e5, 2e7, log=True),
    Free('bristle_damping', 1e4, 5e5, log=True),
    Free('wing_flex_frequency', 1.0, 3.0),
    Free('wing_flex_damping_ratio', 0.01, 0.05),
    Free('mr_preyield_displacement', 2e-4, 5e-3, log=True),
    # the suspension's structure (docs/model_structure.md): searched only when named in --free
    Free('centering_stiffness', 1e4, 1e6, log=True),
    Free('centering_preload', 100.0, 30000.0, log=True),
    Free('centering_preload_play', 2e-4, 5e-3, log=True),
    # the chassis' roll support (tyres in series with the air bags)
    Free('wheel_stiffness', 4e4, 6e5, log=True),
    Free('wheel_damping', 4e3, 4e4, log=True),
)
DEFAULT_FREE = tuple(f.name for f in FREE[:10])  # the MR damper, friction and wing flex


def apply(machine: MachineParams, values: dict[str, float]) -> MachineParams:
    """The machine with `values`; the breakaway is kept at or above the sliding torque."""
    v = dict(values)
    if 'friction_breakaway' in v or 'suspension_friction' in v:
        tc = v.get('suspension_friction', machine.suspension_friction)
        v['friction_breakaway'] = max(v.get('friction_breakaway', machine.friction_breakaway), tc)
    return machine.replace(**v)


def evaluate(base: MachineParams, free: Sequence[Free], u: Sequence[float], cache: Cache,
             seeds: Sequence[int], terrain_duration: float | None,
             log: Callable[[str], None] = print) -> float:
    """The objective at unit point `u`: from the cached figures of these settings, or
    simulated (and cached when it succeeds); 1e6 for a machine that cannot exist."""
    values = {f.name: f.from_unit(x) for f, x in zip(free, u)}
    settings = Settings.of(base, seeds, terrain_duration)
    hit = cache.get(settings, values)
    if hit is not None:  # the figures are cached; the objective is recomputed from them
        return objective(hit['model'], cache.exclude, cache.weights)
    if cache.failure(settings, values) is not None:
        return 1e6
    t0 = time.perf_counter()
    try:
        model = figures(apply(base, values), seeds, terrain_duration)
        obj = objective(model, cache.exclude, cache.weights)
        if not math.isfinite(obj):
            raise ValueError(f'objective {obj} (a figure is not finite)')
    except (ValueError, FloatingPointError) as e:  # a machine that cannot exist
        cache.put_failure(settings, values, str(e))
        log(f'failed: {e}  ' + ' '.join(f'{k}={v:.4g}' for k, v in values.items()))
        return 1e6
    cache.put(settings, values, model, obj)
    log(f'obj {obj:8.4f}  ' + ' '.join(f'{k}={v:.4g}' for k, v in values.items())
        + f'  ({time.perf_counter() - t0:.1f} s)')
    return obj


def identify(base: MachineParams, free: Sequence[Free], cache: Cache, n_lhs: int, n_nm: int,
             seed: int, seeds: Sequence[int], terrain_duration: float | None,
             log: Callable[[str], None] = print) -> dict[str, Any]:
    """Latin hypercube (n_lhs points, seeded; the base machine's point first), then
    Nelder-Mead (at most n_nm evaluations) from the best cached point."""
    from scipy.optimize import minimize
    from scipy.stats import qmc

    def f(u: Sequence[float]) -> float:
        return evaluate(base, free, u, cache, seeds, terrain_duration, log)

    start = [fr.to_unit(min(max(getattr(base, fr.name), fr.lo), fr.hi)) for fr in free]
    f(start)
    pts = qmc.LatinHypercube(d=len(free), seed=seed).random(n_lhs)
    for p in pts:
        f(list(p))
    best = _best(cache, base, free, seeds, terrain_duration)
    x0 = [fr.to_unit(best['values'][fr.name]) for fr in free]
    if n_nm > 0:
        simplex = [x0] + [[x + (0.15 if j == i else 0.0) * (1 if x < 0.85 else -1)
                           for j, x in enumerate(x0)] for i in range(len(free))]
        minimize(lambda u: f(np.clip(u, 0.0, 1.0)), x0, method='Nelder-Mead',
                 options={'maxfev': n_nm, 'initial_simplex': np.array(simplex),
                          'xatol': 0.01, 'fatol': 1e-3})
    return _best(cache, base, free, seeds, terrain_duration)


def _best(cache: Cache, base: MachineParams, free: Sequence[Free], seeds: Sequence[int],
          terrain_duration: float | None) -> dict[str, Any]:
    best = cache.best(Settings.of(base, seeds, terrain_duration), [f.name for f in free],
                      lambda model, exclude: objective(model, exclude, cache.weights))
    if best is None:
        raise IdentifyError(f'no evaluation succeeded ({len(cache.failures)} failed; last: '
                            f'{next(reversed(cache.failures.values()), "none")})')
    return best


def write_machine(path: Path, values: dict[str, float], note: str) -> None:
    """Set each value in the machine file in place, its source 'identified (...)' (KeyError
    naming the parameter, the file unchanged, when the file has no line for one)."""
    lines = path.read_text().splitlines()
    for name, v in values.items():
        for i, line in enumerate(lines):
            if line.startswith(f'  {name}: {{'):
                unit = line.split('unit: ', 1)[1].split(',', 1)[0]
                lines[i] = (f'  {name}: {{value: {float(f"{v:.4g}")!r}, unit: {unit}, source: '
                            f'identified ({note})}}')
                break
        else:
            raise KeyError(f'{path}: no line for {name}')
    write_atomic(path, '\n'.join(lines) + '\n')


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='identify', description=__doc__.split('\n')[0])
    ap.add_argument('--machine', default='30m', help='machine name (30m, 36m) or machine YAML')
    ap.add_argument('--cache', default='identify_cache.json',
                    help='JSON checkpoint (resumable; keyed by machine and terrain settings)')
    ap.add_argument('--lhs', type=int_in(0, 10_000), default=24,
                    help='Latin hypercube points, 0..10000')
    ap.add_argument('--nm', type=int_in(0, 10_000), default=40,
                    help='Nelder-Mead evaluations at most, 0..10000 (0: none)')
    ap.add_argument('--seed', type=seed_type, default=1, help='seed of the Latin hypercube')
    ap.add_argument('--terrain-seeds', type=int_in(1, MAX_SEEDS), default=len(DEFAULT_SEEDS),
                    help=f'terrain seeds 0..N-1 (N in 1..{MAX_SEEDS})')
    ap.add_argument('--terrain-duration', type=positive_float, default=None,
                    help='s, > 0 (default 60)')
    ap.add_argument('--free', default=','.join(DEFAULT_FREE),
                    help='comma-separated free parameters (of: {})'.format(','.join(f.name for f in FREE)))
    ap.add_argument('--bound', action='append', default=[], metavar='NAME=LO:HI',
                    help='other bounds for a free parameter, LO < HI (repeat)')
    ap.add_argument('--exclude', default='', help='comma-separated figure keys left out of the '
                    'objective (figures shown unreachable; docs/model.md)')
    ap.add_argument('--weight', action='append', default=[], metavar='GROUP=W',
                    help='factor W >= 0 on a figure group in the objective: terrain, wing or a '
                    'figure key (repeat; default 1)')
    ap.add_argument('--write', action='store_true', help='write the best point to the machine file')
    return ap


def parse_bound(item: str) -> Free:
    """'name=lo:hi' -> that free parameter with those bounds (ValueError naming the rule)."""
    by_name = {f.name: f for f in FREE}
    name, eq, rng = item.partition('=')
    lo_text, colon, hi_text = rng.partition(':')
    if name not in by_name:
        raise ValueError(f'--bound {item!r}: unknown free parameter {name!r}; known: '
                         + ', '.join(by_name))
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        lo = hi = math.nan
    if not (eq and colon and math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f'--bound {item!r}: allowed NAME=LO:HI with LO and HI finite numbers')
    if not lo < hi:
        raise ValueError(f'--bound {item!r}: allowed LO < HI')
    if by_name[name].log and lo <= 0.0:
        raise ValueError(f'--bound {item!r}: {name} is searched on a log scale; allowed LO > 0')
    return dataclasses.replace(by_name[name], lo=lo, hi=hi)


def free_parameters(free: str, bounds: Sequence[str]) -> list[Free]:
    """The --free list with the --bound replacements (ValueError naming the option)."""
    by_name = {f.name: f for f in FREE}
    for item in bounds:
        fr = parse_bound(item)
        by_name[fr.name] = fr
    names = [n for n in free.split(',') if n]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f'--free: unknown free parameter(s) {unknown}; known: {", ".join(by_name)}')
    if not names or len(set(names)) != len(names):
        raise ValueError(f'--free {free!r}: allowed one or more distinct names of: {", ".join(by_name)}')
    return [by_name[n] for n in names]


def main(argv: Sequence[str] | None = None) -> int:
    ns = build_parser().parse_args(argv)
    try:
        free = free_parameters(ns.free, ns.bound)
        exclude = tuple(k for k in ns.exclude.split(',') if k)
        unknown = set(exclude) - set(FIGURE_KEYS)
        if unknown:
            raise ValueError(f'--exclude: unknown figure(s) {sorted(unknown)}')
        weights = dict(parse_weight(w) for w in ns.weight)
        base = load_machine(ns.machine)
        cache = Cache(Path(ns.cache), exclude, weights)
    except ValueError as e:  # MachineError and CacheError are ValueErrors too
        print(f'identify: {e}', file=sys.stderr)
        return 2
    seeds = tuple(range(ns.terrain_seeds))
    try:
        best = identify(base, free, cache, ns.lhs, ns.nm, ns.seed, seeds, ns.terrain_duration,
                        log=lambda s: print(s, flush=True))
    except IdentifyError as e:
        print(f'identify: {e}', file=sys.stderr)
        return 1
    print('best objective', f'{best["objective"]:.4f}')
    for k, v in best['values'].items():
        print(f'  {k} = {v:.4g}')
    if ns.write:
        path = Path(ns.machine) if Path(ns.machine).suffix == '.yaml' else \
            config_dir() / f'machine_{ns.machine}.yaml'
        vals = dict(best['values'])
        if 'friction_breakaway' in vals:
            vals['friction_breakaway'] = max(vals['friction_breakaway'],
                                             vals.get('suspension_friction', base.suspension_friction))
        try:
            write_machine(path, vals, f'boom_roll_sim.identify, objective {best["objective"]:.3f}, '
                                      f'{len(cache.rows)} evaluations; docs/model.md')
        except (KeyError, OSError) as e:  # the search ran; its result is in the cache and above
            print(f'identify: --write: {str(e).strip(chr(39))}; the machine file is unchanged',
                  file=sys.stderr)
            return 1
        print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
