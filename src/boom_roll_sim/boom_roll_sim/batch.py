"""Closed-loop runs without ROS: the Simulation and the controller core in lock-step, many
cases at once. The loop is the bench's protocol: per control tick t_k the sim integrates
(t_{k-1}, t_k] with the command of tick t_{k-1} (0 A before the first), the controller gets the
samples due in that interval in time order, then step(t_k) gives the command applied from t_k."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np

from boom_roll_controller.core import Controller
from boom_roll_controller.params import ControllerParams
from boom_roll_controller.samples import BoomSample, ChassisSample, HeightsSample

from .errors import SimulationError
from .machine import MachineParams, load_machine
from .metrics import RunSeries, study_metrics
from .scenarios import load_scenario
from .simulation import Simulation


@dataclass(frozen=True)
class Case:
    """One closed-loop run: scenario name, controller parameters, noise/terrain seed,
    machine name or file, run length (s; None = the scenario's duration)."""

    scenario: str
    controller: ControllerParams
    seed: int = 0
    machine: str = '30m'
    duration: Optional[float] = None


@dataclass(frozen=True)
class RunResult:
    """The recorded streams of one case and its study metrics over the scenario's window."""

    case: Case
    series: RunSeries
    metrics: dict[str, float] = field(default_factory=dict)
    window: tuple[float, float] = (0.0, 0.0)


class _Recorder:
    """Rows of per-case values (each stored as an (n,) or (n, k) array), split per case."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.rows: dict[str, list[tuple[float, tuple[np.ndarray, ...]]]] = {
            'c': [], 'b': [], 'h': [], 'cmd': [], 'tr': []}
        self.names: tuple[str, ...] = ()
        self.target = 1.0

    def add(self, kind: str, stamp: float, *values: Any) -> None:
        n = self.n
        self.rows[kind].append((stamp, tuple(np.asarray(v, dtype=float).reshape(n, -1)
                                             for v in values)))

    def _t(self, kind: str) -> np.ndarray:
        return np.array([r[0] for r in self.rows[kind]], dtype=float)

    def _col(self, kind: str, j: int, i: int, width: int = 1) -> np.ndarray:
        rows = self.rows[kind]
        if not rows:
            return np.zeros((0, width)) if width > 1 else np.zeros(0)
        a = np.stack([r[1][j][i] for r in rows])
        return a if width > 1 else a[:, 0]

    def series(self, i: int) -> RunSeries:
        k = len(self.names)
        tr = bool(self.rows['tr'])
        return RunSeries(
            chassis_t=self._t('c'), chassis_roll=self._col('c', 0, i),
            chassis_roll_rate=self._col('c', 1, i), boom_t=self._t('b'),
            boom_roll=self._col('b', 0, i), boom_roll_rate=self._col('b', 1, i),
            left_cylinder_extension=self._col('b', 2, i),
            right_cylinder_extension=self._col('b', 3, i),
            heights_t=self._t('h'), heights=self._col('h', 0, i, k), height_names=self.names,
            target_height=self.target, command_t=self._t('cmd'), current=self._col('cmd', 0, i),
            mode=self._col('cmd', 1, i).astype(np.int64),
            truth_t=self._t('tr') if tr else None,
            truth_chassis_roll=self._col('tr', 0, i) if tr else None,
            truth_boom_roll=self._col('tr', 1, i) if tr else None,
            truth_boom_angle_to_ground=self._col('tr', 2, i) if tr else None,
            truth_heights=self._col('tr', 3, i, k) if tr else None)


def closed_loop(sim: Simulation, controller: Controller, duration: float, record: bool = True,
                truth: bool = False,
                on_tick: Optional[Callable[[int, int], None]] = None) -> list[RunSeries]:
    """Run sim and controller in lock-step from sim.t for `duration` s; returns one RunSeries
    per case (empty if record is False). on_tick(k, n_ticks) is called every tick."""
    period = controller.control_period
    k0 = round(sim.t / period)
    n_ticks = round(duration / period)
    rec = _Recorder(sim.n_cases)
    rec.names, rec.target = sim.machine.sensor_names, sim.machine.target_height
    current: Any = np.zeros(sim.n_cases) if sim.n_cases > 1 else 0.0
    one = sim.n_cases == 1
    for k in range(k0 + 1, k0 + n_ticks + 1):
        t_k = k * period
        for s in sim.advance(t_k, current):
            if isinstance(s, ChassisSample):
                controller.on_chassis(s)
                if record:
                    rec.add('c', s.stamp, s.roll, s.roll_rate)
            elif isinstance(s, BoomSample):
                controller.on_boom(s)
                if record:
                    rec.add('b', s.stamp, s.roll, s.roll_rate, s.left_cylinder_extension,
                            s.right_cylinder_extension)
            elif isinstance(s, HeightsSample):
                controller.on_heights(s)
                if record:
                    rec.add('h', s.stamp, s.heights)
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
    return [rec.series(i) for i in range(sim.n_cases)] if record else []


def run_batch(cases: Sequence[Case], progress: bool = False, truth: bool = False,
              dt: Optional[float] = None) -> list[RunResult]:
    """Run every case closed-loop; cases with the same machine, duration and control rate run
    vectorised in one Simulation. Results in the order of `cases`."""
    machines: dict[str, MachineParams] = {}
    groups: dict[tuple[str, float, float, bool, str], list[int]] = {}
    scen = []
    for i, c in enumerate(cases):
        m = machines.setdefault(c.machine, load_machine(c.machine))
        s = load_scenario(c.scenario, m)
        scen.append(s)
        dur = float(c.duration if c.duration is not None else s.duration)
        groups.setdefault((c.machine, dur, c.controller.control_rate, s.roll_stops,
                           s.boom_ground), []).append(i)
    results: list[Optional[RunResult]] = [None] * len(cases)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sum(round(k[1] * k[2]) for k in groups), unit='tick', desc='sim_batch')
    try:
        for (mname, dur, _, _, _), idx in groups.items():
            sim = Simulation(machines[mname], [scen[i] for i in idx],
                             seed=[cases[i].seed for i in idx], n_cases=len(idx), dt=dt)
            ctl = Controller([cases[i].controller for i in idx])

            def tick(k: int, n: int) -> None:
                if bar is not None:
                    bar.update(1)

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
