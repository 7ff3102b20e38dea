"""Whole MCAP chunks of fixed-layout messages, written from numpy rows into a rosbags writer.

An in-process run publishes the same topics at every step, each message of a fixed layout
(:mod:`.cdr_batch`). One step is then one fixed-size *row*: the MCAP message records
(opcode 0x05, length, channel id, sequence 0, log and publish time, CDR data) of every topic in
a fixed order. :class:`StepRows` builds blocks of such rows and :func:`write_chunk` writes a
block as one MCAP chunk with its message indexes and its chunk-index entry, into the storage
of an open rosbags ``Writer`` (rosbags 0.11's ``McapWriter``: ``bio``, ``chunks``,
``channel_stats``, ``compressor``, ``compression``), updating the counts its ``close()``
writes into the summary and ``metadata.yaml``. The schemas, channels, summary and metadata
stay rosbags' own; the records are the ones rosbags' ``McapWriter.write`` would write for the
same messages in the same order (log time = publish time = the step's stamp, sequence 0).

Chunking: rosbags' default of about 1 MiB uncompressed per chunk, rounded to whole steps
(:data:`CHUNK_BYTES`), and the writer's own compression (none unless the Writer was set to
``CompressionMode.STORAGE``): a run's bag is written once after the run, read whole by the
analysis, and not compressing keeps both the writer and the four readers cheap.
"""
from __future__ import annotations

import struct
from io import BytesIO
from typing import Any, Mapping, Sequence

import numpy as np

from .cdr_batch import MessageLayout, fill_fields

__all__ = ["StepRows", "write_chunk", "close_pending_chunk", "CHUNK_BYTES"]

#: Target uncompressed chunk size [bytes] (rosbags closes its chunks past 1 MiB too).
CHUNK_BYTES = 1 << 20

_HEADER = struct.Struct("<BQHIQQ")     # opcode, record length, channel, sequence, log, publish
_LOG_AT, _PUBLISH_AT = 15, 23          # byte offsets of the two times in a message record


class StepRows:
    """The per-step row of MCAP message records for a fixed list of (channel id, layout).

    Parameters
    ----------
    parts : sequence of (int, MessageLayout)
        Channel id and layout of each message of a step, in the order they are written.
    """

    def __init__(self, parts: Sequence[tuple[int, MessageLayout]]):
        self.parts = list(parts)
        pieces, self.record_at, self.data_at = [], [], []
        pos = 0
        for cid, lay in self.parts:
            self.record_at.append(pos)
            self.data_at.append(pos + _HEADER.size)
            pieces.append(_HEADER.pack(0x05, 22 + lay.size, cid, 0, 0, 0))
            pieces.append(lay.template.tobytes())
            pos += _HEADER.size + lay.size
        self.template = np.frombuffer(b"".join(pieces), np.uint8)
        self.width = pos
        self._buf: np.ndarray | None = None   # the rows block() reuses (template once)

    def steps_per_chunk(self, chunk_bytes: int = CHUNK_BYTES) -> int:
        """Whole steps in a chunk of about ``chunk_bytes`` (at least one).

        Parameters
        ----------
        chunk_bytes : int
            Target uncompressed chunk size [bytes], default :data:`CHUNK_BYTES`.

        Returns
        -------
        int
            ``max(1, chunk_bytes // width)``.
        """
        return max(1, chunk_bytes // self.width)

    def block(self, stamps_ns: np.ndarray, columns: Sequence[Mapping[str, Any]]) -> np.ndarray:
        """The (m, width) uint8 rows of m steps: every message's fields and both times written.

        The rows are a view of one buffer that the next call overwrites (write them first):
        the template is copied into it once (again only when a longer block is asked for), and
        every call writes every numeric field and both times.

        Parameters
        ----------
        stamps_ns : ndarray, shape (m,)
            Log and publish time of each step [ns], cast to uint64.
        columns : sequence of mapping
            ``columns[i]`` fills message i of the step (field name -> (m,) or (m, count)
            values, or a shared scalar), see :func:`.cdr_batch.fill_fields`.

        Returns
        -------
        ndarray, shape (m, width), uint8
            The MCAP message records of each step, one row a step.

        Raises
        ------
        LayoutError
            A column set that does not match its layout, or an integer out of its field's
            range (:func:`.cdr_batch.fill_fields`).
        TypeError
            A column that ``same_kind`` casting does not put into its field.
        """
        m = len(stamps_ns)
        if self._buf is None or self._buf.shape[0] < m:
            self._buf = np.empty((m, self.width), np.uint8)
            self._buf[:] = self.template
        rows = self._buf[:m]
        for (_, lay), at, cols in zip(self.parts, self.data_at, columns):
            fill_fields(rows, at, lay, cols)
        ts = np.asarray(stamps_ns, np.uint64)
        for at in self.record_at:
            for off in (_LOG_AT, _PUBLISH_AT):
                np.ndarray((m,), "<u8", rows, at + off, (self.width,))[:] = ts
        return rows


def _u64(v: int) -> bytes:
    return int(v).to_bytes(8, "little")


def _string(s: str) -> bytes:
    b = s.encode()
    return len(b).to_bytes(4, "little") + b


def _record(opcode: int, body: bytes) -> bytes:
    return bytes([opcode]) + _u64(len(body)) + body


def close_pending_chunk(writer) -> None:
    """Close rosbags' pending chunk so that the batches that follow start a chunk of their own.

    The pending chunk holds the schemas and channels written at ``add_connection``; an
    empty pending chunk is left as it is, one without messages gets a 0..0 time range.

    Parameters
    ----------
    writer : rosbags.rosbag2.Writer
        An open writer with MCAP storage (rosbags 0.11's ``McapWriter``).
    """
    storage = writer.storage
    if storage.chunk.bio.tell():
        if not storage.chunk.msgs:          # no messages: a valid empty time range
            storage.chunk.message_start_time = storage.chunk.message_end_time = 0
        storage.close_chunk()


def write_chunk(writer, rows: StepRows, block: np.ndarray, stamps_ns: np.ndarray) -> None:
    """Write ``block`` as one MCAP chunk of an open rosbags ``Writer``, with its indexes.

    Writes the chunk record, one message-index record per channel and the chunk-index
    entry, and updates the writer's and storage's message counts and time range, as
    rosbags' ``Writer.write`` would for the same messages. An empty block writes nothing.

    Parameters
    ----------
    writer : rosbags.rosbag2.Writer
        An open writer with MCAP storage whose pending chunk is empty
        (:func:`close_pending_chunk`).
    rows : StepRows
        The row layout ``block`` was built with.
    block : ndarray, shape (m, rows.width), uint8
        From ``rows.block(stamps_ns, ...)``.
    stamps_ns : ndarray, shape (m,)
        The steps' stamps [ns] (the block's log times), cast to uint64.

    Raises
    ------
    RuntimeError
        rosbags' pending chunk is not empty.
    """
    storage = writer.storage
    m = len(stamps_ns)
    if m == 0:
        return
    if storage.chunk.bio.tell():
        raise RuntimeError("rosbags' pending chunk is not empty: close it first")
    ts = np.asarray(stamps_ns, np.uint64)
    start, end = int(ts.min()), int(ts.max())
    data = memoryview(np.ascontiguousarray(block)).cast("B")   # type: ignore[arg-type]
    packed = storage.compressor(data)
    comp = _string(storage.compression)
    head = _u64(start) + _u64(end) + _u64(len(data)) + (0).to_bytes(4, "little") + comp
    bio = storage.bio
    chunk_start = bio.tell()
    bio.write(b"\x06" + _u64(len(head) + 8 + len(packed)) + head + _u64(len(packed)))
    bio.write(packed)                       # the records, not copied again
    chunk_end = bio.tell()
    index = np.empty((m, 2), "<u8")
    index[:, 0] = ts
    steps = np.arange(m, dtype=np.uint64) * np.uint64(rows.width)
    offsets = []
    for (cid, _), at in zip(rows.parts, rows.record_at):
        index[:, 1] = steps + np.uint64(at)
        offsets.append((cid, bio.tell()))
        bio.write(_record(0x07, cid.to_bytes(2, "little") + (16 * m).to_bytes(4, "little")
                          + index.tobytes()))
    _add_chunk_index(storage, start, end, chunk_start, chunk_end, offsets, len(packed),
                     len(data))
    _count(writer, rows, m, start, end)


def _add_chunk_index(storage, start, end, chunk_start, chunk_end, offsets, packed_size,
                     size) -> None:
    rec = BytesIO()
    rec.write(_u64(start) + _u64(end) + _u64(chunk_start) + _u64(chunk_end - chunk_start))
    rec.write((10 * len(offsets)).to_bytes(4, "little"))
    for cid, off in offsets:
        rec.write(cid.to_bytes(2, "little") + _u64(off))
    rec.write(_u64(storage.bio.tell() - chunk_end) + _string(storage.compression)
              + _u64(packed_size) + _u64(size))
    storage.chunks.append(rec)


def _count(writer, rows: StepRows, m: int, start: int, end: int) -> None:
    """What rosbags' ``Writer.write`` and ``McapWriter.write`` count per message."""
    storage = writer.storage
    for cid, _ in rows.parts:
        storage.channel_stats[cid] += m
        writer.counts[cid] += m
    storage.message_start_time = min(start, storage.message_start_time)
    storage.message_end_time = max(end, storage.message_end_time)
    writer.min_timestamp = min(start, writer.min_timestamp)
    writer.max_timestamp = max(end, writer.max_timestamp)
