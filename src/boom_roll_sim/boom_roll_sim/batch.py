"""Closed-loop runs without ROS: the Simulation and the controller core in lock-step, many
cases at once. The loop is the bench's protocol: per control tick t_k the sim integrates
(t_{k-1}, t_k] with the command of tick t_{k-1} (0 A before the first), the controller gets the
samples due in that interval in time order, then step(t_k) gives the command applied from t_k."""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from boom_roll_common.samples import BoomSample, ChassisSample, HeightsSample
from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams

from .errors import SimulationError
from .machine import MachineParams, load_machine
from .metrics import RunSeries, study_metrics
from .scenarios import Scenario, load_scenario
from .simulation import Simulation


@dataclass(frozen=True)
class Case:
    """One closed-loop run: scenario name, controller parameters, noise/terrain seed,
    machine name or file, run length (s; None = the scenario's duration)."""

    scenario: str
    controller: ControllerParams
    seed: int = 0
    machine: str = '30m'
    duration: float | None = None


@dataclass(frozen=True)
class RunResult:
    """The recorded streams of one case and its study metrics over the scenario's window."""

    case: Case
    series: RunSeries
    metrics: dict[str, float] = field(default_factory=dict)
    window: tuple[float, float] = (0.0, 0.0)


_KINDS = ('c', 'b', 'h', 'cmd', 'tr')


class _Recorder:
    """Rows of per-case values (floats for one case, (n,) or (n, k) arrays for a batch),
    split per case. Rows are kept as given and each column is stacked once, in finish():
    stacking per case and per column was a quarter of a batch's time."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.stamps: dict[str, list[float]] = {k: [] for k in _KINDS}
        self.rows: dict[str, list[tuple[Any, ...]]] = {k: [] for k in _KINDS}
        self.names: tuple[str, ...] = ()
        self.target = 1.0
        self._t: dict[str, np.ndarray] = {}
        self._cols: dict[str, list[np.ndarray]] = {}

    def add(self, kind: str, stamp: float, *values: Any) -> None:
        self.stamps[kind].append(stamp)
        # non-float values (modes) are converted now: the caller may reuse its int arrays
        self.rows[kind].append(tuple(v if type(v) is float or (
            isinstance(v, np.ndarray) and v.dtype == np.float64) else
            np.asarray(v, dtype=float) for v in values))

    def finish(self) -> None:
        """Stack every recorded column once into an (n_cases, n_rows, width) array."""
        n = self.n
        for kind in _KINDS:
            rows = self.rows[kind]
            self._t[kind] = np.array(self.stamps[kind], dtype=float)
            cols = []
            for j in range(len(rows[0]) if rows else 0):
                a = np.asarray([r[j] for r in rows], dtype=float).reshape(len(rows), n, -1)
                cols.append(np.ascontiguousarray(a.transpose(1, 0, 2)))
            self._cols[kind] = cols
            self.rows[kind], self.stamps[kind] = [], []

    def _time(self, kind: str) -> np.ndarray:
        return self._t[kind].copy()  # one array per case, as a caller may edit its own

    def _col(self, kind: str, j: int, i: int, width: int = 1) -> np.ndarray:
        cols = self._cols[kind]
        if not cols:
            return np.zeros((0, width)) if width > 1 else np.zeros(0)
        a = cols[j][i]
        return a if width > 1 else a[:, 0].copy()

    def series(self, i: int) -> RunSeries:
        k = len(self.names)
        tr = bool(self._cols['tr'])
        return RunSeries(
            chassis_t=self._time('c'), chassis_roll=self._col('c', 0, i),
            chassis_roll_rate=self._col('c', 1, i), boom_t=self._time('b'),
            boom_roll=self._col('b', 0, i), boom_roll_rate=self._col('b', 1, i),
            left_cylinder_extension=self._col('b', 2, i),
            right_cylinder_extension=self._col('b', 3, i),
            heights_t=self._time('h'), heights=self._col('h', 0, i, k), height_names=self.names,
            target_height=self.target, command_t=self._time('cmd'),
            current=self._col('cmd', 0, i), mode=self._col('cmd', 1, i).astype(np.int64),
            truth_t=self._time('tr') if tr else None,
            truth_chassis_roll=self._col('tr', 0, i) if tr else None,
            truth_boom_roll=self._col('tr', 1, i) if tr else None,
            truth_boom_angle_to_ground=self._col('tr', 2, i) if tr else None,
            truth_heights=self._col('tr', 3, i, k) if tr else None)


def closed_loop(sim: Simulation, controller: Controller, duration: float, record: bool = True,
                truth: bool = False,
                on_tick: Callable[[int, int], None] | None = None) -> list[RunSeries]:
    """Run sim and controller in lock-step from sim.t for `duration` s; returns one RunSeries
    per case (empty if record is False). on_tick(k, n_ticks) is called every tick."""
    period = controller.control_period
    k0 = round(sim.t / period)
    n_ticks = round(duration / period)
    rec = _Recorder(sim.n_cases)
    rec.names, rec.target = sim.machine.sensor_names, sim.machine.target_height
    current: Any = np.zeros(sim.n_cases) if sim.n_cases > 1 else 0.0
    one = sim.n_cases == 1
    # per sample: a dict lookup on its exact type instead of an isinstance chain; the
    # recorded rows are appended directly (this loop runs ~5000 samples per 30 s run)
    on_sample = controller.on_sample
    c_t, c_v = rec.stamps['c'], rec.rows['c']
    b_t, b_v = rec.stamps['b'], rec.rows['b']
    h_t, h_v = rec.stamps['h'], rec.rows['h']
    kinds = {ChassisSample: 0, BoomSample: 1, HeightsSample: 2}
    for k in range(k0 + 1, k0 + n_ticks + 1):
        t_k = k * period
        for s in sim.advance(t_k, current):
            on_sample(s)
            if not record:
                continue
            kind = kinds.get(type(s))
            if kind is None:  # a subclass: the slow, general lookup
                kind = next((k for t, k in kinds.items() if isinstance(s, t)), -1)
            if kind == 0:
                c_t.append(s.stamp)
                c_v.append((s.roll, s.roll_rate))
            elif kind == 1:
                b_t.append(s.stamp)
                b_v.append((s.roll, s.roll_rate, s.left_cylinder_extension,
                            s.right_cylinder_extension))
            elif kind == 2:
                h_t.append(s.stamp)
                h_v.append((s.heights,))
        out = controller.step(t_k)
        current = float(out.current[0]) if one else out.current
        if record:
            rec.add('cmd', t_k, out.current, out.mode)
            if truth:
                tr = sim.truth()
                rec.add('tr', tr.stamp, tr.chassis_roll, tr.boom_roll, tr.boom_angle_to_ground,
                        tr.heights)
        if on_tick is not None:
            on_tick(k - k0, n_ticks)
    if not record:
        return []
    rec.finish()
    return [rec.series(i) for i in range(sim.n_cases)]


def run_batch(cases: Sequence[Case], progress: bool = False, truth: bool = False,
              dt: float | None = None) -> list[RunResult]:
    """Run every case closed-loop; cases with the same machine, duration and control rate run
    vectorised in one Simulation, the cases holding a constant current apart (on open_loop's
    fast path: the same samples). Results in the order of `cases`."""
    from .open_loop import holds_constant, open_loop  # it builds on closed_loop

    machines: dict[str, MachineParams] = {}
    # one Scenario object per (machine, name): loading is not free, and the Simulation
    # computes the ground input once per distinct (scenario object, seed)
    scenarios: dict[tuple[str, str], Scenario] = {}
    groups: dict[tuple[str, float, float, bool, str, bool], list[int]] = {}
    scen = []
    for i, c in enumerate(cases):
        m = machines.get(c.machine)
        if m is None:
            m = machines[c.machine] = load_machine(c.machine)
        s = scenarios.get((c.machine, c.scenario))
        if s is None:
            s = scenarios[(c.machine, c.scenario)] = load_scenario(c.scenario, m)
        scen.append(s)
        dur = float(c.duration if c.duration is not None else s.duration)
        groups.setdefault((c.machine, dur, c.controller.control_rate, s.roll_stops,
                           s.boom_ground, holds_constant(c.controller)), []).append(i)
    results: list[RunResult | None] = [None] * len(cases)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sum(round(k[1] * k[2]) for k in groups), unit='tick', desc='sim_batch')
    try:
        for (mname, dur, _, _, _, held), idx in groups.items():
            sim = Simulation(machines[mname], [scen[i] for i in idx],
                             seed=[cases[i].seed for i in idx], n_cases=len(idx), dt=dt)
            ctl = Controller([cases[i].controller for i in idx])
            if held:
                # one held current per case: the same samples in one compiled run
                series = open_loop(sim, dur, ctl.peek(0.0).current, ctl.control_period, truth)
                if bar is not None:
                    bar.update(round(dur * ctl.params[0].control_rate))
            else:
                tick = None if bar is None else (lambda k, n, b=bar: b.update(1))
                series = closed_loop(sim, ctl, dur, truth=truth, on_tick=tick)
            for j, i in enumerate(idx):
                w = scen[i].metric_window
                w = (min(w[0], dur), min(w[1], dur))
                results[i] = RunResult(case=cases[i], series=series[j],
                                       metrics=study_metrics(series[j], w), window=w)
    finally:
        if bar is not None:
            bar.close()
    if any(r is None for r in results):
        raise SimulationError('internal: a case produced no result')
    return [r for r in results if r is not None]
