"""Named scenarios (config/scenarios.yaml + drive files): what drives the plant.

A scenario gives the ground heights under the left/right wheel tracks as a function of time
(and, with boom_ground 'surface', under every ultrasonic sensor), the scripted wing cylinder
valve commands, the initial boom offset, and run options. Every event starts at t = 0; before
that the simulation sits in static equilibrium. Terrain and ground files: docs/terrain.md.
"""
from __future__ import annotations

import csv
import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from . import terrain
from .errors import ScenarioError
from .machine import MachineParams, config_dir
from .model import chassis_roll_mode

F = npt.NDArray[np.float64]
KINDS = ('wing_raise', 'sine', 'step', 'release', 'ramp', 'terrain', 'drive_file')
BOOM_GROUNDS = ('level', 'mean', 'plane', 'surface')
GROUND_FILE_SEP = ',ground_file:'  # drive_file:<drive.csv>,ground_file:<ground.csv>
_SINE = re.compile(r'^sine_(\d+(?:\.\d+)?)deg_(\d+(?:\.\d+)?)s$')
_COMMON = {'kind', 'duration', 'metric_window', 'height_control', 'boom_ground', 'roll_stops'}
_KIND_KEYS = {
    'wing_raise': {'side', 'raise_time'},
    'sine': {'amplitude_deg', 'period'},
    'step': {'amplitude_deg', 'rise_time'},
    'release': {'amplitude_deg'},
    'ramp': {'speed_kmh', 'height', 'slope_deg', 'flat', 'side', 'lead_in'},
    'terrain': {'speed_kmh', 'gd0', 'coherence_n', 'waterway', 'boom_behind_axle',
                'realisation_of'},
    'drive_file': {'path'},
}
# optional fields (handled by name in _build): not required like the numbers above
_OPTIONAL = {'waterway', 'side', 'path', 'coherence_n', 'boom_behind_axle', 'realisation_of'}
BOOM_BEHIND_AXLE = 2.0  # m, default: the boom's sensor line behind the rear axle (estimated)
SURFACE_DX = 0.05  # m, spacing of the tabulated terrain profiles


@dataclass(frozen=True)
class Scenario:
    """One scenario for one machine. Times in s, heights in m, angles in rad."""

    name: str
    kind: str
    duration: float
    metric_window: tuple[float, float]
    machine: MachineParams = field(repr=False)
    speed: float = 0.0  # m/s travel speed (reported by the GPS)
    height_control: bool = False
    boom_ground: str = 'level'
    roll_stops: bool = True
    initial_boom_roll: float = 0.0  # rad relative to the chassis, released at t = 0
    options: tuple[tuple[str, Any], ...] = ()
    drive: tuple[tuple[float, ...], tuple[float, ...]] | None = field(default=None, repr=False)
    # drive file only: (times, one height tuple per sensor) of the ground under the sensors
    ground_profile: tuple[tuple[float, ...], tuple[tuple[float, ...], ...]] | None = field(
        default=None, repr=False)

    def opt(self, key: str) -> Any:
        return dict(self.options)[key]

    def _differential_gain(self, omega: float) -> float:
        """|chassis roll / (wheel height difference / track)| of the chassis roll mode alone
        (springs, dampers, gravity); used to set wheel amplitudes for a wanted roll."""
        k, c, kg, J = chassis_roll_mode(self.machine)
        return abs(complex(k, c * omega) / complex(k - kg - J * omega ** 2, c * omega))

    def wheel_ground(self, t: F, seed: int = 0) -> tuple[F, F]:
        """Ground heights (m) under the left and right wheel tracks at times t (s)."""
        t = np.asarray(t, dtype=float)
        track = self.machine.track_width
        zero = np.zeros_like(t)
        if self.kind in ('wing_raise', 'release'):
            return zero, zero.copy()
        if self.kind == 'sine':
            A, P = math.radians(self.opt('amplitude_deg')), self.opt('period')
            dz = track * math.tan(A) / self._differential_gain(2 * math.pi / P)
            s = 0.5 * dz * np.sin(2 * np.pi * np.maximum(t, 0.0) / P)
            return s, -s
        if self.kind == 'step':
            A, rise = math.radians(self.opt('amplitude_deg')), self.opt('rise_time')
            dz = track * math.tan(A) / self._differential_gain(0.0)
            u = np.clip(t / rise, 0.0, 1.0)
            s = 0.5 * dz * 0.5 * (1 - np.cos(np.pi * u))
            return s, -s
        if self.kind == 'ramp':
            x = self.speed * t - self.opt('lead_in')
            args = (self.opt('height'), self.opt('slope_deg'), self.opt('flat'))
            # front and rear axle on the ramp one wheelbase apart, lumped into one wheel
            z = 0.5 * (terrain.ramp_profile(x, *args)
                       + terrain.ramp_profile(x - self.machine.wheelbase, *args))
            return (z, zero) if self.opt('side') == 'left' else (zero, z)
        if self.kind == 'terrain' and self.boom_ground == 'surface':
            lines, x0, dx = _surface_lines(self, seed)
            x = self.speed * np.maximum(t, 0.0)
            wb = self.machine.wheelbase

            def line_z(prof: F) -> F:
                # front and rear axle lumped into one wheel per side: their mean
                return 0.5 * (_at(prof, dx, x + wb + x0) + _at(prof, dx, x + x0))

            return line_z(lines[0]), line_z(lines[1])
        if self.kind == 'terrain':
            left, right, dx = _terrain_tracks(self, seed)
            x = self.speed * np.maximum(t, 0.0)
            wb = self.machine.wheelbase
            xs = np.arange(left.size) * dx

            def track_z(prof: F) -> F:
                # front and rear axle lumped into one wheel per side: their mean
                return 0.5 * (np.interp(x + wb, xs, prof) + np.interp(x, xs, prof))

            return track_z(left), track_z(right)
        assert self.kind == 'drive_file' and self.drive is not None
        ts, rolls = (np.asarray(v) for v in self.drive)
        idx = np.clip(np.searchsorted(ts, t, side='right') - 1, 0, ts.size - 1)
        roll = np.where(t < ts[0], rolls[0], rolls[idx])
        s = 0.5 * track * np.tan(roll) / self._differential_gain(0.0)
        return s, -s

    def sensor_ground(self, t: F, seed: int = 0) -> F:
        """Ground heights (m) under the ultrasonic sensors at times t (s): (len(t), n_sensors)
        in the machine's sensor order. Only for boom_ground 'surface' (terrain: the lines of
        the 2D surface at the sensors' lateral positions, boom_behind_axle behind the rear
        axle; drive file: its ground file, linear in t, held beyond its ends)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        if self.boom_ground != 'surface':
            raise ScenarioError(f'scenario {self.name!r}: no ground under the sensors with '
                                f'boom_ground {self.boom_ground!r}')
        if self.kind == 'terrain':
            lines, x0, dx = _surface_lines(self, seed)
            xb = self.speed * np.maximum(t, 0.0) - self.opt('boom_behind_axle') + x0
            return np.stack([_at(lines[2 + j], dx, xb) for j in range(lines.shape[0] - 2)],
                            axis=1)
        assert self.kind == 'drive_file' and self.ground_profile is not None
        ts = np.asarray(self.ground_profile[0])
        return np.stack([np.interp(t, ts, np.asarray(h)) for h in self.ground_profile[1]], axis=1)

    def cylinder_commands(self, t: F) -> tuple[F, F]:
        """Scripted valve speed commands (m/s, positive raising) for the left/right cylinder,
        each held over the integration step starting at its t (s)."""
        t = np.asarray(t, dtype=float)
        zero = np.zeros_like(t)
        if self.kind != 'wing_raise':
            return zero, zero.copy()
        v = np.where((0.0 <= t) & (t < self.opt('raise_time') - 1e-9), self.machine.cylinder_max_speed, 0.0)
        return (v, zero) if self.opt('side') == 'left' else (zero, v)


@functools.lru_cache(maxsize=64)
def _terrain_cached(key: tuple[Any, ...], seed: int) -> tuple[F, F, float]:
    length, gd0, track, coh, waterway, scen_hash = key
    rng = np.random.default_rng([seed, scen_hash])
    dx = 0.05
    left, right = terrain.iso8608_tracks(length, dx, gd0, track, coh, rng)
    if waterway is not None:
        dist, width, depth, angle = waterway
        xs = np.arange(left.size) * dx
        along = width / math.cos(math.radians(angle))
        shift = track * math.tan(math.radians(angle))  # right track meets it later
        left = left + terrain.ditch_profile(xs, dist, along, depth)
        right = right + terrain.ditch_profile(xs, dist + shift, along, depth)
    return left, right, dx


def _at(prof: F, dx: float, x: F) -> F:
    """Linear interpolation of a profile tabulated at i * dx (i = 0 .. size - 1)."""
    u = np.clip(x / dx, 0.0, prof.size - 1.000001)
    i = u.astype(np.int64)
    f = u - i
    return prof[i] * (1.0 - f) + prof[i + 1] * f


def _realisation_hash(s: Scenario) -> int:
    name = s.opt('realisation_of') or s.name
    return sum(ord(c) * (i + 1) for i, c in enumerate(name)) % (2 ** 31)


@functools.lru_cache(maxsize=64)
def _surface_cached(key: tuple[Any, ...], seed: int) -> tuple[F, float, float]:
    length, gd0, lateral, x0, waterway, scen_hash = key
    rng = np.random.default_rng([seed, scen_hash, 2])
    dx = SURFACE_DX
    lines = terrain.surface_lines(length, dx, gd0, lateral, rng)
    if waterway is not None:
        # a straight ditch across the field at angle_deg to the lateral axis: the left track
        # (y = +track/2) meets it at `distance`, a line at y (distance + (track/2 - y) tan a)
        dist, width, depth, angle, a = waterway
        xs = np.arange(lines.shape[1]) * dx - x0
        along = width / math.cos(math.radians(angle))
        tan = math.tan(math.radians(angle))
        lines = lines + np.stack([terrain.ditch_profile(xs, dist + (a - y) * tan, along, depth)
                                  for y in lateral])
    lines.setflags(write=False)
    return lines, x0, dx


def _surface_lines(s: Scenario, seed: int) -> tuple[F, float, float]:
    """(lines, x0, dx): profiles of the 2D surface under the left track, the right track and
    each sensor (nominal lateral position), tabulated from x = -x0 (x: the rear axle's travel)."""
    m = s.machine
    a = m.track_width / 2
    ww = s.opt('waterway')
    wkey = None if ww is None else (ww['distance'], ww['width'], ww['depth'], ww['angle_deg'], a)
    x0 = s.opt('boom_behind_axle') + 10.0
    length = s.speed * (s.duration + 120.0) + m.wheelbase + 10.0 + x0
    lateral = (a, -a) + tuple(float(y) for y in m.sensor_positions)
    return _surface_cached((length, s.opt('gd0'), lateral, x0, wkey, _realisation_hash(s)),
                           int(seed))


def _terrain_tracks(s: Scenario, seed: int) -> tuple[F, F, float]:
    ww = s.opt('waterway')
    wkey = None if ww is None else (ww['distance'], ww['width'], ww['depth'], ww['angle_deg'])
    length = s.speed * (s.duration + 120.0) + s.machine.wheelbase + 10.0
    return _terrain_cached((length, s.opt('gd0'), s.machine.track_width, s.opt('coherence_n'),
                            wkey, _realisation_hash(s)), int(seed))


def _scenario_file() -> Path:
    return config_dir() / 'scenarios.yaml'


@functools.lru_cache(maxsize=4)
def _read_defs(path: str, mtime: float) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise ScenarioError(f'{path}: cannot read scenarios: {e}') from None
    if not isinstance(doc, dict):
        raise ScenarioError(f'{path}: expected a mapping of scenario name -> definition')
    return doc


def _defs(path: Path | None = None) -> tuple[Path, dict[str, Any]]:
    p = path or _scenario_file()
    return p, _read_defs(str(p), p.stat().st_mtime if p.exists() else 0.0)


def scenario_names() -> list[str]:
    """The public names (sine as its pattern, drive_file as drive_file:<path>)."""
    _, defs = _defs()
    names = [n for n in defs if n != 'sine']
    return names + ['sine_<A>deg_<P>s', 'drive_file:<path>']


def _num(path: Path, name: str, key: str, value: Any, lo: float = -math.inf,
         hi: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (lo <= value <= hi):
        raise ScenarioError(f'{path}: scenario {name!r} field {key!r} = {value!r} must be a number '
                            f'in [{lo:g}, {hi:g}]')
    return float(value)


def _window_and_ground(path: Path, name: str, kind: str, d: Mapping[str, Any]
                       ) -> tuple[float, tuple[float, float], str]:
    """(duration s, metric window (t0, t1) s, boom ground) of a scenario entry."""
    duration = _num(path, name, 'duration', d.get('duration'), 0.01, 1e5)
    win = d.get('metric_window', [0.0, duration])
    if not (isinstance(win, (list, tuple)) and len(win) == 2):
        raise ScenarioError(f'{path}: scenario {name!r} field \'metric_window\' = {win!r} must be '
                            '[t0, t1]')
    t0 = _num(path, name, 'metric_window', win[0], 0.0, duration)
    t1 = _num(path, name, 'metric_window', win[1], t0, duration)
    ground = d.get('boom_ground', 'surface' if kind == 'terrain' else 'level')
    if ground not in BOOM_GROUNDS:
        raise ScenarioError(f'{path}: scenario {name!r} field \'boom_ground\' = {ground!r} must be '
                            f'one of {", ".join(BOOM_GROUNDS)}')
    if ground == 'surface' and kind not in ('terrain', 'drive_file'):
        raise ScenarioError(f'{path}: scenario {name!r} field \'boom_ground\' = \'surface\' needs '
                            'kind terrain (a drive file takes it from its ground file)')
    return duration, (t0, t1), ground


def _terrain_options(path: Path, name: str, d: Mapping[str, Any], ground: str) -> dict[str, Any]:
    """The terrain kind's own options: coherence, boom offset, realisation, waterway."""
    opts: dict[str, Any] = {}
    if ground != 'surface' and 'coherence_n' not in d:
        raise ScenarioError(f'{path}: scenario {name!r} is missing field \'coherence_n\' (the '
                            f'two-track terrain of boom_ground {ground!r} needs it)')
    if 'coherence_n' in d:
        opts['coherence_n'] = _num(path, name, 'coherence_n', d['coherence_n'], 1e-6, 1e3)
    opts['boom_behind_axle'] = _num(path, name, 'boom_behind_axle',
                                    d.get('boom_behind_axle', BOOM_BEHIND_AXLE), 0.0, 50.0)
    real = d.get('realisation_of')
    if real is not None and not (isinstance(real, str) and real):
        raise ScenarioError(f'{path}: scenario {name!r} field \'realisation_of\' = {real!r} must '
                            'be a scenario name')
    opts['realisation_of'] = real
    ww = d.get('waterway')
    if ww is not None:
        need = {'distance', 'width', 'depth', 'angle_deg'}
        if not isinstance(ww, Mapping) or set(ww) != need:
            raise ScenarioError(f'{path}: scenario {name!r} field \'waterway\' must have '
                                f'exactly {sorted(need)}')
        for k in need:
            _num(path, name, f'waterway.{k}', ww[k], 0.0, 1e5)
        if not ww['angle_deg'] < 89.0:
            raise ScenarioError(f'{path}: scenario {name!r} field \'waterway.angle_deg\' must '
                                'be below 89')
    opts['waterway'] = ww
    return opts


def _build(path: Path, name: str, d: Mapping[str, Any], machine: MachineParams,
           extra: Mapping[str, Any], drive: Any = None, ground_profile: Any = None) -> Scenario:
    if not isinstance(d, Mapping):
        raise ScenarioError(f'{path}: scenario {name!r} must be a mapping, got {d!r}')
    kind = d.get('kind')
    if kind not in KINDS:
        raise ScenarioError(f'{path}: scenario {name!r} field \'kind\' = {kind!r} must be one of '
                            f'{", ".join(KINDS)}')
    d = {**d, **extra}
    unknown = set(d) - _COMMON - _KIND_KEYS[kind]
    if unknown:
        raise ScenarioError(f'{path}: scenario {name!r} has unknown field(s) {sorted(unknown)}; '
                            f'allowed: {sorted(_COMMON | _KIND_KEYS[kind])}')
    duration, (t0, t1), ground = _window_and_ground(path, name, kind, d)
    opts: dict[str, Any] = {}
    speed = 0.0
    rel0 = 0.0
    for key in sorted(_KIND_KEYS[kind] - _OPTIONAL):
        if key not in d:
            raise ScenarioError(f'{path}: scenario {name!r} is missing field {key!r}')
        opts[key] = _num(path, name, key, d[key], 0.0, 1e6)
    if 'side' in _KIND_KEYS[kind]:
        side = d.get('side', 'left')
        if side not in ('left', 'right'):
            raise ScenarioError(f'{path}: scenario {name!r} field \'side\' = {side!r} must be left '
                                'or right')
        opts['side'] = side
    if kind == 'terrain':
        opts.update(_terrain_options(path, name, d, ground))
    if kind in ('sine',) and opts['period'] <= 0:
        raise ScenarioError(f'{path}: scenario {name!r} field \'period\' must be > 0')
    if 'speed_kmh' in opts:
        speed = opts['speed_kmh'] / 3.6
    if kind == 'release':
        rel0 = math.radians(opts['amplitude_deg'])
    for flag in ('height_control', 'roll_stops'):
        if flag in d and not isinstance(d[flag], bool):
            raise ScenarioError(f'{path}: scenario {name!r} field {flag!r} = {d[flag]!r} must be '
                                'true or false')
    return Scenario(name=name, kind=kind, duration=duration, metric_window=(t0, t1),
                    machine=machine, speed=speed,
                    height_control=bool(d.get('height_control', False)), boom_ground=ground,
                    roll_stops=bool(d.get('roll_stops', True)), initial_boom_roll=rel0,
                    options=tuple(sorted(opts.items(), key=lambda kv: kv[0])), drive=drive,
                    ground_profile=ground_profile)


def read_drive_file(path: str | Path) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A chassis roll CSV: header with `t` (s) and `chassis_roll` (rad) or `chassis_roll_deg`;
    times strictly increasing (recorded at 10 Hz). Returns (times, rolls in rad)."""
    p = Path(path)
    try:
        text = p.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f'drive file {p}: cannot read: {e}') from None
    rows = list(csv.reader(line for line in text.splitlines()
                           if line.strip() and not line.lstrip().startswith('#')))
    if not rows:
        raise ScenarioError(f'drive file {p}: empty (want a header t,chassis_roll)')
    header = [h.strip() for h in rows[0]]
    if 't' not in header:
        raise ScenarioError(f'drive file {p}, line 1: no field \'t\' in header {header}')
    if 'chassis_roll' in header:
        col, scale = header.index('chassis_roll'), 1.0
    elif 'chassis_roll_deg' in header:
        col, scale = header.index('chassis_roll_deg'), math.pi / 180.0
    else:
        raise ScenarioError(f'drive file {p}, line 1: no field \'chassis_roll\' or '
                            f'\'chassis_roll_deg\' in header {header}')
    tcol = header.index('t')
    ts: list[float] = []
    rolls: list[float] = []
    lines = [i + 1 for i, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith('#')]
    for line_no, row in zip(lines[1:], rows[1:]):
        vals = []
        for c, fname in ((tcol, 't'), (col, header[col])):
            try:
                v = float(row[c])
            except (IndexError, ValueError):
                got = row[c] if c < len(row) else '<missing>'
                raise ScenarioError(f'drive file {p}, line {line_no}: field {fname!r} = {got!r} '
                                    'is not a number') from None
            if not math.isfinite(v):
                raise ScenarioError(f'drive file {p}, line {line_no}: field {fname!r} = {v!r} '
                                    'is not finite')
            vals.append(v)
        if ts and vals[0] <= ts[-1]:
            raise ScenarioError(f'drive file {p}, line {line_no}: field \'t\' = {vals[0]!r} does '
                                f'not increase (previous {ts[-1]!r})')
        if abs(vals[1] * scale) > math.radians(30):
            raise ScenarioError(f'drive file {p}, line {line_no}: field {header[col]!r} = '
                                f'{vals[1]!r} outside +-30 deg')
        ts.append(vals[0])
        rolls.append(vals[1] * scale)
    if len(ts) < 2:
        raise ScenarioError(f'drive file {p}: needs at least two data lines')
    return tuple(t - ts[0] for t in ts), tuple(rolls)


def _rows(p: Path, what: str) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """(header, [(line number, fields)]) of a CSV with '#' comments and blank lines."""
    try:
        text = p.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f'{what} {p}: cannot read: {e}') from None
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith('#')]
    if not lines:
        raise ScenarioError(f'{what} {p}: empty')
    rows = list(csv.reader(line for _, line in lines))
    return ([h.strip() for h in rows[0]],
            [(no, row) for (no, _), row in zip(lines[1:], rows[1:])])


def _first_time(drive_path: str) -> float:
    """The first `t` of a drive file (its times are shifted to start at 0); 0 if unreadable
    (read_drive_file reports the problem)."""
    try:
        header, rows = _rows(Path(drive_path), 'drive file')
        return float(rows[0][1][header.index('t')])
    except (ScenarioError, ValueError, IndexError):
        return 0.0


def read_ground_file(path: str | Path, sensor_names: tuple[str, ...], t_shift: float = 0.0,
                     span: tuple[float, float] = (-math.inf, math.inf)
                     ) -> tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]:
    """The ground under the ultrasonic sensors beside a drive file (docs/terrain.md): CSV
    with a header `t` (s, the drive file's clock) and one column per sensor of the machine
    named as the sensor (L2, L1, ...; m, the ground height under it, + up, 0 = level with the
    wheels at rest); other columns are ignored. Times strictly increasing and covering the
    drive file (`span` after the shift by t_shift, its first time). Returns (times - t_shift,
    heights per sensor in sensor order)."""
    p = Path(path)
    header, rows = _rows(p, 'ground file')
    if 't' not in header:
        raise ScenarioError(f'ground file {p}, line 1: no field \'t\' in header {header}')
    missing = [n for n in sensor_names if n not in header]
    if missing:
        raise ScenarioError(f'ground file {p}, line 1: no field {missing[0]!r} in header {header} '
                            f'(want t and one column per sensor: {", ".join(sensor_names)})')
    cols = [('t', header.index('t'))] + [(n, header.index(n)) for n in sensor_names]
    data: list[list[float]] = []
    for line_no, row in rows:
        vals = []
        for fname, c in cols:
            try:
                v = float(row[c])
            except (IndexError, ValueError):
                got = row[c] if c < len(row) else '<missing>'
                raise ScenarioError(f'ground file {p}, line {line_no}: field {fname!r} = {got!r} '
                                    'is not a number') from None
            if not math.isfinite(v):
                raise ScenarioError(f'ground file {p}, line {line_no}: field {fname!r} = {v!r} '
                                    'is not finite')
            if fname != 't' and abs(v) > 5.0:
                raise ScenarioError(f'ground file {p}, line {line_no}: field {fname!r} = {v!r} '
                                    'outside +-5 m')
            vals.append(v)
        if data and vals[0] <= data[-1][0]:
            raise ScenarioError(f'ground file {p}, line {line_no}: field \'t\' = {vals[0]!r} does '
                                f'not increase (previous {data[-1][0]!r})')
        data.append(vals)
    if len(data) < 2:
        raise ScenarioError(f'ground file {p}: needs at least two data lines')
    t0, t1 = data[0][0] - t_shift, data[-1][0] - t_shift
    if t0 > span[0] + 1e-9 or t1 < span[1] - 1e-9:
        raise ScenarioError(f'ground file {p}: field \'t\' covers {data[0][0]:g} to '
                            f'{data[-1][0]:g} s, the drive file {span[0] + t_shift:g} to '
                            f'{span[1] + t_shift:g} s')
    return (tuple(r[0] - t_shift for r in data),
            tuple(tuple(r[j] for r in data) for j in range(1, len(cols))))


def load_scenario(name: str, machine: MachineParams,
                  scenarios_file: str | Path | None = None) -> Scenario:
    """The scenario called `name` for `machine` (see scenario_names()).

    Raises ScenarioError listing the known names for an unknown one, and naming the file,
    line/scenario and field for a malformed definition or drive file."""
    path, defs = _defs(Path(scenarios_file) if scenarios_file else None)
    if name.startswith('drive_file:'):
        spec = name[len('drive_file:'):]
        drive_path, _, ground_path = spec.partition(GROUND_FILE_SEP)
        t_first = _first_time(drive_path)
        drive = read_drive_file(drive_path)
        ground = None
        if ground_path:
            ground = read_ground_file(ground_path, machine.sensor_names, t_first,
                                      (0.0, drive[0][-1]))
        dur = drive[0][-1] + 0.1
        return _build(path, name, {'kind': 'drive_file', 'duration': dur,
                                   'metric_window': [0.0, dur],
                                   'boom_ground': 'surface' if ground else 'level'},
                      machine, {}, drive, ground)
    m = _SINE.match(name)
    if m:
        if 'sine' not in defs:
            raise ScenarioError(f'{path}: no \'sine\' template for {name!r}')
        amp, period = float(m.group(1)), float(m.group(2))
        if not (0 < amp <= 15 and 0.2 <= period <= 120):
            raise ScenarioError(f'scenario {name!r}: amplitude {amp:g} deg must be in (0, 15], '
                                f'period {period:g} s in [0.2, 120]')
        return _build(path, name, defs['sine'], machine,
                      {'amplitude_deg': amp, 'period': period})
    if name not in defs or name == 'sine':
        raise ScenarioError(f'unknown scenario {name!r}; known: {", ".join(scenario_names())}')
    return _build(path, name, defs[name], machine, {})
