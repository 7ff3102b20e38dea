"""``rsra run``: fly a scenario on the node graph, record it, analyse it.

    rsra run [--scenario hover] [--duration S] [--clock lockstep|realtime] [--out DIR]
             [--seed N] [--inproc] [--json] [--controller fs_lqr|hhc]

The run directory holds ``bag/`` (rosbag2 MCAP), ``gains.json`` (the gains the
controller loaded), ``params.yaml`` (the ROS 2 parameters every node got),
``run.json`` (the resolved scenario), ``logs/``, ``report.md``, ``plots/`` and
``analysis.json``. With ``--controller hhc`` (or ``controller_type: hhc`` in the scenario)
the T-matrix HHC node replaces the FS-LQR controller on the same topics; without an
``hhc.t_file`` the T is identified first on the scenario's nominal plant (cached) and
copied to ``tmatrix.yaml``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import yaml

from rsra_common.config import ConfigError

from rsra_tools.console import say
from rsra_tools.runs.params_yaml import node_parameters

if TYPE_CHECKING:
    from rsra_tools.stability.closed_loop import ClosedLoop
    from rsra_tools.runs.hil import HilPlan
    from rsra_tools.runs.scenario import Scenario
    from vibration_controller.design import DesignResult

from rsra_common.node_common import EXIT_DIVERGED as SIM_DIVERGED   # the node's own code

EXIT_BAD_INPUT = 2
EXIT_NODE_FAILED = 1
#: The run happened but a per-step topic is short in the bag (analysis ``completeness``).
EXIT_DATA_LOST = 3
EXIT_DIVERGED = 4
from rsra_tools.runs.outcome import EPILOG  # noqa: F401  (rsra run --help: the exit codes)


def add_arguments(parser) -> None:
    """Add ``--scenario`` (default hover), ``--duration S``, ``--clock``, ``--seed``, ``--rate HZ``,
    ``--out DIR``, ``--controller``, ``--inproc``, ``--domain-id``, ``--no-analyze``, ``--json``,
    ``--allow-low-margin``, ``--startup-timeout S`` (default 60), the hidden test fault
    ``--fault-recorder-drop-every N``, then the HIL options (:func:`rsra_tools.runs.hil.add_arguments`)
    and the live view's (:func:`rsra_tools.live.run_live.add_arguments`).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--scenario", default="hover",
                        help="scenario name under config/scenarios/ or a YAML path (default hover)")
    parser.add_argument("--duration", type=float, metavar="S", help="simulated time [s]")
    parser.add_argument("--clock", choices=("lockstep", "realtime"), help="clock mode")
    parser.add_argument("--seed", type=int, help="noise seed")
    parser.add_argument("--rate", type=float, metavar="HZ", help="step rate [Hz] (default 500)")
    parser.add_argument("--out", metavar="DIR", help="run directory (default runs/<scenario>-<time>)")
    parser.add_argument("--controller", choices=("fs_lqr", "hhc"),
                        help="vibration controller (default: the scenario's, else fs_lqr)")
    parser.add_argument("--inproc", action="store_true",
                        help="couple the cores in this process, without DDS (fast sweeps)")
    parser.add_argument("--domain-id", type=int, metavar="ID", help="ROS_DOMAIN_ID (default: picked)")
    parser.add_argument("--no-analyze", action="store_true", help="record only")
    parser.add_argument("--json", action="store_true", help="print the analysis as one JSON object")
    parser.add_argument("--allow-low-margin", action="store_true",
                        help="fly a loop whose least damping is below loop_check.min_damping "
                             "(the report's first line and run.json then say so)")
    parser.add_argument("--startup-timeout", type=float, default=60.0, metavar="S",
                        help="bound on node start-up [s]")
    # fault injection for the tests: the recorder drops every N-th message it receives
    parser.add_argument("--fault-recorder-drop-every", type=int, default=0,
                        help=argparse.SUPPRESS)
    from rsra_tools.runs.hil import add_arguments as hil_arguments
    hil_arguments(parser)
    from rsra_tools.live import run_live
    run_live.add_arguments(parser)


def _prepare_out(path: str | None, scenario_name: str) -> Path:
    if path is None:
        path = os.path.join("runs", f"{scenario_name}-{datetime.now():%Y%m%d-%H%M%S}")
    out = Path(path)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError("--out", f"{out} exists and is not an empty directory "
                                   "(a recorded run is never overwritten)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError("--out", f"{out} is not writable: {exc.strerror or exc}") from None
    return out


from rsra_tools.stability.closed_loop import (  # noqa: E402  (cheap; numpy only)
    airframe_only_instability, format_closed_loop)
_airframe_only_instability = airframe_only_instability   # the name docs/notes use


#: SCHED_FIFO priority of the controller and SAS processes in real time (the simulator: 10)
PEER_RT_PRIORITY = 9
#: ... and of the recorder, below them: at normal priority a CPU hog starved it until its
#: readers fell further behind than the writers' histories and samples were lost for good
#: (2-5 % of every topic under --hil netns with two busy loops; docs/notes/verdict.md)
RECORDER_RT_PRIORITY = 8


def _run_graph(args, sc, out: Path, hil=None) -> int:
    """Start recorder, controller, SAS and simulator; wait for the simulator to finish.

    ``hil``: a started :class:`rsra_tools.runs.hil.HilSession` (two hosts), or None."""
    from rsra_tools.runs.orchestrate import (DomainsBusy, NodeProcess, isolated_env,
                                             pick_domain_id, stop_signals)
    try:        # held (a lock file) until this process ends: no other run shares it
        domain = args.domain_id if args.domain_id is not None else pick_domain_id()
    except DomainsBusy as exc:
        print(f"rsra run: {exc}", file=sys.stderr)
        return EXIT_NODE_FAILED
    env = isolated_env(domain) if hil is None else hil.env(isolated_env(domain))
    ros_args = ["--ros-args", "--params-file", str(out / "params.yaml")]
    logs = out / "logs"
    # The recorder is stopped after the producers (stop_all below), so it need not record
    # on until they are gone: a SIGKILLed node's publishers linger in DDS discovery and
    # would hold it for the whole drain. Not in params.yaml, which ros2 launch reuses.
    rec_args = [*ros_args, "-p", "stop_drain_s:=0.0"]
    if args.fault_recorder_drop_every:
        rec_args += ["-p", f"fault_drop_every_n:={args.fault_recorder_drop_every}"]
    peers = [NodeProcess("recorder", "rsra_tool_nodes", "recorder", rec_args, logs)]
    # --live: the recorder hosts the live view (its live.* parameters in params.yaml)
    if sc.vibration_controller:
        exe = "hhc_node" if getattr(sc, "controller_type", "fs_lqr") == "hhc" else "controller_node"
        peers.append(NodeProcess("controller", "vibration_controller", exe, ros_args, logs))
    if sc.sas:
        peers.append(NodeProcess("sas", "rsra_sim", "sas_node", ros_args, logs))
    sim = NodeProcess("simulator", "rsra_sim", "sim_node", ros_args, logs)
    if sc.clock_mode == "realtime":
        # the flight computer's control tasks at real-time priority, one below the
        # simulator's tick loop (realtime_priority 10): CPU load elsewhere on the machine no
        # longer makes them miss their step (docs/notes/link.md)
        for p in peers:
            if p.name in ("controller", "sas"):
                p.rt_priority = PEER_RT_PRIORITY
            elif p.name == "recorder":
                p.rt_priority = RECORDER_RT_PRIORITY
        # the simulator's DDS threads too (its tick loop raises itself to 10 when it runs;
        # the threads that deliver the commands were made before, at normal priority)
        sim.rt_priority = PEER_RT_PRIORITY + 1
    nodes = peers + [sim]
    if hil is not None:
        for n in nodes:
            n.wrap = hil.wrap(n.name)
    say(args.json, f"domain {domain}: starting {', '.join(n.name for n in nodes)} "
               f"({sc.clock_mode}, {sc.step_rate_hz:g} Hz, {sc.duration_s:g} s)")
    t_start = time.monotonic()
    with stop_signals() as fired:
        code = _drive(args, sc, env, sim, peers, logs, fired, hil)
    say(args.json, f"graph stopped ({time.monotonic() - t_start:.1f} s total)")
    if args.live:
        from rsra_tools.live import run_live
        say(args.json, run_live.report(out))
    return code


def _drive(args, sc, env, sim, peers, logs, fired, hil=None) -> int:
    """Start, watch and (always, bounded) stop the graph; SIGTERM/SIGHUP act like Ctrl-C."""
    from rsra_tools.runs.orchestrate import NodeDied, stop_all
    code = 0
    try:
        for n in peers:
            n.start(env)
            if n.rt_note:
                say(args.json, f"real time: {n.name} at {n.rt_note}")
        for n in peers:
            n.wait_for_log(r"\bready\b", args.startup_timeout)
        if args.live:               # serving now, before the simulator's step 0
            from rsra_tools.live.run_live import urls
            say(args.json, urls(args))
        sim.start(env)
        if sim.rt_note:
            say(args.json, f"real time: simulator at {sim.rt_note}")
        sim.wait_for_log(r"\brunning\b", args.startup_timeout)
        say(args.json, "all nodes ready; running")
        t_run = time.monotonic()
        last = 0.0
        while sim.alive():
            for n in peers:
                if not n.alive():
                    raise NodeDied(n.name, n.returncode, n.tail())
            if hil is not None:
                hil.tick(time.monotonic() - t_run)
            time.sleep(0.02 if hil is not None else 0.05)
            el = time.monotonic() - t_run
            if el - last >= 2.0:
                last = el
                say(args.json, f"  ... {el:.0f} s wall")
        code = sim.returncode
        if code == SIM_DIVERGED:
            code = EXIT_DIVERGED
        if hil is not None:
            hil.finished()
        finished = [ln for ln in sim.log_text().splitlines() if "finished" in ln]
        if finished:
            say(args.json, "simulator " + finished[-1].split("]: ", 1)[-1])
        say(args.json, f"graph ran {time.monotonic() - t_run:.2f} s wall "
                   f"({sc.duration_s / max(time.monotonic() - t_run, 1e-9):.2f}x real time)")
        if code == EXIT_DIVERGED:
            say(args.json, "simulator: divergence guard fired (see report)")
        elif code != 0:
            raise NodeDied("simulator", code, sim.tail())
    except NodeDied as exc:
        print(f"rsra run: node '{exc.name}' died (exit code {exc.code}); its log "
              f"({logs / (exc.name + '.log')}) ends:\n{exc.tail}", file=sys.stderr)
        code = EXIT_NODE_FAILED
    except TimeoutError as exc:
        print(f"rsra run: {exc}", file=sys.stderr)
        code = EXIT_NODE_FAILED
    except KeyboardInterrupt:
        what = f"signal {fired[0]}" if fired and fired[0] != 2 else "interrupted"
        print(f"rsra run: {what}; stopping the graph (the partial bag is kept and analysed)",
              file=sys.stderr)
        code = 128 + (fired[0] if fired else 2)
    finally:
        # Stop the producers first so the recorder sees everything, the recorder last.
        stop_all([sim] + [p for p in peers if p.name != "recorder"],
                 [p for p in peers if p.name == "recorder"])
    return code


class _Prepared(NamedTuple):
    """What ``rsra run`` checked before anything starts."""

    scenario: Scenario
    hil_plan: HilPlan
    design: DesignResult
    loop: ClosedLoop | None
    margin: dict[str, Any] | None
    out: Path


def run(args: argparse.Namespace) -> int:
    """``rsra run``: check the inputs, write the run's inputs, fly it, analyse the bag.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or :data:`EXIT_BAD_INPUT` (refused before anything started),
        :data:`EXIT_NODE_FAILED`, :data:`EXIT_DATA_LOST`, :data:`EXIT_DIVERGED`, or 128 + a
        signal (see :mod:`rsra_tools.runs.outcome`).
    """
    prepared = _prepare(args)
    if isinstance(prepared, int):
        return prepared
    sc, hil_plan, out = prepared.scenario, prepared.hil_plan, prepared.out
    record = _write_inputs(args, prepared)
    say(args.json, f"run {sc.name}: {sc.description}\n  -> {out}")
    plant_line = _plant_line(sc)
    if plant_line:
        say(args.json, plant_line)
    if prepared.loop is not None:
        say(args.json, format_closed_loop(prepared.loop))
    t0 = time.monotonic()
    if args.inproc:
        code = _run_inproc(args, sc, out)
    elif hil_plan.netns:
        code = _run_hil(args, sc, out, hil_plan, record)
    else:
        code = _run_graph(args, sc, out)
    wall = time.monotonic() - t0
    if args.no_analyze or not (out / "bag").exists():
        return code
    return _analyze(args, out, code, wall, record.get("hil"), record.get("loop_check"))


def _prepare(args: argparse.Namespace) -> _Prepared | int:
    """The scenario, the --hil plan, the design, the closed-loop check and the run
    directory, or :data:`EXIT_BAD_INPUT` (the reason printed) if any is refused."""
    from rsra_sim.blade_element.params import TrimError
    from rsra_tools.runs.scenario import load_scenario
    from vibration_controller.design import DesignError, design_from_file
    try:
        if args.duration is not None and not args.duration > 0:
            raise ConfigError("--duration", f"must be > 0 s, got {args.duration:g}")
        from rsra_tools.live import run_live
        run_live.check(args)        # a live port in use: exit 2 before anything starts
        if args.inproc and args.clock == "realtime":
            raise ConfigError("--clock", "realtime pacing needs the node graph; --inproc "
                                         "always runs step by step as fast as it can")
        sc = load_scenario(args.scenario, duration_s=args.duration, clock_mode=args.clock,
                           seed=args.seed, step_rate_hz=args.rate,
                           controller_type=getattr(args, "controller", None))
        hil_plan = _hil_plan(args, sc)
        if sc.controller_settings.design:
            from rsra_common.model import load_model
            from vibration_controller.design import design_with_overrides
            model, spec = load_model(sc.model_file)
            result = design_with_overrides(model, spec, sc.controller_settings.design)
        else:
            result = design_from_file(sc.model_file)
        loop, margin = _check_closed_loop(sc, getattr(args, "allow_low_margin", False))
        out = _prepare_out(args.out, sc.name)
        if sc.vibration_controller and sc.controller_type == "hhc":
            from rsra_tools.runs.hhc_setup import prepare_hhc
            sc = prepare_hhc(args.json, sc, out)
    except (ConfigError, DesignError, ValueError, TrimError) as exc:  # TrimError: the plant's
        print(f"rsra run: {exc}", file=sys.stderr)                    # trim (closed-loop check)
        return EXIT_BAD_INPUT
    return _Prepared(sc, hil_plan, result, loop, margin, out)


def _write_inputs(args: argparse.Namespace, prepared: _Prepared) -> dict[str, Any]:
    """``gains.json``, ``params.yaml`` and ``run.json`` in the run directory; the run.json
    record (the HIL section is completed by :func:`_run_hil`)."""
    from rsra_tools.live import run_live
    from vibration_controller.controller import settings_to_dict
    from vibration_controller.gains import Gains
    sc, out, margin = prepared.scenario, prepared.out, prepared.margin
    gains_file = out / "gains.json"
    Gains.from_design(prepared.design, sample_rate_hz=sc.step_rate_hz).save(gains_file)
    params = node_parameters(sc, out, gains_file)
    if args.live:
        params.update(run_live.node_parameters(args, sc, params))
    (out / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    record: dict[str, Any] = {
        "scenario": sc.name, "description": sc.description, "duration_s": sc.duration_s,
        "seed": sc.seed, "clock_mode": sc.clock_mode, "step_rate_hz": sc.step_rate_hz,
        "inproc": bool(args.inproc), "vibration_controller": sc.vibration_controller,
        "sas": sc.sas, "model_file": sc.model_file, "simulator_file": sc.simulator_file,
        "simulator_overrides": sc.simulator_overrides, "gains_file": str(gains_file),
        "controller": settings_to_dict(sc.controller_settings) | {"gains_file": str(gains_file)},
        "controller_type": sc.controller_type}
    if sc.controller_type == "hhc":
        from vibration_controller.hhc import hhc_settings_to_dict
        record["hhc"] = hhc_settings_to_dict(sc.hhc_settings)
        from rsra_tools.runs.hhc_setup import hhc_references
        record["hhc"]["references"] = hhc_references(sc.hhc_settings)
        say(args.json, "hhc: " + record["hhc"]["references"]["note"])
    record["hil"] = {"mode": prepared.hil_plan.mode}
    if margin is not None:
        record["loop_check"] = margin
        if margin.get("banner"):
            record = {"warning": margin["banner"], **record}
    (out / "run.json").write_text(json.dumps(record, indent=1) + "\n")
    return record


def _run_inproc(args: argparse.Namespace, sc: Scenario, out: Path) -> int:
    """The cores coupled in this process, the bag written after; the run's exit code."""
    from rsra_sim.blade_element.params import TrimError
    from rsra_tools.live import run_live
    from rsra_tools.runs.inproc import run_inproc, write_bag
    live = run_live.start_inproc(args, sc) if args.live else None
    if live is not None:
        say(args.json, run_live.urls(args))
    try:
        r = run_inproc(sc, observer=live.follow if live else None)
    except (TrimError, ConfigError) as exc:     # the blade-element plant's trim/offsets
        print(f"rsra run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        if live is not None:
            say(args.json, run_live.stop_inproc(live))
    if r.plant_note:
        say(args.json, r.plant_note)
    write_bag(out / "bag", r, clock_mode="lockstep")
    say(args.json, f"in-process: {r.steps} steps in {r.wall_s:.2f} s "
               f"({r.steps / max(r.wall_s, 1e-9):.0f} steps/s, "
               f"{r.steps / sc.step_rate_hz / max(r.wall_s, 1e-9):.1f}x real time; "
               f"{r.loop} loop)")
    if r.diverged:
        say(args.json, "diverged: " + r.diverged)
    return EXIT_DIVERGED if r.diverged else 0


def _hil_plan(args, sc):
    """The checked --hil/--link-* options; netns needs CAP_NET_ADMIN (else ConfigError)."""
    from rsra_tools.runs.hil import plan_from_args
    from rsra_tools.runs.netns import unavailable_reason
    plan = plan_from_args(args, sc.duration_s)
    if plan.netns:
        reason = unavailable_reason()
        if reason:
            raise ConfigError("--hil", f"netns cannot be used here: {reason}")
    return plan


def _run_hil(args, sc, out: Path, plan, record: dict) -> int:
    """The graph on two hosts; the namespaces are removed however it ends (run.json ``hil``)."""
    from rsra_tools.runs.hil import HilSession
    from rsra_tools.runs.netns import NetnsUnavailable
    hil = HilSession(plan, out, say=lambda text: say(args.json, text),
                     live=(args.live_host, args.live_port) if args.live else None)
    try:
        hil.start()
        return _run_graph(args, sc, out, hil)
    except NetnsUnavailable as exc:
        print(f"rsra run: --hil netns cannot be used here: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ConfigError as exc:      # a live port taken since the check (before any node)
        print(f"rsra run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RuntimeError as exc:     # a namespace command or the live forwarder failed to start
        print(f"rsra run: --hil netns: {exc}", file=sys.stderr)
        return EXIT_NODE_FAILED
    finally:
        hil.close()
        record["hil"] = hil.record(steps=int(round(sc.duration_s * sc.step_rate_hz)))
        record["hil"]["missed_command"] = sc.simulator_settings.actuation.missed_command
        (out / "run.json").write_text(json.dumps(record, indent=1) + "\n")


def _plant_line(sc) -> str:
    """The blade-element plant's file and what it was calibrated to ('' for the linear plant)."""
    st = sc.simulator_settings
    if st.plant != "blade_element":
        return ""
    from rsra_sim.blade_element.params import load_blade_element_params
    p = load_blade_element_params(st.blade_element_file or None,
                                  overrides=st.blade_element_overrides or None)
    name = st.blade_element_file or "config/blade_element.yaml"
    return f"plant: blade-element {name}" + (f"; {p.calibration}" if p.calibration else "")


def _check_closed_loop(sc, allow_low_margin: bool = False):
    """``(loop, margin record)`` of what will run; an unstable loop, or one damped below
    ``loop_check.min_damping`` (unless allowed), is refused (ConfigError)."""
    from rsra_tools.stability.closed_loop import NotModelled, closed_loop, margin_check
    try:
        loop = closed_loop(sc)
    except NotModelled as exc:
        print(f"rsra run: discrete closed loop not checked: {exc}", file=sys.stderr)
        return None, None
    if not loop.stable:
        airframe = airframe_only_instability(sc, loop)
        if airframe is None:
            raise ConfigError("scenario", f"{sc.name}: the discrete closed loop is unstable "
                              f"({format_closed_loop(loop)}); with an accelerometer delay, set "
                              f"controller.loop_delay_steps to 1 + the delay, or reduce the "
                              f"delay")
        print(f"rsra run: {airframe}", file=sys.stderr)
    margin = margin_check(sc, loop, allow_low_margin)
    for line in margin["messages"]:
        print(f"rsra run: {line}", file=sys.stderr)
    return loop, margin


def _analyze(args, out: Path, code: int, wall: float, hil: dict | None = None,
             loop_check: dict | None = None) -> int:
    from rsra_tools.analysis import analyze
    from rsra_tools.bag.read import BagError, read_run
    from rsra_tools.commands.analyze import summary_table
    from rsra_tools.analysis.report import markdown_report, write_plots
    try:
        data = read_run(out / "bag")
    except BagError as exc:
        print(f"rsra run: the bag cannot be analysed: {exc}", file=sys.stderr)
        return code or EXIT_NODE_FAILED
    result = {"bag": str(out / "bag"), **analyze(data), "run_wall_s": wall}
    if loop_check is not None:
        result["loop_check"] = loop_check
    if hil and hil.get("link_events"):
        from rsra_tools.analysis.link_window import format_link_returned, link_returned
        result["link_returned"] = link_returned(
            data, result, hil, missed_command=hil.get("missed_command", "hold"))
    plots = write_plots(data, result, out / "plots")
    md = markdown_report(
        result, bag=str(out / "bag"), plots={k: os.path.relpath(v, out) for k, v in plots.items()})
    if "link_returned" in result:
        md += ("\n## After the link returned\n\n"
               + format_link_returned(result["link_returned"]) + "\n")
    if loop_check and loop_check.get("banner"):
        md = f"**{loop_check['banner']}**\n\n" + md
    (out / "report.md").write_text(md)
    (out / "analysis.json").write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    if args.json:
        json.dump(result, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(summary_table(result))
        if "link_returned" in result:
            from rsra_tools.analysis.link_window import format_link_returned
            print(format_link_returned(result["link_returned"]))
        print(f"report: {out / 'report.md'}  plots: {out / 'plots'}")
    from rsra_tools.runs.outcome import closing
    return closing(args.json, result, code, EXIT_DATA_LOST)
