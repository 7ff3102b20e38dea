"""Where the shipped configuration lives: installed share dir first, then the source tree."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["config_dir", "config_path"]


def config_dir() -> Path:
    """The ``config/`` tree: ``$RSRA_CONFIG_DIR``, the installed ``share/rsra_common/config``,
    or the repository's ``config/`` when running from a source checkout."""
    env = os.environ.get("RSRA_CONFIG_DIR")
    if env:
        return Path(env)
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory("rsra_common")) / "config"
        if share.is_dir():
            return share
    except Exception:  # not installed with ament, or no ament_index_python
        pass
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        share = Path(prefix) / "share" / "rsra_common" / "config"
        if prefix and share.is_dir():
            return share
    return Path(__file__).resolve().parents[3] / "config"


def config_path(name: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("rsra_hover_model.yaml")``."""
    return config_dir() / name
