"""How ``rsra run`` ends: its exit codes (``rsra run --help``) and its closing lines."""
from __future__ import annotations

import sys

from rsra_tools.console import say

__all__ = ["EPILOG", "closing"]

EPILOG = """exit codes:
  0  the run finished and every per-step topic is complete in the bag
  1  the run failed (a node died, start-up timed out, an unexpected error)
  2  bad input (a named option or config field; nothing was started)
  3  the run finished but lost data: a per-step topic holds fewer messages than were
     published (analysis.json completeness, the report, the last line)
  4  the simulator's divergence guard fired
  128+N  stopped by signal N (the partial bag is kept and analysed)"""


def closing(to_stderr: bool, result: dict, code: int, exit_data_lost: int = 3) -> int:
    """Print the run's last lines (its real-time verdict, any data lost); return its exit code.

    Parameters
    ----------
    to_stderr : bool
        stdout carries JSON (``--json``): the lines go to stderr.
    result : dict
        The run's analysis result (``realtime``, ``completeness``).
    code : int
        The exit code so far.
    exit_data_lost : int
        The code for a per-step topic that is short (see :data:`EPILOG`).

    Returns
    -------
    int
        ``code`` if not 0; else ``exit_data_lost`` when a per-step topic is short, else 0.
    """
    from rsra_tools.analysis.verdict import completeness_lines, is_short
    rt = result.get("realtime")
    if rt is not None:
        say(to_stderr, f"real time: {rt['verdict']}"
                       + (f" ({'; '.join(rt['reasons'])})" if rt["reasons"] else ""))
    if result.get("completeness") is None:
        say(to_stderr, "completeness not checked (no published counts in the bag)")
    if is_short(result):
        print(f"rsra run: data lost: {', '.join(completeness_lines(result))} (exit "
              f"{exit_data_lost})", file=sys.stderr if to_stderr else sys.stdout)
        return code or exit_data_lost
    if code == 0:
        say(to_stderr, "complete: every per-step topic holds every published message")
    return code
