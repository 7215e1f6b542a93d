import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'boom_roll_bringup'
here = os.path.dirname(os.path.abspath(__file__))
# The workspace keeps one config/ for all packages; each installs the files it reads.
config_files = sorted(
    os.path.relpath(path, here)
    for pattern in ('fastdds_localhost.xml', )
    for path in glob(os.path.join(here, '..', '..', 'config', pattern))
)

setup(
    name=package_name,
    version='0.2.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ] + ([('share/' + package_name + '/config', config_files)] if config_files else []),
    install_requires=['setuptools'],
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
        ],
    },
)
