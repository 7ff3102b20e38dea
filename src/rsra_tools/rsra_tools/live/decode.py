"""The few fields the live view's derived channels need, read straight from CDR bytes.

The server sees every step's messages; a generic deserializer costs ~25 us a message, these
read only what the envelope needs (a few us). Byte order and alignment come from
:mod:`rsra_common.cdr` (every encapsulation it decodes); the acceleration reader is
:func:`rsra_common.interfaces.accel_from_cdr`. A malformed message raises
:class:`rsra_common.cdr.CdrError`. Tested against rosbags' deserializer.
"""
from __future__ import annotations

import struct

import numpy as np

from rsra_common.cdr import HEADER_SIZE, CdrError, encoding

__all__ = ["truth_from_cdr", "rotor_from_cdr", "command_from_cdr", "enabled_from_cdr"]


def _after_header(raw):
    """``(encoding, stamp_ns, offset after Header.frame_id)``."""
    enc = encoding(raw)
    if len(raw) < HEADER_SIZE + 12:
        raise CdrError(f"{len(raw)} bytes: too short for a Header")
    sec, nsec = enc.i32u32.unpack_from(raw, HEADER_SIZE)
    (n,) = enc.u32.unpack_from(raw, HEADER_SIZE + 8)
    off = HEADER_SIZE + 12 + n
    if off > len(raw):
        raise CdrError(f"frame_id of {n} bytes runs past the end ({len(raw)} bytes)")
    return enc, sec * 1_000_000_000 + nsec, off


def _need(raw, end, what):
    if end > len(raw):
        raise CdrError(f"{what}: {len(raw)} bytes, need {end}")


def truth_from_cdr(raw):
    """The step, stamp and samples of a TruthAccel message.

    Parameters
    ----------
    raw : bytes
        One serialized ``rsra_msgs/TruthAccel`` message, encapsulation header included
        (any encapsulation :func:`rsra_common.cdr.encoding` decodes).

    Returns
    -------
    tuple
        ``(step, stamp_ns, sample_period_s, samples)``: step (int), header stamp [ns],
        sub-step sample period [s], samples ndarray (M, 6) float in ACCEL_FIELDS order.

    Raises
    ------
    rsra_common.cdr.CdrError
        An encapsulation ``encoding`` refuses, or a message too short for its fields.
        Also when the six sample arrays differ in length.
    """
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    _need(raw, off + 20, "TruthAccel")
    (step,) = enc.u64.unpack_from(raw, off)
    (sp,) = struct.unpack_from(enc.order + "d", raw, off + 8)
    off += 20                                  # step, sample_period_s, points (uint32)
    cols = []
    for _ in range(6):
        off = enc.align(off, 4)
        _need(raw, off + 4, "TruthAccel")
        (n,) = enc.u32.unpack_from(raw, off)
        off = enc.align(off + 4, 8) if n else off + 4
        _need(raw, off + 8 * n, "TruthAccel")
        cols.append(np.frombuffer(raw, enc.dtype("<f8"), n, off))
        off += 8 * n
    if len({len(c) for c in cols}) != 1:
        raise CdrError("TruthAccel: sample arrays of different lengths")
    return step, stamp, sp, np.column_stack(cols).astype(float)


def rotor_from_cdr(raw):
    """The step, stamp and rotor reference of a RotorState message.

    Parameters
    ----------
    raw : bytes
        One serialized ``rsra_msgs/RotorState`` message, encapsulation header included
        (any encapsulation :func:`rsra_common.cdr.encoding` decodes).

    Returns
    -------
    tuple
        ``(step, stamp_ns, azimuth, omega, n_blades)``: step (int), header stamp [ns],
        blade-1 azimuth [rad], rotor speed [rad/s], blade count (int).

    Raises
    ------
    rsra_common.cdr.CdrError
        An encapsulation ``encoding`` refuses, or a message too short for its fields.
    """
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    _need(raw, off + 25, "RotorState")
    (step,) = enc.u64.unpack_from(raw, off)
    az, om = struct.unpack_from(enc.order + "2d", raw, off + 8)
    return step, stamp, az, om, raw[off + 24]


def command_from_cdr(raw):
    """The step, stamp and swashplate command of a SwashplateCommand message.

    Parameters
    ----------
    raw : bytes
        One serialized ``rsra_msgs/SwashplateCommand`` message, encapsulation header included
        (any encapsulation :func:`rsra_common.cdr.encoding` decodes).

    Returns
    -------
    tuple
        ``(step, stamp_ns, u)``: step (int), header stamp [ns], ``u`` ndarray (4,) [rad]
        in COMMAND_FIELDS order.

    Raises
    ------
    rsra_common.cdr.CdrError
        An encapsulation ``encoding`` refuses, or a message too short for its fields.
    """
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    _need(raw, off + 12, "SwashplateCommand")
    (step,) = enc.u64.unpack_from(raw, off)
    (n,) = enc.u32.unpack_from(raw, off + 8)   # source string
    off = enc.align(off + 12 + n, 8)
    _need(raw, off + 32, "SwashplateCommand")
    return step, stamp, np.array(struct.unpack_from(enc.order + "4d", raw, off))


def enabled_from_cdr(raw):
    """The step, stamp and ``enabled`` flag of a ControllerStatus message.

    Parameters
    ----------
    raw : bytes
        One serialized ``rsra_msgs/ControllerStatus`` message, encapsulation header included
        (any encapsulation :func:`rsra_common.cdr.encoding` decodes).

    Returns
    -------
    tuple
        ``(step, stamp_ns, enabled)``: step (int), header stamp [ns], bool.

    Raises
    ------
    rsra_common.cdr.CdrError
        An encapsulation ``encoding`` refuses, or a message too short for its fields.
    """
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    _need(raw, off + 12, "ControllerStatus")
    (step,) = enc.u64.unpack_from(raw, off)
    (n,) = enc.u32.unpack_from(raw, off + 8)   # mode string
    _need(raw, off + 13 + n, "ControllerStatus")
    return step, stamp, bool(raw[off + 12 + n])
