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

import os
from pathlib import Path
from typing import Iterable

from .cdr_layout import decode_topic
from .containers import RunData, TopicData
from .recover import list_mcap_files, read_with_anyreader, read_mcap_stream
from .typestore import (READ_TOPICS, RECEIVED_COUNTS_KEY, REQUIRED_TOPICS, TOPICS, BagError,
                        msg_dirs, parse_received_counts, received_counts_custom_data,
                        repo_typestore)

# The reader's public names, wherever they are defined.
__all__ = ["READ_TOPICS", "RECEIVED_COUNTS_KEY", "REQUIRED_TOPICS", "TOPICS", "BagError", "RunData",
           "TopicData", "msg_dirs", "parse_received_counts", "plain_read", "read_raw", "read_run",
           "received_counts_custom_data", "repo_typestore"]


def resolve_bag(path: str | os.PathLike) -> Path:
    """The bag a path names: the path itself, or the ``bag/`` of a run directory.

    Parameters
    ----------
    path : path
        A rosbag2 directory, a ``.mcap`` file, or the directory ``rsra run --out DIR``
        wrote (``DIR/bag`` beside ``run.json``).

    Returns
    -------
    Path
        ``path/bag`` when ``path`` is a directory with no ``metadata.yaml`` or ``.mcap`` of
        its own and a ``bag/`` subdirectory; else ``path``.

    Raises
    ------
    BagError
        ``path`` does not exist.
    """
    p = Path(path)
    if not p.exists():
        raise BagError(f'bag not found: {p}')
    if (p.is_dir() and not (p / 'metadata.yaml').exists() and not list_mcap_files(p)
            and (p / 'bag').is_dir()):
        return p / 'bag'
    return p


def read_raw(bag: str | os.PathLike):
    """The raw CDR messages of a bag, tolerating a recording that was never finalized.

    A finalized bag is read with rosbags' ``AnyReader``; a directory without
    ``metadata.yaml``, or a file whose summary or footer rosbags cannot open, is read with
    the non-seeking MCAP stream reader (then ``truncated`` may be True). Shared by
    :func:`read_run`, the replay node and ``rsra replay-check``.

    Parameters
    ----------
    bag : path
        A rosbag2 directory, a directory with only ``*.mcap``, one ``.mcap`` file, or a run
        directory with ``bag/`` (:func:`resolve_bag`).

    Returns
    -------
    tuple
        ``(raws, msgtypes, store, custom, truncated, warnings)``: ``raws`` topic -> list of
        CDR bytes in log order, ``msgtypes`` topic -> type name, ``store`` a typestore that
        decodes them, ``custom`` the metadata's custom data (or None), ``truncated`` bool,
        ``warnings`` list of str.

    Raises
    ------
    BagError
        Missing path; a directory with no ``.mcap`` file; an empty ``.mcap`` file; a bad
        MCAP magic; corrupt metadata; any other rosbags read error; no ``rsra_msgs``
        definitions found (:func:`repo_typestore`).
    """
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag2 import ReaderError
    path = resolve_bag(bag)
    warnings: list[str] = []
    files = list_mcap_files(path)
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
            raws, msgtypes, store, custom = read_with_anyreader(path)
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
        raws, msgtypes, store, truncated = read_mcap_stream(files)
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
                run.topics[topic], run.decoder[topic] = decode_topic(
                    raws[topic], msgtypes[topic], store)
            except Exception as err:  # noqa: BLE001
                raise BagError(f'cannot decode {topic} ({msgtypes[topic]}): {err}') from None
    return run


def plain_read(bag: str | os.PathLike) -> int:
    """Benchmark baseline: open with rosbags' AnyReader and deserialize every message.

    Parameters
    ----------
    bag : path
        A finalized rosbag2 bag directory or ``.mcap`` file (no fallback, no
        run-directory resolution).

    Returns
    -------
    int
        Number of messages read.

    Raises
    ------
    BagError
        No ``rsra_msgs`` definitions found (:func:`repo_typestore`); rosbags' own errors
        pass through unchanged.
    """
    from rosbags.highlevel import AnyReader
    n = 0
    with AnyReader([Path(bag)], default_typestore=repo_typestore()) as reader:
        for conn, _ts, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n
