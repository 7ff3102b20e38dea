"""Read rsra-hil runs from rosbag2 MCAP bags into numpy arrays (no rclpy).

The reader is :func:`read_run`. It opens the bag with rosbags' ``AnyReader``
(types from the message definitions stored in the bag, so bags recorded with
other versions of ``rsra_msgs`` still decode) and falls back to the ``mcap``
library's non-seeking :class:`mcap.stream_reader.StreamReader` when the file
has no summary/footer (recorder SIGKILLed): such a bag is read up to the last
complete chunk and reported ``truncated``.

Decoding
--------
Each message is decoded once. For a topic whose messages all have the same
CDR layout (same byte length and same string/sequence length prefixes, which
holds for every run topic: frame ids, sources and array sizes are constant
over a run) the fields are cut out of the joined raw buffer with
``numpy.ndarray`` strided views: no per-message Python work beyond the read
itself. The layout is computed by walking the first message with the
typestore's field definitions and is verified against rosbags'
``deserialize_cdr`` of the first and last message; if anything disagrees
(variable layouts, big-endian CDR, nested sequences) that topic falls back to
``deserialize_cdr`` per message. Both paths give the same arrays.

Received-count metadata
-----------------------
The recorder stores what it received per topic in the bag's
``metadata.yaml`` ``custom_data`` under :data:`RECEIVED_COUNTS_KEY` as a JSON
object ``{topic: count}`` (rosbags: ``writer.set_custom_data(*received_counts_custom_data(c))``).
The helpers live here for now (:func:`received_counts_custom_data`,
:func:`parse_received_counts`); move them to a shared ``bag_meta`` module when
the recorder lands.

Nothing is ever written into the input bag.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from rsra_common import interfaces as _interfaces

# Run topics and their types (the data contract, owned by rsra_common.interfaces).
TOPICS: dict[str, str] = dict(_interfaces.TOPICS)
#: Topics :func:`read_run` decodes by default: the run topics plus the truth channel
#: (judging only; absent from bags recorded before it existed).
READ_TOPICS: dict[str, str] = dict(TOPICS)
#: Topics without which a run cannot be analysed.
REQUIRED_TOPICS = (_interfaces.ACCEL, _interfaces.ROTOR_STATE)

RECEIVED_COUNTS_KEY = 'rsra.received_counts'

_MCAP_MAGIC = b'\x89MCAP0\r\n'


class BagError(Exception):
    """A bag that cannot be read as an rsra-hil run (message names the problem)."""


# --------------------------------------------------------------------------
# received-count metadata (shared with the recorder; see module docstring)

def received_counts_custom_data(counts: Mapping[str, int]) -> tuple[str, str]:
    """``(key, value)`` for rosbags' ``Writer.set_custom_data`` (values must be str)."""
    return RECEIVED_COUNTS_KEY, json.dumps({str(k): int(v) for k, v in counts.items()},
                                           sort_keys=True)


def parse_received_counts(custom_data: Mapping[str, str] | None) -> dict[str, int] | None:
    """Received counts from a bag's ``custom_data`` mapping, or None if absent/invalid."""
    if not custom_data or RECEIVED_COUNTS_KEY not in custom_data:
        return None
    try:
        value = json.loads(custom_data[RECEIVED_COUNTS_KEY])
        return {str(k): int(v) for k, v in value.items()}
    except (ValueError, TypeError, AttributeError):
        return None


# --------------------------------------------------------------------------
# types

def _default_store_name():
    from rosbags.typesys import Stores
    return getattr(Stores, 'ROS2_KILTED', None) or Stores.LATEST


def msg_dirs() -> list[Path]:
    """Candidate directories holding ``rsra_msgs/msg/*.msg`` (env, source tree, install)."""
    dirs = []
    if env := os.environ.get('RSRA_MSG_DIR'):
        dirs.append(Path(env))
    dirs.append(Path(__file__).resolve().parents[2] / 'rsra_msgs' / 'msg')  # source tree
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / 'share' / 'rsra_msgs' / 'msg')
    return dirs


def repo_typestore():
    """rosbags typestore with the ROS 2 standard types plus ``rsra_msgs`` from .msg files.

    Raises
    ------
    BagError
        If no ``rsra_msgs/msg`` directory is found.
    """
    from rosbags.typesys import get_typestore, get_types_from_msg
    store = get_typestore(_default_store_name())
    for d in msg_dirs():
        files = sorted(d.glob('*.msg'))
        if files:
            types = {}
            for f in files:
                types.update(get_types_from_msg(f.read_text(), f'rsra_msgs/msg/{f.stem}'))
            store.register(types)
            return store
    raise BagError('rsra_msgs .msg definitions not found (set RSRA_MSG_DIR)')


# --------------------------------------------------------------------------
# result

@dataclass
class TopicData:
    """Decoded numeric fields of one topic.

    Attributes
    ----------
    msgtype : str
    t : ndarray, shape (n,)
        Header stamp (``/clock``: the clock value) [s], simulation time.
    fields : dict[str, ndarray]
        Every numeric scalar field by flattened name (``'u_dot'``,
        ``'header.stamp.sec'``), shape (n,); fixed-length numeric sequences
        as shape (n, m). bool fields are bool arrays.
    last : object | None
        The last message fully deserialized (strings such as ``clock_mode``).
    first : object | None
        The first message fully deserialized.
    """
    msgtype: str
    t: np.ndarray
    fields: dict[str, np.ndarray]
    last: Any = None
    first: Any = None

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]


@dataclass
class RunData:
    """A recorded run, as :func:`read_run` returns it.

    Attributes
    ----------
    path : str
    topics : dict[str, TopicData]
        Run topics present in the bag (empty topics omitted).
    messages : dict[str, int]
        Messages read per topic (all topics in the bag, run topics or not).
    received : dict[str, int] | None
        The recorder's received counts from the bag metadata, if present.
    truncated : bool
        The bag ended before its summary (recording killed): data read up to
        the last complete chunk.
    warnings : list[str]
    decoder : dict[str, str]
        Per topic ``'numpy'`` (fixed-layout fast path) or ``'rosbags'``.
    """
    path: str
    topics: dict[str, TopicData] = field(default_factory=dict)
    messages: dict[str, int] = field(default_factory=dict)
    received: dict[str, int] | None = None
    truncated: bool = False
    warnings: list[str] = field(default_factory=list)
    decoder: dict[str, str] = field(default_factory=dict)


# --------------------------------------------------------------------------
# fixed-layout CDR decoding

_PRIM = {
    'bool': ('?', 1), 'byte': ('u1', 1), 'char': ('u1', 1), 'octet': ('u1', 1),
    'int8': ('i1', 1), 'uint8': ('u1', 1), 'int16': ('<i2', 2), 'uint16': ('<u2', 2),
    'int32': ('<i4', 4), 'uint32': ('<u4', 4), 'int64': ('<i8', 8), 'uint64': ('<u8', 8),
    'float32': ('<f4', 4), 'float64': ('<f8', 8), 'float': ('<f4', 4), 'double': ('<f8', 8),
}


class _Unsupported(Exception):
    pass


def _layout(raw: bytes, msgtype: str, store) -> tuple[list, list]:
    """Field offsets of one CDR message (byte order and alignment from its encapsulation,
    :func:`rsra_common.cdr.encoding`: CDR or CDR2, either byte order).

    Returns ``(fields, prefixes)``: fields ``(name, offset, dtype, count)``
    (count None for a scalar) and the offsets of every uint32 length prefix,
    whose values must be equal across messages for the layout to be shared.
    Alignment is relative to the end of the 4-byte encapsulation header.
    """
    from rosbags.typesys.base import Nodetype
    from rsra_common.cdr import HEADER_SIZE, CdrError, encoding
    try:
        enc = encoding(raw)
    except CdrError as err:
        raise _Unsupported(str(err)) from None
    fields: list = []
    prefixes: list = []
    pos = 0                     # offset in the body (after the encapsulation header)
    body = memoryview(raw)[HEADER_SIZE:]
    u4 = enc.dtype('<u4')

    def align(n):
        nonlocal pos
        pos = enc.align(pos + HEADER_SIZE, n) - HEADER_SIZE   # the one alignment rule

    def u32():
        nonlocal pos
        align(4)
        prefixes.append(pos + HEADER_SIZE)      # offset in the raw message
        if pos + 4 > len(body):
            raise _Unsupported('walked past end')
        (n,) = np.frombuffer(body, u4, 1, pos)
        pos += 4
        return int(n)

    def walk(typename: str, prefix: str):
        nonlocal pos
        for name, (ntype, detail) in store.fielddefs[typename][1]:
            full = prefix + name
            if ntype == Nodetype.NAME:
                walk(detail, full + '.')
            elif ntype == Nodetype.BASE:
                tname = detail[0]
                if tname == 'string':
                    n = u32()  # (not `pos += u32()`: u32 moves pos itself)
                    pos += n
                elif tname in _PRIM:
                    dt, size = _PRIM[tname]
                    align(size)
                    fields.append((full, pos + HEADER_SIZE, enc.dtype(dt), None))
                    pos += size
                else:
                    raise _Unsupported(tname)
            elif ntype in (Nodetype.SEQUENCE, Nodetype.ARRAY):
                (etype, edetail), count = detail
                if ntype == Nodetype.SEQUENCE:
                    count = u32()
                if etype == Nodetype.BASE and edetail[0] == 'string':
                    for _ in range(count):  # e.g. filter_names: skipped, prefixes checked
                        n = u32()
                        pos += n
                    continue
                if etype != Nodetype.BASE or edetail[0] not in _PRIM:
                    raise _Unsupported('sequence of non-primitive')
                dt, size = _PRIM[edetail[0]]
                if count:
                    align(size)
                fields.append((full, pos + HEADER_SIZE, enc.dtype(dt), count))
                pos += size * count
            else:
                raise _Unsupported(str(ntype))
            if pos > len(body):
                raise _Unsupported('walked past end')

    walk(msgtype, '')
    return fields, prefixes


def _flatten(msg, prefix='') -> dict[str, Any]:
    """Numeric leaves of a deserialized message by flattened name."""
    out = {}
    for name in getattr(msg, '__dataclass_fields__', ()):
        v = getattr(msg, name)
        if isinstance(v, (bool, int, float, np.integer, np.floating, np.bool_)):
            out[prefix + name] = v
        elif isinstance(v, np.ndarray):
            out[prefix + name] = v
        elif hasattr(v, '__dataclass_fields__'):
            out.update(_flatten(v, prefix + name + '.'))
    return out


def _decode_numpy(raws: list[bytes], msgtype: str, store, first, last) -> dict[str, np.ndarray]:
    fields, prefixes = _layout(raws[0], msgtype, store)
    size = len(raws[0])
    buf = b''.join(raws)
    n = len(raws)
    if len(buf) != n * size:
        raise _Unsupported('messages differ in length')
    rows = np.frombuffer(buf, np.uint8).reshape(n, size)
    for off in prefixes:  # same string/sequence lengths => same layout
        col = rows[:, off:off + 4]
        if not (col == col[0]).all():
            raise _Unsupported('length prefixes differ')
    out = {}
    for name, off, dt, count in fields:
        if count is None:
            arr = np.ndarray((n,), dt, buf, off, (size,))
        else:
            arr = np.ndarray((n, count), dt, buf, off, (size, np.dtype(dt).itemsize))
        out[name] = arr.copy()
    # self-check against rosbags' deserializer on the first and last message
    for idx, ref in ((0, first), (n - 1, last)):
        for name, value in _flatten(ref).items():
            if name not in out or not np.array_equal(np.asarray(out[name][idx]),
                                                     np.asarray(value)):
                raise _Unsupported(f'self-check failed on {name}')
    return out


def _decode_rosbags(raws: list[bytes], msgtype: str, store) -> dict[str, np.ndarray]:
    deser = store.deserialize_cdr
    rows = [_flatten(deser(r, msgtype)) for r in raws]
    out = {}
    for name in rows[0]:
        try:
            out[name] = np.array([r[name] for r in rows])
        except (KeyError, ValueError):  # ragged sequence: skip the field
            continue
    return out


def _decode_topic(raws: list[bytes], msgtype: str, store) -> tuple[TopicData, str]:
    from rsra_common.cdr import CdrError, encoding
    try:
        enc = encoding(raws[0])
    except CdrError as err:
        raise BagError(f'{msgtype}: {err}') from None
    if enc.max_align != 8:
        # rosbags' deserializer knows XCDR1 only: no self-check, no per-message fallback.
        raise BagError(f'{msgtype}: {enc.name} messages in the bag; the analysis reader '
                       f'decodes CDR_LE/CDR_BE (XCDR1) recordings only')
    first = store.deserialize_cdr(raws[0], msgtype)
    last = store.deserialize_cdr(raws[-1], msgtype)
    try:
        fields, how = _decode_numpy(raws, msgtype, store, first, last), 'numpy'
    except _Unsupported:
        fields, how = _decode_rosbags(raws, msgtype, store), 'rosbags'
    if 'header.stamp.sec' in fields:
        t = fields['header.stamp.sec'] + 1e-9 * fields['header.stamp.nanosec']
    elif 'clock.sec' in fields:
        t = fields['clock.sec'] + 1e-9 * fields['clock.nanosec']
    else:
        t = np.arange(len(raws), dtype=float)
    return TopicData(msgtype, np.asarray(t, float), fields, last, first), how


# --------------------------------------------------------------------------
# raw readers

def _read_anyreader(path: Path) -> tuple[dict, dict, Any, dict | None]:
    """Raw messages per topic via rosbags: ``(raws, msgtypes, typestore, custom)``."""
    from rosbags.highlevel import AnyReader
    with AnyReader([path], default_typestore=repo_typestore()) as reader:
        custom = None
        for r in reader.readers:  # rosbag2.Reader -> DirectoryReader.metadata.custom
            meta = getattr(getattr(r, 'storage', None), 'metadata', None)
            custom = getattr(meta, 'custom', None) or custom
        msgtypes = {c.topic: c.msgtype for c in reader.connections}
        raws: dict[str, list] = {t: [] for t in msgtypes}
        for conn, _ts, raw in reader.messages():
            raws[conn.topic].append(raw)
        return raws, msgtypes, reader.typestore, custom


def _read_stream(mcap_files: list[Path]) -> tuple[dict, dict, Any, bool]:
    """Raw messages per topic from possibly truncated MCAP files (non-seeking).

    Returns ``(raws, msgtypes, typestore, truncated)``.
    """
    from mcap.records import Channel, Footer, Message, Schema
    from mcap.stream_reader import StreamReader
    from rosbags.typesys import TypesysError, get_types_from_msg
    store = repo_typestore()
    raws: dict[str, list] = {}
    msgtypes: dict[str, str] = {}
    truncated = False
    registered: set[str] = set()
    for f in mcap_files:
        with f.open('rb') as fh:
            if fh.read(8) != _MCAP_MAGIC:
                raise BagError(f'corrupt bag file {f}: not an MCAP file (bad magic)')
            fh.seek(0)
            schemas: dict[int, Schema] = {}
            channels: dict[int, str] = {}
            seen_footer = False
            try:
                for rec in StreamReader(fh, skip_magic=False).records:
                    if isinstance(rec, Message):
                        topic = channels.get(rec.channel_id)
                        if topic is not None:
                            raws[topic].append(rec.data)
                    elif isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        schema = schemas.get(rec.schema_id)
                        if schema is None:
                            continue
                        if (schema.encoding == 'ros2msg' and schema.data
                                and schema.name not in registered):
                            registered.add(schema.name)
                            try:  # prefer the definition stored in the bag
                                store.register(get_types_from_msg(schema.data.decode(),
                                                                  schema.name))
                            except TypesysError:  # unparsable definition: keep the repo's
                                registered.discard(schema.name)
                        msgtypes[rec.topic] = schema.name
                        channels[rec.id] = rec.topic
                        raws.setdefault(rec.topic, [])
                    elif isinstance(rec, Footer):
                        seen_footer = True
            except Exception:  # noqa: BLE001 - any read error past the header = truncation
                truncated = True
            if not seen_footer:
                truncated = True
    return raws, msgtypes, store, truncated


def _mcap_files(path: Path) -> list[Path]:
    return sorted(path.glob('*.mcap')) if path.is_dir() else [path]


def read_raw(bag: str | os.PathLike):
    """The raw CDR messages of a bag, tolerating a recording that was never finalized.

    Returns ``(raws, msgtypes, store, custom, truncated, warnings)``: ``raws`` maps
    topic -> list of CDR bytes in log order, ``msgtypes`` topic -> type name, ``store``
    a typestore that decodes them, ``custom`` the metadata's custom data (or None).
    Shared by :func:`read_run`, the replay node and ``rsra replay-check``.

    Raises
    ------
    BagError
        Missing path, not a bag, empty or corrupt file.
    """
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag2 import ReaderError
    path = Path(bag)
    warnings: list[str] = []
    if not path.exists():
        raise BagError(f'bag not found: {path}')
    files = _mcap_files(path)
    if path.is_dir() and not files:
        if (path / 'metadata.yaml').exists():
            raise BagError(f'bag {path} has metadata.yaml but no .mcap file '
                           '(only MCAP storage is supported)')
        raise BagError(f'not a rosbag2 bag: no metadata.yaml or .mcap file in {path}')
    for f in files:
        if f.stat().st_size == 0:
            raise BagError(f'empty bag file: {f}')
    custom = None
    truncated = False
    use_stream = path.is_dir() and not (path / 'metadata.yaml').exists()
    if use_stream:
        warnings.append(f'{path} has no metadata.yaml (recording not finalized); '
                        'reading the .mcap stream')
    else:
        try:
            raws, msgtypes, store, custom = _read_anyreader(path)
        except (AnyReaderError, ReaderError) as err:
            text = str(err)
            if 'magic' in text.lower() and 'end magic' not in text.lower():
                raise BagError(f'corrupt bag {path}: {text}') from None
            if 'metadata' in text.lower() or 'yaml' in text.lower():
                raise BagError(f'corrupt bag metadata in {path}: {text}') from None
            use_stream = True  # no/invalid summary or footer: try a truncated read
            warnings.append(f'rosbags could not open {path} ({text}); '
                            'reading the .mcap stream')
        except BagError:
            raise
        except Exception as err:  # noqa: BLE001 - surface as a bag problem
            raise BagError(f'cannot read bag {path}: {type(err).__name__}: {err}') from None
    if use_stream:
        raws, msgtypes, store, truncated = _read_stream(files)
        if truncated:
            warnings.append('bag is truncated (no MCAP summary/footer or partial last '
                            'chunk): analysed as far as it goes')
    return raws, msgtypes, store, custom, truncated, warnings


def read_run(bag: str | os.PathLike, topics: Iterable[str] | None = None,
             required: Iterable[str] = REQUIRED_TOPICS) -> RunData:
    """Read an rsra-hil run from a rosbag2 MCAP bag directory (or a bare .mcap file).

    Parameters
    ----------
    bag : path
        rosbag2 directory (``metadata.yaml`` + ``*.mcap``), a directory with
        only ``*.mcap`` (recording killed before ``metadata.yaml`` was
        written), or one ``.mcap`` file.
    topics : iterable of str, optional
        Topics to decode (default :data:`READ_TOPICS`). All topics are counted.
    required : iterable of str
        Topics that must be present with at least one message.

    Returns
    -------
    RunData

    Raises
    ------
    BagError
        Missing path, not a bag, empty bag, corrupt file, missing required topics.
    """
    path = Path(bag)
    want = set(READ_TOPICS if topics is None else topics)
    run = RunData(str(path))
    raws, msgtypes, store, custom, run.truncated, run.warnings = read_raw(path)
    run.messages = {t: len(v) for t, v in sorted(raws.items())}
    run.received = parse_received_counts(custom)
    if run.received is not None and not run.truncated:
        for topic, n in run.received.items():
            if run.messages.get(topic, 0) != n:
                run.warnings.append(f'{topic}: recorder received {n} messages, bag holds '
                                    f'{run.messages.get(topic, 0)}')
    if sum(run.messages.values()) == 0:
        raise BagError(f'bag {path} has no messages')
    missing = [t for t in required if not raws.get(t)]
    if missing:
        raise BagError(f'bag {path} lacks required topics (or they are empty): '
                       + ', '.join(missing))
    for topic in sorted(want):
        if raws.get(topic):
            try:
                run.topics[topic], run.decoder[topic] = _decode_topic(
                    raws[topic], msgtypes[topic], store)
            except Exception as err:  # noqa: BLE001
                raise BagError(f'cannot decode {topic} ({msgtypes[topic]}): {err}') from None
    return run


def plain_read(bag: str | os.PathLike) -> int:
    """Benchmark baseline: open with rosbags' AnyReader and deserialize every message.

    Returns the number of messages read.
    """
    from rosbags.highlevel import AnyReader
    n = 0
    with AnyReader([Path(bag)], default_typestore=repo_typestore()) as reader:
        for conn, _ts, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n
