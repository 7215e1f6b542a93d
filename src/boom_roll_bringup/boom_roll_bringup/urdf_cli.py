"""`urdf`: the URDF of a machine file (boom_roll_sim.frames), for RViz and Foxglove.

    ros2 run boom_roll_bringup urdf --machine 30m_imu -o sprayer.urdf

The same text `tf_broadcaster` publishes on robot_description. No rclpy here.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from boom_roll_sim.errors import SimError
from boom_roll_sim.frames import Mounting, urdf
from boom_roll_sim.machine import load_machine


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='urdf', description='Write the URDF of a machine file: '
                                     'base_link, boom_pivot, boom_link (revolute joint boom_roll), '
                                     '<sensor>_link, imu_link.')
    parser.add_argument('--machine', default='30m', help='30m (default), 30m_imu, 36m or a machine YAML')
    parser.add_argument('--imu-xyz', type=float, nargs=3, default=[0.0, 0.0, 0.0], metavar=('X', 'Y', 'Z'),
                        help='m, the IMU in base_link (default 0 0 0)')
    parser.add_argument('--imu-rpy', type=float, nargs=3, default=[0.0, 0.0, 0.0], metavar=('R', 'P', 'Y'),
                        help='rad, the IMU\'s mounting in base_link (default 0 0 0)')
    parser.add_argument('-o', '--out', type=Path, help='write here instead of stdout')
    return parser


def main(args: Sequence[str] | None = None) -> int:
    opts = build_parser().parse_args(sys.argv[1:] if args is None else args)
    try:  # a machine file refused names itself; an --out that cannot be written, its path
        text = urdf(load_machine(opts.machine), Mounting(tuple(opts.imu_xyz), tuple(opts.imu_rpy)))
        if opts.out is not None:
            opts.out.write_text(text, encoding='utf-8')
    except (SimError, OSError) as error:
        print(f'urdf: {error}', file=sys.stderr)
        return 2
    if opts.out is None:
        sys.stdout.write(text)
    return 0

if __name__ == '__main__':
    sys.exit(main())
