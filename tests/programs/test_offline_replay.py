"""`replay LOG` (the offline replay: codec and controller core without DDS) against the lock-step
replay `vehicle --replay LOG --replay-rate 0`: the same messages on every topic the bridge and
the controller put in the vehicle's bag, sample for sample; bad input answers in one line."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from boom_roll_bringup.replay_cli import main as replay
from boom_roll_bringup.vehicle import main as vehicle

pytestmark = pytest.mark.slow

COMPARED = ('/chassis/state', '/boom/state', '/boom/heights', '/damper/command',
            '/controller/status', '/can/rx', '/clock', '/diagnostics')
CONTROLLER_DIAGNOSTICS = 'controller: boom roll damper control'


def _plain(value: Any) -> Any:
    """A deserialized message as nested tuples, NaN equal to NaN."""
    if hasattr(value, '__dataclass_fields__'):
        return tuple((k, _plain(getattr(value, k))) for k in value.__dataclass_fields__
                     if k != '__msgtype__')
    if isinstance(value, np.ndarray):
        return tuple(_plain(x) for x in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(_plain(x) for x in value)
    if isinstance(value, float) and math.isnan(value):
        return 'nan'
    return value


def messages(bag: Path) -> dict[str, list[Any]]:
    """Every message per topic, in bag order, deserialized; /diagnostics only the controller's
    (the bridge's come on a wall-clock timer)."""
    from rosbags.highlevel import AnyReader

    from boom_roll_recorder.typestore import MessageTypes

    typestore = MessageTypes().typestore
    out: dict[str, list[Any]] = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in COMPARED:  # /rosout: the nodes' log lines
                continue
            msg = typestore.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == '/diagnostics' and msg.status[0].name != CONTROLLER_DIAGNOSTICS:
                continue
            out.setdefault(conn.topic, []).append(_plain(msg))
    return out


@pytest.fixture(scope='module', params=['epoch 1.7e9', 'epoch 100.33 s'])
def any_epoch_log(request: pytest.FixtureRequest, sim_can_log: Path,
                  tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wing-raise log near 1.7e9 s (floats coarser than 1 ns: a header's stamp reads back
    as the frame's own) and near 100 s (it reads back rounded to the ns)."""
    if request.param == 'epoch 1.7e9':
        return sim_can_log
    from support.can_logs import write_sim_can_log

    path = tmp_path_factory.mktemp('canlog') / 'wing_raise_100s.blf'
    assert write_sim_can_log(path, epoch=100.0 + 1 / 3) > 0
    return path


def test_offline_replay_equals_the_lock_step_replay(any_epoch_log: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    sim_can_log = any_epoch_log
    args = ['--set', 'style=wing']
    assert vehicle(['--replay', str(sim_can_log), '--replay-rate', '0', *args,
                    '--bag', str(tmp_path / 'lockstep')]) == 0
    assert replay([str(sim_can_log), *args, '--bag', str(tmp_path / 'offline')]) == 0
    out = capsys.readouterr().out
    assert 'replay: lock-step: 150 ticks' in out, out
    lockstep, offline = messages(tmp_path / 'lockstep'), messages(tmp_path / 'offline')
    assert set(offline) == set(COMPARED)
    for topic in COMPARED:
        assert len(offline[topic]) == len(lockstep[topic]) > 0, topic
        first = next((i for i, (a, b) in enumerate(zip(offline[topic], lockstep[topic], strict=True))
                      if a != b), None)
        assert first is None, f'{topic}: message {first} differs'
    modes = {dict(m)['mode'] for m in offline['/controller/status']}
    assert len(modes) > 1, 'the trigger never fired: vacuous check'


@pytest.fixture(scope='module')
def messy_log(sim_can_log: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wing-raise log with what a bus also carries: an identifier in no DBC, a mapped
    frame of the wrong length, a remote and an error frame, a sensor frame from another source
    address, a damper command, and frames out of time order within the reorder window."""
    import can

    frames = list(can.BLFReader(str(sim_can_log)))
    extra = {
        50: dict(arbitration_id=0x123, data=b'\x01\x02', is_extended_id=False),
        60: dict(arbitration_id=frames[60].arbitration_id, data=b'\x01\x02\x03'),
        70: dict(arbitration_id=frames[70].arbitration_id, is_remote_frame=True, dlc=8),
        80: dict(arbitration_id=0, is_error_frame=True, dlc=0),
        90: dict(arbitration_id=(frames[90].arbitration_id & ~0xFF) | 0x33, data=frames[90].data),
        95: dict(arbitration_id=0x0CEF5327, data=bytes(8)),
    }
    out = []
    for i, frame in enumerate(frames):
        out.append(frame)
        if i in extra:
            out.append(can.Message(timestamp=frame.timestamp, **{'is_extended_id': True, **extra[i]}))
    out[300], out[312] = out[312], out[300]
    path = tmp_path_factory.mktemp('canlog') / 'messy.blf'
    with can.BLFWriter(str(path)) as writer:
        for frame in out:
            writer.on_message_received(frame)
    return path


def test_a_messy_log_replays_as_the_lock_step_replay(messy_log: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    args = ['--set', 'style=wing']
    assert vehicle(['--replay', str(messy_log), '--replay-rate', '0', *args,
                    '--bag', str(tmp_path / 'lockstep')]) == 0
    assert replay([str(messy_log), *args, '--bag', str(tmp_path / 'offline')]) == 0
    out = capsys.readouterr().out
    assert '1 unknown id, 1 undecodable' in out and 'frames out of time order sorted' in out, out
    lockstep, offline = messages(tmp_path / 'lockstep'), messages(tmp_path / 'offline')
    assert set(offline) == set(COMPARED)
    for topic in COMPARED:
        assert offline[topic] == lockstep[topic], topic
    assert len(offline['/can/rx']) == 756


def test_without_raw_frames_the_bag_has_no_can_rx(sim_can_log: Path, tmp_path: Path) -> None:
    assert replay([str(sim_can_log), '--no-raw-frames', '--bag', str(tmp_path / 'b')]) == 0
    topics = messages(tmp_path / 'b')
    assert '/can/rx' not in topics and len(topics['/clock']) == 150


@pytest.mark.parametrize('args,match', [
    (['missing.blf'], r'^replay: refusing to start: .*missing\.blf'),
    (['LOG', '--set', 'hold_time=-1'], r'^replay: refusing to start: .*hold_time'),
])
def test_bad_input_is_refused_in_one_line(sim_can_log: Path, tmp_path: Path, args: list[str],
                                          match: str, capsys: pytest.CaptureFixture[str]) -> None:
    import re

    args = [str(sim_can_log) if a == 'LOG' else str(tmp_path / a) if a.endswith('.blf') else a
            for a in args]
    assert replay(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.match(match, err[0]), err


def test_a_sqlite3_bag_holds_what_an_mcap_bag_holds(sim_can_log: Path, tmp_path: Path) -> None:
    args = [str(sim_can_log), '--set', 'style=wing']
    assert replay([*args, '--bag', str(tmp_path / 'mcap')]) == 0
    assert replay([*args, '--storage', 'sqlite3', '--bag', str(tmp_path / 'sqlite3')]) == 0
    mcap, sqlite3 = messages(tmp_path / 'mcap'), messages(tmp_path / 'sqlite3')
    assert set(sqlite3) == set(COMPARED)
    assert sqlite3 == mcap
    assert (tmp_path / 'sqlite3' / 'sqlite3_0.db3').is_file()


def test_without_a_bag_the_run_is_the_same(sim_can_log: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    args = [str(sim_can_log), '--set', 'style=wing']
    summaries = []
    for extra in (['--bag', str(tmp_path / 'b')], []):
        assert replay([*args, *extra]) == 0
        lines = capsys.readouterr().out.splitlines()
        summaries.append([line.split(' (')[0] for line in lines if ' bag ' not in line])
    assert summaries[0] == summaries[1]
    assert any('fail-safe' in line for line in summaries[1]), summaries[1]
