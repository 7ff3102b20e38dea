"""Fixed-layout CDR serialisation in batches: many messages of one type written from numpy
columns, with no Python object per message.

A message type whose strings and sequence lengths are the same in every message (every run
topic: the frame ids, the source, the filter names and the blade and sample counts are fixed
for a run) has one byte layout. :func:`message_layout` takes it from one *template* message
serialised by rosbags (``Typestore.serialize_cdr``), so the encapsulation header, string
bytes, length prefixes and alignment padding are rosbags' own; :func:`fill_fields` then
writes every numeric field of ``n`` messages at once through strided views
(:func:`rsra_tools.bag.cdr_layout._layout` gives the offsets, the same walk the reader uses).
:func:`serialize_batch` is the two together. tests/test_cdr_batch.py checks the bytes against
rosbags' per-message serialisation for every run topic type.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from . import cdr_layout

__all__ = ["MessageLayout", "message_layout", "fill_fields", "serialize_batch",
           "LayoutError"]


class LayoutError(ValueError):
    """A message type or a column set that the batch writer cannot serialise."""


@dataclass(frozen=True)
class MessageLayout:
    """One message type's fixed CDR layout.

    Attributes
    ----------
    template : np.ndarray
        (size,) uint8: the template message's CDR bytes (strings, prefixes, padding).
    fields : dict
        Flattened field name (``header.stamp.sec``, ``u_dot``, ...) -> ``(offset, dtype,
        count)``: byte offset in the message, numpy dtype, element count (None: a scalar).
    """

    template: np.ndarray
    fields: dict[str, tuple[int, np.dtype, int | None]]

    @property
    def size(self) -> int:
        """Byte length (int) of one message of this layout, the template's length."""
        return int(self.template.shape[0])


def message_layout(template_msg, msgtype: str, store) -> MessageLayout:
    """The fixed layout of ``msgtype`` messages shaped like ``template_msg``.

    Parameters
    ----------
    template_msg : rosbags message
        A message of ``msgtype`` whose strings and sequence lengths every message of the
        batch shares; it is serialised once with ``store.serialize_cdr``.
    msgtype : str
        Its message type name (``rsra_msgs/msg/RotorState``).
    store : rosbags Typestore
        The typestore that knows ``msgtype``.

    Returns
    -------
    MessageLayout
        The template's CDR bytes (a copy) and every numeric field's offset, dtype, count.

    Raises
    ------
    LayoutError
        A field the fixed-layout walk does not know (nested sequences, wide strings), or
        an encapsulation :func:`rsra_common.cdr.encoding` refuses.
    """
    raw = bytes(store.serialize_cdr(template_msg, msgtype))
    try:
        fields, _ = cdr_layout.message_layout(raw, msgtype, store)
    except cdr_layout.UnsupportedLayout as err:
        raise LayoutError(f"{msgtype}: {err}") from None
    return MessageLayout(np.frombuffer(raw, np.uint8).copy(),
                         {name: (off, np.dtype(dt), count) for name, off, dt, count in fields})


def fill_fields(rows: np.ndarray, start: int, layout: MessageLayout,
                columns: Mapping[str, Any]) -> None:
    """Write every numeric field of ``layout`` into ``rows[:, start:start + layout.size]``.

    Parameters
    ----------
    rows : np.ndarray
        (n, row_bytes) uint8, C-contiguous, already holding the template at ``start``.
    start : int
        Byte offset of the message in each row.
    layout : MessageLayout
    columns : mapping
        Field name -> value: (n,) or (n, count) arrays, or a scalar / (count,) array for
        a value every message shares. Integer columns must fit the field's type (an int64
        step into uint64, nanoseconds into uint32); other values are cast with numpy's
        ``same_kind`` rule (never a float into an integer or bool field).

    Raises
    ------
    LayoutError
        A field of the layout without a column, a column the layout does not have, or an
        integer out of its field's range.
    TypeError
        A column numpy's ``same_kind`` rule does not cast into its field.
    """
    missing = sorted(set(layout.fields) - set(columns))
    extra = sorted(set(columns) - set(layout.fields))
    if missing or extra:
        raise LayoutError(f"columns do not match the message fields: missing {missing}, "
                          f"unknown {extra}")
    if rows.dtype != np.uint8 or rows.ndim != 2 or not rows.flags.c_contiguous:
        raise LayoutError("rows must be a C-contiguous (n, row_bytes) uint8 array")
    n, width = rows.shape
    if start < 0 or start + layout.size > width:
        raise LayoutError(f"a {layout.size}-byte message at {start} overflows {width}-byte rows")
    for name, (off, dt, count) in layout.fields.items():
        shape = (n,) if count is None else (n, count)
        strides = (width,) if count is None else (width, dt.itemsize)
        view = np.ndarray(shape, dt, rows, start + off, strides)
        _put(view, np.asarray(columns[name]), name)


def _put(view: np.ndarray, col: np.ndarray, name: str) -> None:
    """``view[...] = col``: integers into integer fields checked against the field's range,
    anything else by numpy's ``same_kind`` rule (never a float into an integer or bool)."""
    if view.dtype.kind in "iu" and col.dtype.kind in "iu":
        info = np.iinfo(view.dtype)
        if col.size and (col.min() < info.min or col.max() > info.max):
            raise LayoutError(f"{name}: values outside {view.dtype} "
                              f"[{info.min}, {info.max}]")
        np.copyto(view, col, casting="unsafe")
    else:
        np.copyto(view, col, casting="same_kind")


def serialize_batch(template_msg, msgtype: str, store, columns: Mapping[str, Any],
                    n: int) -> np.ndarray:
    """``n`` messages of ``msgtype`` as an (n, size) uint8 array, one CDR message a row.

    Parameters
    ----------
    template_msg : rosbags message
        The template of :func:`message_layout`.
    msgtype : str
        Its message type name.
    store : rosbags Typestore
        The typestore that knows ``msgtype``.
    columns : mapping
        Field name -> value for every numeric field, as in :func:`fill_fields`.
    n : int
        Number of messages (rows).

    Returns
    -------
    ndarray, shape (n, size), uint8
        Row i is the CDR bytes of message i (encapsulation header included).

    Raises
    ------
    LayoutError
        As :func:`message_layout` and :func:`fill_fields`.
    TypeError
        A column numpy's ``same_kind`` rule does not cast into its field.
    """
    layout = message_layout(template_msg, msgtype, store)
    rows = np.empty((n, layout.size), np.uint8)
    rows[:] = layout.template
    fill_fields(rows, 0, layout, columns)
    return rows
