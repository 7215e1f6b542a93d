"""The pendulum estimator's plant constants from a machine file, and the presets that carry them.

`estimator_plant(machine)` gives the controller's `estimator_*` model constants from the
plant's own quantities (`Plant`: the rigid boom's inertia and first moment, the pivot
coupling, the wing flex modal masses) and the machine's suspension, friction, damper and stop
values; `wing_trigger(machine)` the wing trigger's current and hold from the boom's inertia and
the damper lever arm. `estimated_preset(machine)` is the text of
`controller_estimated_<machine>.yaml`: the estimated preset (controller_estimated.yaml) with the
machine's constants, chassis latency and wing trigger.

    python -m boom_roll_sim.estimator_plant --out src/boom_roll_controller/config   # regenerate
    python -m boom_roll_sim.estimator_plant --check src/boom_roll_controller/config # exit 1 if stale
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from boom_roll_common.damper import current_to_rate, rate_to_current
from boom_roll_controller.errors import ControllerError
from boom_roll_controller.params import load_params_file, params_yaml
from boom_roll_controller.presets import config_file

from .errors import SimError
from .machine import MachineParams, config_dir, load_machine
from .model import GRAVITY, Plant

BASE_PRESET = 'controller_estimated.yaml'
# The study's wing trigger (1 A, hold 0.5 s) on its 30 m machine: the reference the other
# machines' wing triggers are scaled from.
WING_REFERENCE = ('30m', 1.0, 0.5)  # machine, A, s
MAX_CURRENT = 2.0  # A, the dampers' largest


def estimator_plant(machine: MachineParams | str | Path) -> dict[str, float]:
    """The estimator's model constants (ControllerParams names, SI) for a machine (its
    parameters, name or file), with the wings level and the roll stops fitted."""
    m = machine if isinstance(machine, MachineParams) else load_machine(machine)
    plant = Plant(m, scalar=True)
    # wings level: the inertia the plant's rhs uses, I0 + 2 m_w l (h_uL + h_uR), h_u = y_h
    inertia = plant.I0 + 4.0 * plant.mwl * m.hinge_lateral
    # the modal masses sit at y_h + wing_flex_point from the pivot, one per wing
    flex_arm = m.hinge_lateral + plant.lq
    linear_damper = m.mr_model == 'linear'
    return {
        'estimator_boom_inertia': inertia,
        'estimator_pivot_coupling': plant.mb * m.pivot_height * plant.sGz0,
        'estimator_gravity_stiffness': -plant.mb * GRAVITY * plant.sGz0,
        'estimator_flex_inertia': 2.0 * plant.mq * flex_arm * flex_arm,
        'estimator_flex_frequency': m.wing_flex_frequency,
        'estimator_flex_damping_ratio': m.wing_flex_damping_ratio,
        'estimator_centering_stiffness': m.centering_stiffness,
        'estimator_suspension_damping': m.suspension_damping,
        'estimator_friction': m.suspension_friction,
        'estimator_friction_breakaway': m.friction_breakaway,
        'estimator_bristle_stiffness': m.bristle_stiffness,
        'estimator_bristle_damping': m.bristle_damping,
        'estimator_stribeck_velocity': m.stribeck_velocity,
        'estimator_damper_lever_arm': m.damper_lever_arm,
        'estimator_yield_fraction_0A': 0.0 if linear_damper else m.mr_yield_fraction_0A,
        'estimator_yield_fraction_2A': 0.0 if linear_damper else m.mr_yield_fraction_2A,
        'estimator_preyield_displacement': m.mr_preyield_displacement,
        'estimator_coil_time_constant': m.mr_time_constant,
        'estimator_stop_angle': m.roll_stop_angle,
        'estimator_stop_stiffness': m.roll_stop_stiffness,
        'estimator_stop_damping': m.roll_stop_damping,
    }


def chassis_latency(machine: MachineParams | str | Path) -> float:
    """s, the age of the chassis roll the estimator is told: the GPS latency, or the IMU's
    where the machine rolls on an IMU."""
    m = machine if isinstance(machine, MachineParams) else load_machine(machine)
    return m.imu_latency if m.imu_enabled else m.gps_latency


def wing_trigger(machine: MachineParams | str | Path) -> dict[str, float]:
    """The wing trigger's current (A) and hold (s) for a machine: the damper rate that gives
    the boom's relative roll the decay rate c r^2 / J (c the damping rate, r the damper lever
    arm, J the boom's inertia) of the study's trigger on its 30 m machine, at most 2 A; where
    2 A falls short, the hold is lengthened by the same factor (the same c r^2 / J x hold, the
    impulse per inertia the damper gives after the wings stop)."""
    m = machine if isinstance(machine, MachineParams) else load_machine(machine)
    ref_name, ref_current, ref_hold = WING_REFERENCE
    ref = estimator_plant(ref_name)
    decay = (current_to_rate(ref_current) * ref['estimator_damper_lever_arm'] ** 2
             / ref['estimator_boom_inertia'])  # 1/s
    want = decay * estimator_plant(m)['estimator_boom_inertia'] / m.damper_lever_arm ** 2
    got = min(want, current_to_rate(MAX_CURRENT))
    return {'wing_triggered_current': round(rate_to_current(got), 3),
            'wing_hold_time': round(ref_hold * want / got, 2)}


def machine_names() -> list[str]:
    """The shipped machines (config/machine_<name>.yaml)."""
    return sorted(f.stem[len('machine_'):] for f in config_dir().glob('machine_*.yaml'))


def estimated_preset(machine: str) -> str:
    """The text of controller_estimated_<machine>.yaml (see the module docstring)."""
    constants = {**estimator_plant(machine), 'estimator_latency': chassis_latency(machine),
                 **wing_trigger(machine)}
    params = load_params_file(config_file(BASE_PRESET)).replace(**constants)
    header = [f'# Style estimated on machine {machine}: {BASE_PRESET} with the estimator\'s plant '
              f'constants and wing trigger of machine_{machine}.yaml',
              '# (boom_roll_sim.estimator_plant). Generated: do not edit; regenerate with',
              '#   python -m boom_roll_sim.estimator_plant --out src/boom_roll_controller/config']
    return '\n'.join(header) + '\n' + params_yaml(params, always=tuple(constants))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='estimator_plant', description=__doc__.split('\n\n')[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument('--out', type=Path, help='write controller_estimated_<machine>.yaml here')
    group.add_argument('--check', type=Path, help='compare the files here; exit 1 if one differs')
    a = ap.parse_args(argv)
    stale = []
    try:
        for name in machine_names():
            text = estimated_preset(name)
            path = (a.out or a.check) / f'controller_estimated_{name}.yaml'
            if a.out:
                path.write_text(text, encoding='utf-8')
                print(f'estimator_plant: wrote {path}')
            elif not path.is_file() or path.read_text(encoding='utf-8') != text:
                stale.append(str(path))
    except (SimError, ControllerError, OSError) as e:
        print(f'estimator_plant: {e}', file=sys.stderr)
        return 2
    if stale:
        print(f'estimator_plant: differ from their machine files: {", ".join(stale)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
