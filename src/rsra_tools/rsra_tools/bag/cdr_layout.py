"""Fixed-layout CDR decoding: a topic's fields cut out of the joined raw buffer with strided
numpy views, verified against rosbags' ``deserialize_cdr`` (the fallback, per message)."""
from __future__ import annotations

from typing import Any

import numpy as np

from .containers import TopicData
from .typestore import BagError


_PRIM = {
    'bool': ('?', 1), 'byte': ('u1', 1), 'char': ('u1', 1), 'octet': ('u1', 1),
    'int8': ('i1', 1), 'uint8': ('u1', 1), 'int16': ('<i2', 2), 'uint16': ('<u2', 2),
    'int32': ('<i4', 4), 'uint32': ('<u4', 4), 'int64': ('<i8', 8), 'uint64': ('<u8', 8),
    'float32': ('<f4', 4), 'float64': ('<f8', 8), 'float': ('<f4', 4), 'double': ('<f8', 8),
}


class UnsupportedLayout(Exception):
    """A message whose layout :func:`message_layout` does not walk (the generic decoder
    reads it instead)."""


def message_layout(raw: bytes, msgtype: str, store) -> tuple[list, list]:
    """Field offsets of one CDR message, walked with the typestore's field definitions.

    Byte order and alignment come from its encapsulation (:func:`rsra_common.cdr.encoding`:
    CDR or CDR2, either byte order); alignment is relative to the end of the 4-byte
    encapsulation header.

    Parameters
    ----------
    raw : bytes
        One serialized message, encapsulation header included.
    msgtype : str
        Its message type name (a key of ``store.fielddefs``).
    store : rosbags Typestore
        The typestore that knows ``msgtype`` and its nested types.

    Returns
    -------
    (list, list)
        ``fields``: ``(name, offset, dtype, count)`` per numeric leaf (flattened name,
        byte offset in ``raw``, numpy dtype in the message's byte order, element count or
        None for a scalar); ``prefixes``: the byte offset in ``raw`` of every uint32
        length prefix, whose values must be equal across messages for the layout to be
        shared.

    Raises
    ------
    UnsupportedLayout
        An encapsulation ``encoding`` refuses, a non-primitive base type, a sequence of
        non-primitives, another node type, or a walk past the end of ``raw``.
    """
    from rosbags.typesys.base import Nodetype
    from rsra_common.cdr import HEADER_SIZE, CdrError, encoding
    try:
        enc = encoding(raw)
    except CdrError as err:
        raise UnsupportedLayout(str(err)) from None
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
            raise UnsupportedLayout('walked past end')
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
                    raise UnsupportedLayout(tname)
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
                    raise UnsupportedLayout('sequence of non-primitive')
                dt, size = _PRIM[edetail[0]]
                if count:
                    align(size)
                fields.append((full, pos + HEADER_SIZE, enc.dtype(dt), count))
                pos += size * count
            else:
                raise UnsupportedLayout(str(ntype))
            if pos > len(body):
                raise UnsupportedLayout('walked past end')

    walk(msgtype, '')
    return fields, prefixes


def _flatten(msg, prefix='') -> dict[str, Any]:
    """Numeric leaves of a deserialized message by flattened name."""
    out: dict[str, Any] = {}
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
    fields, prefixes = message_layout(raws[0], msgtype, store)
    size = len(raws[0])
    buf = b''.join(raws)
    n = len(raws)
    if len(buf) != n * size:
        raise UnsupportedLayout('messages differ in length')
    rows = np.frombuffer(buf, np.uint8).reshape(n, size)
    for off in prefixes:  # same string/sequence lengths => same layout
        col = rows[:, off:off + 4]
        if not (col == col[0]).all():
            raise UnsupportedLayout('length prefixes differ')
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
                raise UnsupportedLayout(f'self-check failed on {name}')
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


def decode_topic(raws: list[bytes], msgtype: str, store: Any) -> tuple[TopicData, str]:
    """Every message of one topic into arrays: as strided views of a fixed layout when the
    messages have one, else through the generic decoder.

    Parameters
    ----------
    raws : list of bytes
        The topic's serialized messages, in order (at least one).
    msgtype : str
        Its message type (``rsra_msgs/msg/RotorState``).
    store
        The rosbags typestore that knows the type.

    Returns
    -------
    (TopicData, str)
        The fields by flattened name, and which decoder read them.

    Raises
    ------
    BagError
        An encapsulation the reader does not decode (only XCDR1, either byte order).
    """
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
    except UnsupportedLayout:
        fields, how = _decode_rosbags(raws, msgtype, store), 'rosbags'
    if 'header.stamp.sec' in fields:
        t = fields['header.stamp.sec'] + 1e-9 * fields['header.stamp.nanosec']
    elif 'clock.sec' in fields:
        t = fields['clock.sec'] + 1e-9 * fields['clock.nanosec']
    else:
        t = np.arange(len(raws), dtype=float)
    return TopicData(msgtype, np.asarray(t, float), fields, last, first), how

