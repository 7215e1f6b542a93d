"""Repair a bag whose writer died in the middle of a checkpoint (no rclpy here).

MCAP: the recorder checkpoints by truncating the old summary and writing chunk + new
summary + footer in one write, so the only damage a crash can do is a file that ends
without a complete footer. Everything up to the last complete chunk is still there; this
copies it into a fresh bag of the same name and keeps the damaged file beside it
(``*.mcap.damaged``).

sqlite3: a crash inside a commit leaves a hot rollback journal, which rosbags' read-only
``immutable`` reader ignores; opening the database once normally lets sqlite roll it back.
"""
from __future__ import annotations

import shutil
import sqlite3
import struct
from pathlib import Path
from typing import TYPE_CHECKING

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import parse_qos
from ruamel.yaml import YAML

from boom_roll_common.guard import contained
from boom_roll_recorder.errors import BagRecoverError, RecordingError
from boom_roll_recorder.typestore import MessageTypes, TypeDefinition
from boom_roll_recorder.writer import BagWriter, StorageFormat, storage_file_name

if TYPE_CHECKING:
    from collections.abc import Iterator


def _bag_opens(path: Path) -> int | None:
    """The bag's message count if it opens *and* every message reads back, else None.

    Opening reads only the summary: a bag with an intact summary and a corrupt chunk opens
    and then fails on the first read of that chunk, so every message is read here.
    """
    count: int | None = None
    with contained(lambda _error: None):  # a corrupt file raises anything (OverflowError, ...)
        with Reader(path) as reader:
            read = sum(1 for _ in reader.messages())
            count = read if read == reader.message_count else None
    return count


def _recorded_hashes(path: Path) -> dict[str, str]:
    """type -> RIHS01 hash from the bag's last metadata.yaml, where one survived."""
    try:
        info = YAML(typ='safe').load((path / 'metadata.yaml').read_text())
        return {
            t['topic_metadata']['type']: t['topic_metadata']['type_description_hash']
            for t in info['rosbag2_bagfile_information']['topics_with_message_count']
        }
    except (OSError, KeyError, TypeError, ValueError, AttributeError):
        return {}


def _complete_records(mcap_path: Path) -> Iterator[object]:
    """Records of `mcap_path` up to the first incomplete one."""
    with mcap_path.open('rb') as stream:
        try:
            yield from StreamReader(stream).records
        except (McapError, EOFError, ValueError, struct.error, OverflowError, MemoryError):
            return  # a torn or corrupt record (an absurd length gives Overflow/MemoryError)


def _recover_sqlite(path: Path, database: Path) -> int:
    try:
        conn = sqlite3.connect(database)  # rolls a hot journal back on first read
        try:
            check = conn.execute('PRAGMA quick_check').fetchall()
        finally:
            conn.close()
    except sqlite3.Error as err:
        raise BagRecoverError(f'bag {path}: {database} cannot be repaired: {err}') from err
    if check != [('ok',)]:
        raise BagRecoverError(f'bag {path}: {database} is damaged: {check[:3]}')
    if (count := _bag_opens(path)) is None:
        raise BagRecoverError(f'bag {path}: {database} is consistent but the bag does not read back')
    return count


def recover_bag(path: Path | str) -> int:
    """Make the MCAP bag at `path` readable again; returns its message count.

    A bag that already opens with rosbags' Reader and reads back is left untouched; a repaired
    one is read back before it counts as recovered (BagRecoverError if it does not).
    """
    path = Path(path)
    if (count := _bag_opens(path)) is not None:
        return count
    databases = sorted(path.glob('*.db3'))
    if len(databases) == 1:
        return _recover_sqlite(path, databases[0])
    mcaps = sorted(path.glob('*.mcap'))
    if not path.is_dir() or len(mcaps) != 1:
        raise BagRecoverError(
            f'bag {path}: does not open and is not a directory with one .mcap file '
            f'(found {len(mcaps)}); nor with one .db3 file'
        )
    source = mcaps[0]
    damaged = source.with_name(source.name + '.damaged')
    if damaged.exists():
        raise BagRecoverError(f'bag {path}: {damaged} exists already from an earlier attempt')
    hashes = _recorded_hashes(path)
    types: MessageTypes | None = None
    work = path.parent / f'.{path.name}.recovering'
    shutil.rmtree(work, ignore_errors=True)
    writer = BagWriter(work / path.name, storage=StorageFormat.MCAP, min_free_bytes=0)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    topic_ids: dict[int, int] = {}
    try:
        writer.open()
        for record in _complete_records(source):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                if record.channel_id not in topic_ids:
                    channel = channels[record.channel_id]
                    schema = schemas[channel.schema_id]
                    # The channel's own hash (rosbag2 Jazzy's key), else metadata.yaml's.
                    rihs01 = channel.metadata.get('topic_type_hash') or hashes.get(schema.name)
                    if rihs01 is None:
                        types = types or MessageTypes(())
                        rihs01 = types.definition(schema.name).rihs01
                    definition = TypeDefinition(schema.name, schema.data.decode(), rihs01, False)
                    qos = parse_qos(channel.metadata.get('offered_qos_profiles', ''))
                    topic_ids[record.channel_id] = writer.add_topic(channel.topic, definition, qos)
                writer.write(topic_ids[record.channel_id], record.log_time, record.data)
        writer.close()
        source.rename(damaged)
        recovered = storage_file_name(path, StorageFormat.MCAP)
        shutil.move(str(work / path.name / recovered), path / recovered)
        shutil.move(str(work / path.name / 'metadata.yaml'), path / 'metadata.yaml')
    except (OSError, KeyError, RecordingError) as err:
        with contained(lambda _second: None):  # the first error is the one to report
            writer.close()
        raise BagRecoverError(f'bag {path}: recovery failed: {err!r}') from err
    finally:
        shutil.rmtree(work, ignore_errors=True)
    # Said recovered only once it reads back, every message of it.
    if (count := _bag_opens(path)) is None or count != writer.durable_count:
        raise BagRecoverError(f'bag {path}: rewritten from {damaged.name} but it still does not read '
                              f'back ({writer.durable_count} messages written); the original is kept')
    return count
