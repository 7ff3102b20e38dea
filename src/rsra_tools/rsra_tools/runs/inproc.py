"""In-process runs: simulator, SAS and controller cores coupled directly, no DDS.

The loop reproduces the lockstep node graph step for step: the simulator core
publishes step k, the SAS answers from the fuselage state, the controller from
the accelerations and rotor MBC states with control time ``k * period_ns * 1e-9``
(the RotorState stamp the node uses), and the simulator applies both. The
values are the float64 numbers the messages would carry, so a lockstep ROS run
and an in-process run of the same scenario and seed agree to the last bit
(tested). :func:`write_bag` writes the same topics as the recorder would.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsra_common.interfaces import FUSELAGE_FIELDS, FUSELAGE_MODEL_FIELDS, period_ns

from .station_rows import StationArrays, station_arrays

__all__ = ["RunArrays", "run_inproc", "build_cores", "write_bag", "FUSELAGE_TO_MODEL"]

#: Indices taking the FuselageState order (u, v, w, p, q, r, phi, theta, psi) to the
#: model's fuselage-state order (u, w, theta, q, v, phi, p, r): [0, 2, 7, 4, 1, 6, 3, 5].
FUSELAGE_TO_MODEL = np.array([FUSELAGE_FIELDS.index(f) for f in FUSELAGE_MODEL_FIELDS])


@dataclass
class RunArrays:
    """Everything one run published, one row per step."""

    period_ns: int
    n_blades: int
    accel: np.ndarray           # (n, 6)
    fuselage: np.ndarray        # (n, 9)
    azimuth: np.ndarray         # (n,)
    omega: np.ndarray           # (n,)
    blade_flap: np.ndarray      # (n, N)
    blade_flap_rate: np.ndarray
    mbc: np.ndarray
    mbc_rate: np.ndarray
    sas: np.ndarray | None      # (n, 4)
    vibration: np.ndarray | None
    vib_flags: np.ndarray | None    # (n, 3) saturated, rate_limited, stale
    vib_fade: np.ndarray | None
    vib_filters: np.ndarray | None  # (n, 2 nf)
    vib_switched_on: np.ndarray | None  # (n,) bool
    mode: str
    filter_names: tuple
    applied: np.ndarray         # (n, 4)
    applied_flags: np.ndarray   # (n, 3)
    steps: int
    wall_s: float
    truth_samples: np.ndarray | None = None   # (n, M, 6) exact accelerations inside step k
    truth_mean: np.ndarray | None = None      # (n, 6) their mean over step k
    truth_velocity: np.ndarray | None = None  # (n, 6) u..r at t_k
    frame_id: str = "cg"                      # where accel and truth were measured
    diverged: str = ""
    plant_note: str = ""        # e.g. the blade-element plant's trim table
    command_age: tuple = (0, 0, 0)   # steps whose command was 0, 1, 2+ steps late (link)
    loop: str = ""              # which loop ran: "compiled", or "python (why)"
    cpu_s: float = 0.0          # the loop's process CPU time (beside wall_s)
    stations: StationArrays | None = None   # elastic fuselage on: the station rows


def build_cores(scenario, plant=None):
    """Simulator core, SAS core (or None) and supervised controller (or None) for a scenario.

    The controller is the HHC's (``controller_type: hhc``) or the FS-LQR's, built from the
    scenario's model file and settings at the step period ``1 / step_rate_hz``.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario (:func:`~rsra_tools.runs.scenario.load_scenario`).
    plant : optional
        A prebuilt plant for the core; None: the scenario's.

    Returns
    -------
    (SimulatorCore, Sas or None, controller or None)

    Raises
    ------
    vibration_controller.hhc.TMatrixError
        HHC: a T file the controller refuses (from ``build_hhc_controller``).
    """
    from rsra_sim.sas import Sas
    from rsra_sim.simulation import SimulatorCore
    from vibration_controller.controller import build_controller
    dt = period_ns(scenario.step_rate_hz) * 1e-9
    core = SimulatorCore(scenario.model, scenario.simulator_settings, seed=scenario.seed,
                         plant=plant)
    sas = Sas(scenario.simulator_settings.sas, dt) if scenario.sas else None
    ctrl = None
    if scenario.vibration_controller and getattr(scenario, "controller_type", "fs_lqr") == "hhc":
        from vibration_controller.hhc import build_hhc_controller
        ctrl, _ = build_hhc_controller(scenario.model_file, scenario.hhc_settings, dt)
    elif scenario.vibration_controller:
        ctrl, _ = build_controller(scenario.model_file, scenario.controller_settings, dt,
                                   sensors=scenario_sensors(scenario))
    return core, sas, ctrl


def scenario_sensors(scenario) -> dict:
    """The scenario's merged ``sensors`` section (the estimator's noise source)."""
    from rsra_common.config import deep_merge, load_yaml
    base = (load_yaml(scenario.simulator_file) or {}).get("sensors") or {}
    return deep_merge(base, (scenario.simulator_overrides or {}).get("sensors") or {})


#: ``run_inproc(loop=...)``: "auto" (compiled when it can serve the cores), "python", "compiled"
LOOPS = ("auto", "python", "compiled")
#: steps per compiled call when an observer follows the rows (the live view's refresh)
_OBSERVED_CHUNK = 250


def _run_arrays(scenario, core, sas, ctrl, n: int, record: bool) -> RunArrays:
    """The empty RunArrays of a run of ``n`` steps (0 rows unless ``record``)."""
    tr = getattr(core.plant, "trim_result", None)
    N = core.n_blades
    rows = n if record else 0

    def buf(*shape):
        return np.zeros((rows,) + shape)
    return RunArrays(
        period_ns=period_ns(scenario.step_rate_hz), n_blades=N, accel=buf(6), fuselage=buf(9),
        azimuth=buf(), omega=buf(), blade_flap=buf(N), blade_flap_rate=buf(N), mbc=buf(N),
        mbc_rate=buf(N), sas=buf(4) if sas else None, vibration=buf(4) if ctrl else None,
        vib_flags=buf(3) if ctrl else None, vib_fade=buf() if ctrl else None,
        vib_filters=buf(len(ctrl.filter_names)) if ctrl else None,
        vib_switched_on=np.zeros(rows, dtype=bool) if ctrl else None,
        mode=ctrl.settings.mode if ctrl else "",
        filter_names=tuple(ctrl.filter_names) if ctrl else (),
        applied=buf(4), applied_flags=buf(3), steps=0, wall_s=0.0,
        truth_samples=buf(core.plant.truth_points, 6), truth_mean=buf(6),
        truth_velocity=buf(6), frame_id=core.frame_id,
        plant_note=tr.table() if tr is not None else "")


def _req(a: np.ndarray | None) -> np.ndarray:
    """``a``, which the run's configuration allocated (a missing one is a bug)."""
    if a is None:
        raise ValueError("a row array this run should have is missing")
    return a


def _record_sensed(out: RunArrays, k: int, fr, cmds: dict, r) -> None:
    """Step k's published rows before the simulator applies the commands."""
    out.accel[k] = fr.accel
    out.fuselage[k] = fr.fuselage
    out.azimuth[k] = fr.azimuth
    out.omega[k] = fr.omega
    out.blade_flap[k] = fr.blade_flap
    out.blade_flap_rate[k] = fr.blade_flap_rate
    out.mbc[k] = fr.mbc
    out.mbc_rate[k] = fr.mbc_rate
    if out.sas is not None:
        out.sas[k] = cmds["sas"]
    if out.vibration is not None:
        out.vibration[k] = r.u
        _req(out.vib_flags)[k] = (r.saturated, r.rate_limited, r.stale)
        _req(out.vib_fade)[k] = r.fade
        _req(out.vib_switched_on)[k] = r.switched_on
        _req(out.vib_filters)[k] = r.filter_states
    if out.stations is not None:
        out.stations.sense(k, fr)


def _record_applied(out: RunArrays, k: int, core, u, sources: list) -> None:
    """Step k's truth and applied command, after the simulator's step."""
    act = core.actuation
    _req(out.truth_samples)[k] = core.truth_samples
    _req(out.truth_mean)[k] = core.truth_mean
    _req(out.truth_velocity)[k] = core.truth_velocity
    if out.stations is not None:
        out.stations.record_truth(k, core)
    out.applied[k] = u
    # (lists: numpy's any() on a 4-vector costs more than the rest of the row)
    out.applied_flags[k] = (any(act.saturated.tolist()), any(act.rate_limited.tolist()),
                            any([src.decaying for src in sources]))


def _python_loop(core, sas, ctrl, out: RunArrays, n: int, record: bool, intake) -> None:
    """The loop over the cores in Python (every plant, controller and option)."""
    rotor6 = np.zeros(6)
    fus8 = np.zeros(8)
    cmds: dict = {}
    hhc = ctrl is not None and ctrl.settings.mode == "hhc"
    sources = list(core.actuation.sources.values())
    pns = out.period_ns
    r = None
    for k in range(n):
        fr = core.sensors(k, copy=False)
        t = k * pns * 1e-9
        f = fr.fuselage
        if sas is not None:
            cmds["sas"] = sas.command(f[3], f[4], f[5], f[6], f[7], f[2])
        if hhc:
            r = ctrl.step(t, fr.accel, t, fr.azimuth, t)
            cmds["vibration_controller"] = r.u
        elif ctrl is not None:
            rotor6[:3] = fr.mbc[:3]
            rotor6[3:] = fr.mbc_rate[:3]
            f.take(FUSELAGE_TO_MODEL, out=fus8)
            # azimuth: RotorState.azimuth; u_applied: the input applied over the previous
            # step (the estimator's input; a servo-position measurement on an aircraft)
            r = ctrl.step(t, fr.accel, t, rotor6, t, fus8, t, fr.azimuth, core.u_prev)
            cmds["vibration_controller"] = r.u
        if record:
            _record_sensed(out, k, fr, cmds, r)
        if intake is None:
            u = core.apply(k, cmds)
        else:
            u = core.apply(k, *intake(k, cmds))
        if record:
            _record_applied(out, k, core, u, sources)
        out.steps = k + 1


def _compiled_loop(loop, core, sas, ctrl, out: RunArrays, n: int, observer) -> None:
    """The compiled loop ``loop`` (:class:`rsra_tools.runs.compiled_loop.CompiledLoop`), in
    chunks when observed; raises Diverged as ``SimulatorCore.apply`` does."""
    chunk = _OBSERVED_CHUNK if observer is not None else max(n, 1)
    k = 0
    while k < n:
        k_next, status = loop.run(k, min(n, k + chunk))
        if status:
            out.steps = k_next
            _count_age(core, k_next + 1, sas, ctrl)
            core._check_guard()           # raises the Diverged the Python loop would
            raise RuntimeError("the compiled guard tripped but the core's guard did not")
        k = out.steps = k_next
    _count_age(core, n, sas, ctrl)


def _count_age(core, applied: int, sas, ctrl) -> None:
    """The command ages of ``applied`` steps of on-time commands (``CommandPath`` without a
    link: every step with a command delivered counts 0 steps late)."""
    if sas is not None or ctrl is not None:
        core.command_path.age.counts[0] += applied


def run_inproc(scenario, n_steps: int | None = None, record: bool = True,
               plant=None, observer=None, intake=None, loop: str = "auto") -> RunArrays:
    """Run a scenario in one process; returns the published streams (if ``record``).

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
    n_steps : int, optional
        Steps to run (default the scenario's).
    record : bool
        Keep every step's rows (else only the counts and the wall time).
    plant : Plant, optional
        A prebuilt plant (e.g. on a continued trim), default the scenario's.
    observer : callable, optional
        Called once with the RunArrays before step 0 (rows ``< steps`` are valid as the loop
        runs; the live view follows them from its own thread).
    intake : callable, optional
        ``intake(k, cmds) -> (cmds, sent)``, what reaches the simulator for step k and the
        step each command answers (default: every command on time, as in lockstep; a study
        injects a stall's gap and backlog, :mod:`rsra_tools.studies.stalls`).
    loop : {"auto", "python", "compiled"}
        The compiled loop (:mod:`rsra_tools.runs.inproc_kernel`) when it serves the cores
        ("auto"), or the Python loop over them; both give bit-identical rows.

    Returns
    -------
    RunArrays
        ``loop`` says which loop ran ("compiled", or "python" and why).

    Raises
    ------
    ValueError
        ``loop`` unknown, or "compiled" asked for cores it cannot serve.
    """
    from rsra_sim.simulation import Diverged
    from rsra_tools.runs.compiled_loop import CompiledLoop, unsupported
    if loop not in LOOPS:
        raise ValueError(f"loop must be one of {LOOPS}, got {loop!r}")
    core, sas, ctrl = build_cores(scenario, plant=plant)
    n = scenario.n_steps if n_steps is None else n_steps
    why = unsupported(core, sas, ctrl, intake) if loop != "python" else "asked for"
    if loop == "compiled" and why:
        raise ValueError(f"the compiled loop cannot run this scenario: {why}")
    out = _run_arrays(scenario, core, sas, ctrl, n, record)
    out.stations = station_arrays(core, n) if record else None
    out.loop = "compiled" if not why else f"python ({why})"
    compiled = None
    if not why:
        compiled = CompiledLoop(core, sas, ctrl, out, record, out.period_ns, n)
        compiled.run(0, 0)                # compiled or loaded now, not inside the timing
    if observer is not None:
        observer(out)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        if compiled is None:
            _python_loop(core, sas, ctrl, out, n, record, intake)
        else:
            _compiled_loop(compiled, core, sas, ctrl, out, n, observer)
    except Diverged as exc:
        out.diverged = str(exc)
    out.wall_s = time.perf_counter() - t0
    out.cpu_s = time.process_time() - c0
    out.command_age = tuple(core.command_path.age.counts)
    return out


def _bag_topics(run: RunArrays) -> dict:
    """Topic -> type of the bag of ``run`` (the recorder's topics the run has)."""
    from rsra_common import interfaces
    topics = dict(interfaces.TOPICS)
    if run.sas is None:
        topics.pop(interfaces.CMD_SAS)
    if run.vibration is None:
        topics.pop(interfaces.CMD_VIBRATION)
        topics.pop(interfaces.CONTROLLER_STATUS)
    from .station_rows import station_topics
    topics.update(station_topics(run.stations))
    return topics


def _cmd_columns(head: dict, u: np.ndarray, flags: np.ndarray | None) -> dict:
    m = len(u)
    f = np.zeros((m, 3), bool) if flags is None else np.asarray(flags) != 0
    return {**head, "b1s": u[:, 0], "theta_c": u[:, 1], "a1s": u[:, 2], "theta_tr": u[:, 3],
            "saturated": f[:, 0], "rate_limited": f[:, 1], "stale_hold": f[:, 2]}


def _step_messages(run: RunArrays, T, topics: dict) -> list:
    """Per message of a step, in the order the recorder's run writes them: (topic, template
    message, columns(sl, head)) with ``head`` the step index and header stamp columns."""
    from rsra_common import interfaces
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    N = run.n_blades
    nf, M = len(run.filter_names), _req(run.truth_samples).shape[1]

    def hdr(frame):
        return Header(stamp=Time(sec=0, nanosec=0), frame_id=frame)

    def cmd(source):
        return T["rsra_msgs/msg/SwashplateCommand"](
            header=hdr("swashplate"), step=0, source=source, b1s=0.0, theta_c=0.0, a1s=0.0,
            theta_tr=0.0, saturated=False, rate_limited=False, stale_hold=False)
    acc, fus = run.accel, run.fuselage
    out = [(interfaces.CLOCK, T["rosgraph_msgs/msg/Clock"](clock=Time(sec=0, nanosec=0)),
            lambda sl, h: {"clock.sec": h["header.stamp.sec"],
                           "clock.nanosec": h["header.stamp.nanosec"]}),
           (interfaces.ACCEL, T["rsra_msgs/msg/FuselageAccel"](
               header=hdr(run.frame_id), step=0, **dict.fromkeys(interfaces.ACCEL_FIELDS, 0.0)),
            lambda sl, h: {**h, **{f: acc[sl, i] for i, f in enumerate(interfaces.ACCEL_FIELDS)}}),
           (interfaces.FUSELAGE_STATE, T["rsra_msgs/msg/FuselageState"](
               header=hdr("body"), step=0, **dict.fromkeys(interfaces.FUSELAGE_FIELDS, 0.0)),
            lambda sl, h: {**h, **{f: fus[sl, i] for i, f in enumerate(interfaces.FUSELAGE_FIELDS)}}),
           (interfaces.ROTOR_STATE, T["rsra_msgs/msg/RotorState"](
               header=hdr("rotor"), step=0, azimuth=0.0, omega=0.0, n_blades=N,
               blade_flap=np.zeros(N), blade_flap_rate=np.zeros(N), mbc=np.zeros(N),
               mbc_rate=np.zeros(N)),
            lambda sl, h: {**h, "azimuth": run.azimuth[sl], "omega": run.omega[sl],
                           "n_blades": N, "blade_flap": run.blade_flap[sl],
                           "blade_flap_rate": run.blade_flap_rate[sl], "mbc": run.mbc[sl],
                           "mbc_rate": run.mbc_rate[sl]})]
    from .station_rows import station_messages
    st_acc, st_truth = station_messages(run.stations, run.period_ns, T, hdr)
    out += [st_acc] if st_acc else []
    if run.sas is not None:
        out.append((interfaces.CMD_SAS, cmd("sas"),
                     lambda sl, h: _cmd_columns(h, _req(run.sas)[sl], None)))
    if run.vibration is not None:
        out.append((interfaces.CMD_VIBRATION, cmd("vibration_controller"),
                    lambda sl, h: _cmd_columns(h, _req(run.vibration)[sl],
                                               _req(run.vib_flags)[sl])))
        out.append((interfaces.CONTROLLER_STATUS, T["rsra_msgs/msg/ControllerStatus"](
            header=hdr(""), step=0, mode=run.mode, enabled=False, fade=0.0,
            filter_names=list(run.filter_names), filter_states=np.zeros(nf), saturated=False,
            rate_limited=False, stale=False, nonfinite_input=False, stale_events=0,
            nonfinite_events=0, compute_time_us=0.0), lambda sl, h: _status_columns(run, sl, h)))
    out.append((interfaces.CMD_APPLIED, cmd("applied"),
                lambda sl, h: _cmd_columns(h, run.applied[sl], run.applied_flags[sl])))
    if interfaces.TRUTH in topics:
        out.append((interfaces.TRUTH, T["rsra_msgs/msg/TruthAccel"](
            header=hdr(run.frame_id), step=0, sample_period_s=0.0, points=M,
            **{f: np.zeros(M) for f in interfaces.ACCEL_FIELDS}, mean=np.zeros(6),
            velocity=np.zeros(6)), lambda sl, h: _truth_columns(run, sl, h)))
    out += [st_truth] if st_truth else []
    return out


def _status_columns(run: RunArrays, sl: slice, head: dict) -> dict:
    fl = np.asarray(_req(run.vib_flags)[sl]) != 0
    return {**head, "enabled": _req(run.vib_switched_on)[sl].astype(bool),
            "fade": _req(run.vib_fade)[sl],
            "filter_states": _req(run.vib_filters)[sl], "saturated": fl[:, 0],
            "rate_limited": fl[:, 1], "stale": fl[:, 2], "nonfinite_input": False,
            "stale_events": 0, "nonfinite_events": 0, "compute_time_us": 0.0}


def _truth_columns(run: RunArrays, sl: slice, head: dict) -> dict:
    from rsra_common import interfaces
    s = _req(run.truth_samples)[sl]
    return {**head, "sample_period_s": run.period_ns * 1e-9 / s.shape[1],
            "points": s.shape[1], **{f: s[:, :, i] for i, f in enumerate(interfaces.ACCEL_FIELDS)},
            "mean": _req(run.truth_mean)[sl], "velocity": _req(run.truth_velocity)[sl]}


def _write_steps(writer, conns: dict, run: RunArrays, store, topics: dict) -> None:
    """Every step's messages, in whole MCAP chunks built from the run arrays."""
    from rsra_tools.bag.cdr_batch import message_layout
    from rsra_tools.bag.mcap_rows import StepRows, close_pending_chunk, write_chunk
    msgs = _step_messages(run, store.types, topics)
    rows = StepRows([(conns[tp].id, message_layout(tmpl, topics[tp], store))
                     for tp, tmpl, _ in msgs])
    close_pending_chunk(writer)
    per = rows.steps_per_chunk()
    for k0 in range(0, run.steps, per):
        k = np.arange(k0, min(k0 + per, run.steps), dtype=np.int64)
        ts = k * run.period_ns
        head = {"step": k, "header.stamp.sec": ts // 1_000_000_000,
                "header.stamp.nanosec": ts % 1_000_000_000}
        sl = slice(k0, k0 + len(k))
        block = rows.block(ts, [cols(sl, head) for _, _, cols in msgs])
        write_chunk(writer, rows, block, ts)


@functools.lru_cache(maxsize=1)
def _bag_typestore():
    """The typestore ``write_bag`` serialises with, built once per process (rosbags compiles a
    serialiser per type on first use); only ``write_bag`` uses it, and never registers types."""
    from rsra_tools.bag.read import repo_typestore
    return repo_typestore()


def write_bag(bag_dir: str | Path, run: RunArrays, clock_mode: str = "lockstep") -> Path:
    """Write ``run`` as a rosbag2 MCAP bag with the recorder's topics and log times.

    The messages are the ones rosbags' per-message serialiser gives for the same values, in
    the same order (step by step: /clock, the sensor topics, the commands, the truth; then
    one SimulatorStatus), written as whole chunks from the arrays (:mod:`rsra_tools.bag.mcap_rows`).

    Parameters
    ----------
    bag_dir : str or Path
        The bag directory to create (must not exist).
    run : RunArrays
        A recorded run (``record=True``); its first ``run.steps`` rows are written.
    clock_mode : str
        Recorded as ``inproc-<clock_mode>`` in the SimulatorStatus.

    Returns
    -------
    Path
        ``bag_dir``.

    Raises
    ------
    rosbags.rosbag2.WriterError
        ``bag_dir`` exists already.
    BagError
        No ``rsra_msgs`` definitions found (:func:`rsra_tools.bag.read.repo_typestore`).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rsra_common import interfaces
    store = _bag_typestore()
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    topics = _bag_topics(run)
    writer = Writer(Path(bag_dir), version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        c = {tp: writer.add_connection(tp, ty, typestore=store) for tp, ty in topics.items()}
        _write_steps(writer, c, run, store, topics)
        ts = max(run.steps - 1, 0) * run.period_ns
        writer.write(c[interfaces.SIM_STATUS], ts, store.serialize_cdr(T["rsra_msgs/msg/SimulatorStatus"](
            header=Header(stamp=Time(sec=ts // 1_000_000_000, nanosec=ts % 1_000_000_000),
                          frame_id=""),
            step=run.steps, clock_mode=f"inproc-{clock_mode}", step_rate_hz=1e9 / run.period_ns,
            lockstep_timeouts=0, deadline_misses=0, rejected_commands=0, stale_commands=0,
            latency_p99_us=0.0, diverged=bool(run.diverged), message=run.diverged,
            command_age_0=run.command_age[0], command_age_1=run.command_age[1],
            command_age_2plus=run.command_age[2],
            # in process: nothing crosses a transport, no counts to check the bag against
            final=True, published_topics=[], published_counts=np.zeros(0, np.uint64),
            command_topics=[], command_counts=np.zeros(0, np.uint64), wall_s=run.wall_s,
            catch_up_ticks=0, catch_up_timeouts=0, catch_up_wait_s=0.0, max_lag_s=0.0,
            rebases=0, rebase_lag_s=0.0, missed_command="",
            advanced_commands=0), topics[interfaces.SIM_STATUS]))
    return Path(bag_dir)
