"""report and validate refuse bad input in one line naming it (rc 2), never a traceback: a
corrupt MCAP chunk, a directory that is not a bag, an unknown --sensor, --alpha outside (0, 1)."""
from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import pytest

from boom_roll_controller.params import ControllerParams
from boom_roll_sim.batch import Case, run_batch
from boom_roll_study.report.bagio import read_bag, write_series_bag
from boom_roll_study.report.cli import main as report_main
from boom_roll_study.report.errors import BagReadError
from boom_roll_study.validate import main as validate_main

MCAP_CHUNK, MCAP_MESSAGE_INDEX, MCAP_DATA_END = 0x06, 0x07, 0x0F


@pytest.fixture(scope='module')
def bag(tmp_path_factory) -> Path:
    r = run_batch([Case('wing_raise', ControllerParams(style='wing'), seed=0, duration=4.0)])[0]
    return write_series_bag(tmp_path_factory.mktemp('refusals') / 'run', r.series)


@pytest.fixture
def corrupt_bag(bag, tmp_path) -> Path:
    """A copy of the bag where one message record inside the first chunk claims 1 MiB (the
    summary and the indexes intact, so the bag opens and the read fails in the chunk)."""
    copy = tmp_path / 'corrupt'
    shutil.copytree(bag, copy)
    mcap = next(copy.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    pos, chunk, index = 8, None, None
    while data[pos] != MCAP_DATA_END:
        if data[pos] == MCAP_CHUNK and chunk is None:
            chunk = pos
        if data[pos] == MCAP_MESSAGE_INDEX and index is None:
            index = pos
        pos += 9 + struct.unpack_from('<Q', data, pos + 1)[0]
    assert chunk is not None and index is not None
    # Chunk: start, end, uncompressed size (u64 each), crc (u32), compression (string), records.
    compression = struct.unpack_from('<I', data, chunk + 9 + 28)[0]
    records = chunk + 9 + 32 + compression + 8
    # Message index: channel id (u16), entries (u32 length, then (time u64, offset u64) each).
    offset = struct.unpack_from('<Q', data, index + 9 + 2 + 4 + 8)[0]
    struct.pack_into('<Q', data, records + offset + 1, 2**20)
    mcap.write_bytes(bytes(data))
    return copy


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_corrupt_chunk_is_a_bag_read_error_naming_the_bag(corrupt_bag):
    with pytest.raises(BagReadError, match=f'bag {corrupt_bag}: corrupt, cannot read it: ReaderError: '
                                           'Truncated record'):
        read_bag(corrupt_bag)


@pytest.mark.parametrize('main, prog', [(report_main, 'report'), (validate_main, 'validate')])
def test_corrupt_chunk_refused_in_one_line(corrupt_bag, capsys, main, prog):
    assert main([str(corrupt_bag)]) == 2
    assert _one_line(capsys).startswith(f'{prog}: bag {corrupt_bag}: corrupt, cannot read it: ')


@pytest.mark.parametrize('main, prog', [(report_main, 'report'), (validate_main, 'validate')])
def test_a_directory_that_is_not_a_bag_is_refused(tmp_path, capsys, main, prog):
    (tmp_path / 'photos').mkdir()
    assert main([str(tmp_path / 'photos')]) == 2
    assert _one_line(capsys) == (f'{prog}: bag {tmp_path / "photos"}: not a rosbag2 bag (Expected '
                                 f"metadata file '{tmp_path / 'photos'}' does not exist.)")


@pytest.mark.parametrize('main, prog', [(report_main, 'report'), (validate_main, 'validate')])
def test_an_unknown_sensor_names_the_allowed_ones(bag, capsys, main, prog):
    assert main([str(bag), '--sensor', 'XX']) == 2
    line = _one_line(capsys)
    assert line.startswith(f"{prog}: --sensor 'XX': not a height sensor of bag {bag}; allowed: ")
    assert set(line.rsplit('allowed: ', 1)[1].split(', ')) == {'L1', 'L2', 'R1', 'R2'}


@pytest.mark.parametrize('alpha', ['2', '0', '1', '-0.1', 'nan', 'inf', 'x'])
def test_alpha_outside_the_open_unit_interval_is_refused(bag, capsys, alpha):
    with pytest.raises(SystemExit) as exit_:
        report_main([str(bag), '--alpha', alpha])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"report: error: argument --alpha: {alpha!r}: allowed a significance level in (0, 1), e.g. 0.05")


def test_the_executables_refuse_without_a_traceback(corrupt_bag, tmp_path):
    from ament_index_python.packages import get_package_prefix

    lib = Path(get_package_prefix('boom_roll_study')) / 'lib' / 'boom_roll_study'
    (tmp_path / 'empty').mkdir()
    for argv in ([lib / 'report', corrupt_bag], [lib / 'validate', tmp_path / 'empty']):
        done = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        assert 'Traceback' not in done.stderr and len(done.stderr.strip().splitlines()) == 1
