"""rosbag2 (MCAP storage) writer for raw CDR messages, with small, flushed chunks (no rclpy).

:class:`RunBagWriter` is the recorder's storage: rosbags'
``Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)`` (so
``metadata.yaml``, schemas, summary and chunk index are exactly rosbags'
rosbag2 format), plus a chunk policy that rosbags does not expose:

* rosbags closes an MCAP chunk only when it exceeds 1 MiB and never flushes
  the file, so a SIGKILLed recording at 500 Hz could lose several seconds.
  Here the pending chunk is closed when it holds ``chunk_bytes`` (default
  256 KiB) or is 0.8 ``chunk_period_s`` old (default period 0.1 s wall time;
  the 20 % margin covers the writer's tick and queue), and every closed chunk
  (with its message indexes) is flushed to the OS at once. A killed recorder
  therefore loses at most the last ``chunk_period_s`` of what it had received
  (tests/test_realtime.py measures it at full rate); :func:`rsra_tools.bag.read.read_run`
  reads the rest and reports ``truncated``.
* The chunk policy uses rosbags 0.11's ``McapWriter.close_chunk`` (private
  API, pinned in requirements.lock). If a rosbags version lacks it, the
  writer still works with rosbags' own 1 MiB chunks (``small_chunks`` False).

Log time
--------
Each message's MCAP log/publish time is its header stamp (``/clock``: the
clock value), read straight from the CDR bytes (every run topic starts with
``builtin_interfaces/Time``), not the receive time: two identical lockstep
runs give bags with identical messages and timestamps, and the bag's time
axis is simulation time (a lockstep run starts at 1970-01-01 00:00:00 in
tools that show wall-clock dates).
"""
from __future__ import annotations

import struct
import tempfile
import time
from io import BytesIO
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Iterator, Mapping

from rsra_common.cdr import CdrError, header_stamp_ns
from rsra_common.interfaces import STATION_TOPICS
from rsra_tools.bag.read import TOPICS, received_counts_custom_data, repo_typestore

if TYPE_CHECKING:
    from rosbags.rosbag2.storage_mcap import McapWriter

__all__ = ['RunBagWriter', 'BagDirError', 'check_bag_dir', 'stamp_ns_from_cdr']

#: An MCAP message record's header: opcode, length, channel, sequence, log and publish time.
_MESSAGE = struct.Struct('<BQHIQQ')


class _IndexRecord:
    """A finished MCAP chunk-index record: bytes with the two methods rosbags'
    ``write_record`` uses."""

    __slots__ = ('_data',)

    def __init__(self, data: bytes):
        self._data = data

    def tell(self) -> int:
        return len(self._data)

    def getbuffer(self) -> bytes:
        return self._data


class _SpilledChunkIndex:
    """rosbags' ``McapWriter.chunks`` kept in an anonymous temporary file, not in memory.

    rosbags holds one chunk-index record per closed chunk until ``close()`` writes the
    summary: with chunks every 80 ms that grew the recorder by ~3 KB/s (11 MB an hour). Here
    each record is appended to a temporary file (length-prefixed) and read back, in order,
    when the summary is written; the recorder's memory stays flat however long it records.
    """

    _LEN = struct.Struct('<I')

    def __init__(self) -> None:
        self._file = tempfile.TemporaryFile(prefix='rsra-mcap-index-')
        self._n = 0

    def append(self, record: BytesIO | _IndexRecord) -> None:
        data = record.getvalue() if hasattr(record, 'getvalue') else bytes(record.getbuffer())
        self._file.write(self._LEN.pack(len(data)))
        self._file.write(data)
        self._n += 1

    def __len__(self) -> int:
        return self._n

    def __iter__(self) -> Iterator[_IndexRecord]:
        f = self._file
        f.flush()
        f.seek(0)
        for _ in range(self._n):
            (n,) = self._LEN.unpack(f.read(4))
            yield _IndexRecord(f.read(n))
        f.seek(0, 2)


class BagDirError(Exception):
    """The output bag directory cannot be used (message names the problem)."""


def stamp_ns_from_cdr(raw: bytes | memoryview) -> int:
    """Header stamp (or Clock value) [ns] of a serialized run message.

    Every run topic's first field is a ``builtin_interfaces/Time`` (header stamp, or
    ``clock`` for rosgraph_msgs/Clock), at offset 4 after the CDR encapsulation header, in
    the byte order that header names (:func:`rsra_common.cdr.header_stamp_ns`).

    Parameters
    ----------
    raw : bytes or memoryview
        One serialized message, encapsulation header included.

    Returns
    -------
    int
        The stamp [ns]; 0 for a negative or zero stamp and for an encapsulation
        :mod:`rsra_common.cdr` refuses (such messages are still recorded; never raises
        ``CdrError``).
    """
    try:
        ns = header_stamp_ns(raw)
    except CdrError:
        return 0
    return ns if ns > 0 else 0


def check_bag_dir(path: str | Path) -> Path:
    """Refuse an existing non-empty directory (or a file) as a bag directory; return the path.

    An existing empty directory is removed (rosbags' writer creates the directory itself
    and refuses existing paths).

    Parameters
    ----------
    path : str or Path
        The bag directory to be written.

    Returns
    -------
    Path
        ``path``, which does not exist on return.

    Raises
    ------
    BagDirError
        ``path`` exists and is not a directory, or is a non-empty directory.
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise BagDirError(f'bag_dir {path} exists and is not a directory; '
                              'refusing to overwrite it (choose a new bag_dir)')
        if any(path.iterdir()):
            raise BagDirError(f'bag_dir {path} exists and is not empty; refusing to '
                              'overwrite a recorded bag (choose a new bag_dir)')
        path.rmdir()
    return path


class RunBagWriter:
    """Write raw CDR run messages into a new rosbag2 MCAP bag directory.

    Parameters
    ----------
    path : path
        Bag directory to create (must not exist or be empty).
    topics : iterable of str, optional
        Topics to record (default every run topic of ``interfaces.TOPICS``).
        Connections for all of them are added at open, so an empty topic is
        still listed in the bag.
    types : mapping topic -> msgtype, optional
        Types of topics outside ``TOPICS``.
    chunk_bytes, chunk_period_s
        Chunk policy (see module docstring).
    """

    def __init__(self, path: str | Path, topics: Iterable[str] | None = None,
                 types: Mapping[str, str] | None = None, chunk_bytes: int = 256 * 1024,
                 chunk_period_s: float = 0.1) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.storage_mcap import McapWriter
        self.path = check_bag_dir(path)
        alltypes = {**TOPICS, **STATION_TOPICS}     # the station topics: only when asked
        alltypes.update(types or {})
        self.topics = list(TOPICS if topics is None else topics)
        unknown = [t for t in self.topics if t not in alltypes]
        if unknown:
            raise BagDirError('no message type known for topic(s): ' + ', '.join(unknown))
        self.chunk_bytes = int(chunk_bytes)
        self.chunk_period_s = float(chunk_period_s)
        store = repo_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._conn = {t: self._writer.add_connection(t, alltypes[t], typestore=store)
                      for t in self.topics}
        self.counts = {t: 0 for t in self.topics}
        storage = self._writer.storage
        #: rosbags' MCAP storage when it has the chunk API the chunk policy uses, else None
        self._mcap: McapWriter | None = storage if isinstance(storage, McapWriter) and all(
            hasattr(storage, a) for a in ('close_chunk', 'chunk', 'bio', 'chunks')) else None
        self.small_chunks = self._mcap is not None
        if self._mcap is not None and isinstance(self._mcap.chunks, list) \
                and not self._mcap.chunks:
            # rosbags types the index a list of BytesIO; this duck type has what it uses
            self._mcap.chunks = _SpilledChunkIndex()  # type: ignore[assignment]
        self._chunk_started = time.monotonic()
        self._nchunks = 0
        self.closed = False
        # the message record written here, not through rosbags' Writer.write (a BytesIO and
        # five writes per message): the same bytes and counts, without the objects
        self.direct = self._mcap is not None and self.chunk_bytes <= 2**20 and all(
            hasattr(storage, a) for a in ('channel_stats', 'message_start_time',
                                          'message_end_time')) and hasattr(self._writer, 'counts')
        self._cid = {t: c.id for t, c in self._conn.items()}
        # Schemas and channels sit in the first chunk: write them out now, so a
        # recording killed before its first data chunk is still a valid MCAP file.
        self._close_chunk()

    @property
    def mcap_path(self) -> Path:
        """The MCAP file being written (the bag directory if rosbags has not opened one)."""
        return Path(self._writer.storage.path) if self._writer.storage else self.path

    def write(self, topic: str, raw: bytes | memoryview, stamp_ns: int | None = None) -> None:
        """Append one serialized message.

        Parameters
        ----------
        topic : str
            One of the writer's topics (KeyError for another).
        raw : bytes or memoryview
            The message's CDR bytes, encapsulation header included.
        stamp_ns : int, optional
            Its MCAP log and publish time [ns]; default its header stamp
            (:func:`stamp_ns_from_cdr`).
        """
        if stamp_ns is None:
            stamp_ns = stamp_ns_from_cdr(raw)
        if self.direct:
            self._write_record(self._cid[topic], stamp_ns, raw)
        else:
            self._writer.write(self._conn[topic], stamp_ns, raw)
        self.counts[topic] += 1
        if self._mcap is not None and self._mcap.chunk.bio.tell() >= self.chunk_bytes:
            self._close_chunk()

    def _write_record(self, cid: int, ts: int, raw: bytes | memoryview) -> None:
        """What rosbags' ``Writer.write`` + ``McapWriter.write`` do for one message (no
        per-message compression; chunks close here at ``chunk_bytes``, below rosbags' 1 MiB)."""
        w = self._writer
        st = self._mcap
        if st is None:
            raise RuntimeError('direct writes need the MCAP chunk API')
        ch = st.chunk
        bio = ch.bio
        ch.msgs[cid].append((ts, bio.tell()))
        bio.write(_MESSAGE.pack(0x05, 22 + len(raw), cid, 0, ts, ts))
        bio.write(raw)
        if ts < ch.message_start_time:
            ch.message_start_time = ts
        if ts > ch.message_end_time:
            ch.message_end_time = ts
        if ts < st.message_start_time:
            st.message_start_time = ts
        if ts > st.message_end_time:
            st.message_end_time = ts
        st.channel_stats[cid] += 1
        w.counts[cid] += 1
        if ts < w.min_timestamp:
            w.min_timestamp = ts
        if ts > w.max_timestamp:
            w.max_timestamp = ts

    def tick(self) -> None:
        """Close the pending chunk if it is older than ``chunk_period_s`` (call when idle, too)."""
        if self.small_chunks and \
                time.monotonic() - self._chunk_started >= 0.8 * self.chunk_period_s:
            self._close_chunk()

    def _close_chunk(self) -> None:
        self._chunk_started = time.monotonic()
        storage = self._mcap
        if storage is None:
            return
        if storage.chunk.bio.tell():
            if not storage.chunk.msgs:  # schemas/channels only: a valid empty time range
                storage.chunk.message_start_time = storage.chunk.message_end_time = 0
            storage.close_chunk()
        if len(storage.chunks) != self._nchunks or self._nchunks == 0:
            self._nchunks = len(storage.chunks)
            storage.bio.flush()

    def close(self, received: Mapping[str, int] | None = None) -> None:
        """Finalize: received counts into ``custom_data``, MCAP summary, ``metadata.yaml``
        (idempotent).

        Parameters
        ----------
        received : mapping, optional
            Topic -> messages received; default the counts written.
        """
        if self.closed:
            return
        counts = dict(self.counts if received is None else received)
        self._writer.set_custom_data(*received_counts_custom_data(counts))
        self._writer.close()
        self.closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
