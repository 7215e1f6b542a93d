import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'boom_roll_sim'
here = os.path.dirname(os.path.abspath(__file__))
# The workspace keeps one config/ for all packages; each installs the files it reads.
config_files = sorted(
    os.path.relpath(path, here)
    for pattern in ('machine_*.yaml', 'scenarios.yaml', )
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
        'The 2D (roll plane) suspended-boom simulator: plant model, scenarios, terrain, sensors, '
        'batch runs and the sim node.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim = boom_roll_sim.node:main',
            'sim_batch = boom_roll_sim.batch_cli:main',
            'identify = boom_roll_sim.identify:main',
            'model_card = boom_roll_sim.model_card:main',
        ],
    },
)
