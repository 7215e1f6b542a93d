
from setuptools import find_packages, setup

package_name = 'boom_roll_common'
config_files: list = []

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
    extras_require={'test': ['pytest']},
    zip_safe=False,
    maintainer='boom_roll developers',
    maintainer_email='boom-roll@example.com',
    description=(
        'The contract every boom_roll package shares: sample types, the MR damper table, message '
        'and stamp conversions, config lookup, the program lifecycle and the lock-step driver.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
        ],
    },
)
