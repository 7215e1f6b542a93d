"""The machine's coordinate frames from its geometry: the transforms of its TF tree and a URDF.

REP 103 axes (x forward, y left, z up), REP 105 names:

    base_link          the chassis at its roll axis O (axle height, between the wheels)
    └ boom_pivot       the boom suspension's effective pivot P, pivot_height above O
      └ boom_link      the boom, rolled by its roll relative to the chassis (the pot's angle;
        │              the one moving joint, `boom_roll`)
        └ <name>_link  each ultrasonic sensor on the boom beam line (hinge_below_pivot under
                       P, lateral position from sensor_positions), x pointing down at the
                       ground as a sensor_msgs/Range's x axis points along its beam
    └ imu_link         the chassis IMU at its mounting (given: the machine file has none)

The study's model is a rear view: it has no fore-aft geometry, so every x offset is 0, and
the sensors sit where they are with the wings at rest (a raised wing carries its outer
sensors up; the transforms do not follow it). No rclpy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from boom_roll_sim.errors import SimError
from boom_roll_sim.machine import MachineParams

BASE_FRAME = 'base_link'
PIVOT_FRAME = 'boom_pivot'
BOOM_FRAME = 'boom_link'
IMU_FRAME = 'imu_link'
BOOM_JOINT = 'boom_roll'
Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # x, y, z, w
LOOKING_DOWN: Vector = (0.0, math.pi / 2, 0.0)  # roll, pitch, yaw (rad): a sensor's x axis to -z


@dataclass(frozen=True)
class Transform:
    """`child` in `parent`: translation (m) and rotation (quaternion x, y, z, w)."""

    parent: str
    child: str
    translation: Vector
    rotation: Quaternion = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Mounting:
    """Where a sensor sits in its parent frame: position (m) and roll, pitch, yaw (rad)."""

    xyz: Vector = (0.0, 0.0, 0.0)
    rpy: Vector = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name, value in (('xyz', self.xyz), ('rpy', self.rpy)):
            if len(value) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value):
                raise SimError(f'mounting {name} = {list(value)!r}: must be 3 finite numbers')


def quaternion(roll: float, pitch: float, yaw: float) -> Quaternion:
    """The rotation of fixed-axis roll (x), then pitch (y), then yaw (z), as ROS/URDF rpy."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def sensor_frame(name: str) -> str:
    """The frame of ultrasonic sensor `name` (the Range messages' header.frame_id)."""
    return f'{name}_link'


def static_transforms(machine: MachineParams, imu: Mounting | None = None) -> list[Transform]:
    """Every transform of the tree that does not move: parents before children."""
    imu = imu or Mounting()
    beam = -machine.hinge_below_pivot
    down = quaternion(*LOOKING_DOWN)
    return [Transform(BASE_FRAME, PIVOT_FRAME, (0.0, 0.0, machine.pivot_height)),
            *(Transform(BOOM_FRAME, sensor_frame(name), (0.0, float(y), beam), down)
              for name, y in zip(machine.sensor_names, machine.sensor_positions, strict=True)),
            Transform(BASE_FRAME, IMU_FRAME, imu.xyz, quaternion(*imu.rpy))]


def boom_transform(relative_roll: float) -> Transform:
    """boom_link in boom_pivot for the boom's roll relative to the chassis (rad; positive
    lowers the right side, REP 103)."""
    if not math.isfinite(relative_roll):
        raise SimError(f'boom roll {relative_roll!r}: must be a finite angle (rad)')
    return Transform(PIVOT_FRAME, BOOM_FRAME, (0.0, 0.0, 0.0), quaternion(relative_roll, 0.0, 0.0))


def urdf(machine: MachineParams, imu: Mounting | None = None) -> str:
    """A URDF of the tree for RViz and Foxglove: fixed joints for the static transforms, the
    revolute `boom_roll` joint (limits: the roll stops), boxes for chassis and boom."""
    imu = imu or Mounting()
    span = 2.0 * (machine.hinge_lateral + machine.wing_length)
    links = [_link(BASE_FRAME, (machine.wheelbase, machine.track_width, 0.4)), _link(PIVOT_FRAME),
             _link(BOOM_FRAME, (0.3, span, 0.2), (0.0, 0.0, -machine.hinge_below_pivot)),
             *(_link(sensor_frame(name)) for name in machine.sensor_names), _link(IMU_FRAME)]
    joints = [_joint('boom_pivot_joint', BASE_FRAME, PIVOT_FRAME, (0.0, 0.0, machine.pivot_height)),
              _joint(BOOM_JOINT, PIVOT_FRAME, BOOM_FRAME, (0.0, 0.0, 0.0), limit=machine.roll_stop_angle),
              *(_joint(f'{name}_joint', BOOM_FRAME, sensor_frame(name),
                       (0.0, float(y), -machine.hinge_below_pivot), LOOKING_DOWN)
                for name, y in zip(machine.sensor_names, machine.sensor_positions, strict=True)),
              _joint('imu_joint', BASE_FRAME, IMU_FRAME, imu.xyz, imu.rpy)]
    body = '\n'.join(links + joints)
    return (f'<?xml version="1.0"?>\n<!-- generated from machine {machine.name} by boom_roll_sim.frames -->\n'
            f'<robot name={quoteattr("sprayer_" + machine.name)}>\n{body}\n</robot>\n')


def _xyz(values: Vector) -> str:
    return ' '.join(f'{v:.6g}' for v in values)


def _link(name: str, box: Vector | None = None, offset: Vector = (0.0, 0.0, 0.0)) -> str:
    if box is None:
        return f'  <link name={quoteattr(name)}/>'
    return (f'  <link name={quoteattr(name)}>\n    <visual>\n      <origin xyz="{_xyz(offset)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{_xyz(box)}"/></geometry>\n    </visual>\n  </link>')


def _joint(name: str, parent: str, child: str, xyz: Vector, rpy: Vector = (0.0, 0.0, 0.0),
           limit: float | None = None) -> str:
    kind = 'fixed' if limit is None else 'revolute'
    extra = '' if limit is None else (
        f'\n    <axis xyz="1 0 0"/>\n    <limit lower="{-limit:.6g}" upper="{limit:.6g}" effort="0" velocity="0"/>')
    return (f'  <joint name={quoteattr(name)} type="{kind}">\n    <parent link={quoteattr(parent)}/>\n'
            f'    <child link={quoteattr(child)}/>\n    <origin xyz="{_xyz(xyz)}" rpy="{_xyz(rpy)}"/>{extra}\n'
            '  </joint>')
