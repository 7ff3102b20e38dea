"""Nodes stop with the process that started them (no rclpy here).

:func:`watch_parent` starts a daemon thread that polls ``os.getppid()``; when the parent
changes (it died: the node was re-parented to init or a subreaper) the node sends itself
``SIGTERM``, which its normal stop handler turns into an orderly exit (the recorder
finalizes its bag). This works whoever started the node (``rsra run``, ``ros2 launch``,
``ros2 run``, a test) and whatever killed the parent, SIGKILL included. ``rsra run``
additionally sets a parent-death signal in each child before exec
(:func:`rsra_tools.runs.orchestrate.die_with_parent`).

A node started directly by init (parent pid 1, e.g. a systemd unit) is not watched.
Set ``RSRA_NO_PARENT_WATCH=1`` to keep a node running after its parent exits.
"""
from __future__ import annotations

import os
import signal
import threading

__all__ = ["watch_parent", "STOP_SIGNALS", "ignore_stop_signals"]

#: Signals every rsra node treats as "stop now, cleanly" (SIGHUP: the terminal went away).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def ignore_stop_signals() -> None:
    """Ignore further stop signals (:data:`STOP_SIGNALS`); call once the node is stopping.

    A Ctrl-C under ``ros2 launch`` reaches every node twice (the terminal signals the whole
    process group, then launch signals each node). A Python handler does not outlive the
    interpreter's finalization (CPython resets it to SIG_DFL), so a second SIGINT arriving
    while the node exits would kill it (exit code -2, "process has died"); SIG_IGN stays.
    SIGKILL still ends a node whose bounded stop hangs.

    Raises
    ------
    ValueError
        If called from a thread other than the main thread (:func:`signal.signal`).
    """
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)


def watch_parent(period_s: float = 0.25, sig: int = signal.SIGTERM) -> threading.Thread | None:
    """Send ``sig`` to this process once its parent has gone.

    Parameters
    ----------
    period_s : float
        Poll period of ``os.getppid()`` [s].
    sig : int
        Signal sent to this process when the parent pid changes.

    Returns
    -------
    threading.Thread or None
        The started daemon watcher thread; ``None`` (nothing watched) if the parent is
        init (pid <= 1) or ``RSRA_NO_PARENT_WATCH`` is set to anything but ``""``/``"0"``.
    """
    parent = os.getppid()
    if parent <= 1 or os.environ.get("RSRA_NO_PARENT_WATCH", "") not in ("", "0"):
        return None
    stop = threading.Event()

    def watch():
        while not stop.wait(period_s):
            if os.getppid() != parent:
                os.kill(os.getpid(), sig)
                return

    t = threading.Thread(target=watch, name="parent-watch", daemon=True)
    t.start()
    return t
