"""`colcon test` of boom_roll_bridge: ruff over its sources, its package.xml against its imports, its
setup.py installing its own config/ (boom_roll_common.package_checks, also run by tests/workspace)."""
from boom_roll_common.package_checks import package_tests

test_ruff, test_package_xml, test_config_install = package_tests(__file__)
