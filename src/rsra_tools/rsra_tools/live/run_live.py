"""``rsra run --live``: the flags and the few steps the run command takes for the live view.

Kept here so the run command gains a handful of lines: :func:`add_arguments`,
:func:`check` (before anything starts: a port in use is a ConfigError naming it, exit 2),
:func:`node_parameters` (the recorder's ``live.*`` parameters: the recorder hosts the
view), :func:`start_inproc` / :func:`stop_inproc` (an in-process run feeds the
server from its loop) and :func:`report` (the node's counters, from its log).
"""
from __future__ import annotations

from pathlib import Path

from rsra_common.config import ConfigError

__all__ = ["add_arguments", "check", "node_parameters", "start_inproc", "stop_inproc",
           "report", "DEFAULT_PORT", "LOOPBACK"]

DEFAULT_PORT = 8765
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def add_arguments(parser) -> None:
    """Add ``--live``, ``--live-port`` and ``--live-host`` to the run command's parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--live", action="store_true",
                        help="serve the run on a Foxglove WebSocket (and a dashboard page on the "
                             "next port) while it runs")
    parser.add_argument("--live-port", type=int, default=DEFAULT_PORT, metavar="P",
                        help=f"live view WebSocket port (default {DEFAULT_PORT}; dashboard P+1)")
    parser.add_argument("--live-host", default="127.0.0.1", metavar="H",
                        help="live view bind address (default 127.0.0.1; another address opens "
                             "the run's data to the network, deliberately)")


def _ports(args) -> dict:
    return {"--live-port": args.live_port, "dashboard (--live-port + 1)": args.live_port + 1}


def check(args) -> None:
    """Refuse a live port that is out of range or taken (before anything starts).

    Parameters
    ----------
    args : argparse.Namespace
        With ``live``, ``live_port``, ``live_host``; nothing is checked without ``live``.

    Raises
    ------
    ConfigError
        ``--live-port`` not in 1..65534 or it or the next port taken, or ``--live-host``
        not bindable.
    """
    if not getattr(args, "live", False):
        return
    from .server import PortInUse, check_ports
    if not 0 < args.live_port < 65535:
        raise ConfigError("--live-port", f"must be 1..65534 (the dashboard takes the next), "
                                         f"got {args.live_port}")
    try:
        check_ports(args.live_host, _ports(args))
    except PortInUse as exc:
        raise ConfigError("--live-port", str(exc)) from None
    except OSError as exc:      # e.g. an address that is not this host's
        raise ConfigError("--live-host", f"cannot bind {args.live_host}: {exc}") from None


def urls(args) -> str:
    h, p = args.live_host, args.live_port
    text = (f"live: Foxglove WebSocket ws://{h}:{p} (Foxglove: Open connection -> Foxglove "
            f"WebSocket; layouts in docs/foxglove/), dashboard http://{h}:{p + 1}/")
    if h not in LOOPBACK:
        text += (f"\nlive: bound to {h}, not the loopback: the run's data is open to every host "
                 f"that can reach ports {p} and {p + 1}")
    if _netns(args):
        text += ("\nlive: with --hil netns the live server runs in the rig's network namespace; "
                 "these addresses are on this host, forwarded into it (run.json hil.live_forward)")
    return text


def _netns(args) -> bool:
    return getattr(args, "hil", "none") not in (None, "none")


def serve_host(args) -> str:
    """Where the live server binds: ``--live-host``; under ``--hil netns`` the rig
    namespace's loopback (the host-side forwarder listens on ``--live-host``)."""
    return "127.0.0.1" if _netns(args) else args.live_host


def authority(sc):
    """The controller's authority per control [rad] (None without a controller)."""
    if not sc.vibration_controller:
        return None
    s = sc.hhc_settings if getattr(sc, "controller_type", "fs_lqr") == "hhc" else sc.controller_settings
    a = getattr(s, "authority_rad", None) or getattr(sc.controller_settings, "authority_rad", None)
    return None if a is None else [float(v) for v in a]


def node_parameters(args, sc, params: dict, link_topic: str = "") -> dict:
    """The recorder's section of params.yaml with the live view's ``live.*`` parameters.

    The recorder hosts the server and feeds it the messages it records, so the view adds
    no DDS reader (and no subscriber to wait for) to the graph.

    Parameters
    ----------
    args : argparse.Namespace
        ``live_host``, ``live_port`` (dashboard on the next), ``hil``.
    sc : Scenario
        Duration, step rate and the controller's authority.
    params : dict
        The params.yaml contents, with ``rsra_recorder.ros__parameters`` (not modified).
    link_topic : str
        ``--hil``: the link emulator's JSON state topic; ``""`` without.

    Returns
    -------
    dict
        ``{"rsra_recorder": {"ros__parameters": ...}}`` with ``live`` added.
    """
    lim = authority(sc)
    rec = dict(params["rsra_recorder"]["ros__parameters"])
    rec["live"] = {
        "host": serve_host(args), "port": int(args.live_port), "http_port": int(args.live_port) + 1,
        "duration_s": float(sc.duration_s), "step_rate_hz": float(sc.step_rate_hz),
        "authority_rad": "" if lim is None else " ".join(f"{v:.17g}" for v in lim),
        # --hil: the link emulator's JSON state topic (std_msgs/String), shown on /rsra/live/link
        "link_topic": link_topic}
    return {"rsra_recorder": {"ros__parameters": rec}}


def start_inproc(args, sc):
    """Start the live server of an in-process run (``run_inproc(..., observer=server.follow)``).

    Parameters
    ----------
    args : argparse.Namespace
        ``live_host`` and ``live_port`` (the dashboard on the next port).
    sc : Scenario
        Duration, step rate and the controller's authority.

    Returns
    -------
    LiveServer
        Started (the ports are not checked here: :func:`check` first).
    """
    from .server import LiveServer
    return LiveServer(args.live_host, args.live_port, args.live_port + 1,
                      duration_s=sc.duration_s, step_rate_hz=sc.step_rate_hz,
                      limits=authority(sc)).start()


def _counts(c: dict) -> str:
    return (f"live: {c['frames_in']} frames in, {c['frames_forwarded']} forwarded, "
            f"{c['frames_dropped']} dropped, {c['steps_missed']} steps never received")


def stop_inproc(server) -> str:
    """Close an in-process run's live server.

    Parameters
    ----------
    server : LiveServer
        From :func:`start_inproc`.

    Returns
    -------
    str
        The counters line (``live: N frames in, ...``).
    """
    return _counts(server.close())


def report(out: Path) -> str:
    """The live view's closing counters line (from the recorder's log), or a note.

    Parameters
    ----------
    out : Path
        The run directory (``logs/recorder.log``, ``logs/live.log`` read if present).

    Returns
    -------
    str
        ``live: <counters>`` of the last ``live: stopped`` line, else
        ``live: no counters logged``.
    """
    lines: list = []
    for name in ("recorder.log", "live.log"):
        try:
            lines += [ln for ln in (Path(out) / "logs" / name).read_text(errors="replace")
                      .splitlines() if "live: stopped" in ln]
        except OSError:
            continue
    return "live: " + lines[-1].split("live: stopped: ", 1)[-1] if lines else "live: no counters logged"
