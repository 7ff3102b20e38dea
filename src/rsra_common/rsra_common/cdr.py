"""The one CDR layout reader of rsra-hil: encapsulation, byte order, alignment (no rclpy).

A serialized ROS 2 message starts with a 4-byte encapsulation header: a big-endian
``uint16`` representation id and two option bytes. The body's fields are aligned to
their size relative to the end of that header, up to a maximum alignment that depends
on the representation. Every hand-written decoder (the controller's per-step inputs in
:mod:`rsra_common.interfaces`, the bag reader's fixed-layout path, the recorder's log
time) takes its byte order and alignment from :func:`encoding`.

Representations (DDS-XTypes 1.3, 7.6.3.1.2):

====== ============= ================================================ ==========
id     name          body                                             here
====== ============= ================================================ ==========
0x0000 CDR_BE        plain XCDR1, big-endian, max alignment 8         decoded
0x0001 CDR_LE        plain XCDR1, little-endian, max alignment 8      decoded
0x0006 CDR2_BE       plain XCDR2 (final types), max alignment 4       decoded
0x0007 CDR2_LE       plain XCDR2 (final types), max alignment 4       decoded
0x0002 PL_CDR_BE     XCDR1 parameter list (mutable types)             refused
0x0003 PL_CDR_LE                                                      refused
0x0008 D_CDR2_BE     XCDR2 with DHEADERs (appendable types)           refused
0x0009 D_CDR2_LE                                                      refused
0x000a PL_CDR2_BE    XCDR2 parameter list (mutable types)             refused
0x000b PL_CDR2_LE                                                     refused
====== ============= ================================================ ==========

rsra-hil's messages are plain structs, so a conforming peer sends one of the decoded
four (Fast DDS sends CDR_LE). A refused or malformed message raises :class:`CdrError`;
the consumer counts and logs it and carries on.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field

__all__ = ["CdrError", "Encoding", "encoding", "ENCAPSULATIONS", "REFUSED", "header_stamp_ns",
           "HEADER_SIZE"]

#: Size of the encapsulation header [bytes]; alignment is relative to its end.
HEADER_SIZE = 4


class CdrError(ValueError):
    """A serialized message this reader does not decode (names the reason)."""


@dataclass(frozen=True)
class Encoding:
    """Byte order and alignment rule of one encapsulation, with ready-made structs.

    Attributes
    ----------
    id : int
        Representation id of the encapsulation header (``0x0001`` for CDR_LE).
    name : str
        Its DDS-XTypes name.
    order : {"<", ">"}
        struct/numpy byte-order prefix.
    max_align : int
        Largest alignment [bytes]: 8 for XCDR1, 4 for XCDR2.
    u32, i32u32, u64, f64x3, f64x6 : struct.Struct
        Precompiled structs in this byte order (``I``, ``iI``, ``Q``, ``3d``, ``6d``).
    """

    id: int
    name: str
    order: str          # struct/numpy byte-order prefix: "<" or ">"
    max_align: int      # 8 for XCDR1, 4 for XCDR2
    u32: struct.Struct = field(init=False, repr=False, compare=False)
    i32u32: struct.Struct = field(init=False, repr=False, compare=False)
    u64: struct.Struct = field(init=False, repr=False, compare=False)
    f64x3: struct.Struct = field(init=False, repr=False, compare=False)
    f64x6: struct.Struct = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        o = self.order
        for name, fmt in (("u32", "I"), ("i32u32", "iI"), ("u64", "Q"), ("f64x3", "3d"),
                          ("f64x6", "6d")):
            object.__setattr__(self, name, struct.Struct(o + fmt))

    def align(self, off: int, size: int) -> int:
        """Move an offset up to the alignment of a primitive of ``size`` bytes.

        Parameters
        ----------
        off : int
            Absolute offset into the serialized bytes [bytes], the 4-byte encapsulation
            header included.
        size : int
            Size of the primitive to be read at the offset [bytes], > 0.

        Returns
        -------
        int
            The smallest offset ``>= off`` whose distance from the end of the header is a
            multiple of ``min(size, max_align)``.
        """
        n = size if size < self.max_align else self.max_align
        return off + (-(off - HEADER_SIZE) % n)

    def dtype(self, code: str) -> str:
        """A numpy dtype string in this encoding's byte order.

        Parameters
        ----------
        code : str
            A numpy dtype string with or without a byte-order prefix (``'<f8'``, ``'=u4'``,
            ``'u1'``).

        Returns
        -------
        str
            ``code`` with its leading ``<``, ``>`` or ``=`` replaced by :attr:`order`;
            a code without such a prefix (1-byte codes) is returned unchanged.
        """
        return self.order + code[1:] if code[0] in "<>=" else code


ENCAPSULATIONS = {
    0x0000: Encoding(0x0000, "CDR_BE", ">", 8),
    0x0001: Encoding(0x0001, "CDR_LE", "<", 8),
    0x0006: Encoding(0x0006, "CDR2_BE", ">", 4),
    0x0007: Encoding(0x0007, "CDR2_LE", "<", 4),
}
REFUSED = {0x0002: "PL_CDR_BE", 0x0003: "PL_CDR_LE", 0x0008: "D_CDR2_BE", 0x0009: "D_CDR2_LE",
           0x000A: "PL_CDR2_BE", 0x000B: "PL_CDR2_LE"}
_BY_BYTES = {(eid >> 8, eid & 0xFF): enc for eid, enc in ENCAPSULATIONS.items()}


def encoding(raw) -> Encoding:
    """The :class:`Encoding` named by the encapsulation header of serialized bytes.

    Parameters
    ----------
    raw : bytes-like
        A serialized message, starting with its 4-byte encapsulation header.

    Returns
    -------
    Encoding
        One of the four decoded representations of :data:`ENCAPSULATIONS`.

    Raises
    ------
    CdrError
        If ``raw`` is shorter than :data:`HEADER_SIZE`, or its representation id is one of
        :data:`REFUSED` (parameter-list or DHEADER forms) or is unknown.
    """
    if len(raw) < HEADER_SIZE:
        raise CdrError(f"{len(raw)} bytes: shorter than the CDR encapsulation header")
    enc = _BY_BYTES.get((raw[0], raw[1]))
    if enc is None:
        eid = raw[0] << 8 | raw[1]
        what = REFUSED.get(eid)
        raise CdrError(f"encapsulation 0x{eid:04x} ({what}) is not decoded: rsra-hil messages "
                       f"are plain structs (CDR or CDR2)" if what else
                       f"unknown encapsulation 0x{eid:04x}")
    return enc


def header_stamp_ns(raw) -> int:
    """The leading ``builtin_interfaces/Time`` of a serialized message, in nanoseconds.

    The first field of a message with a ``std_msgs/Header`` (its stamp), or of
    ``rosgraph_msgs/Clock``: ``int32 sec`` then ``uint32 nanosec``.

    Parameters
    ----------
    raw : bytes-like
        A serialized message, starting with its encapsulation header.

    Returns
    -------
    int
        ``sec * 10**9 + nanosec`` [ns].

    Raises
    ------
    CdrError
        If the encapsulation is refused or unknown (see :func:`encoding`), or ``raw``
        holds fewer than 8 bytes after the header.
    """
    enc = encoding(raw)
    if len(raw) < HEADER_SIZE + 8:
        raise CdrError(f"{len(raw)} bytes: too short for a time stamp")
    sec, nsec = enc.i32u32.unpack_from(raw, HEADER_SIZE)
    return sec * 1_000_000_000 + nsec
