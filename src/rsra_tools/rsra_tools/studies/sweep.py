"""Sweeps: many in-process runs of one base scenario with parameters varied (pure, no ROS).

Spec (YAML)::

    base: hover                 # scenario name under config/scenarios/ or a YAML path
    duration_s: 4.0             # optional: overrides of the base scenario
    step_rate_hz: 500
    seed: 0                     # seed of the random draws (the noise seed is the `seed` knob)
    samples: 200                # random draws; required iff a parameter is random
    settle_s: 1.0               # switch-on to the fixed 1-s "after" window [s] (default 1)
    parameters:
      controller:  {grid: [fs_lqr, hhc]}
      omega_scale: {uniform: [0.95, 1.05]}
      rotor_F_scale: {normal: [1.0, 0.03]}
      accel_noise_density.w_dot: {choice: [0.0, 9.7e-5]}

Grid parameters span a Cartesian product; every random draw is crossed with every grid
point (paired cases: FS-LQR and HHC fly the same draw). Parameters are the entries of
:data:`KNOBS` (one table entry per knob: name -> how it maps onto the scenario), so only
what the scenario/settings schema accepts today can be swept; every case's scenario is
built and validated before any case runs, so an unknown parameter, an empty range, a bad
distribution or an out-of-range value is refused up front, naming the key.

A case is identified by a hash of the base scenario text, the spec's overrides and its
parameter values; its result is one JSON file ``cases/<hash>.json`` (the figures of
:func:`rsra_tools.studies.judge.summary_row` plus the parameters, status and reason), so an
interrupted sweep resumes where it stopped. A case that fails or diverges is recorded
with its reason and the sweep goes on.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from rsra_common import interfaces
from rsra_common.config import ConfigError, check_keys, deep_merge, get_int, get_number, load_yaml

__all__ = ["KNOBS", "Knob", "SweepSpec", "load_spec", "parse_spec", "expand_cases",
           "run_case", "case_hash", "validate_cases", "CASE_STATUS"]

CASE_STATUS = ("ok", "diverged", "failed")


@dataclass(frozen=True)
class Knob:
    """One sweepable parameter: ``apply(scenario_dict, value)`` edits the scenario layer."""

    doc: str
    apply: Callable[[dict[str, Any], Any], None]
    choices: tuple[str, ...] | None = None     # categorical knobs
    late: bool = False               # applied after the others (reads what they set)


def _set(path: str):
    keys = path.split(".")

    def apply(d, v):
        node = d
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ConfigError(path, "the base scenario has a non-mapping here")
        node[keys[-1]] = v
    return apply


def _servo(d, v):
    if not v > 0:
        raise ConfigError("servo_bandwidth_hz", f"must be > 0 Hz, got {v!r}")
    _set("simulator.actuation.actuator_lag")(d, {"enabled": True,
                                                 "time_constant_s": 1.0 / (2 * math.pi * v)})


#: Sweepable parameters. A new knob is one entry here.
KNOBS: dict[str, Knob] = {
    "controller": Knob("vibration controller (scenario controller_type)",
                       _set("controller_type"), ("fs_lqr", "hhc")),
    "seed": Knob("noise seed of the run", _set("seed")),
    "omega_scale": Knob("plant rotor speed / design Omega (simulator.rotor.omega_scale)",
                        _set("simulator.rotor.omega_scale")),
    "rotor_F_scale": Knob("factor on the rotor rows of F (simulator.rotor.F_scale)",
                          _set("simulator.rotor.F_scale")),
    "rotor_G_scale": Knob("factor on the rotor rows of G (simulator.rotor.G_scale)",
                          _set("simulator.rotor.G_scale")),
    "servo_bandwidth_hz": Knob("first-order actuator lag of this bandwidth [Hz] "
                               "(simulator.actuation.actuator_lag)", _servo),
    "hhc_alpha": Knob("HHC relaxation alpha (hhc.alpha)", _set("hhc.alpha")),
    "hhc_identification": Knob("HHC T offline or online (hhc.identification)",
                               _set("hhc.identification"), ("offline", "online")),
    "fs_lqr_mode": Knob("FS-LQR feedback mode (controller.mode)", _set("controller.mode"),
                        ("rotor_and_filter", "full_state", "filter_only")),
}
KNOBS.update({
    "accel_delay_steps": Knob("accelerometer transport delay [steps] "
                              "(simulator.sensors.accelerometer.delay_steps)",
                              _set("simulator.sensors.accelerometer.delay_steps")),
    "loop_delay_steps": Knob("N/rev loop delay the FS-LQR compensates [periods] "
                             "(controller.loop_delay_steps)", _set("controller.loop_delay_steps")),
    "filter_domain": Knob("FS-LQR filter domain (controller.filter_domain)",
                          _set("controller.filter_domain"), ("time", "azimuth")),
})


def link_delay_steps(d: dict) -> float:
    """Mean delay [steps] the case's link model adds: E[floor((latency + jitter U) / dt)]
    over U uniform in [0, 1) (rsra_sim.link's convention), plus its pipeline steps."""
    act = (d.get("simulator") or {}).get("actuation") or {}
    link = act.get("link") or {}
    rate = float(d.get("step_rate_hz") or 500.0)
    lat, jit = float(link.get("latency_s", 0.0)), float(link.get("jitter_s", 0.0))
    u = (np.arange(4000) + 0.5) / 4000
    steps = np.maximum(int(act.get("pipeline_steps", 0)),
                       np.floor((lat + jit * u) * rate + 1e-9))
    return float(steps.mean())


def _link_controller(d, v):
    """fs_lqr: the design's nominal loop delay; fs_lqr_compensated: plus the link's mean
    delay (controller.loop_delay_steps); hhc: the T-matrix HHC (quasi-static)."""
    d["controller_type"] = "hhc" if v == "hhc" else "fs_lqr"
    if v == "fs_lqr_compensated":
        base = float((d.get("controller") or {}).get("loop_delay_steps", 1.0))
        _set("controller.loop_delay_steps")(d, base + link_delay_steps(d))


KNOBS.update({
    "link_latency_s": Knob("link model latency on the command path [s] "
                           "(simulator.actuation.link.latency_s)",
                           _set("simulator.actuation.link.latency_s")),
    "link_jitter_s": Knob("link model jitter, uniform in [0, jitter) [s] "
                          "(simulator.actuation.link.jitter_s)",
                          _set("simulator.actuation.link.jitter_s")),
    "link_loss": Knob("link model command loss probability (simulator.actuation.link.loss)",
                      _set("simulator.actuation.link.loss")),
    "missed_command": Knob("a step without a new command: hold or advance_nrev "
                           "(simulator.actuation.missed_command)",
                           _set("simulator.actuation.missed_command"),
                           ("hold", "advance_nrev")),
    "link_controller": Knob("fs_lqr, fs_lqr_compensated (controller.loop_delay_steps plus the "
                            "link's mean delay) or hhc", _link_controller,
                            ("fs_lqr", "fs_lqr_compensated", "hhc"), late=True),
})
for _ax in interfaces.ACCEL_FIELDS:
    KNOBS[f"accel_noise_density.{_ax}"] = Knob(
        f"accelerometer noise density of {_ax} [unit/sqrt(Hz)] "
        f"(simulator.sensors.accelerometer.noise_density.{_ax})",
        _set(f"simulator.sensors.accelerometer.noise_density.{_ax}"))

_DISTS = {"grid": "list of values", "choice": "list of values drawn at random",
          "uniform": "[low, high]", "normal": "[mean, std]"}
_SPEC_KEYS = {"base", "duration_s", "step_rate_hz", "seed", "samples", "parameters", "settle_s",
              "description"}


@dataclass
class SweepSpec:
    """A validated sweep spec (:func:`parse_spec`): the base scenario, its overrides, the knobs."""
    base: str
    base_path: Path
    overrides: dict[str, float]   # duration_s / step_rate_hz onto the base scenario
    seed: int
    samples: int
    grid: dict[str, list[Any]]                  # name -> values
    random: dict[str, tuple[str, list[Any]]]    # name -> (dist, args)
    description: str = ""
    source: str = ""
    raw: dict[str, Any] = field(default_factory=dict)    # the spec file as read
    settle_s: float = 1.0     # switch-on to the analysis "after" window [s]


def load_spec(path) -> SweepSpec:
    """Read and validate a sweep spec file into a :class:`SweepSpec` (:func:`parse_spec`).

    Parameters
    ----------
    path : str or path-like
        The spec YAML; a relative ``base`` path in it is taken from the file's directory.

    Raises
    ------
    ConfigError
        Naming the key and the file: unreadable YAML, or as :func:`parse_spec`.
    """
    d = load_yaml(path)
    try:
        return parse_spec(d, base_dir=Path(path).parent)
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.reason, str(path)) from None


def parse_spec(d: dict, base_dir: Path | None = None) -> SweepSpec:
    """Validate a spec mapping into a :class:`SweepSpec`; see the module docstring.

    Parameters
    ----------
    d : dict
        The spec as read.
    base_dir : Path, optional
        Directory a relative ``base`` YAML path is taken from.

    Raises
    ------
    ConfigError
        Naming the key: an unknown key, base, parameter or distribution; a bad number
        (``duration_s`` <= 0, ``step_rate_hz`` < 1, ``seed`` or ``settle_s`` < 0); no
        parameters; not one distribution; an empty list; a value not a choice (categorical) or
        not a number; a range on a categorical knob, not two finite numbers, ``low >= high``
        or ``std <= 0``; ``samples`` missing with random parameters, out of [1, 1e6], or set
        without.
    """
    from rsra_tools.runs.scenario import scenario_path
    check_keys(d, _SPEC_KEYS)
    base = d.get("base", "hover")
    if not isinstance(base, str) or not base:
        raise ConfigError("base", f"expected a scenario name or path, got {base!r}")
    cand = Path(base) if Path(base).is_absolute() or base_dir is None else base_dir / base
    try:
        base_path = scenario_path(str(cand) if cand.suffix in (".yaml", ".yml") and cand.exists()
                                  else base)
    except ConfigError as exc:
        raise ConfigError("base", exc.reason) from None
    over = {}
    if "duration_s" in d:
        over["duration_s"] = get_number(d, "duration_s", minimum=0.0, exclusive_minimum=True)
    if "step_rate_hz" in d:
        over["step_rate_hz"] = get_number(d, "step_rate_hz", minimum=1.0)
    seed = get_int(d, "seed", "", 0, minimum=0, maximum=2**63 - 1)
    params = d.get("parameters")
    if not isinstance(params, dict) or not params:
        raise ConfigError("parameters", "expected a mapping of at least one parameter "
                                        f"(known: {', '.join(KNOBS)})")
    grid: dict[str, list[Any]] = {}                  # name -> values
    rnd: dict[str, tuple[str, list[Any]]] = {}       # name -> (distribution, its arguments)
    for name, dist in params.items():
        p = f"parameters.{name}"
        if name not in KNOBS:
            raise ConfigError(p, f"unknown parameter (known: {', '.join(KNOBS)})")
        if not isinstance(dist, dict) or len(dist) != 1:
            raise ConfigError(p, "expected exactly one distribution: "
                                 + "; ".join(f"{k}: {v}" for k, v in _DISTS.items()))
        (kind, args), = dist.items()
        pk = f"{p}.{kind}"
        if kind not in _DISTS:
            raise ConfigError(pk, f"unknown distribution (known: {', '.join(_DISTS)})")
        if not isinstance(args, list):
            raise ConfigError(pk, f"expected {_DISTS[kind]}, got {args!r}")
        knob = KNOBS[name]
        if kind in ("grid", "choice"):
            if not args:
                raise ConfigError(pk, "empty list: nothing to sweep")
            for i, v in enumerate(args):
                if knob.choices is not None and v not in knob.choices:
                    raise ConfigError(f"{pk}[{i}]", f"must be one of {', '.join(knob.choices)},"
                                                    f" got {v!r}")
                if knob.choices is None and (isinstance(v, bool)
                                             or not isinstance(v, (int, float))):
                    raise ConfigError(f"{pk}[{i}]", f"expected a number, got {v!r}")
            if kind == "grid":
                grid[name] = list(args)
            else:
                rnd[name] = (kind, list(args))
        else:
            if knob.choices is not None:
                raise ConfigError(pk, f"{name} is categorical: use grid or choice")
            if len(args) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                         and math.isfinite(v) for v in args):
                raise ConfigError(pk, f"expected {_DISTS[kind]} (two finite numbers), got {args!r}")
            a, b = float(args[0]), float(args[1])
            if kind == "uniform" and not a < b:
                raise ConfigError(pk, f"empty range: low {a:g} must be < high {b:g}")
            if kind == "normal" and not b > 0:
                raise ConfigError(pk, f"std must be > 0, got {b:g}")
            rnd[name] = (kind, [a, b])
    if rnd:
        if "samples" not in d:
            raise ConfigError("samples", f"random parameters ({', '.join(rnd)}) need a number "
                                         "of samples")
        samples = get_int(d, "samples", minimum=1, maximum=1_000_000)
    else:
        if "samples" in d:
            raise ConfigError("samples", "no random parameter: samples has no meaning for a "
                                         "pure grid")
        samples = 1
    settle = get_number(d, "settle_s", default=1.0, minimum=0.0)
    return SweepSpec(base=base, base_path=base_path, overrides=over, seed=seed,
                     samples=samples, grid=grid, random=rnd,
                     description=str(d.get("description", "")), raw=copy.deepcopy(d),
                     settle_s=settle)


def expand_cases(spec: SweepSpec) -> list[dict]:
    """Every case, ``{"draw": i, "params": {name: value}}``, in a fixed order (draws x grid).

    Parameters
    ----------
    spec : SweepSpec
        Its ``seed`` seeds the draws (PCG64); ``samples`` draws, each crossed with the grid.
    """
    rng = np.random.Generator(np.random.PCG64(spec.seed))
    draws = []
    for _ in range(spec.samples):
        dr = {}
        for name, (kind, args) in spec.random.items():
            if kind == "uniform":
                dr[name] = float(rng.uniform(args[0], args[1]))
            elif kind == "normal":
                dr[name] = float(rng.normal(args[0], args[1]))
            else:
                v = args[int(rng.integers(len(args)))]
                dr[name] = v.item() if hasattr(v, "item") else v
        draws.append(dr)
    names = list(spec.grid)
    cases = []
    for i, dr in enumerate(draws):
        for combo in itertools.product(*(spec.grid[n] for n in names)):
            params = dict(zip(names, combo))
            params.update(dr)
            cases.append({"draw": i, "params": params})
    return cases


def case_scenario_dict(spec: SweepSpec, params: dict) -> dict:
    d = load_yaml(spec.base_path)
    d = deep_merge(d, spec.overrides)
    for late in (False, True):        # late knobs read what the others set
        for name, v in params.items():
            if KNOBS[name].late == late:
                KNOBS[name].apply(d, v)
    return d


def case_hash(spec: SweepSpec, scenario: dict) -> str:
    """A case's identity (16 hex digits): hash of its scenario, the base file's text, ``settle_s``.

    Parameters
    ----------
    spec : SweepSpec
    scenario : dict
        The case's scenario mapping.
    """
    key = json.dumps({"scenario": scenario, "base": spec.base_path.read_text(), "v": 1,
                      "settle_s": spec.settle_s},
                     sort_keys=True, default=str)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def base_scenario(spec: SweepSpec):
    """The base scenario with the spec's overrides (no parameter applied), validated."""
    from rsra_tools.runs.scenario import load_scenario
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / f"{spec.base_path.stem}.yaml"
        p.write_text(yaml.safe_dump(deep_merge(load_yaml(spec.base_path), spec.overrides)))
        return load_scenario(str(p))


def validate_cases(spec: SweepSpec, cases: list[dict]) -> list[dict]:
    """Build and validate every case's scenario (no run); returns the runnable cases.

    Parameters
    ----------
    spec : SweepSpec
    cases : list of dict
        Cases of :func:`expand_cases`.

    Returns
    -------
    list of dict
        ``{"index", "hash", "draw", "params", "scenario", "settle_s"}`` per case.

    Raises
    ------
    ConfigError
        Naming the first bad case and the key (nothing has run).
    """
    from rsra_tools.runs.scenario import load_scenario
    out = []
    with tempfile.TemporaryDirectory() as td:
        for i, c in enumerate(cases):
            d = case_scenario_dict(spec, c["params"])
            h = case_hash(spec, d)
            p = Path(td) / f"case-{h}.yaml"
            p.write_text(yaml.safe_dump(d, sort_keys=True))
            try:
                load_scenario(str(p))
            except ConfigError as exc:
                desc = ", ".join(f"{k}={v}" for k, v in c["params"].items())
                raise ConfigError(exc.field, f"{exc.reason} (case {i}: {desc})") from None
            out.append({"index": i, "hash": h, "draw": c["draw"], "params": c["params"],
                        "scenario": d, "settle_s": spec.settle_s})
    return out


def run_case(case: dict, t_text: str | None = None, write_bag: bool = False,
             allow_low_margin: bool = False) -> dict:
    """Run one case in this process; never raises: failures are recorded in the row.

    Before it runs, the case's loop is checked as ``rsra run`` checks it (:func:`loop_margin`):
    one damped below ``loop_check.min_damping`` is not run (status ``refused``) unless
    ``allow_low_margin``; the row carries ``loop_zeta`` and, flown anyway, ``low_margin``.

    Parameters
    ----------
    case : dict
        A case of :func:`validate_cases`.
    t_text : str, optional
        The T file's text an HHC case flies unless its scenario names one (a remote worker
        needs no shared file system); default the nominal T file.
    write_bag : bool
        Analyse the run written to a bag (else the in-memory data).
    allow_low_margin : bool
        Fly a case below the minimum damping.

    Returns
    -------
    dict
        ``case``, ``index``, ``draw``, the parameters, ``status`` (ok, diverged, refused or
        failed), ``reason``, ``wall_s`` and the figures of :func:`.judge.summary_row`.
    """
    t0 = time.perf_counter()
    row = {"case": case["hash"], "index": case["index"], "draw": case["draw"]}
    row.update(case["params"])
    try:
        from rsra_tools.analysis import analyze
        from rsra_tools.runs.inproc import run_inproc
        from rsra_tools.studies.judge import summary_row
        from rsra_tools.bag.memory import run_data
        from rsra_tools.runs.scenario import load_scenario
        with tempfile.TemporaryDirectory() as td:
            p = Path(td) / f"case-{case['hash']}.yaml"
            p.write_text(yaml.safe_dump(case["scenario"], sort_keys=True))
            sc = load_scenario(str(p))
            if sc.vibration_controller and sc.controller_type == "hhc":
                from rsra_tools.studies.t_matrix import nominal_t_file, with_t_file
                tf: str | Path = sc.hhc_settings.t_file
                if not tf and t_text:
                    tf = Path(td) / "T.yaml"
                    tf.write_text(t_text)
                sc = with_t_file(sc, str(tf or nominal_t_file(sc)))
            refused = loop_margin(sc, row, allow_low_margin)
            if refused:
                row["status"], row["reason"] = "refused", refused
                row["wall_s"] = time.perf_counter() - t0
                return row
            r = run_inproc(sc)
            if write_bag:
                from rsra_tools.bag.read import read_run
                from rsra_tools.runs.inproc import write_bag as _wb
                data = read_run(_wb(Path(td) / "bag", r))
            else:
                data = run_data(r)
            status, reason = ("diverged", r.diverged) if r.diverged else ("ok", "")
            try:
                result = analyze(data, settle_s=case.get("settle_s", 1.0))
                row.update(summary_row(data, result))
            except Exception as exc:  # a diverged run may be too short to analyse
                if status == "ok":
                    raise
                reason += f"; not analysed: {exc}"
        row["status"], row["reason"] = status, reason
    except Exception as exc:
        row["status"], row["reason"] = "failed", f"{type(exc).__name__}: {exc}"
    row["wall_s"] = time.perf_counter() - t0
    row["worker_pid"] = os.getpid()
    return row


def loop_margin(sc, row: dict, allow_low_margin: bool = False) -> str:
    """``rsra run``'s damping check on a case (:func:`rsra_tools.stability.closed_loop.margin_check`):
    fills ``row["loop_zeta"]`` (and ``row["low_margin"]`` when flown below the minimum);
    returns the refusal text, or "" to run it. A loop the discrete model leaves out (the
    HHC, the estimator, servos) is not checked."""
    from rsra_common.config import ConfigError
    from rsra_tools.stability.closed_loop import NotModelled, margin_check
    from rsra_tools.stability.search import loop_on
    try:
        loop = loop_on(sc)
    except NotModelled:
        return ""
    try:
        rec = margin_check(sc, loop, allow_low_margin)
    except ConfigError as exc:
        return str(exc)
    row["loop_zeta"] = rec["zeta"]
    if rec["allowed_low_margin"]:
        row["low_margin"] = rec["banner"]
    return ""
