"""rosbag2 bags that survive their writer: a thin layer on ``rosbags.rosbag2.Writer``.

rosbags writes a complete bag only at ``close()``: its MCAP summary and footer, the sqlite3
commit and ``metadata.yaml`` all come last, so a writer killed before that leaves a bag no
reader opens. This layer adds :meth:`BagWriter.checkpoint`, which makes everything written
so far a complete, readable bag on disk (the recorder calls it every half second):

* MCAP: the pending chunk, then a fresh summary section and footer, are written after the
  last chunk in one positioned write. The old summary is truncated away first, so a crash
  in the middle of a checkpoint leaves a file without footer (:func:`recover_bag` repairs
  it) and never a stale footer that points into new data. Between checkpoints messages
  wait in memory, so a SIGKILL loses at most one checkpoint period.
* sqlite3: a commit. Cache spill is off, so the database file changes only inside a
  commit and otherwise holds exactly the last one (rosbags opens it ``immutable``,
  ignoring journals); a crash inside a commit leaves a hot journal (:func:`recover_bag`).
* ``metadata.yaml``: rewritten (temporary file + rename) with the counts of that state.

No rclpy here: topics arrive as (name, :class:`TypeDefinition`, QoS list), messages as bytes.
"""
from __future__ import annotations

import os
import re
import shutil
import sqlite3
import threading
from collections import Counter
from contextlib import contextmanager, suppress
from enum import Enum
from io import BytesIO
from pathlib import Path, PosixPath
from typing import TYPE_CHECKING, NoReturn, cast

from rosbags.rosbag2 import Writer, WriterError
from rosbags.rosbag2 import storage_mcap as rosbags_mcap
from rosbags.rosbag2 import writer as rosbags_writer
from rosbags.rosbag2.enums import CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import Channel, McapWriter, write_channel, write_string
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

from boom_roll_common.guard import contained
from boom_roll_recorder import mcap_records
from boom_roll_recorder.errors import BagOpenError, BagWriteError, RecordingError
from boom_roll_recorder.metadata_yaml import LibyamlSafeDump, metadata_yaml_text

if TYPE_CHECKING:
    from collections.abc import Iterator, Mapping, Sequence
    from types import TracebackType

    from rosbags.interfaces import Connection, ConnectionExtRosbag2, Qos

    from boom_roll_recorder.typestore import TypeDefinition

# rosbag2 metadata version of Jazzy (QoS as a YAML list, enums as names).
ROSBAG2_VERSION = 9
# What rosbag2 Jazzy writes as metadata.yaml's ros_distro (rosbags writes 'rosbags').
ROS_DISTRO = 'jazzy'
# Below this much free space a bag is not started, and a running one is closed.
DEFAULT_MIN_FREE_BYTES = 64 * 2**20
# rosbags closes an MCAP chunk above 1 MiB; we make that a full checkpoint instead.
_MCAP_CHUNK_LIMIT = 2**20
# What a full disk or a broken file raises, from the file system or from sqlite.
_WRITE_ERRORS = (OSError, sqlite3.Error)


class StorageFormat(Enum):
    """Storage plugin of a rosbag2 bag."""

    MCAP = 'mcap'
    SQLITE3 = 'sqlite3'


def jazzy_metadata(bagfile_information: str) -> str:
    """rosbags' ``rosbag2_bagfile_information`` YAML with rosbag2 Jazzy's ``ros_distro``."""
    return re.sub(
        r'^ros_distro: .*$', f'ros_distro: {ROS_DISTRO}', bagfile_information, count=1,
        flags=re.MULTILINE,
    )


def _replace_text(path: Path, text: str) -> None:
    tmp = path.with_suffix('.yaml.tmp')
    _ = tmp.write_text(text, 'utf8')
    _ = tmp.replace(path)


_YAML_SWAP = threading.Lock()  # one bag's close at a time swaps rosbags' YAML class


@contextmanager
def _libyaml_metadata() -> Iterator[None]:
    with _YAML_SWAP:
        saved = rosbags_writer.YAML  # type: ignore[attr-defined]
        rosbags_writer.YAML = LibyamlSafeDump  # type: ignore[attr-defined]
        try:
            yield
        finally:
            rosbags_writer.YAML = saved  # type: ignore[attr-defined]


def _pwrite_all(fd: int, data: bytes, offset: int) -> None:
    view = memoryview(data)
    while view:
        written = os.pwrite(fd, view, offset)
        view = view[written:]
        offset += written


def storage_file_name(bag: Path, storage: StorageFormat) -> str:
    """The name of the storage file BagWriter writes in bag directory `bag`."""
    return f'{bag.name}_0.{"mcap" if storage is StorageFormat.MCAP else "db3"}'


class _FirstFileDir(PosixPath):
    """A bag directory whose ``name`` reads ``<name>_0``: rosbags' storages name their file
    ``<dir>/<dir.name>.<ext>``, rosbag2 names a bag's first (here only) file
    ``<bag>_0.<ext>``."""

    @property
    def name(self) -> str:
        return f'{super().name}_0'


class _OffsetBuffer(BytesIO):
    """In-memory bytes meant for file offset `base`: tell() gives file offsets.

    rosbags' MCAP code records absolute offsets with ``bio.tell()``; pointing it at this
    buffer lets a checkpoint assemble chunk + summary + footer before touching the file.
    """

    def __init__(self, base: int) -> None:
        super().__init__()
        self.base = base

    def tell(self) -> int:
        return self.base + super().tell()

    def close(self) -> None:
        """rosbags closes its file after the footer; the buffer must outlive that."""


class _DurableMcapWriter(McapWriter):
    """McapWriter whose close() is a checkpoint until `final` is set; file ``<bag>_0.mcap``,
    chunks Zstd-compressed (the mcap library's default writer options, so rosbag2's)."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        super().__init__(_FirstFileDir(path), compression)
        self.path = Path(self.path)
        self.compression = 'zstd'
        self.compressor = rosbags_mcap.zstd.compress  # type: ignore[attr-defined]
        self.file = self.bio  # header and profile record written by rosbags, still buffered
        self.file.flush()
        self.fd = self.file.fileno()
        self.data_end = self.file.tell()  # end of the last committed chunk and its indexes
        self.tail = b''  # metadata + summary + footer currently on disk after data_end
        self.metapath = path / 'metadata.yaml'
        self.fsync = True
        self.final = False
        self.metadata = ''  # rosbag2_bagfile_information YAML of the last commit

    @property
    def chunk_full(self) -> bool:
        return self.chunk.bio.tell() > _MCAP_CHUNK_LIMIT

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """rosbags' channel plus the ``topic_type_hash`` key rosbag2 Jazzy writes and reads."""
        metadata = BytesIO()  # map entries in key order, as rosbag2 (a std::map) writes them
        write_string(metadata, 'offered_qos_profiles')
        write_string(metadata, offered_qos_profiles)
        write_string(metadata, 'topic_type_hash')
        write_string(metadata, connection.digest)
        self.channels.append(
            Channel(
                connection.id,
                connection.msgtype,
                connection.topic,
                cast('ConnectionExtRosbag2', connection.ext).serialization_format,
                metadata.getvalue(),
            )
        )
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    def close_chunk(self) -> None:
        """Called by rosbags' write() for a full chunk: the owner checkpoints instead."""

    def close(self, version: int, metadata: str) -> None:
        self.commit(version, metadata)
        if self.final:
            self.file.close()

    def commit(self, version: int, metadata: str) -> None:
        metadata = jazzy_metadata(metadata)
        self.metadata = metadata
        n_chunks = len(self.chunks)
        buf = _OffsetBuffer(self.data_end)
        self.bio = buf
        try:
            if self.chunk.bio.tell():
                mcap_records.close_chunk(self)
            new_data_end = buf.tell()
            McapWriter.close(self, version, metadata)
        finally:
            self.bio = self.file
        payload = buf.getvalue()
        try:
            # Truncate first: a crash mid-write then leaves no footer (recoverable), never
            # an old footer pointing at what is now chunk data.
            os.ftruncate(self.fd, self.data_end)
            _pwrite_all(self.fd, payload, self.data_end)
            # metadata.yaml right away, fsync after: a SIGKILL between the two files then
            # has a window of microseconds (rosbags rewrites the same text after us).
            _replace_text(self.metapath, metadata_yaml_text(metadata))
            if self.fsync:
                os.fsync(self.fd)
        except OSError:
            del self.chunks[n_chunks:]
            self.restore()
            raise
        self.tail = payload[new_data_end - self.data_end :]
        self.data_end = new_data_end

    def restore(self) -> None:
        """Put the last committed summary back after a failed commit (best effort)."""
        with suppress(OSError):
            os.ftruncate(self.fd, self.data_end)
            _pwrite_all(self.fd, self.tail, self.data_end)

    def abort(self) -> None:
        self.restore()
        self.file.close()


class _DurableSqlite3Writer(Sqlite3Writer):
    """Sqlite3Writer whose close() is a commit until `final` is set.

    Rollback journal with cache spill off: the database file changes only inside a
    commit, so between commits it is exactly the last commit, which is what rosbags'
    ``immutable`` reader sees (it ignores journals and WAL files). A failed commit (disk
    full) is rolled back by sqlite into that same state.
    """

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        super().__init__(_FirstFileDir(path), compression)  # <bag>_0.db3, as rosbag2's
        self.path = Path(self.path)
        _ = self.conn.execute('PRAGMA cache_spill=OFF').fetchall()
        self.metapath = path / 'metadata.yaml'
        self._fsync = True
        self.final = False
        self.metadata = ''  # rosbag2_bagfile_information YAML of the last commit

    @property
    def fsync(self) -> bool:
        return self._fsync

    @fsync.setter
    def fsync(self, value: bool) -> None:
        # Set right after open, outside any transaction (sqlite refuses it inside one).
        _ = self.conn.execute(f'PRAGMA synchronous={"FULL" if value else "OFF"}').fetchall()
        self._fsync = value

    @property
    def chunk_full(self) -> bool:
        return False

    def close(self, version: int, metadata: str) -> None:
        metadata = jazzy_metadata(metadata)
        self.metadata = metadata
        _ = self.cursor.execute('DELETE FROM metadata')
        if self.final:
            super().close(version, metadata)
            return
        _ = self.cursor.execute(
            'INSERT INTO metadata(metadata_version, metadata) VALUES(?, ?)', (version, metadata)
        )
        self.conn.commit()
        _replace_text(self.metapath, metadata_yaml_text(metadata))

    def abort(self) -> None:
        # Keep what was committed; only the open transaction goes.
        with suppress(sqlite3.Error):
            self.conn.rollback()
        self.conn.close()


_DurableStorage = _DurableMcapWriter | _DurableSqlite3Writer


class _CheckpointingWriter(Writer):
    """rosbags Writer whose close() can also run as a checkpoint.

    rosbags builds metadata.yaml and the storage's own metadata inside close(); a checkpoint
    runs that same close() against a storage that only commits, then keeps the storage.
    """

    STORAGE_PLUGINS: Mapping[StoragePlugin, type[object]] = {  # type: ignore[assignment]
        StoragePlugin.SQLITE3: _DurableSqlite3Writer,
        StoragePlugin.MCAP: _DurableMcapWriter,
    }

    @property
    def durable_storage(self) -> _DurableStorage:
        assert self.storage is not None
        return cast('_DurableStorage', self.storage)

    def write_many(self, connections: Sequence[Connection],
                   messages: Sequence[tuple[int, int, bytes]], counts: Mapping[int, int]) -> None:
        """write() of each (index into `connections`, log time ns, data), the MCAP records
        in one call; `counts`: the messages per index."""
        storage = self.durable_storage
        if not messages:
            return
        if self.compression_mode is CompressionMode.MESSAGE or not isinstance(storage, _DurableMcapWriter):
            for topic, t_ns, data in messages:
                self.write(connections[topic], t_ns, data)
            return
        lo, hi = mcap_records.append_messages(storage, [c.id for c in connections], messages, counts)
        for topic, n in counts.items():
            self.counts[connections[topic].id] += n
        self.min_timestamp = min(self.min_timestamp, lo)
        self.max_timestamp = max(self.max_timestamp, hi)

    def checkpoint(self) -> None:
        storage = self.durable_storage
        try:
            with _libyaml_metadata():
                super().close()
        finally:
            self.storage = storage
        self._rewrite_metadata(storage)

    def finish(self) -> None:
        storage = self.durable_storage
        storage.final = True
        with _libyaml_metadata():
            super().close()
        self._rewrite_metadata(storage)

    def _rewrite_metadata(self, storage: _DurableStorage) -> None:
        # rosbags rewrites metadata.yaml last with its own ros_distro; put the storage's back.
        _replace_text(self.metapath, metadata_yaml_text(storage.metadata))


def _existing_ancestor(path: Path) -> Path:
    for parent in path.parents:
        if parent.exists():
            return parent
    return Path(path.anchor or '.')


def check_bag_path(path: Path, min_free_bytes: int = DEFAULT_MIN_FREE_BYTES) -> None:
    """Raise BagOpenError unless a new bag can be created at `path` (checked before creating)."""
    if path.exists() or path.is_symlink():
        raise BagOpenError(f'bag {path}: exists already; a bag is never overwritten')
    ancestor = _existing_ancestor(path)
    if not ancestor.is_dir():
        raise BagOpenError(f'bag {path}: cannot create it, {ancestor} is not a directory')
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise BagOpenError(f'bag {path}: cannot create it, {ancestor} is not writable')
    free = shutil.disk_usage(ancestor).free
    if free < min_free_bytes:
        raise BagOpenError(
            f'bag {path}: only {free / 2**20:.1f} MiB free on {ancestor}, '
            f'need at least {min_free_bytes / 2**20:.1f} MiB'
        )


class BagWriter:
    """A rosbag2 bag (MCAP or sqlite3) that is complete on disk after every checkpoint.

    Usage: ``open()``, ``add_topic()`` per topic, ``write()`` per message (timestamps in
    ns), ``checkpoint()`` at least once a second, ``close()``. Not thread-safe. After a
    BagWriteError the bag is closed with what its last checkpoint held.
    """

    def __init__(
        self,
        path: Path | str,
        *,
        storage: StorageFormat = StorageFormat.MCAP,
        fsync: bool = True,
        min_free_bytes: int = DEFAULT_MIN_FREE_BYTES,
    ) -> None:
        if min_free_bytes < 0:
            raise ValueError(f'min_free_bytes must be >= 0, got {min_free_bytes}')
        self.path = Path(path)
        self.storage = StorageFormat(storage)
        self.fsync = fsync
        self.min_free_bytes = min_free_bytes
        self._writer: _CheckpointingWriter | None = None
        self._connections: list[Connection] = []
        self._closed = False
        self.durable_count = 0  # messages complete on disk (at the last checkpoint)
        self.pending_count = 0  # messages written since

    @property
    def is_open(self) -> bool:
        return self._writer is not None

    @property
    def message_count(self) -> int:
        """Messages accepted so far (durable + pending)."""
        return self.durable_count + self.pending_count

    def open(self) -> None:
        """Create the bag directory and storage file, and write a first metadata.yaml."""
        if self._writer is not None or self._closed:
            raise RecordingError(f'bag {self.path}: open() called twice')
        check_bag_path(self.path, self.min_free_bytes)
        plugin = StoragePlugin.MCAP if self.storage is StorageFormat.MCAP else StoragePlugin.SQLITE3
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            writer = _CheckpointingWriter(
                self.path, version=ROSBAG2_VERSION, storage_plugin=plugin
            )
            writer.open()
        except (OSError, WriterError) as err:
            raise BagOpenError(f'bag {self.path}: cannot create it: {err}') from err
        writer.durable_storage.fsync = self.fsync
        self._writer = writer
        try:
            # An empty but valid bag from the start: a writer killed at once still opens.
            self.checkpoint()
        except BagWriteError as err:
            raise BagOpenError(str(err)) from err

    def add_topic(
        self, topic: str, definition: TypeDefinition, qos: Sequence[Qos] = ()
    ) -> int:
        """Register `topic`; returns the id to pass to write()."""
        writer = self._require_open()
        try:
            connection = writer.add_connection(
                topic,
                definition.msgtype,
                msgdef=definition.msgdef,
                rihs01=definition.rihs01,
                offered_qos_profiles=list(qos),
            )
        except WriterError as err:
            raise RecordingError(f'bag {self.path}: topic {topic!r}: {err}') from err
        self._connections.append(connection)
        return len(self._connections) - 1

    def write(self, topic_id: int, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Append one serialized (CDR) message; `timestamp_ns` is its log time."""
        writer = self._require_open()
        try:
            connection = self._connections[topic_id]
        except IndexError:
            raise RecordingError(f'bag {self.path}: unknown topic id {topic_id}') from None
        try:
            writer.write(connection, timestamp_ns, data)
        except _WRITE_ERRORS as err:  # sqlite inserts touch the disk
            self._abort(f'writing failed: {err}', err)
        self.pending_count += 1
        if writer.durable_storage.chunk_full:
            self.checkpoint()

    def write_many(self, messages: Sequence[tuple[int, int, bytes]]) -> None:
        """Append serialized messages, (topic id, log time ns, CDR bytes) each, in their order:
        the bag write() would make, in one call (MCAP: one chunk append)."""
        writer = self._require_open()
        counts = Counter(m[0] for m in messages)
        unknown = set(counts).difference(range(len(self._connections)))
        if unknown:
            raise RecordingError(f'bag {self.path}: unknown topic id {min(unknown)}')
        if not messages:
            return
        try:
            writer.write_many(self._connections, messages, counts)
        except _WRITE_ERRORS as err:
            self._abort(f'writing failed: {err}', err)
        self.pending_count += len(messages)
        if writer.durable_storage.chunk_full:
            self.checkpoint()

    def checkpoint(self) -> None:
        """Make everything written so far a complete bag on disk (storage + metadata.yaml).

        Raises BagWriteError (and closes the bag at its previous checkpoint) when the disk
        is full, falls below min_free_bytes, or the write fails.
        """
        writer = self._require_open()
        try:
            free = shutil.disk_usage(self.path).free
        except OSError as err:
            self._abort(f'bag directory gone: {err}', err)
        if free < self.min_free_bytes:
            self._stop_low_space(free)
        try:
            writer.checkpoint()
        except _WRITE_ERRORS as err:
            self._abort(f'writing failed: {err}', err)
        self.durable_count += self.pending_count
        self.pending_count = 0

    def close(self) -> None:
        """Write the last messages, the final summary and metadata.yaml; idempotent."""
        writer, self._writer = self._writer, None
        self._closed = True
        if writer is None:
            return
        try:
            writer.finish()
        except _WRITE_ERRORS as err:
            self._writer = writer
            self._abort(f'closing failed: {err}', err)
        self.durable_count += self.pending_count
        self.pending_count = 0

    def _stop_low_space(self, free: int) -> None:
        # Still room for the last chunk and summary: close normally, keep everything.
        reason = (
            f'only {free / 2**20:.1f} MiB left on the disk '
            f'(min_free_bytes {self.min_free_bytes / 2**20:.1f} MiB)'
        )
        try:
            self.close()
        except BagWriteError as err:
            raise BagWriteError(f'{err} ({reason})') from err
        raise BagWriteError(
            f'bag {self.path}: {reason}; recording stopped, the bag is closed with '
            f'{self.durable_count} messages'
        )

    def _abort(self, reason: str, err: BaseException) -> NoReturn:
        writer, self._writer = self._writer, None
        self._closed = True
        lost = self.pending_count
        self.pending_count = 0
        if writer is not None:
            with contained(lambda _second: None):  # the first error is the one to report
                writer.abort()
        raise BagWriteError(
            f'bag {self.path}: {reason}; recording stopped, the bag keeps the '
            f'{self.durable_count} messages of its last checkpoint ({lost} not written)'
        ) from err

    def _require_open(self) -> _CheckpointingWriter:
        if self._writer is None:
            state = 'closed' if self._closed else 'not open'
            raise RecordingError(f'bag {self.path}: {state}')
        return self._writer

    def __enter__(self) -> BagWriter:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
