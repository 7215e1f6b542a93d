"""A bench bag as the tools expect it: every stamp on the graph's sim time line, /diagnostics
(controller and bridge) and the bridge's can/tx included; file <bag>_0.mcap, Zstd chunks."""
from __future__ import annotations

from pathlib import Path

import pytest

from boom_roll_bringup.bench import BenchConfig, run_bench

pytestmark = pytest.mark.slow


def test_a_through_can_bench_bag_is_stamped_on_sim_time(tmp_path: Path) -> None:
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    from rosbags.rosbag2 import Reader

    from boom_roll_common.stamps import stamp_ns
    from boom_roll_recorder.typestore import MessageTypes

    seconds = 2.0
    run = run_bench(BenchConfig(scenario='wing_raise', style='wing', duration=seconds,
                                through_can=True, bag=tmp_path / 'bag', keep_series=False))
    assert run.recording_error is None
    end_ns = round((run.start_seconds + seconds) * 1e9)
    types = MessageTypes()
    stamps: dict[str, list[int]] = {}
    names: set[str] = set()
    with Reader(tmp_path / 'bag') as reader:
        wanted = [c for c in reader.connections if c.topic in ('/diagnostics', '/can/tx')]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = types.deserialize(raw, conn.msgtype)
            stamps.setdefault(conn.topic, []).append(stamp_ns(msg.header.stamp))  # type: ignore[attr-defined]
            if conn.topic == '/diagnostics':
                names |= {s.name for s in msg.status}  # type: ignore[attr-defined]
    assert any('boom roll damper control' in n for n in names), names  # the controller's
    assert len(names) > 1, names  # and the bridge's
    for topic in ('/diagnostics', '/can/tx'):
        assert stamps.get(topic), topic
        assert all(0 <= t <= end_ns for t in stamps[topic]), (topic, min(stamps[topic]), end_ns)
    assert [p.name for p in sorted((tmp_path / 'bag').iterdir())] == ['bag_0.mcap', 'metadata.yaml']
    with (tmp_path / 'bag' / 'bag_0.mcap').open('rb') as stream:
        compressions = {r.compression for r in StreamReader(stream, emit_chunks=True).records
                        if isinstance(r, Chunk)}
    assert compressions == {'zstd'}


def _as_old_layout(new: Path, old: Path) -> None:
    """`new` rewritten as the recorder wrote bags before: rosbags' own Writer, file
    <bag>.mcap, chunks uncompressed."""
    from rosbags.rosbag2 import Reader, Writer
    from rosbags.rosbag2.enums import StoragePlugin

    with Reader(new) as reader, Writer(old, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                             rihs01=c.digest) for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            writer.write(conns[conn.id], t_ns, raw)
    assert (old / f'{old.name}.mcap').is_file()


def test_the_report_reads_old_and_new_bags_alike(tmp_path: Path) -> None:
    import numpy as np

    from boom_roll_study.report.bagio import read_bag

    run_bench(BenchConfig(scenario='wing_raise', style='wing', duration=1.0, bag=tmp_path / 'new',
                          keep_series=False))
    _as_old_layout(tmp_path / 'new', tmp_path / 'old')
    new, old = read_bag(tmp_path / 'new'), read_bag(tmp_path / 'old')
    assert new.counts == old.counts and new.counts['/boom/state'] == 100
    for name in ('boom_t', 'boom_roll', 'heights', 'command_t', 'current', 'truth_boom_roll'):
        assert np.array_equal(getattr(new.series, name), getattr(old.series, name)), name
    assert read_bag(tmp_path / 'new' / 'new_0.mcap').counts == new.counts  # the file itself
