"""The machine's frames from its geometry: the static transforms, the boom's roll, the URDF."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from boom_roll_sim.errors import SimError
from boom_roll_sim.frames import (
    Mounting,
    Transform,
    boom_transform,
    quaternion,
    static_transforms,
    urdf,
)
from boom_roll_sim.machine import load_machine


def rotate(q: tuple[float, float, float, float], v: tuple[float, float, float]) -> np.ndarray:
    x, y, z, w = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return r @ np.asarray(v)


@pytest.fixture(scope='module')
def machine():
    return load_machine('30m')


def test_the_tree_is_base_pivot_sensors_and_imu_from_the_machine_file(machine) -> None:
    by_child = {t.child: t for t in static_transforms(machine)}
    assert set(by_child) == {'boom_pivot', 'imu_link', *(f'{n}_link' for n in machine.sensor_names)}
    assert by_child['boom_pivot'] == Transform('base_link', 'boom_pivot', (0.0, 0.0, machine.pivot_height))
    for name, y in zip(machine.sensor_names, machine.sensor_positions, strict=True):
        sensor = by_child[f'{name}_link']
        assert sensor.parent == 'boom_link'
        assert sensor.translation == (0.0, y, -machine.hinge_below_pivot)
        # a Range's x axis is its beam: it points at the ground
        np.testing.assert_allclose(rotate(sensor.rotation, (1.0, 0.0, 0.0)), (0.0, 0.0, -1.0), atol=1e-12)
    assert by_child['imu_link'] == Transform('base_link', 'imu_link', (0.0, 0.0, 0.0))


def test_a_positive_boom_roll_lowers_the_right_side(machine) -> None:
    t = boom_transform(0.1)
    assert (t.parent, t.child) == ('boom_pivot', 'boom_link')
    right = rotate(t.rotation, (0.0, -10.0, 0.0))  # 10 m to the right (y < 0)
    assert right[2] == pytest.approx(-10.0 * math.sin(0.1))
    with pytest.raises(SimError, match=r'boom roll nan: must be a finite angle'):
        boom_transform(math.nan)


def test_the_imu_mounting_is_its_transform(machine) -> None:
    imu = static_transforms(machine, Mounting((0.5, 0.0, 1.8), (0.0, 0.0, math.pi)))[-1]
    assert imu.translation == (0.5, 0.0, 1.8)
    np.testing.assert_allclose(rotate(imu.rotation, (1.0, 0.0, 0.0)), (-1.0, 0.0, 0.0), atol=1e-12)
    with pytest.raises(SimError, match=r'mounting rpy = \[0.0, nan, 0.0\]: must be 3 finite numbers'):
        Mounting(rpy=(0.0, math.nan, 0.0))


def test_quaternions_are_unit_and_rpy_ordered() -> None:
    q = quaternion(0.3, -0.2, 1.1)
    assert math.fsum(c * c for c in q) == pytest.approx(1.0)
    # fixed-axis roll then pitch then yaw: R = Rz(yaw) Ry(pitch) Rx(roll)
    c, s = math.cos, math.sin
    rx = np.array([[1, 0, 0], [0, c(0.3), -s(0.3)], [0, s(0.3), c(0.3)]])
    ry = np.array([[c(-0.2), 0, s(-0.2)], [0, 1, 0], [-s(-0.2), 0, c(-0.2)]])
    rz = np.array([[c(1.1), -s(1.1), 0], [s(1.1), c(1.1), 0], [0, 0, 1]])
    np.testing.assert_allclose(rotate(q, (0.3, 0.5, 0.7)), rz @ ry @ rx @ np.array([0.3, 0.5, 0.7]), atol=1e-12)


def test_the_urdf_holds_the_same_tree_with_the_roll_stops_as_limits(machine) -> None:
    robot = ET.fromstring(urdf(machine))
    links = {link.get('name') for link in robot.iter('link')}
    assert links == {'base_link', 'boom_pivot', 'boom_link', 'imu_link', *(f'{n}_link' for n in machine.sensor_names)}
    joints = {j.get('name'): j for j in robot.iter('joint')}
    roll = joints['boom_roll']
    assert roll.get('type') == 'revolute' and roll.find('axis').get('xyz') == '1 0 0'
    assert float(roll.find('limit').get('upper')) == pytest.approx(machine.roll_stop_angle, rel=1e-5)
    r2 = joints['R2_joint']
    assert (r2.find('parent').get('link'), r2.find('child').get('link')) == ('boom_link', 'R2_link')
    y = float(r2.find('origin').get('xyz').split()[1])
    assert y == pytest.approx(dict(zip(machine.sensor_names, machine.sensor_positions, strict=True))['R2'])
    assert {j.get('type') for name, j in joints.items() if name != 'boom_roll'} == {'fixed'}
