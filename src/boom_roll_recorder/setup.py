
from setuptools import find_packages, setup

package_name = 'boom_roll_recorder'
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
        'A rosbag2 recorder in Python (rosbags): writer with a disk reserve, crash recovery, a '
        'typestore of the installed interfaces, the record node and CLI.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'record = boom_roll_recorder.cli:main',
        ],
    },
)
