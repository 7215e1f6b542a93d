"""Open-loop runs at a held damper current, fast: the whole run integrated by the compiled
run kernel (Simulation.integrate), the sensor streams computed afterwards from the stored
states, vectorised over samples and cases.

    series = open_loop(sim, duration, current)   # current (A, (n_cases,)) from the first tick

The result is what batch.closed_loop records for a controller that commands `current` at
every tick (HeldCommand; 0 A before the first tick, as the bench's protocol has it): the
same steps, states, noise and samples (tests/sim/test_open_loop.py holds them equal to the
bit). The command rows carry `current` and DamperMode.DEFAULT. On the numpy plant it is
closed_loop with a HeldCommand.
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_common.samples import DamperMode
from boom_roll_controller.laws import OVERLAYS, ConstantLaw, law_for
from boom_roll_controller.params import ControllerParams

from .batch import closed_loop
from .errors import SimulationError
from .metrics import RunSeries
from .model import IPHI, IPHID, IPSI, ITH, IXL, IXR
from .sensors import NoiseBank, Stream, ground_under_boom, range_limited
from .simulation import Simulation, Trajectory

F = npt.NDArray[np.float64]
DEFAULT_CONTROL_PERIOD = 0.02  # s, the controller's default 50 Hz


class HeldCommand:
    """A stand-in for the controller core that ignores its samples and commands `current`
    (A, (n,)) at every tick (for closed_loop)."""

    class Output:
        def __init__(self, current: F, mode: npt.NDArray[np.int64]) -> None:
            self.current, self.mode = current, mode

    def __init__(self, current: Any, control_period: float = DEFAULT_CONTROL_PERIOD) -> None:
        self.current = np.atleast_1d(np.asarray(current, dtype=float))
        self.control_period = float(control_period)
        self._mode = np.full(self.current.shape, int(DamperMode.DEFAULT), dtype=np.int64)

    def on_sample(self, sample: object) -> None:
        """Samples change nothing."""

    def step(self, now: float) -> HeldCommand.Output:
        return HeldCommand.Output(self.current.copy(), self._mode.copy())


def holds_constant(p: ControllerParams) -> bool:
    """Whether a case's controller commands one current at every tick whatever it reads: the
    constant law and no overlay (it needs no input, so it never fails safe either)."""
    return law_for(p.style) is ConstantLaw and not any(o.active(p) for o in OVERLAYS)


@functools.lru_cache(maxsize=32)
def _tick_steps(dt: float, period: float, n_ticks: int) -> tuple[int, ...]:
    """The steps closed_loop's advance() takes in each tick (its rounding, from t = 0)."""
    out, step = [], 0
    for k in range(1, n_ticks + 1):
        n = round((k * period - step * dt) / dt)
        out.append(n)
        step += n
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _stamps(step0: int, n_steps: int, period: int, latency: int, dt: float) -> tuple[F, F]:
    """(trajectory indices, stamps) of a stream's samples over steps step0 .. step0 + n_steps,
    as Simulation._sense takes them (none at step 0 without latency); read-only arrays."""
    steps = step0 + np.arange(n_steps + 1)
    on = (steps + latency) % period == 0
    if latency == 0:
        on &= steps != 0
    idx = np.flatnonzero(on)
    stamps = np.array([round((int(st) + latency) * dt, 9) for st in steps[idx]], dtype=float)
    idx.flags.writeable = stamps.flags.writeable = False
    return idx, stamps


def open_loop(sim: Simulation, duration: float, current: Any,
              control_period: float = DEFAULT_CONTROL_PERIOD, truth: bool = False) -> list[RunSeries]:
    """One RunSeries per case of `sim` (fresh, at t = 0) run for `duration` s, the dampers at
    `current` (A, float or (n_cases,)) from the first control tick on, with the ground truth
    at every tick if `truth`; see the module."""
    if sim.t != 0.0:
        raise SimulationError(f'open_loop starts a fresh simulation at t = 0, not {sim.t!r} s')
    held = HeldCommand(np.broadcast_to(np.asarray(current, dtype=float), (sim.n_cases,)),
                       control_period)
    if sim.backend != 'compiled':
        return closed_loop(sim, held, duration, truth=truth)  # type: ignore[arg-type]
    n_ticks = round(duration / control_period)
    steps = _tick_steps(sim.dt, control_period, n_ticks)
    cur = np.repeat(np.vstack([np.zeros(sim.n_cases), np.tile(held.current, (n_ticks - 1, 1))])
                    if n_ticks > 0 else np.zeros((0, sim.n_cases)), steps, axis=0)
    traj = sim.integrate(cur)
    t_end = n_ticks * control_period
    cmd_t = np.array([k * control_period for k in range(1, n_ticks + 1)], dtype=float)
    series = _series(sim, traj, t_end, cmd_t, held)
    return _with_truth(sim, traj, np.cumsum(steps), series) if truth else series


def _with_truth(sim: Simulation, traj: Trajectory, tick_steps: Any,
                series: list[RunSeries]) -> list[RunSeries]:
    """series with Simulation.truth's fields at the ticks' steps (their stamps step * dt)."""
    idx = np.asarray(tick_steps, dtype=np.int64) - traj.step0
    X, n, k = traj.states, sim.n_cases, sim.machine.n_sensors
    stamps = np.array([int(s) * sim.dt for s in tick_steps], dtype=float)
    heights = (_true_heights(sim, traj, idx).reshape(len(idx), n, k) if len(idx)
               else np.zeros((0, n, k)))
    ch, th = X[idx, IPHI], X[idx, ITH]
    rel = th - ch
    return [dataclasses.replace(
        s, truth_t=stamps.copy(), truth_chassis_roll=ch[:, j].copy(), truth_boom_roll=rel[:, j].copy(),
        truth_boom_angle_to_ground=th[:, j].copy(), truth_heights=heights[:, j].copy())
        for j, s in enumerate(series)]


def _samples(s: Stream, traj: Trajectory, t_end: float, dt: float) -> tuple[F, F]:
    """(trajectory indices, stamps) of stream s's samples stamped up to t_end (samples 0, 1,
    ... of the stream: the stamps increase)."""
    idx, stamps = _stamps(traj.step0, traj.states.shape[0] - 1, s.period, s.latency, dt)
    keep = int(np.count_nonzero(stamps <= t_end + 1e-9))
    return idx[:keep], stamps[:keep].copy()


def _series(sim: Simulation, traj: Trajectory, t_end: float, cmd_t: F,
            held: HeldCommand) -> list[RunSeries]:
    m, n, dt, X = sim.machine, sim.n_cases, sim.dt, traj.states
    bank = NoiseBank(sim.seeds, sim.streams)
    ch, pots, us = sim.streams
    # chassis: the GPS on the cab roof reads the cab's roll; the IMU the chassis' and its rate
    ci, ct = _samples(ch, traj, t_end, dt)
    cn = bank.first(ch.name, len(ci), n)
    if ch.name == 'gps':
        c_roll = X[ci, IPHI] + X[ci, IPSI] + m.gps_roll_noise * cn[:, :, 0]
        c_rate = np.full(c_roll.shape, np.nan)
    else:
        c_roll = X[ci, IPHI] + m.imu_roll_noise * cn[:, :, 0]
        c_rate = X[ci, IPHID] + m.imu_rate_noise * cn[:, :, 1]
    bi, bt = _samples(pots, traj, t_end, dt)
    bn = bank.first(pots.name, len(bi), n)
    b_roll = X[bi, ITH] - X[bi, IPHI] + m.pot_roll_noise * bn[:, :, 0]
    xl = X[bi, IXL] + m.pot_extension_noise * bn[:, :, 1]
    xr = X[bi, IXR] + m.pot_extension_noise * bn[:, :, 2]
    b_rate = np.full(b_roll.shape, np.nan)
    if m.pot_rates_differenced and len(bt) > 1:
        b_rate[1:] = (b_roll[1:] - b_roll[:-1]) / (bt[1:] - bt[:-1])[:, None]
    hi, ht = _samples(us, traj, t_end, dt)
    heights = _heights(sim, traj, hi, bank.first(us.name, len(hi), n))
    cmd = np.broadcast_to(held.current, (len(cmd_t), n))
    out = []
    for j in range(n):
        out.append(RunSeries(
            chassis_t=ct.copy(), chassis_roll=c_roll[:, j].copy(), chassis_roll_rate=c_rate[:, j].copy(),
            boom_t=bt.copy(), boom_roll=b_roll[:, j].copy(), boom_roll_rate=b_rate[:, j].copy(),
            left_cylinder_extension=xl[:, j].copy(), right_cylinder_extension=xr[:, j].copy(),
            heights_t=ht.copy(), heights=heights[:, j].copy(), height_names=m.sensor_names,
            target_height=m.target_height, command_t=cmd_t.copy(), current=cmd[:, j].copy(),
            mode=np.full(len(cmd_t), int(DamperMode.DEFAULT), dtype=np.int64)))
    return out


def _heights(sim: Simulation, traj: Trajectory, idx: F, noise: F) -> F:
    """The ultrasonic readings at trajectory indices idx: (samples, n_cases, n_sensors)."""
    m, n, k = sim.machine, sim.n_cases, sim.machine.n_sensors
    if len(idx) == 0:
        return np.zeros((0, n, k))
    true = _true_heights(sim, traj, idx)
    meas, _ = range_limited(true, noise.reshape(-1, k), m.ultrasonic_noise,
                            m.ultrasonic_min_range, m.ultrasonic_max_range)
    return meas.reshape(len(idx), n, k)


def _true_heights(sim: Simulation, traj: Trajectory, idx: F) -> F:
    """The true heights at trajectory indices idx (as Simulation.truth gives them): (samples
    * n_cases, n_sensors), sample-major."""
    m, k = sim.machine, sim.machine.n_sensors
    states = traj.states[idx].transpose(1, 0, 2).reshape(traj.states.shape[1], -1)
    y, z = sim.plant.boom_points(states, np.asarray(m.sensor_positions, dtype=float))
    wheels = traj.wheels[idx]  # (samples, 2, n)
    under = (traj.sensor_ground[idx].reshape(-1, k) if traj.sensor_ground is not None else None)
    ground = ground_under_boom(sim.boom_ground, y, wheels[:, 0].reshape(-1), wheels[:, 1].reshape(-1),
                               m.track_width, under)
    true: F = z - sim.sensor_drop - ground
    return true
