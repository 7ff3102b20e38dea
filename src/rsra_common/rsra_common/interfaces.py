"""Topic names, types, QoS and message conversion: the one place that owns them.

Names and type strings are plain data (usable by the rosbags-based tools with no rclpy); QoS
profiles and conversions import rclpy / rsra_msgs lazily, so importing needs no ROS.

Time: every stamp is simulation time from the integer step index, ``stamp_ns = step *
period_ns``: exact integers, identical in the ROS graph and in the in-process runner.
"""
from __future__ import annotations

import math
import struct

import numpy as np

__all__ = [
    "CLOCK", "ACCEL", "FUSELAGE_STATE", "ROTOR_STATE", "CMD_SAS", "CMD_VIBRATION", "CMD_APPLIED",
    "CONTROLLER_STATUS", "SIM_STATUS", "TRUTH", "TRUTH_TYPE", "TOPICS", "SENSOR_TOPICS", "SOURCES",
    "STATION_ACCEL", "STATION_TRUTH", "STATION_TOPICS", "ALL_TOPICS", "STATION_AXES",
    "fill_station_accel", "fill_station_truth",
    "ACCEL_FIELDS", "FUSELAGE_FIELDS", "FUSELAGE_MODEL_FIELDS", "ROTOR_MODEL_FIELDS", "MODEL_STATES",
    "COMMAND_FIELDS", "CONTROL_NAMES",
    "period_ns", "step_time_s", "qos", "fill_header", "stamp_ns_of", "stamp_s",
    "fill_accel", "accel_array", "fill_fuselage_state", "fuselage_array", "fill_rotor_state",
    "rotor_mbc_array", "fill_command", "command_array",
]

CLOCK = "/clock"
ACCEL = "/rsra/fuselage/accel"
FUSELAGE_STATE = "/rsra/fuselage/state"
ROTOR_STATE = "/rsra/rotor/state"
CMD_SAS = "/rsra/swashplate/sas"
CMD_VIBRATION = "/rsra/swashplate/vibration"
CMD_APPLIED = "/rsra/swashplate/applied"
CONTROLLER_STATUS = "/rsra/controller/status"
SIM_STATUS = "/rsra/sim/status"
#: Truth channel (exact continuous accelerations inside each step); never a controller input.
TRUTH = "/rsra/truth/accel"

#: Every run topic and its type (the recorder records exactly these).
TOPICS = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    ACCEL: "rsra_msgs/msg/FuselageAccel",
    FUSELAGE_STATE: "rsra_msgs/msg/FuselageState",
    ROTOR_STATE: "rsra_msgs/msg/RotorState",
    CMD_SAS: "rsra_msgs/msg/SwashplateCommand",
    CMD_VIBRATION: "rsra_msgs/msg/SwashplateCommand",
    CMD_APPLIED: "rsra_msgs/msg/SwashplateCommand",
    CONTROLLER_STATUS: "rsra_msgs/msg/ControllerStatus",
    SIM_STATUS: "rsra_msgs/msg/SimulatorStatus",
    TRUTH: "rsra_msgs/msg/TruthAccel",
}
#: Type of the truth topic.
TRUTH_TYPE = TOPICS[TRUTH]

#: The elastic fuselage's station accelerometers and their truth: published and recorded
#: only when the simulator's ``elastic_fuselage`` is on (a run without it has neither).
STATION_ACCEL = "/rsra/fuselage/stations"
STATION_TRUTH = "/rsra/truth/stations"
STATION_TOPICS = {
    STATION_ACCEL: "rsra_msgs/msg/StationAccel",
    STATION_TRUTH: "rsra_msgs/msg/StationTruth",
}
#: Every topic a run may carry: :data:`TOPICS` plus the optional station topics.
ALL_TOPICS = {**TOPICS, **STATION_TOPICS}
#: A station's three axes (body x forward, y right, z down), the fields of StationAccel.
STATION_AXES = ("x", "y", "z")

#: What the simulator publishes each step (and a replay republishes).
SENSOR_TOPICS = (ACCEL, FUSELAGE_STATE, ROTOR_STATE)

#: Command sources the simulator accepts, by topic.
SOURCES = {CMD_SAS: "sas", CMD_VIBRATION: "vibration_controller"}

#: The six accelerations [ft/s^2 x3, rad/s^2 x3]: FuselageAccel's and TruthAccel's field
#: names and the order of the acceleration vector everywhere (cores, bags, reports). The
#: one name tuple; every other module takes it from here.
ACCEL_FIELDS = ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot")
#: FuselageState's fields in message order [ft/s x3, rad/s x3, rad x3] (psi = integral of r).
FUSELAGE_FIELDS = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
#: Field order of the fuselage state vector (the model's fuselage-state order).
FUSELAGE_MODEL_FIELDS = ("u", "w", "theta", "q", "v", "phi", "p", "r")
#: The model's rotor (multi-blade coordinate) states in model order; their rates are
#: ``<name>_dot`` (:func:`rotor_from_cdr` fills ``out`` in this order, then the rates).
ROTOR_MODEL_FIELDS = ("beta_0", "beta_1c", "beta_1s")
#: The 14 states of the hover model (``config/rsra_hover_model.yaml``), in order.
MODEL_STATES = (FUSELAGE_MODEL_FIELDS + ROTOR_MODEL_FIELDS
                + tuple(f"{s}_dot" for s in ROTOR_MODEL_FIELDS))
#: SwashplateCommand fields in the model's control order.
COMMAND_FIELDS = ("b1s", "theta_c", "a1s", "theta_tr")
#: The model's control names [rad], in the same order (COMMAND_FIELDS[i] carries CONTROL_NAMES[i]).
CONTROL_NAMES = ("B1s", "theta_C", "A1s", "theta_TR")


def period_ns(rate_hz: float) -> int:
    """Integer step period [ns] of a step rate: ``round(1e9 / rate_hz)``.

    Parameters
    ----------
    rate_hz : float
        Step rate [Hz].

    Raises
    ------
    ValueError
        If ``rate_hz`` is not > 0, or its period is not a whole nanosecond (within 1e-6 ns).
    """
    if not rate_hz > 0:
        raise ValueError(f"step rate must be > 0 Hz, got {rate_hz!r}")
    ns = round(1e9 / rate_hz)
    if abs(1e9 / rate_hz - ns) > 1e-6:
        raise ValueError(f"step rate {rate_hz:g} Hz has no whole-nanosecond period")
    return ns


def step_time_s(step: int, period: int) -> float:
    """Simulation time [s] of a step: ``step * period * 1e-9``.

    Parameters
    ----------
    step, period : int
        Step index; step period [ns].
    """
    return step * period * 1e-9


# -- QoS ---------------------------------------------------------------------------------
def qos(kind: str):
    """``rclpy.qos.QoSProfile`` (keep-last, volatile) for a topic class; imports rclpy.

    Parameters
    ----------
    kind : str
        ``"data"`` (sensors, commands, status; lockstep waits on each): reliable, depth 100.
        ``"clock"``: reliable, depth 10. ``"record"`` (the recorder's readers): reliable, depth
        2000. ``"stream"`` (the simulator's per-step writers): reliable, depth 1000, so a reader
        up to 1000 steps behind loses nothing. ``"view"`` (live view readers): best-effort,
        depth 1000, so a slow viewer loses samples instead of holding back the loop.
        Any other ``kind`` raises ``KeyError``.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    depth = {"data": 100, "clock": 10, "record": 2000, "stream": 1000, "view": 1000}[kind]
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.BEST_EFFORT if kind == "view"
                                   else ReliabilityPolicy.RELIABLE),
                      durability=DurabilityPolicy.VOLATILE)


# -- conversion ---------------------------------------------------------------------------
def fill_header(msg, stamp_ns: int, frame_id: str = "") -> None:
    """Set ``msg.header`` in place: stamp (split into sec, nanosec) and frame id.

    Parameters
    ----------
    msg : message with a ``header``
    stamp_ns : int
    frame_id : str
    """
    msg.header.stamp.sec = int(stamp_ns // 1_000_000_000)
    msg.header.stamp.nanosec = int(stamp_ns % 1_000_000_000)
    msg.header.frame_id = frame_id


def stamp_ns_of(msg) -> int:
    """Header stamp of ``msg`` [ns] as an integer.

    Parameters
    ----------
    msg : message with a ``header``
    """
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def stamp_s(msg) -> float:
    """Header stamp [s] (simulation time).

    Parameters
    ----------
    msg : message with a ``header``
    """
    return stamp_ns_of(msg) * 1e-9


def fill_accel(msg, step: int, stamp_ns: int, accel: np.ndarray) -> None:
    """Fill a FuselageAccel (frame ``pilot_station``) in place.

    Parameters
    ----------
    msg : rsra_msgs.msg.FuselageAccel
    step, stamp_ns : int
    accel : numpy.ndarray, shape (6,)
        In :data:`ACCEL_FIELDS` order [ft/s^2 x3, rad/s^2 x3].
    """
    fill_header(msg, stamp_ns, "pilot_station")
    msg.step = int(step)
    msg.u_dot, msg.v_dot, msg.w_dot, msg.p_dot, msg.q_dot, msg.r_dot = (float(v) for v in accel)


def fill_station_accel(msg, step: int, stamp_ns: int, stations, values: np.ndarray) -> None:
    """Fill a StationAccel (frame ``stations``) in place.

    Parameters
    ----------
    msg : rsra_msgs.msg.StationAccel
    step, stamp_ns : int
    stations : sequence of S str
    values : array_like, shape (3 S,)
        x, y, z of station s at 3 s .. 3 s + 2 [ft/s^2].
    """
    from array import array
    fill_header(msg, stamp_ns, "stations")
    msg.step = int(step)
    msg.stations = list(stations)
    v = np.asarray(values, dtype=float).reshape(-1, 3)
    msg.x = array("d", np.ascontiguousarray(v[:, 0]).tobytes())
    msg.y = array("d", np.ascontiguousarray(v[:, 1]).tobytes())
    msg.z = array("d", np.ascontiguousarray(v[:, 2]).tobytes())


def fill_station_truth(msg, step: int, stamp_ns: int, stations, samples: np.ndarray,
                       mean: np.ndarray, sample_period_s: float) -> None:
    """Fill a StationTruth (frame ``stations``) in place.

    Parameters
    ----------
    msg : rsra_msgs.msg.StationTruth
    step, stamp_ns : int
    stations : sequence of S str
    samples, mean : array_like, shape (M, 3 S) and (3 S,)
        Samples inside the step and their mean, station-major x, y, z [ft/s^2].
    sample_period_s : float
    """
    from array import array
    fill_header(msg, stamp_ns, "stations")
    msg.step = int(step)
    s = np.asarray(samples, dtype=float)
    msg.points = int(s.shape[0])
    msg.sample_period_s = float(sample_period_s)
    msg.stations = list(stations)
    v = s.reshape(s.shape[0], -1, 3)
    msg.x = array("d", np.ascontiguousarray(v[:, :, 0]).tobytes())
    msg.y = array("d", np.ascontiguousarray(v[:, :, 1]).tobytes())
    msg.z = array("d", np.ascontiguousarray(v[:, :, 2]).tobytes())
    msg.mean = array("d", np.asarray(mean, dtype=float).tobytes())


def accel_array(msg, out: np.ndarray) -> np.ndarray:
    """Write a FuselageAccel's (or TruthAccel's) accelerations into and return ``out``.

    Parameters
    ----------
    msg : FuselageAccel or TruthAccel
    out : numpy.ndarray, shape (6,)
        Filled in :data:`ACCEL_FIELDS` order [ft/s^2, rad/s^2].
    """
    out[0] = msg.u_dot
    out[1] = msg.v_dot
    out[2] = msg.w_dot
    out[3] = msg.p_dot
    out[4] = msg.q_dot
    out[5] = msg.r_dot
    return out


def fill_fuselage_state(msg, step: int, stamp_ns: int, fuselage: np.ndarray) -> None:
    """Fill a FuselageState (frame ``body``) in place.

    Parameters
    ----------
    msg : rsra_msgs.msg.FuselageState
    step, stamp_ns : int
    fuselage : array_like, shape (9,)
        Message order u, v, w, p, q, r, phi, theta, psi [ft/s, rad/s, rad].
    """
    fill_header(msg, stamp_ns, "body")
    msg.step = int(step)
    (msg.u, msg.v, msg.w, msg.p, msg.q, msg.r, msg.phi, msg.theta,
     msg.psi) = (float(v) for v in fuselage)


def fuselage_array(msg, out: np.ndarray) -> np.ndarray:
    """Write a FuselageState into and return ``out``, in model order (psi dropped).

    Parameters
    ----------
    msg : rsra_msgs.msg.FuselageState
    out : numpy.ndarray, shape (8,)
        Filled as :data:`FUSELAGE_MODEL_FIELDS` (u, w, theta, q, v, phi, p, r).
    """
    out[0] = msg.u
    out[1] = msg.w
    out[2] = msg.theta
    out[3] = msg.q
    out[4] = msg.v
    out[5] = msg.phi
    out[6] = msg.p
    out[7] = msg.r
    return out


def fill_rotor_state(msg, step: int, stamp_ns: int, azimuth: float, omega: float, n_blades: int,
                     blade_flap, blade_flap_rate, mbc, mbc_rate) -> None:
    """Fill a RotorState (frame ``rotor``) in place; sequences as plain lists.

    Parameters
    ----------
    msg : rsra_msgs.msg.RotorState
    step, stamp_ns : int
    azimuth, omega : float
        Rotor azimuth [rad] and speed [rad/s].
    n_blades : int
    blade_flap, blade_flap_rate, mbc, mbc_rate : array_like
        Blade flap [rad] and rates [rad/s]; multi-blade coordinates and rates.
    """
    fill_header(msg, stamp_ns, "rotor")
    msg.step = int(step)
    msg.azimuth = float(azimuth)
    msg.omega = float(omega)
    msg.n_blades = int(n_blades)
    msg.blade_flap = np.asarray(blade_flap, dtype=float).tolist()
    msg.blade_flap_rate = np.asarray(blade_flap_rate, dtype=float).tolist()
    msg.mbc = np.asarray(mbc, dtype=float).tolist()
    msg.mbc_rate = np.asarray(mbc_rate, dtype=float).tolist()


def rotor_mbc_array(msg, out: np.ndarray) -> np.ndarray:
    """Write beta_0, beta_1c, beta_1s and their rates from a RotorState into and return ``out``.

    Parameters
    ----------
    msg : rsra_msgs.msg.RotorState
    out : numpy.ndarray, shape (6,)

    Raises
    ------
    ValueError
        If ``mbc`` or ``mbc_rate`` has fewer than 3 entries.
    """
    mbc = msg.mbc
    rate = msg.mbc_rate
    if len(mbc) < 3 or len(rate) < 3:
        raise ValueError(f"RotorState carries {len(mbc)} MBC coordinates; need at least 3")
    out[0] = mbc[0]
    out[1] = mbc[1]
    out[2] = mbc[2]
    out[3] = rate[0]
    out[4] = rate[1]
    out[5] = rate[2]
    return out


def fill_command(msg, step: int, stamp_ns: int, source: str, u: np.ndarray,
                 saturated: bool = False, rate_limited: bool = False,
                 stale_hold: bool = False) -> None:
    """Fill a SwashplateCommand (frame ``swashplate``) in place.

    Parameters
    ----------
    msg : rsra_msgs.msg.SwashplateCommand
    step, stamp_ns : int
    source : str
    u : array_like, shape (4,)
        In :data:`CONTROL_NAMES` order [rad].
    saturated, rate_limited, stale_hold : bool
    """
    fill_header(msg, stamp_ns, "swashplate")
    msg.step = int(step)
    msg.source = source
    msg.b1s, msg.theta_c, msg.a1s, msg.theta_tr = np.asarray(u, dtype=float).tolist()
    msg.saturated = bool(saturated)
    msg.rate_limited = bool(rate_limited)
    msg.stale_hold = bool(stale_hold)


def command_array(msg, out: np.ndarray) -> np.ndarray:
    """Write a SwashplateCommand's controls into and return ``out``.

    Parameters
    ----------
    msg : rsra_msgs.msg.SwashplateCommand
    out : numpy.ndarray, shape (4,)
        Filled in :data:`COMMAND_FIELDS` order (b1s, theta_c, a1s, theta_tr) [rad].
    """
    out[0] = msg.b1s
    out[1] = msg.theta_c
    out[2] = msg.a1s
    out[3] = msg.theta_tr
    return out


# -- raw CDR fast paths (the controller's per-step inputs) -------------------------------
# Straight from the bytes, skipping rclpy's conversion (~25 us each). Byte order and alignment
# come from the encapsulation header (rsra_common.cdr: CDR, CDR2, either byte order); anything
# else, or a truncated message, raises cdr.CdrError (checked in tests/test_interfaces.py).


def _after_header(raw):
    """(encoding, stamp_ns, offset just after the Header's frame_id) of a message with a Header."""
    from .cdr import CdrError, encoding
    enc = encoding(raw)
    if len(raw) < 16:
        raise CdrError(f"{len(raw)} bytes: too short for a Header")
    sec, nsec = enc.i32u32.unpack_from(raw, 4)
    (n,) = enc.u32.unpack_from(raw, 12)
    if 16 + n > len(raw):
        raise CdrError(f"frame_id length {n} runs past the end ({len(raw)} bytes)")
    return enc, sec * 1_000_000_000 + nsec, 16 + n


def accel_from_cdr(raw, out: np.ndarray) -> tuple[int, int]:
    """FuselageAccel CDR bytes -> ``out`` (6,) in :data:`ACCEL_FIELDS`; returns (step, stamp_ns).

    Raises :class:`rsra_common.cdr.CdrError` for a refused encapsulation or short message.
    """
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    if off + 56 > len(raw):
        from .cdr import CdrError
        raise CdrError(f"FuselageAccel: {len(raw)} bytes, need {off + 56}")
    (step,) = enc.u64.unpack_from(raw, off)
    out[:] = enc.f64x6.unpack_from(raw, off + 8)
    return step, stamp


def rotor_from_cdr(raw, out: np.ndarray, strict: bool = True) -> tuple[int, int]:
    """RotorState CDR bytes -> ``out`` (6,) = beta_0, beta_1c, beta_1s and their rates.

    Returns (step, stamp_ns). Fewer than 3 MBC coordinates raise ValueError, or with
    ``strict=False`` fill ``out`` with NaN (so a consumer's non-finite path rejects it).
    A refused encapsulation or a truncated message raises :class:`rsra_common.cdr.CdrError`
    (a ValueError) in either case.
    """
    from .cdr import CdrError
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    end = len(raw)
    if off + 25 > end:
        raise CdrError(f"RotorState: {end} bytes, truncated before n_blades")
    (step,) = enc.u64.unpack_from(raw, off)
    off += 8 + 16 + 1          # step, azimuth and omega (8-byte, contiguous), n_blades (uint8)
    seqs = []
    for _ in range(4):         # blade_flap, blade_flap_rate, mbc, mbc_rate
        off = enc.align(off, 4)
        if off + 4 > end:
            raise CdrError(f"RotorState: {end} bytes, truncated in a sequence length")
        (n,) = enc.u32.unpack_from(raw, off)
        off = enc.align(off + 4, 8) if n else off + 4
        if off + 8 * n > end:
            raise CdrError(f"RotorState: sequence of {n} doubles runs past the end ({end} bytes)")
        seqs.append((off, n))
        off += 8 * n
    (mbc_off, n_mbc), (rate_off, n_rate) = seqs[2], seqs[3]
    if n_mbc < 3 or n_rate < 3:
        if not strict:
            out[:] = math.nan
            return step, stamp
        raise ValueError(f"RotorState carries {n_mbc} MBC coordinates; need at least 3")
    out[:3] = enc.f64x3.unpack_from(raw, mbc_off)
    out[3:] = enc.f64x3.unpack_from(raw, rate_off)
    return step, stamp


def rotor_azimuth_from_cdr(raw) -> tuple[int, int, float, float]:
    """RotorState CDR bytes -> ``(step, stamp_ns, azimuth [rad], omega [rad/s])``.

    The HHC controller's per-step input (it needs the azimuth, not the MBC states), and the
    azimuth-synchronous filters' increment in the FS-LQR controller.
    """
    from .cdr import CdrError
    enc, stamp, off = _after_header(raw)
    off = enc.align(off, 8)
    if off + 24 > len(raw):
        raise CdrError(f"RotorState: {len(raw)} bytes, truncated before omega")
    (step,) = enc.u64.unpack_from(raw, off)
    azimuth, omega = struct.unpack_from(enc.order + "2d", raw, off + 8)
    return step, stamp, azimuth, omega


def parse_topic_counts(entries, topics) -> dict[str, int]:
    """``["<topic>:<count>", ...]`` (empty strings ignored) -> {topic: count}.

    The nodes' ``wait_for_*`` parameters. A topic named twice keeps its larger count.
    Raises ``ValueError`` naming the entry when it is not ``<topic>:<count>`` with a topic
    in ``topics`` and an integer count >= 0.
    """
    counts: dict[str, int] = {}
    for entry in entries:
        if not entry:
            continue
        topic, sep, count = entry.rpartition(":")
        try:
            n = int(count)
        except ValueError:
            n = -1
        if not sep or topic not in topics or n < 0:
            raise ValueError(f"entry {entry!r}: expected '<topic>:<count>' with topic one of "
                             f"{', '.join(sorted(topics))} and count >= 0")
        counts[topic] = max(counts.get(topic, 0), n)
    return counts
