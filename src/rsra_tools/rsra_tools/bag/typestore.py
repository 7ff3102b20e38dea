"""The bag contract without ROS: run topics, the recorder's received-count metadata and a
rosbags typestore that knows ``rsra_msgs`` from its .msg files."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Mapping

from rsra_common import interfaces as _interfaces

# Run topics and their types (the data contract, owned by rsra_common.interfaces).
TOPICS: dict[str, str] = dict(_interfaces.TOPICS)
#: Topics :func:`read_run` decodes by default: the run topics plus the truth channel
#: (judging only; absent from bags recorded before it existed).
READ_TOPICS: dict[str, str] = {**TOPICS, **_interfaces.STATION_TOPICS}
#: Topics without which a run cannot be analysed.
REQUIRED_TOPICS = (_interfaces.ACCEL, _interfaces.ROTOR_STATE)

RECEIVED_COUNTS_KEY = 'rsra.received_counts'

_MCAP_MAGIC = b'\x89MCAP0\r\n'


class BagError(Exception):
    """A bag that cannot be read as an rsra-hil run (message names the problem)."""


# --------------------------------------------------------------------------
# received-count metadata (shared with the recorder: ``custom_data`` of ``metadata.yaml``)

def received_counts_custom_data(counts: Mapping[str, int]) -> tuple[str, str]:
    """``(key, value)`` for rosbags' ``Writer.set_custom_data`` (values must be str).

    Parameters
    ----------
    counts : mapping of str to int
        Messages received per topic.

    Returns
    -------
    (str, str)
        :data:`RECEIVED_COUNTS_KEY` and the counts as a JSON object, keys sorted.

    Raises
    ------
    ValueError, TypeError
        A count ``int()`` does not convert.
    """
    return RECEIVED_COUNTS_KEY, json.dumps({str(k): int(v) for k, v in counts.items()},
                                           sort_keys=True)


def parse_received_counts(custom_data: Mapping[str, str] | None) -> dict[str, int] | None:
    """Received counts from a bag's ``custom_data`` mapping, or None if absent or invalid.

    Parameters
    ----------
    custom_data : mapping of str to str, or None
        The bag metadata's custom data.

    Returns
    -------
    dict of str to int, or None
        Topic -> count; None when the key is missing or its value is not a JSON object of
        integer-convertible counts (never raises for bad data).
    """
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
    dirs.append(Path(__file__).resolve().parents[3] / 'rsra_msgs' / 'msg')  # source tree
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
