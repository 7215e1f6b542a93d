import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'boom_roll_bringup'
here = os.path.dirname(os.path.abspath(__file__))
# The package installs its own config/ (the workspace's config/ is symlinks into the packages).
# A copy without it would build into a package that fails at run time: stop here instead.
config_files = sorted(glob('config/*', root_dir=here))
if not config_files:
    raise SystemExit(f'{package_name}: {here}/config is missing or empty; its files go to share/{package_name}/config')

setup(
    name=package_name,
    version='0.2.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', config_files),
        ('share/' + package_name + '/systemd', sorted(glob('systemd/*', root_dir=here))),
    ],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=False,
    maintainer='boom_roll developers',
    maintainer_email='boom-roll@example.com',
    description=(
        'The compositions a user runs: vehicle (bridge + controller + recorder) and bench '
        '(simulator + controller + recorder, optionally through CAN), on plain rclpy executors.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'vehicle = boom_roll_bringup.vehicle:main',
            'bench = boom_roll_bringup.bench_cli:main',
            'tf_broadcaster = boom_roll_bringup.tf_broadcaster:main',
            'urdf = boom_roll_bringup.urdf_cli:main',
        ],
    },
)
