"""Console output shared by the ``rsra`` subcommands."""
from __future__ import annotations

import sys


def say(to_stderr: bool, text: str) -> None:
    """Print a progress line, flushed.

    Parameters
    ----------
    to_stderr : bool
        Print to stderr (when stdout carries JSON, ``--json``) instead of stdout.
    text : str
    """
    print(text, file=sys.stderr if to_stderr else sys.stdout, flush=True)
