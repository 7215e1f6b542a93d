
from setuptools import find_packages, setup

package_name = 'boom_roll_study'
config_files: list = []

setup(
    name=package_name,
    version='0.2.0',
    packages=find_packages(exclude=['test']),
    # The experiments' fixed text (experiments.common.text) is package data, so a copy of this
    # package alone still has it; the workspace's docs/experiments.md is a symlink to it.
    package_data={package_name: ['py.typed', 'experiments/experiments.md']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ] + ([('share/' + package_name + '/config', config_files)] if config_files else []),
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},
    zip_safe=False,
    maintainer='boom_roll developers',
    maintainer_email='boom-roll@example.com',
    description=("The study's tools: bag reports with statistics and plots, the simulation "
                 'experiments, tuning, model validation and the stationary wing-raise test.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'report = boom_roll_study.report.cli:main',
            'stationary-test = boom_roll_study.stationary:main',
            'validate = boom_roll_study.validate:main',
            'experiment = boom_roll_study.experiments.cli:main',
            'tune = boom_roll_study.tuning.cli:main',
        ],
    },
)
