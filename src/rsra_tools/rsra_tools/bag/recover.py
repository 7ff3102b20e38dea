"""Raw readers: rosbags' ``AnyReader`` for a finalized bag, and the ``mcap`` library's
non-seeking stream reader for a recording that was never finalized (read up to the last
complete chunk, reported truncated)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from .typestore import BagError, repo_typestore

_MCAP_MAGIC = b'\x89MCAP0\r\n'


def read_with_anyreader(path: Path) -> tuple[dict, dict, Any, dict | None]:
    """Raw messages per topic of a finalized bag, read with rosbags' ``AnyReader``.

    Parameters
    ----------
    path : Path
        A rosbag2 directory or ``.mcap`` file.

    Returns
    -------
    tuple
        ``(raws, msgtypes, typestore, custom)``: topic -> list of CDR bytes in log order,
        topic -> type name, the reader's typestore (types from the bag's definitions), and
        the metadata's ``custom_data`` (None if absent).

    Raises
    ------
    BagError
        No ``rsra_msgs`` definitions found (:func:`.typestore.repo_typestore`).
    rosbags.highlevel.AnyReaderError, rosbags.rosbag2.ReaderError
        A bag rosbags cannot open (no summary or footer, bad metadata), passed through.
    """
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


def read_mcap_stream(mcap_files: list[Path]) -> tuple[dict, dict, Any, bool]:
    """Raw messages per topic from possibly truncated MCAP files (non-seeking).

    A read error past the file header, or a file without a footer, marks the result
    truncated; the messages read up to there are kept. Schemas stored in the bag
    (``ros2msg``) are registered in the typestore in preference to the repo's.

    Parameters
    ----------
    mcap_files : list of Path
        The bag's ``.mcap`` files, in order.

    Returns
    -------
    tuple
        ``(raws, msgtypes, typestore, truncated)``: topic -> list of CDR bytes, topic ->
        type name, a typestore that decodes them, and whether any file was cut short.

    Raises
    ------
    BagError
        A file that does not start with the MCAP magic, or no ``rsra_msgs`` definitions
        found (:func:`.typestore.repo_typestore`).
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


def list_mcap_files(path: Path) -> list[Path]:
    """The ``*.mcap`` files of a bag directory, sorted (a file path: itself).

    Parameters
    ----------
    path : Path
        A bag directory or a file.

    Returns
    -------
    list of Path
        Sorted ``path/*.mcap`` for a directory (possibly empty), else ``[path]``.
    """
    return sorted(path.glob('*.mcap')) if path.is_dir() else [path]
