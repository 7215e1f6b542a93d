"""The plants of a bracket on every machine: machine files written for the batch simulator.

A plant of the bracket is a machine file of the 30 m machine (`30m`, a file identified with
other weights, a one-factor variant). What it changes against `30m` is carried onto each
machine as a factor (a float: the machine's value times plant / 30m) or as the plant's value
(anything else), so `36m` with the stiff plant has 40x *its own* centring stiffness and
`30m_imu` rolls on its IMU with the same plant. Each such plant also gets an ensemble of
perturbed members (PERTURB: the identified values within their spread).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from boom_roll_sim.machine import MachineParams, config_dir, load_machine

REFERENCE = '30m'  # the machine the plants of the bracket are variants of

# Perturbed machine parameters (name, relative spread): the identified values +-8-30 %
PERTURB = (('mr_yield_fraction_0A', 0.2), ('mr_yield_fraction_2A', 0.08),
           ('suspension_friction', 0.3), ('friction_breakaway', 0.3),
           ('wing_flex_frequency', 0.25), ('wing_flex_damping_ratio', 0.3),
           ('damper_lever_arm', 0.2), ('gps_latency', 0.3), ('mr_time_constant', 0.3),
           ('centering_stiffness', 0.2))
_UNIT_CAP = {'mr_yield_fraction_0A': 0.99, 'mr_yield_fraction_2A': 0.99}
_UNITS = {f.name: f.metadata.get('unit', '-') for f in dataclasses.fields(MachineParams)}


@dataclass(frozen=True)
class PlantFile:
    """One simulated plant: machine name, bracket plant label, member ('nominal' or 'ensK')
    and the machine file; `nominal` the file of the member-less plant (what the estimator's
    constants are generated from)."""

    machine: str
    plant: str
    member: str
    path: str
    nominal: str


def plant_label(plant: str) -> str:
    """'30m_terrain' for a shipped name, 'k40' for docs/model_structure/machine_k40.yaml."""
    stem = Path(plant).stem if plant.endswith(('.yaml', '.yml')) else plant
    return stem[len('machine_'):] if stem.startswith('machine_') else stem


def _entry(name: str, value: Any, source: str) -> dict[str, Any]:
    if isinstance(value, tuple):
        value = list(value)
    return {'value': value, 'unit': _UNITS[name], 'source': source}


def _machine_doc(machine: str) -> tuple[str, dict[str, Any]]:
    """(the full machine file a shipped machine extends or is, the parameters it overrides)."""
    doc = yaml.safe_load((config_dir() / f'machine_{machine}.yaml').read_text(encoding='utf-8'))
    if doc.get('extends') is None:
        return machine, {}
    return str(doc['extends']), dict(doc['parameters'])


def carried(plant: str, machine: str) -> dict[str, Any]:
    """What `plant` changes against 30m, as machine-file entries for `machine`."""
    ref, p, m = load_machine(REFERENCE), load_machine(plant), load_machine(machine)
    out = {}
    for f in dataclasses.fields(MachineParams):
        pv, rv = getattr(p, f.name), getattr(ref, f.name)
        if f.name == 'name' or pv == rv:
            continue
        if isinstance(pv, float) and isinstance(rv, float) and rv != 0.0:
            value: Any = float(getattr(m, f.name)) * pv / rv
            how = f'x{pv / rv:.4g} of {machine}'
        else:
            value, how = pv, 'its value'
        out[f.name] = _entry(f.name, value, f'estimated (bracket plant {plant_label(plant)}: {how})')
    return out


def perturbation(m: MachineParams, member: int, rng: np.random.Generator) -> dict[str, Any]:
    """PERTURB's values of `m`, each drawn uniformly within its spread, as machine-file entries."""
    out = {}
    for name, spread in PERTURB:
        v = float(getattr(m, name)) * (1.0 + rng.uniform(-spread, spread))
        if name in _UNIT_CAP:
            v = min(v, _UNIT_CAP[name])
        if name == 'gps_latency':  # on the 0.01 s integration grid
            v = round(v / 0.01) * 0.01
        out[name] = _entry(name, v, f'estimated (ensemble member {member})')
    return out


def write_variant(tmp: Path, name: str, base: str, params: dict[str, Any]) -> str:
    """machine_<name>.yaml in `tmp`: `base` (a full shipped machine) with `params` over it."""
    path = tmp / f'machine_{name}.yaml'
    path.write_text(yaml.safe_dump({'name': name, 'extends': base, 'parameters': params}),
                    encoding='utf-8')
    return str(path)


def bracket_plants(tmp: Path, machines: list[str], plants: list[str], ensemble: int,
                   seed: int = 25) -> list[PlantFile]:
    """Every machine x plant, nominal and `ensemble` perturbed members (one generator per
    machine and plant: a plant's members do not change when another plant is added)."""
    out = []
    for mi, machine in enumerate(machines):
        base, own = _machine_doc(machine)
        for pi, plant in enumerate(plants):
            label = plant_label(plant)
            params = {**carried(plant, machine), **own}
            nominal = write_variant(tmp, f'{machine}-{label}', base, params)
            out.append(PlantFile(machine, label, 'nominal', nominal, nominal))
            rng = np.random.default_rng([seed, mi, pi])
            m = load_machine(nominal)
            for k in range(ensemble):
                path = write_variant(tmp, f'{machine}-{label}-ens{k}', base,
                                     {**params, **perturbation(m, k, rng)})
                out.append(PlantFile(machine, label, f'ens{k}', path, nominal))
    return out
