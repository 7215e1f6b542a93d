"""MCAP message records and chunk message indexes, many at a time, on a rosbags ``McapWriter``.

rosbags' ``McapWriter.write`` builds each message record through four small writes and its
``close_chunk`` packs every message index entry with two more: at the offline replay's rate
(tens of thousands of messages per second of wall time) that is most of the bag's cost. These
write the same bytes: one ``struct`` header per message and one join per batch, one ``struct``
call per channel's index (tests/recorder/test_recording_mcap_records.py holds a file written
this way byte for byte equal to one rosbags wrote). No rclpy here.
"""
from __future__ import annotations

import itertools
import struct
from collections import Counter, defaultdict
from io import BytesIO
from typing import TYPE_CHECKING

from rosbags.rosbag2.storage_mcap import PendingChunk, write_record, write_string

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from rosbags.rosbag2.storage_mcap import McapWriter

_OP_MESSAGE, _OP_CHUNK, _OP_MESSAGE_INDEX = 0x05, 0x06, 0x07
# Message record: opcode, record length, then channel id, sequence (0, as rosbags), log time,
# publish time (= log time), the data.
_MESSAGE = struct.Struct('<BQHIQQ')
_MESSAGE_FIELDS = 2 + 4 + 8 + 8  # the record's length before its data
_U64 = struct.Struct('<Q')
_CHUNK_FIELDS = struct.Struct('<QQQI')  # start, end, uncompressed size, crc (0)
_INDEX_HEAD = struct.Struct('<HI')  # channel id, byte length of the entries


def append_messages(writer: McapWriter, channel_ids: Sequence[int],
                    messages: Sequence[tuple[int, int, bytes]],
                    counts: Mapping[int, int] | None = None) -> tuple[int, int]:
    """Append (topic index, log time ns, CDR bytes) per message to the pending chunk, indexed
    and counted as ``McapWriter.write`` does; `channel_ids[topic index]` is the channel,
    `counts` the messages per topic index where the caller has them. Returns the earliest and
    latest log time of `messages` (ValueError if there is none). The chunk is not closed
    here, however large it grows (the caller checkpoints)."""
    if not messages:
        raise ValueError('append_messages: no messages')
    chunk = writer.chunk
    pos = chunk.bio.tell()
    index = chunk.msgs  # a channel's message index starts at its first message in the chunk
    parts: list[bytes] = []
    put = parts.append
    pack = _MESSAGE.pack
    for topic, t_ns, data in messages:
        cid = channel_ids[topic]
        index[cid].append((t_ns, pos))
        size = len(data)
        put(pack(_OP_MESSAGE, _MESSAGE_FIELDS + size, cid, 0, t_ns, t_ns))
        put(data)
        pos += _MESSAGE.size + size
    _ = chunk.bio.write(b''.join(parts))
    for topic, n in (Counter(m[0] for m in messages) if counts is None else counts).items():
        writer.channel_stats[channel_ids[topic]] += n
    lo, hi = min(m[1] for m in messages), max(m[1] for m in messages)
    writer.message_start_time = min(lo, writer.message_start_time)
    writer.message_end_time = max(hi, writer.message_end_time)
    chunk.message_start_time = min(lo, chunk.message_start_time)
    chunk.message_end_time = max(hi, chunk.message_end_time)
    return lo, hi


def close_chunk(writer: McapWriter) -> None:
    """``McapWriter.close_chunk``: the pending chunk compressed, its message indexes after it,
    its chunk index kept for the summary, a new pending chunk."""
    chunk, bio = writer.chunk, writer.bio
    compressed = writer.compressor(chunk.bio.getvalue())
    rec = BytesIO()
    _ = rec.write(_CHUNK_FIELDS.pack(chunk.message_start_time, chunk.message_end_time,
                                     chunk.bio.tell(), 0))
    write_string(rec, writer.compression)
    _ = rec.write(_U64.pack(len(compressed)))
    _ = rec.write(compressed)
    chunk_start = bio.tell()
    write_record(bio, _OP_CHUNK, rec)
    chunk_end = bio.tell()

    offsets: list[tuple[int, int]] = []
    for cid, msgs in chunk.msgs.items():
        offsets.append((cid, bio.tell()))
        entries = struct.pack(f'<{2 * len(msgs)}Q', *itertools.chain.from_iterable(msgs))
        rec = BytesIO()
        _ = rec.write(_INDEX_HEAD.pack(cid, len(entries)))
        _ = rec.write(entries)
        write_record(bio, _OP_MESSAGE_INDEX, rec)

    rec = BytesIO()
    _ = rec.write(struct.pack('<QQQQI', chunk.message_start_time, chunk.message_end_time,
                              chunk_start, chunk_end - chunk_start, len(offsets) * 10))
    for cid, offset in offsets:
        _ = rec.write(struct.pack('<HQ', cid, offset))
    _ = rec.write(_U64.pack(bio.tell() - chunk_end))
    write_string(rec, writer.compression)
    _ = rec.write(struct.pack('<QQ', len(compressed), chunk.bio.tell()))
    writer.chunks.append(rec)
    writer.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
