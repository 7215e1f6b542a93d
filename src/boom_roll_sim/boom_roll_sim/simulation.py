"""The stepping simulation: plant + scenario + sensors, vectorised over cases.

    sim = Simulation(machine, scenario, seed=0, n_cases=1)
    samples = sim.advance(t_end, current)   # current (A per damper) held over (t, t_end]
    truth = sim.truth()

t = 0 is the scenario's event start; the plant starts in static equilibrium (found by
Newton iteration on the accelerations), so no settling run is needed and none is reported.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from boom_roll_common.damper import CURRENT_MAX_A
from boom_roll_common.samples import BoomSample, ChassisSample, ChassisSource, HeightsSample, SensorSample
from boom_roll_common.suspension import ARRAY

from .compiled_plant import CompiledStepper, resolve_backend, rk4_run_kernel
from .errors import SimulationError
from .machine import MachineParams
from .model import IPHI, IPHID, IPSI, ITH, ITHD, IXL, IXR, N_STATE, Plant
from .scenarios import Scenario
from .sensors import NoiseBank, Stream, ground_under_boom, make_stream, range_limited

F = npt.NDArray[np.float64]
DEFAULT_DT = 0.01  # s; RK4 error at this step is far below the 1 % dt-halving bound
TABLE_CHUNK = 2000  # integration steps of ground input computed at once


@dataclass(frozen=True)
class SimTruthSample:
    """Ground truth at sim.t, the fields of boom_roll_msgs/SimTruth (floats for one case,
    arrays (n_cases,) or (n_cases, n_sensors) for a batch). SI units."""

    stamp: float
    chassis_roll: Any
    chassis_roll_rate: Any
    boom_roll: Any
    boom_roll_rate: Any
    boom_angle_to_ground: Any
    boom_rate_to_ground: Any
    sensor_names: tuple[str, ...]
    heights: F
    target_height: Any
    left_wing_angle: Any
    right_wing_angle: Any
    left_cylinder_extension: Any
    right_cylinder_extension: Any
    damper_current: Any
    damping_rate: Any
    damper_force: Any
    roll_stop_torque: Any
    ground_left_wheel: Any
    ground_right_wheel: Any


@dataclass(frozen=True)
class Trajectory:
    """What Simulation.integrate() stepped through: index a is step step0 + a. states (steps +
    1, N_STATE, n), the wheels' ground (zl, zr) (steps + 1, 2, n), the ground under each
    ultrasonic sensor (steps + 1, n, n_sensors) when the boom's ground is a surface, else None."""

    step0: int
    states: F
    wheels: F
    sensor_ground: F | None


class Simulation:
    """One machine, one scenario per case (or one for all), n_cases run in lock-step.

    dt: integration step (s, default 0.01); every sensor period and latency, and every
    t_end passed to advance(), must be a multiple of it. plant: 'numpy' (the reference),
    'compiled' (numba) or 'auto' (compiled if numba imports); None: $BOOM_ROLL_PLANT, else auto."""

    def __init__(self, machine: MachineParams, scenario: Scenario | Sequence[Scenario],
                 seed: int | Sequence[int] = 0, n_cases: int = 1,
                 dt: float | None = None, plant: str | None = None) -> None:
        scen = [scenario] * n_cases if isinstance(scenario, Scenario) else list(scenario)
        if len(scen) != n_cases:
            if n_cases == 1 and len(scen) > 1:
                n_cases = len(scen)
            else:
                raise SimulationError(f'{len(scen)} scenarios given for n_cases = {n_cases}')
        if n_cases < 1:
            raise SimulationError(f'n_cases = {n_cases} must be >= 1')
        seeds = [int(seed)] * n_cases if isinstance(seed, (int, np.integer)) else [int(s) for s in seed]
        if len(seeds) != n_cases:
            raise SimulationError(f'{len(seeds)} seeds given for n_cases = {n_cases}')
        if len({s.roll_stops for s in scen}) > 1 or len({s.boom_ground for s in scen}) > 1:
            raise SimulationError('all scenarios of a batch must agree on roll_stops and boom_ground')
        self.machine, self.scenarios, self.seeds, self.n = machine, tuple(scen), tuple(seeds), n_cases
        self.dt = float(dt or DEFAULT_DT)
        if not 1e-4 <= self.dt <= 0.05:
            raise SimulationError(f'dt = {self.dt!r} s out of range [0.0001, 0.05]')
        self.scalar = n_cases == 1
        self.plant = Plant(machine, self.scalar, roll_stops=scen[0].roll_stops)
        self.backend = resolve_backend(plant)
        self._compiled = (CompiledStepper(self.plant.rhs_params(), n_cases, machine.cylinder_stroke)
                          if self.backend == 'compiled' else None)
        self.duration = max(s.duration for s in scen)
        self.metric_window = scen[0].metric_window
        self.boom_ground = scen[0].boom_ground
        # distinct (scenario, seed) inputs, computed once and mapped onto the cases
        keys: dict[tuple[int, int], int] = {}
        self._case_src = np.array([keys.setdefault((id(s), sd), len(keys))
                                   for s, sd in zip(scen, seeds)])
        self._srcs = [None] * len(keys)
        for (sid, sd), j in keys.items():
            self._srcs[j] = (next(s for s in scen if id(s) == sid), sd)
        self._trivial_map = len(keys) == n_cases and bool(np.all(self._case_src == np.arange(n_cases)))
        m = machine
        self._chassis = (make_stream('imu', m.imu_rate, m.imu_latency, self.dt, 2) if m.imu_enabled
                         else make_stream('gps', m.gps_rate, m.gps_latency, self.dt, 1))
        self._pots = make_stream('pots', m.pot_rate, 0.0, self.dt, 3)
        self._us = make_stream('ultrasonic', m.ultrasonic_rate, m.ultrasonic_latency, self.dt,
                               m.n_sensors)
        self._streams = (self._chassis, self._pots, self._us)
        self._noise = NoiseBank(seeds, self._streams)
        self._sample_k = {s.name: 0 for s in self._streams}
        self._positions = np.asarray(m.sensor_positions, dtype=float)
        self._speed = self._per_case([s.speed for s in scen])
        self._hc = np.array([s.height_control for s in scen])
        self._hc_cmd = np.zeros((2, n_cases))
        self._wing_sensors = (int(np.argmax(self._positions)), int(np.argmin(self._positions)))
        self._step = 0
        self._spent = False  # integrate() ran: no sensor state to advance() from
        self._table_start = -1
        self._pending: list[tuple[float, int, SensorSample]] = []
        self._seq = 0
        self._current = self._per_case(np.zeros(n_cases))
        self._prev_pot: tuple[float, Any, Any, Any] | None = None
        self._ground_now = (self._per_case(np.zeros(n_cases)),) * 2
        self._init_state()
        # The ultrasonic sensors hang below the boom frame so that the level machine at rest
        # reads the target height (the operator sets the boom there before a test; the model's
        # pivot geometry alone would put the sensor line elsewhere).
        self._sensor_drop = self._level_sensor_height() - m.target_height

    # --- helpers ----------------------------------------------------------------------------

    def _per_case(self, v: Any) -> Any:
        a = np.asarray(v, dtype=float).reshape(-1)
        if a.size == 1 and self.n > 1:
            a = np.full(self.n, a[0])
        return float(a[0]) if self.scalar else a.copy()

    @property
    def t(self) -> float:
        """s, current simulation time (0 = the scenario's event start)."""
        return self._step * self.dt

    @property
    def n_cases(self) -> int:
        return self.n

    @property
    def streams(self) -> tuple[Stream, Stream, Stream]:
        """The sensor schedules: (chassis GPS or IMU, pots, ultrasonics)."""
        return self._chassis, self._pots, self._us

    @property
    def sensor_drop(self) -> float:
        """m, how far the ultrasonic sensors hang below the boom points boom_points gives."""
        return float(self._sensor_drop)

    def _ground_tables(self, step0: int) -> None:
        """Ground heights/velocities at half steps for steps [step0, step0 + TABLE_CHUNK]."""
        h = 0.5 * self.dt
        j = np.arange(2 * TABLE_CHUNK + 3) - 1  # one extra point each side for the velocity
        t = (2 * step0 + j) * h
        zl = np.empty((t.size, len(self._srcs)))
        zr = np.empty_like(zl)
        ul = np.zeros((TABLE_CHUNK + 1, len(self._srcs)))
        ur = np.zeros_like(ul)
        t_steps = (step0 + np.arange(TABLE_CHUNK + 1)) * self.dt
        for k, (s, sd) in enumerate(self._srcs):
            zl[:, k], zr[:, k] = s.wheel_ground(t, sd)
            ul[:, k], ur[:, k] = s.cylinder_commands(t_steps)
        # a scenario's ground is at rest before t = 0 (equilibrium); velocity by central
        # differences of the half-step table
        vl = np.zeros_like(zl)
        vr = np.zeros_like(zr)
        vl[1:-1] = (zl[2:] - zl[:-2]) / self.dt
        vr[1:-1] = (zr[2:] - zr[:-2]) / self.dt
        before = t < 0
        vl[before], vr[before] = 0.0, 0.0
        cols = slice(None) if self._trivial_map else self._case_src
        tabs = [a[1:-1][:, cols] for a in (zl, zr, vl, vr)]
        if self._compiled is not None:
            self._G = np.ascontiguousarray(np.stack(tabs))
        self._u_tab = [a[:, cols] for a in (ul, ur)]
        self._any_script = bool(np.any(ul) or np.any(ur))
        if self.boom_ground == 'surface':
            # ground under each ultrasonic sensor at the full steps (the sensors read there)
            tf = (step0 + np.arange(TABLE_CHUNK + 1)) * self.dt
            sg = np.empty((TABLE_CHUNK + 1, len(self._srcs), self.machine.n_sensors))
            for k, (s, sd) in enumerate(self._srcs):
                sg[:, k, :] = s.sensor_ground(tf, sd)
            self._sg_tab = sg[:, cols, :]
        if self.scalar:
            self._g_tab = [list(zip(*(a[:, 0].tolist() for a in tabs)))][0]
        else:
            self._g_tab = list(zip(*tabs))  # rows: (zl, zr, vl, vr) arrays (n,)
        self._table_start = step0

    def _init_state(self) -> None:
        """Static equilibrium at the t = 0 inputs (Newton on the accelerations), then the
        scenario's initial boom offset; the boom is held there until t = 0."""
        m = self.machine
        n = self.n
        zl, zr = np.empty(n), np.empty(n)
        for k, (s, sd) in enumerate(self._srcs):
            a, b = s.wheel_ground(np.array([0.0]), sd)
            zl[self._case_src == k], zr[self._case_src == k] = a[0], b[0]
        rel0 = np.array([s.initial_boom_roll for s in self.scenarios])
        array_plant = Plant(m, scalar=False, roll_stops=self.scenarios[0].roll_stops)
        c0 = np.full(n, array_plant.command(0.0))
        x0 = np.full(n, m.cylinder_rest_extension)
        zero = np.zeros(n)
        u = np.stack([(zl + zr) / 2, (zl - zr) / m.track_width, (zl - zr) / m.track_width])
        held = rel0 != 0.0

        def resid(u: F) -> F:
            th = np.where(held, u[1] + rel0, u[2])
            d = array_plant.rhs(*array_plant.full_state(u[0], zero, u[1], zero, th, zero, c0,
                                                        x0, zero, x0, zero),
                                zl, zr, zero, zero, c0, zero, zero)
            # a held boom: only the chassis must be in equilibrium (the holder takes the rest)
            return np.stack([d[1], d[3], np.where(held, 0.0, d[5])])

        for _ in range(30):
            r = resid(u)
            if np.max(np.abs(r)) < 1e-12:
                break
            J = np.empty((n, 3, 3))
            for i in range(3):
                du = np.zeros_like(u)
                du[i] = 1e-7
                J[:, :, i] = ((resid(u + du) - r) / 1e-7).T
            J[held, 2, 2] = 1.0
            u = u - np.linalg.solve(J, r.T[..., None])[..., 0].T
        th = np.where(held, u[1] + rel0, u[2])
        X = np.stack(array_plant.full_state(u[0], zero, u[1], zero, th, zero, c0, x0, zero, x0, zero))
        self._X: Any = [float(v[0]) for v in X] if self.scalar else X
        self._ground_now = (self._per_case(zl), self._per_case(zr))
        self._ground_tables(0)
        self._sense()  # delayed streams (GPS) measure at t = 0 for their first stamp

    # --- stepping ---------------------------------------------------------------------------

    def advance(self, t_end: float, current: Any) -> list[SensorSample]:
        """Integrate to t_end (s) holding `current` (A per damper, float or (n_cases,),
        clamped to [0, 2], NaN = 0 A) over (t, t_end]; returns the sensor samples with stamps
        in (t, t_end], in time order (float values for one case, arrays for a batch)."""
        if self._spent:
            raise SimulationError('this simulation was integrated without its sensors '
                                  '(integrate()): it cannot advance() any more')
        n_steps = round((t_end - self.t) / self.dt)
        if n_steps < 0:
            raise SimulationError(f't_end = {t_end!r} s is before the simulation time {self.t!r} s')
        if abs(n_steps * self.dt - (t_end - self.t)) > 1e-6 * max(1.0, abs(t_end)):
            raise SimulationError(f't_end = {t_end!r} s is not on the integration grid dt = '
                                  f'{self.dt:g} s')
        cur = np.asarray(current, dtype=float)
        if cur.ndim > 0 and cur.shape != (self.n,) and cur.size != 1:
            raise SimulationError(f'current has shape {cur.shape}, expected a float or ({self.n},)')
        cur = np.clip(np.where(np.isfinite(cur), cur, 0.0), 0.0, CURRENT_MAX_A)
        self._current = self._per_case(cur)
        ccmd = self._per_case(self.plant.command(cur))
        plant, dt = self.plant, self.dt
        stroke = self.machine.cylinder_stroke
        for _ in range(n_steps):
            i = self._step - self._table_start
            if i + 1 > TABLE_CHUNK:
                self._ground_tables(self._step)
                i = 0
            g = self._g_tab
            uL, uR = self._commands(i)
            X = self._X
            if self._compiled is not None:
                self._X = self._compiled_step(X, dt, i, ccmd, uL, uR)
            elif self.scalar:
                if (X[IXL] >= stroke and uL > 0) or (X[IXL] <= 0 and uL < 0):
                    uL = 0.0
                if (X[IXR] >= stroke and uR > 0) or (X[IXR] <= 0 and uR < 0):
                    uR = 0.0
                self._X = plant.step(X, dt, g[2 * i], g[2 * i + 1], g[2 * i + 2], ccmd, uL, uR)
            else:
                uL = np.where(((X[IXL] >= stroke) & (uL > 0)) | ((X[IXL] <= 0) & (uL < 0)), 0.0, uL)
                uR = np.where(((X[IXR] >= stroke) & (uR > 0)) | ((X[IXR] <= 0) & (uR < 0)), 0.0, uR)
                self._X = plant.step_array(X, dt, g[2 * i], g[2 * i + 1], g[2 * i + 2], ccmd, uL, uR)
            self._step += 1
            self._ground_now = g[2 * i + 2][:2]
            self._sense()
        out = [p for p in self._pending if p[0] <= t_end + 1e-9]
        self._pending = [p for p in self._pending if p[0] > t_end + 1e-9]
        out.sort(key=lambda p: (p[0], p[1]))
        return [p[2] for p in out]

    def integrate(self, currents: F) -> Trajectory:
        """Integrate len(currents) steps from sim.t, step s with currents[s] (A, (steps,
        n_cases), clamped and NaN = 0 A as advance() does), through the compiled run kernel,
        without sensor samples: the states and grounds of every step instead (the sensors
        are computed from them afterwards, open_loop.py). Steps, states and the height control
        (its ultrasonic readings at their sample steps) are those advance() takes; the
        simulation cannot advance() afterwards. Needs the compiled plant."""
        if self._compiled is None:
            raise SimulationError('integrate() needs the compiled plant (plant = compiled)')
        if self._spent:
            raise SimulationError('this simulation was integrated already')
        cur = np.asarray(currents, dtype=float).reshape(-1, self.n)
        cc = np.ascontiguousarray(np.clip(np.where(np.isfinite(cur), cur, 0.0), 0.0, CURRENT_MAX_A))
        self._spent = True
        step0, total = self._step, cc.shape[0]
        traj = Trajectory(step0, np.empty((total + 1, N_STATE, self.n)),
                          np.empty((total + 1, 2, self.n)),
                          np.empty((total + 1, self.n, self.machine.n_sensors))
                          if self.boom_ground == 'surface' else None)
        self._record(traj, 0, np.array(self._X, dtype=float).reshape(N_STATE, self.n), 0)
        run, stroke, hc = rk4_run_kernel(), float(self.machine.cylinder_stroke), bool(self._hc.any())
        while self._step < step0 + total:
            i = self._step - self._table_start
            if i + 1 > TABLE_CHUNK:
                self._ground_tables(self._step)
                i = 0
            seg = min(TABLE_CHUNK - i, step0 + total - self._step)
            if hc:  # the height control reads the ultrasonics: stop at their next sample
                us = self._us
                seg = min(seg, (-(self._step + us.latency)) % us.period or us.period)
            a = self._step - step0
            uL, uR = (np.ascontiguousarray(
                (self._u_tab[side][i:i + seg] if self._any_script else np.zeros((seg, self.n)))
                + (np.where(self._hc, self._hc_cmd[side], 0.0) if hc else 0.0)) for side in (0, 1))
            X = np.ascontiguousarray(traj.states[a])
            out = run(X, self.dt, self._G, 2 * i, cc[a:a + seg], uL, uR, stroke, self._compiled.p)
            self._record(traj, a + 1, out, 2 * i + 2)
            self._step += seg
            self._X = out[-1][:, 0].tolist() if self.scalar else out[-1]
            g = self._g_tab[2 * (i + seg)]
            self._ground_now = g[:2]
            if hc and self._us.measures_at(self._step):
                k = self._sample_k[self._us.name]
                self._sample_k[self._us.name] = k + 1
                m = self.machine
                meas, _ = range_limited(self._true_heights(), self._noise.get(self._us.name, k),
                                        m.ultrasonic_noise, m.ultrasonic_min_range,
                                        m.ultrasonic_max_range)
                self._height_control(meas)
        return traj

    def _record(self, traj: Trajectory, a: int, states: F, row: int) -> None:
        """Store states (seg, N_STATE, n) or one (N_STATE, n) from trajectory index a; their
        wheel grounds from ground row `row` on (every other row: the full steps)."""
        seg = states.shape[0] if states.ndim == 3 else 1
        traj.states[a:a + seg] = states
        if a == 0:
            traj.wheels[0] = np.asarray(self._ground_now, dtype=float).reshape(2, self.n)
        else:
            traj.wheels[a:a + seg] = self._G[:2, row:row + 2 * seg:2].transpose(1, 0, 2)
        if traj.sensor_ground is not None:
            i = self._step - self._table_start + (a > 0)
            traj.sensor_ground[a:a + seg] = self._sg_tab[i:i + seg]

    def _compiled_step(self, X: Any, dt: float, i: int, ccmd: Any, uL: Any, uR: Any) -> Any:
        assert self._compiled is not None
        if self.scalar:
            out = self._compiled.step(np.array(X).reshape(N_STATE, 1), dt, self._G, 2 * i, ccmd, uL, uR)
            return out[:, 0].tolist()
        return self._compiled.step(X, dt, self._G, 2 * i, ccmd, uL, uR)

    def _commands(self, i: int) -> tuple[Any, Any]:
        if self.scalar:
            uL = float(self._u_tab[0][i, 0]) if self._any_script else 0.0
            uR = float(self._u_tab[1][i, 0]) if self._any_script else 0.0
            if self._hc[0]:
                uL, uR = uL + float(self._hc_cmd[0, 0]), uR + float(self._hc_cmd[1, 0])
            return uL, uR
        uL = self._u_tab[0][i] if self._any_script else 0.0
        uR = self._u_tab[1][i] if self._any_script else 0.0
        if self._hc.any():
            uL = uL + np.where(self._hc, self._hc_cmd[0], 0.0)
            uR = uR + np.where(self._hc, self._hc_cmd[1], 0.0)
        return uL, uR

    # --- sensors ----------------------------------------------------------------------------

    def _val(self, a: Any) -> Any:
        return float(a[0]) if self.scalar else a

    def _emit(self, stamp: float, sample: SensorSample) -> None:
        self._pending.append((stamp, self._seq, sample))
        self._seq += 1

    def _sense(self) -> None:
        step, dt, m = self._step, self.dt, self.machine
        X = self._X
        for s in self._streams:
            if not s.measures_at(step) or (step == 0 and s.latency == 0):
                continue
            k = self._sample_k[s.name]
            self._sample_k[s.name] = k + 1
            noise = self._noise.get(s.name, k)
            stamp = round((step + s.latency) * dt, 9)
            if s is self._chassis:
                # the GPS on the cab roof reads the cab's roll (chassis + cab on its mounts)
                roll = X[IPHI] + X[IPSI] + m.gps_roll_noise * self._val(noise[:, 0]) \
                    if s.name == 'gps' else X[IPHI] + m.imu_roll_noise * self._val(noise[:, 0])
                rate = (math.nan if self.scalar else np.full(self.n, np.nan)) if s.name == 'gps' \
                    else X[IPHID] + m.imu_rate_noise * self._val(noise[:, 1])
                zero = 0.0 if self.scalar else np.zeros(self.n)
                self._emit(stamp, ChassisSample(
                    stamp=stamp, roll=roll, roll_rate=rate, pitch=zero, yaw_rate=zero,
                    speed=self._speed, source=ChassisSource.GPS if s.name == 'gps' else ChassisSource.IMU,
                    valid=True if self.scalar else np.ones(self.n, dtype=bool)))
            elif s is self._pots:
                roll = X[ITH] - X[IPHI] + m.pot_roll_noise * self._val(noise[:, 0])
                xl = X[IXL] + m.pot_extension_noise * self._val(noise[:, 1])
                xr = X[IXR] + m.pot_extension_noise * self._val(noise[:, 2])
                nan = math.nan if self.scalar else np.full(self.n, np.nan)
                rates = (nan, nan, nan)
                if m.pot_rates_differenced and self._prev_pot is not None:
                    t0, r0, l0, q0 = self._prev_pot
                    h = stamp - t0
                    rates = ((roll - r0) / h, (xl - l0) / h, (xr - q0) / h)
                self._prev_pot = (stamp, roll, xl, xr)
                ok = True if self.scalar else np.ones(self.n, dtype=bool)
                self._emit(stamp, BoomSample(
                    stamp=stamp, roll=roll, roll_rate=rates[0], left_cylinder_extension=xl,
                    left_cylinder_rate=rates[1], right_cylinder_extension=xr,
                    right_cylinder_rate=rates[2], roll_valid=ok, cylinders_valid=ok))
            else:
                true = self._true_heights()
                meas, valid = range_limited(true, noise, m.ultrasonic_noise,
                                            m.ultrasonic_min_range, m.ultrasonic_max_range)
                if self._hc.any():
                    self._height_control(meas)
                self._emit(stamp, HeightsSample(
                    stamp=stamp, names=m.sensor_names, positions=self._positions,
                    heights=meas[0] if self.scalar else meas,
                    valid=valid[0] if self.scalar else valid,
                    target_height=m.target_height if self.scalar else np.full(self.n, m.target_height)))

    def _level_sensor_height(self) -> float:
        """Mean height of the sensor points with the chassis and boom level, wings flat."""
        nominal = self.plant.nominal_state()
        _, z = self.plant.boom_points(nominal, self._positions)
        return float(np.mean(z))

    def _true_heights(self) -> F:
        y, z = self.plant.boom_points(self._X, self._positions)
        return z - self._sensor_drop - self._ground_under(y)

    def _ground_under(self, y: F) -> F:
        zl, zr = self._ground_now
        under = (self._sg_tab[self._step - self._table_start] if self.boom_ground == 'surface'
                 else None)
        return ground_under_boom(self.boom_ground, y, zl, zr, self.machine.track_width, under)

    def sensor_ground(self) -> F:
        """Ground height under each ultrasonic sensor at sim.t, (n_cases, n_sensors): the
        ground the true heights are measured to (the boom_ground model's, 2D surface or the
        line between the wheel tracks)."""
        y, _ = self.plant.boom_points(self._X, self._positions)
        return np.asarray(self._ground_under(y), dtype=float).reshape(self.n, -1)

    def _height_control(self, meas: F) -> None:
        """Production boom height control: each wing's cylinder driven from its outer sensor,
        proportional outside a dead band, limited to the valve's speed; a missing reading
        stops the wing."""
        m = self.machine
        for side, col in enumerate(self._wing_sensors):
            err = meas[:, col] - m.target_height
            v = np.clip(-m.height_control_gain * err, -m.cylinder_max_speed, m.cylinder_max_speed)
            v = np.where(np.isfinite(err) & (np.abs(err) > m.height_control_deadband), v, 0.0)
            self._hc_cmd[side] = np.where(self._hc, v, 0.0)

    # --- truth ------------------------------------------------------------------------------

    def state(self) -> F:
        """The plant state (N_STATE, n_cases), see model.STATE_NAMES."""
        return np.array(self._X, dtype=float).reshape(N_STATE, self.n)

    def truth(self) -> SimTruthSample:
        """Ground truth at sim.t (no noise, range limits or latency)."""
        m, X = self.machine, self._X
        rel, reld = X[ITH] - X[IPHI], X[ITHD] - X[IPHID]
        pen = ARRAY.stop_penetration(np.asarray(rel), m.roll_stop_angle)
        stop = ARRAY.stop_torque(pen, np.asarray(reld), self.plant.k_stop, self.plant.c_stop)
        heights = self._true_heights()
        f = (lambda a: float(np.asarray(a).reshape(-1)[0])) if self.scalar else np.asarray
        return SimTruthSample(
            stamp=self.t, chassis_roll=f(X[IPHI]), chassis_roll_rate=f(X[IPHID]),
            boom_roll=f(rel), boom_roll_rate=f(reld), boom_angle_to_ground=f(X[ITH]),
            boom_rate_to_ground=f(X[ITHD]), sensor_names=m.sensor_names,
            heights=heights[0] if self.scalar else heights,
            target_height=m.target_height if self.scalar else np.full(self.n, m.target_height),
            left_wing_angle=f(self.plant.wing_angle(X[IXL])),
            right_wing_angle=f(self.plant.wing_angle(X[IXR])),
            left_cylinder_extension=f(X[IXL]), right_cylinder_extension=f(X[IXR]),
            damper_current=f(self._current), damping_rate=f(self.plant.damping_rate(X)),
            damper_force=f(self.plant.damper_force(X)),
            roll_stop_torque=f(stop),
            ground_left_wheel=f(self._ground_now[0]), ground_right_wheel=f(self._ground_now[1]))
