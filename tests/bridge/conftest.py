"""Fixtures of the bridge tests: the repo's mapping/DBC, a codec pair, and a bus-leak check."""
from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BRIDGE_YAML = REPO / 'config' / 'bridge.yaml'
FILES = Path(__file__).resolve().parent / 'files'
_channels = itertools.count()


@pytest.fixture(autouse=True)
def no_leaked_bus() -> Iterator[None]:
    """Fail a test that leaves a python-can virtual bus open (as python-can's own tests do)."""
    import can.interfaces.virtual as virtual

    before = {k: len(v) for k, v in virtual.channels.items()}
    yield
    after = {k: len(v) for k, v in virtual.channels.items() if len(v) > before.get(k, 0)}
    for queues in list(virtual.channels.values()):
        queues.clear()  # one leak must not cascade into the next test
    virtual.channels.clear()
    assert not after, f'virtual CAN bus left open on channel(s) {sorted(after)}'


@pytest.fixture
def channel() -> str:
    """A virtual channel name no other test uses."""
    return f'bridge-test-{next(_channels)}'


@pytest.fixture
def codec():  # the bridge side
    from boom_roll_bridge.codec import load_codec

    return load_codec(str(BRIDGE_YAML))


@pytest.fixture
def sim_codec():  # the simulator / damper ECU side, its own counters
    from boom_roll_bridge.damper_ecu import load_ecu_codec

    return load_ecu_codec(str(BRIDGE_YAML))
