"""Where the shipped configuration lives: ``$RSRA_CONFIG_DIR``, the installed share, the tree.

The repository's ``config/`` is the single source of truth; ``rsra_bringup`` installs it
into ``share/rsra_bringup/config`` (colcon build, or a ROS distribution package).
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["config_dir", "config_path", "CONFIG_PACKAGE"]

#: The package whose share directory holds the installed config/ tree.
CONFIG_PACKAGE = "rsra_bringup"


def config_dir() -> Path:
    """The ``config/`` tree: the first found of three places.

    1. ``$RSRA_CONFIG_DIR`` (used as given, not checked to exist);
    2. ``share/rsra_bringup/config`` of the first ``AMENT_PREFIX_PATH`` prefix that has
       it (as ``ament_index_python.get_package_share_directory`` searches);
    3. the source checkout's ``config/`` (running from the tree without an install).

    Returns
    -------
    Path

    Raises
    ------
    FileNotFoundError
        If none of the three exists.
    """
    env = os.environ.get("RSRA_CONFIG_DIR")
    if env:
        return Path(env)
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        share = Path(prefix) / "share" / CONFIG_PACKAGE / "config"
        if prefix and share.is_dir():
            return share
    tree = Path(__file__).resolve().parents[3] / "config"
    if tree.is_dir():
        return tree
    raise FileNotFoundError(
        f"no rsra-hil config/ found: install {CONFIG_PACKAGE} (colcon build; source "
        f"install/setup.bash), or set RSRA_CONFIG_DIR")


def config_path(name: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("rsra_hover_model.yaml")``.

    Parameters
    ----------
    name : str
        File name (or relative path) under ``config/``.

    Returns
    -------
    Path
        ``config_dir() / name``; the file itself is not checked to exist.

    Raises
    ------
    FileNotFoundError
        If no ``config/`` tree is found (:func:`config_dir`).
    """
    return config_dir() / name
