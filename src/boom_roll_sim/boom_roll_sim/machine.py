"""Machine parameters (config/machine_<name>.yaml): one frozen dataclass, every value with its
unit checked against the spec and its source (measured / estimated / calibrated) kept."""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from boom_roll_common.config_files import ConfigNotFoundError, config_file

from .errors import MachineError

SOURCES = ('measured', 'estimated', 'calibrated', 'derived', 'identified')
# parameters that name a model variant (value: one of these strings)
CHOICES = {
    'mr_model': ('linear', 'bingham', 'bouc_wen'),
    'friction_model': ('tanh', 'lugre'),
}


def config_dir() -> Path:
    """The directory with machine_*.yaml and scenarios.yaml (boom_roll_common.config_files)."""
    try:
        return config_file('boom_roll_sim', 'machine_30m.yaml').parent
    except ConfigNotFoundError as error:
        raise MachineError(str(error)) from error


def _p(unit: str, lo: float = -math.inf, hi: float = math.inf) -> Any:
    return field(metadata={'unit': unit, 'min': lo, 'max': hi})


@dataclass(frozen=True)
class MachineParams:
    """Rear-view model parameters, SI units (see docs/model.md for the coordinates).

    Lateral positions y are left positive; heights up. The boom frame has its origin at the
    effective suspension pivot P on the chassis center frame."""

    name: str = field(metadata={'unit': '-'})
    # chassis
    track_width: float = _p('m', 0.5, 10)
    wheelbase: float = _p('m', 0.5, 10)
    roll_axis_height: float = _p('m', 0.0, 3)
    chassis_mass: float = _p('kg', 100, 1e5)
    chassis_roll_inertia: float = _p('kg*m^2', 10, 1e6)
    chassis_cg_height: float = _p('m', -2, 5)
    wheel_stiffness: float = _p('N/m', 1e3, 1e8)
    wheel_damping: float = _p('N*s/m', 0, 1e7)
    travel_speed_default: float = _p('m/s', 0, 20)
    # boom suspension
    pivot_height: float = _p('m', 0, 5)
    center_mass: float = _p('kg', 1, 1e5)
    center_cg_below_pivot: float = _p('m', -3, 5)
    center_inertia: float = _p('kg*m^2', 0, 1e6)
    centering_stiffness: float = _p('N*m/rad', 0, 1e8)
    # preloaded centring springs: off centre they push back with at least the preload
    centering_preload: float = _p('N*m', 0, 1e6)
    centering_preload_play: float = _p('rad', 1e-5, 0.1)
    suspension_damping: float = _p('N*m*s/rad', 0, 1e8)
    suspension_friction: float = _p('N*m', 0, 1e6)
    friction_velocity: float = _p('rad/s', 1e-4, 1.0)
    damper_lever_arm: float = _p('m', 0.05, 5)
    mr_time_constant: float = _p('s', 0, 1)
    # MR damper as a nonlinear device (docs/model.md, MR damper); linear = the table rate
    mr_model: str = field(metadata={'unit': '-'})
    mr_reference_velocity: float = _p('m/s', 1e-3, 1.0)
    mr_yield_fraction_0A: float = _p('-', 0.0, 1.0)
    mr_yield_fraction_2A: float = _p('-', 0.0, 1.0)
    mr_smoothing_velocity: float = _p('m/s', 1e-5, 0.1)
    mr_preyield_displacement: float = _p('m', 1e-6, 0.05)
    # suspension friction: tanh Coulomb (suspension_friction, friction_velocity) or LuGre
    friction_model: str = field(metadata={'unit': '-'})
    friction_breakaway: float = _p('N*m', 0, 1e6)
    stribeck_velocity: float = _p('rad/s', 1e-5, 1.0)
    bristle_stiffness: float = _p('N*m/rad', 1e3, 1e9)
    bristle_damping: float = _p('N*m*s/rad', 0, 1e7)
    relaxation_rate_max: float = _p('1/s', 1.0, 1e4)
    roll_stop_angle: float = _p('rad', 0.001, 0.5)
    roll_stop_stiffness: float = _p('N*m/rad', 0, 1e10)
    roll_stop_damping: float = _p('N*m*s/rad', 0, 1e9)
    # wings
    hinge_lateral: float = _p('m', 0, 10)
    hinge_below_pivot: float = _p('m', -3, 5)
    wing_mass: float = _p('kg', 1, 1e4)
    wing_cg_from_hinge: float = _p('m', 0, 20)
    wing_inertia: float = _p('kg*m^2', 0, 1e6)
    wing_length: float = _p('m', 0.1, 30)
    cylinder_lever_arm: float = _p('m/rad', 0.05, 5)
    cylinder_max_speed: float = _p('m/s', 0.001, 1)
    cylinder_time_constant: float = _p('s', 0.001, 2)
    cylinder_stroke: float = _p('m', 0.01, 2)
    cylinder_rest_extension: float = _p('m', 0, 2)
    # wing flex: first vertical bending mode of each wing, a modal mass on a spring/damper
    wing_flex_enabled: bool = field(metadata={'unit': '-'})
    wing_flex_frequency: float = _p('Hz', 0.1, 50)
    wing_flex_damping_ratio: float = _p('-', 0.0, 1.0)
    wing_flex_modal_mass: float = _p('kg', 0.1, 1e4)
    wing_flex_point: float = _p('m', 0.1, 30)
    # the cab's own roll on its mounts (what the roof GPS reads on top of the chassis roll)
    cab_enabled: bool = field(metadata={'unit': '-'})
    cab_roll_frequency: float = _p('Hz', 0.2, 20)
    cab_damping_ratio: float = _p('-', 0.0, 2.0)
    cab_inertia_ratio: float = _p('-', 0.0, 10)
    cab_gravity_rate: float = _p('1/s^2', 0.0, 100)
    # sensors
    sensor_names: tuple[str, ...] = field(metadata={'unit': '-'})
    sensor_positions: tuple[float, ...] = field(metadata={'unit': 'm'})
    target_height: float = _p('m', 0.1, 5)
    ultrasonic_rate: float = _p('Hz', 1, 1000)
    ultrasonic_latency: float = _p('s', 0, 1)
    ultrasonic_noise: float = _p('m', 0, 1)
    ultrasonic_min_range: float = _p('m', 0, 5)
    ultrasonic_max_range: float = _p('m', 0.1, 20)
    gps_rate: float = _p('Hz', 1, 1000)
    gps_latency: float = _p('s', 0, 2)
    gps_roll_noise: float = _p('rad', 0, 0.1)
    imu_enabled: bool = field(metadata={'unit': '-'})
    imu_rate: float = _p('Hz', 1, 1000)
    imu_latency: float = _p('s', 0, 1)
    imu_roll_noise: float = _p('rad', 0, 0.1)
    imu_rate_noise: float = _p('rad/s', 0, 1)
    pot_rate: float = _p('Hz', 1, 1000)
    pot_roll_noise: float = _p('rad', 0, 0.1)
    pot_extension_noise: float = _p('m', 0, 0.1)
    pot_rates_differenced: bool = field(metadata={'unit': '-'})
    # automatic boom height control (production)
    height_control_deadband: float = _p('m', 0, 2)
    height_control_gain: float = _p('1/s', 0, 100)

    @property
    def boom_mass(self) -> float:
        """kg, center section + both wings."""
        return self.center_mass + 2.0 * self.wing_mass

    @property
    def n_sensors(self) -> int:
        return len(self.sensor_names)

    def replace(self, **changes: Any) -> MachineParams:
        """A copy with `changes` applied (calibration studies, tests)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise MachineError(f'unknown machine parameter(s) {sorted(unknown)}')
        values.update(changes)
        for name, allowed in CHOICES.items():
            if values[name] not in allowed:
                raise MachineError(f'{name} = {values[name]!r} must be one of {allowed}')
        return MachineParams(**values)


_SPECS = {f.name: f for f in fields(MachineParams)}


def _check(path: str, name: str, entry: Any) -> Any:
    spec = _SPECS[name]
    if not isinstance(entry, dict) or 'value' not in entry:
        raise MachineError(f'{path}: parameter {name!r} must be a mapping with value, unit, source; '
                           f'got {entry!r}')
    unit, source = entry.get('unit'), str(entry.get('source', ''))
    if unit != spec.metadata['unit']:
        raise MachineError(f'{path}: parameter {name!r} has unit {unit!r}, expected '
                           f'{spec.metadata["unit"]!r}')
    if source.split(' ')[0].rstrip(':,;') not in SOURCES:
        raise MachineError(f'{path}: parameter {name!r} source {source!r} must start with one of '
                           f'{", ".join(SOURCES)}')
    value = entry['value']
    if name == 'sensor_names':
        if not (isinstance(value, list) and value and all(isinstance(v, str) for v in value)):
            raise MachineError(f'{path}: parameter {name!r} = {value!r} must be a list of names')
        return tuple(value)
    if name == 'sensor_positions':
        if not (isinstance(value, list) and all(isinstance(v, (int, float)) for v in value)):
            raise MachineError(f'{path}: parameter {name!r} = {value!r} must be a list of numbers (m)')
        return tuple(float(v) for v in value)
    if name in CHOICES:
        if value not in CHOICES[name]:
            raise MachineError(f'{path}: parameter {name!r} = {value!r} must be one of '
                               f'{", ".join(CHOICES[name])}')
        return value
    if spec.type in (bool, 'bool'):
        if not isinstance(value, bool):
            raise MachineError(f'{path}: parameter {name!r} = {value!r} must be true or false')
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MachineError(f'{path}: parameter {name!r} = {value!r} must be a number')
    lo, hi = spec.metadata['min'], spec.metadata['max']
    if not (math.isfinite(value) and lo <= value <= hi):
        raise MachineError(f'{path}: parameter {name!r} = {value!r} {unit} out of range '
                           f'[{lo:g}, {hi:g}]')
    return float(value)


def _machine_path(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.is_file():
        return p
    path = config_dir() / f'machine_{name_or_path}.yaml'
    if not path.is_file():
        known = sorted(f.stem[len('machine_'):] for f in config_dir().glob('machine_*.yaml'))
        raise MachineError(f'unknown machine {str(name_or_path)!r}: no {path}; known: {known}')
    return path


_DOCS: dict[str, Any] = {}
_DOCS_MAX = 256


def _parsed(text: str) -> Any:
    """yaml.safe_load(text), a copy of it: a sweep loads the same machine files hundreds of
    times (its groups, its workers), and parsing them is most of a load."""
    if text not in _DOCS:
        if len(_DOCS) >= _DOCS_MAX:
            _DOCS.clear()
        _DOCS[text] = yaml.safe_load(text)
    return copy.deepcopy(_DOCS[text])


def _read_doc(path: Path) -> dict[str, Any]:
    try:
        doc = _parsed(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise MachineError(f'{path}: cannot read machine file: {e}') from None
    if not isinstance(doc, dict) or not isinstance(doc.get('parameters'), dict):
        raise MachineError(f'{path}: expected a mapping with a "parameters" mapping')
    return doc


def _extended(path: Path, base: Any, params: dict[str, Any]) -> dict[str, Any]:
    """A variant's parameters over those of the machine it `extends`."""
    # a variant (say the same machine with the optional IMU) names its base machine and
    # gives only the values it changes, each with its own unit and source
    if not isinstance(base, str) or Path(base).name != base or base == path.stem[len('machine_'):]:
        raise MachineError(f'{path}: field \'extends\' = {base!r} must name another machine '
                           f'(config/machine_<name>.yaml)')
    base_path = path.parent / f'machine_{base}.yaml'
    if not base_path.is_file():
        base_path = config_dir() / f'machine_{base}.yaml'
    try:
        base_doc = _parsed(base_path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise MachineError(f'{path}: field \'extends\' = {base!r}: cannot read {base_path}: '
                           f'{e}') from None
    if not isinstance(base_doc, dict) or not isinstance(base_doc.get('parameters'), dict) \
            or 'extends' in base_doc:
        raise MachineError(f'{path}: field \'extends\' = {base!r}: {base_path} must be a full '
                           'machine file (with "parameters", not itself a variant)')
    unknown = set(params) - set(_SPECS)
    if unknown:
        raise MachineError(f'{path}: unknown parameter(s) {sorted(unknown)}')
    return {**base_doc['parameters'], **params}


def load_machine(name_or_path: str | Path = '30m') -> MachineParams:
    """Machine parameters by name ('30m', '36m', '30m_imu': config/machine_<name>.yaml) or
    file path. A file with `extends: <name>` takes that machine's parameters and overrides the
    ones it lists.

    Raises MachineError naming the file and the parameter on any missing or bad value."""
    path = _machine_path(name_or_path)
    doc = _read_doc(path)
    params = dict(doc['parameters'])
    if doc.get('extends') is not None:
        params = _extended(path, doc['extends'], params)
    values: dict[str, Any] = {'name': str(doc.get('name', path.stem))}
    for name in _SPECS:
        if name == 'name':
            continue
        if name not in params:
            raise MachineError(f'{path}: missing parameter {name!r}')
        values[name] = _check(str(path), name, params[name])
    unknown = set(params) - set(_SPECS)
    if unknown:
        raise MachineError(f'{path}: unknown parameter(s) {sorted(unknown)}')
    m = MachineParams(**values)
    if len(m.sensor_names) != len(m.sensor_positions):
        raise MachineError(f'{path}: sensor_names has {len(m.sensor_names)} entries but '
                           f'sensor_positions {len(m.sensor_positions)}')
    if m.ultrasonic_min_range >= m.ultrasonic_max_range:
        raise MachineError(f'{path}: ultrasonic_min_range must be below ultrasonic_max_range')
    return m
