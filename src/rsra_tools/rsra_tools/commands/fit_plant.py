"""``rsra fit-plant``: calibrate the blade-element plant's physical parameters to a target
linear model (gray-box "model renovation"; core: :mod:`rsra_tools.studies.fit_plant`).

    rsra fit-plant [--target MODEL.yaml] [--bounds BOUNDS.yaml] [--file BASE.yaml]
                   [--out CALIBRATED.yaml] [--max-nfev 25] [--evaluate] [--scenario NAME]
                   [--fg-only] [--start CHECKPOINT.json] [--checkpoint CHECKPOINT.json]

Two calibrations: (b), the default, fits F, G with the bounds file's robust closed-loop
constraint (the paper's gains fly: zeta >= 3 % on the nominal and perturbed plants; a plant
chosen so that those gains fly, said in every output); (a) ``--fg-only`` fits F, G alone, and
the paper's gains on it are a prediction. Prints what the calibration contains, the N/rev
path table with the fuselage and rotor (flapping) paths counted apart, the parameter table
(value, 1-sigma, bounds, source), every parameter at a bound, the physicality checks, the
robust loop per case (b) and the discrete closed-loop roots of ``--scenario`` (default
``hover_blade_element``: the paper's gains + SAS) on the resulting plant. ``--evaluate``
skips the fit and reports the base file (or ``--start``) as it is; with ``--out`` it writes
that plant. Bad input (unknown parameter, empty or inverted bound, a target of the wrong
shape, a trim failure inside the fit) is named and exits 2 with nothing written; the
calibrated file is written only after a complete fit, atomically. A closed-loop check that
cannot be made after the file is written (a scenario the loop model leaves out, a bad
scenario) is named and exits 2, the written file kept.
"""
from __future__ import annotations

import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path

from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra fit-plant`` options to ``parser``.

    Options: ``--target MODEL.yaml`` (target linear model; default
    ``config/rsra_hover_model.yaml``), ``--bounds BOUNDS.yaml`` (parameters, bounds, sources;
    default ``config/fit_plant_bounds.yaml``), ``--file BASE.yaml`` (blade-element file to start
    from; default ``config/blade_element.yaml``), ``--out CALIBRATED.yaml``, ``--max-nfev``
    (optimiser iterations; default 25), ``--evaluate`` (no fit: the base plant against the
    target), ``--scenario`` (closed-loop check of the result; default ``hover_blade_element``,
    ``''`` skips), ``--json REPORT.json``, ``--fg-only`` (F, G only in the objective),
    ``--start CHECKPOINT.json`` (start from these values), ``--checkpoint CHECKPOINT.json``
    (the best point so far, after each improvement).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--target", default="", metavar="MODEL.yaml",
                        help="target linear model (default config/rsra_hover_model.yaml; any "
                             "model file, e.g. one written by rsra identify)")
    parser.add_argument("--bounds", default="", metavar="BOUNDS.yaml",
                        help="parameters, bounds and sources (default config/fit_plant_bounds.yaml)")
    parser.add_argument("--file", default="", metavar="BASE.yaml",
                        help="blade-element file to start from (default config/blade_element.yaml)")
    parser.add_argument("--out", default="", metavar="CALIBRATED.yaml",
                        help="write the calibrated blade-element file here")
    parser.add_argument("--max-nfev", type=int, default=25,
                        help="optimiser iterations (each a Jacobian of n_param evaluations)")
    parser.add_argument("--evaluate", action="store_true",
                        help="no fit: report the base file's plant against the target")
    parser.add_argument("--scenario", default="hover_blade_element",
                        help="closed-loop check on the result (paper's gains + SAS); '' skips")
    parser.add_argument("--json", default="", metavar="REPORT.json",
                        help="also write the report as JSON")
    parser.add_argument("--fg-only", action="store_true",
                        help="calibration (a): F, G only, no closed-loop term in the objective "
                             "(drops the bounds file's objective.closed_loop)")
    parser.add_argument("--start", default="", metavar="CHECKPOINT.json",
                        help="start from these parameter values (a --checkpoint file, or the "
                             "--json report of a fit, whose 1-sigma --evaluate then keeps) "
                             "instead of the base file's")
    parser.add_argument("--checkpoint", default="", metavar="CHECKPOINT.json",
                        help="write the best point so far here after each improvement")


def _say(text: str) -> None:
    print(text, flush=True)


def _closed_loop(scenario: str, blade_file: str):
    from rsra_tools.stability.closed_loop import closed_loop, format_closed_loop
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario(scenario)
    st = dataclasses.replace(sc.simulator_settings, plant="blade_element",
                             blade_element_file=blade_file or sc.simulator_settings.blade_element_file)
    cl = closed_loop(dataclasses.replace(sc, simulator_settings=st))
    return cl, format_closed_loop(cl, 6)


def _start(path: str) -> tuple:
    """(values, sigma) of a --checkpoint file ({values: {name: value}}) or of a --json report
    of a fit ({parameters: {name: {value, sigma}}}); ({}, {}) without one. ConfigError names
    a bad file."""
    if not path:
        return {}, {}
    try:
        d = json.loads(Path(path).read_text())
        if "values" in d:
            return {str(k): float(v) for k, v in d["values"].items()}, {}
        ps = d["parameters"]
        return ({str(k): float(v["value"]) for k, v in ps.items()},
                {str(k): float(v["sigma"]) for k, v in ps.items() if v.get("sigma") is not None})
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError("--start", f"cannot read the values of {path}: {exc}") from None


def run(args) -> int:
    """``rsra fit-plant``: calibrate the blade-element plant to a target model within sourced bounds.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or :data:`EXIT_BAD_INPUT` (2) for bounds, a target, a start or a
        ``--scenario`` refused, or a fit that failed (the reason printed).
    """
    from rsra_tools.studies import fit_plant as study
    t0 = time.monotonic()
    try:
        res = _calibrate(args)
    except (study.FitError, ConfigError) as exc:
        print(f"rsra fit-plant: error: {exc} (nothing written)", file=sys.stderr)
        return EXIT_BAD_INPUT
    report = study.report_dict(res)
    import tempfile
    tmp = tempfile.TemporaryDirectory(prefix="rsra_fit_plant.")
    # the plant reported (fitted, or evaluated: clipped into the bounds, or --start) as a
    # file, for the closed-loop check (a temporary one without --out)
    cmd = "rsra fit-plant " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    path = study.write_calibrated(args.out or Path(tmp.name) / "calibrated.yaml", res,
                               args.file or None, command=cmd)
    if args.out:
        _say(f"wrote {path}")
    blade_file = str(path)
    code = 0
    if args.scenario:
        code = _report_closed_loop(args, blade_file, report)
    tmp.cleanup()
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1, default=str))
    _say(f"({time.monotonic() - t0:.0f} s)")
    return code


def _calibrate(args):
    """The fit (or with --evaluate the base/--start plant) with its tables printed."""
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from rsra_tools.studies import fit_plant as study
    if args.max_nfev < 1:
        raise ConfigError("--max-nfev", "must be >= 1")
    target = args.target or str(config_path("rsra_hover_model.yaml"))
    try:
        model, _ = load_model(target)
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.reason, target) from None
    study.target_transfer(model)                 # shape / names checked before any work
    bounds = study.load_bounds(args.bounds or config_path("fit_plant_bounds.yaml"))
    if args.fg_only:
        bounds = bounds.without_closed_loop()
    start, sigma = _start(args.start)
    base = args.file or None
    _say(("objective of the bounds: " if args.evaluate else "") + study.calibration_line(bounds))
    if args.evaluate:
        from rsra_sim.blade_element.params import load_blade_element_params
        cal = load_blade_element_params(base).calibration
        _say(f"evaluating {base or 'config/blade_element.yaml'}"
             f"{' at --start ' + args.start if args.start else ''}: "
             f"{cal or '(the file has no calibration line)'}")
        res = study.evaluation_result(model, bounds, target_file=target, base_file=base,
                                   start=start, sigma=sigma)
        _say(study.path_table(res.best.H, res.Ht, "plant"))
    else:
        _say(f"rsra fit-plant: {len(bounds.fitted)} parameters against {target} ...")
        res = study.fit_plant(model, bounds, target_file=target, base_file=base,
                           max_nfev=args.max_nfev, log=_say, start=start,
                           checkpoint=args.checkpoint or None)
        _say(f"cost {res.cost_start:.4f} -> {res.cost:.4f} in {res.n_eval} evaluations "
             f"({res.message})")
        _say(study.path_table(res.start.H, res.Ht, "start"))
        _say(study.path_table(res.best.H, res.Ht, "fitted"))
    _say(study.parameter_table(res))
    _say(study.checks_table(res.best))
    _say(study.at_bound_text(bounds, res.best.values, res.best.checks))
    if bounds.closed_loop is not None:
        _say(study.robust_table(res.best, bounds.closed_loop))
    _say(("objective of the bounds: " if args.evaluate else "") +
         study.calibration_line(bounds, res.best))
    return res


def _report_closed_loop(args, blade_file: str, report: dict) -> int:
    """The scenario's discrete closed loop on the plant (printed, into ``report``); a
    scenario the loop model cannot check or a bad one is named, exit 2 (a written --out
    stays: it is complete)."""
    from rsra_sim.blade_element.params import TrimError
    from rsra_tools.stability.closed_loop import NotModelled
    kept = f" ({args.out} was written and is kept)" if args.out else ""
    try:
        cl, txt = _closed_loop(args.scenario, blade_file)
    except NotModelled as exc:
        print(f"rsra fit-plant: the closed loop of --scenario {args.scenario} cannot be "
              f"checked: {exc}{kept}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ConfigError, TrimError) as exc:
        print(f"rsra fit-plant: error: --scenario {args.scenario}: {exc}{kept}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    from rsra_tools.studies.fit_plant_robust import loop_damping
    z, s = loop_damping(cl, 1.0)
    what = args.out or ("the fitted plant" if not args.evaluate else "the evaluated plant")
    _say(f"closed loop of {args.scenario} on {what}: {txt}")
    _say(f"  least damped root with |Im s| > 1 rad/s: s = {s.real:+.3f} {s.imag:+.2f}j, "
         f"zeta {z:+.4f}")
    report["closed_loop"] = {"scenario": args.scenario, "stable": cl.stable,
                             "spectral_radius": cl.spectral_radius, "zeta_min": z,
                             "least_damped_s": [s.real, s.imag],
                             "slowest_s": [[q.real, q.imag] for q in cl.s_plane[:12]]}
    return 0
