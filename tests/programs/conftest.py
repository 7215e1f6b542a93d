"""Fixtures for the program tests: a CAN log made by the simulator through the project's DBC."""
from __future__ import annotations

from pathlib import Path

import pytest

from support.can_logs import write_sim_can_log


@pytest.fixture(scope='session')
def sim_can_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('canlog') / 'wing_raise.blf'
    assert write_sim_can_log(path) > 0
    return path
