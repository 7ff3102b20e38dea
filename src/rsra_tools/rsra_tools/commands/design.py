"""``rsra design CONFIG [--json] [--plots DIR] [--out GAINS]``."""
from __future__ import annotations

import json
import sys

import numpy as np

from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2


def add_arguments(parser):
    """Add the ``rsra design`` arguments to ``parser``.

    Arguments: ``config`` (model file with a ``design`` section, e.g.
    ``config/rsra_hover_model.yaml``), ``--json`` (one JSON object on stdout), ``--plots DIR``
    (Fig. 1 and Fig. 3 style PNGs), ``--out GAINS`` (a gains file for the controller node),
    ``--rate HZ`` (the control rate the gains file is for; default the simulator file's step
    rate; the controller refuses it at another rate).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("config", help="model file with a design section, e.g. config/rsra_hover_model.yaml")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")
    parser.add_argument("--plots", metavar="DIR", help="write Fig. 1 and Fig. 3 style PNGs here")
    parser.add_argument("--out", metavar="GAINS", help="write a gains file for the controller node")
    parser.add_argument("--rate", type=float, metavar="HZ",
                        help="control rate the gains file is for (default: the simulator "
                             "file's step rate); the controller refuses it at another rate")


def _fmt_roots(ev) -> str:
    ev = sorted((e for e in ev if e.imag >= -1e-9), key=lambda e: (e.real, e.imag))
    return "  ".join(f"{e.real:8.3f}{e.imag:+8.2f}j" if abs(e.imag) > 1e-9 else f"{e.real:8.3f}"
                     for e in ev)


def format_report(result) -> str:
    """The text report of a design: model, weights, gain table, time constants, roots.

    Parameters
    ----------
    result : vibration_controller.design.DesignResult

    Returns
    -------
    str
        Lines joined by newlines (no trailing newline); roots listed per group for the open
        loop and the three closed-loop cases.
    """
    lines = []
    model = result.aug.model
    spec = result.aug.spec
    lines.append(f"Model {model.name}: N = {model.n_blades}, Omega = {model.omega:g} rad/s, "
                 f"filters at {', '.join(f'{h:g}' for h in spec.harmonics)} x Omega "
                 f"({spec.harmonics[0] * model.omega:.2f} rad/s = "
                 f"{spec.harmonics[0] * model.omega / (2 * np.pi):.2f} Hz)")
    lines.append("Weights on z2: " + ", ".join(f"{c} {w:g}" for c, w in spec.channels.items())
                 + f"; control weights {list(spec.control_weights)}; filter input gain "
                 f"{spec.filter_input_gain}; damping {spec.filter_damping:g}")
    lines.append(f"Solved in {result.solve_time_s * 1e3:.1f} ms. Convention: {result.convention}.")
    lines.append("")
    lines.append("Gain table K [rad per state unit]:")
    names = result.state_names
    header = f"{'state':>12} " + " ".join(f"{c:>12}" for c in result.control_names)
    lines.append(header)
    for j, name in enumerate(names):
        lines.append(f"{name:>12} " + " ".join(f"{result.K[i, j]:12.4e}"
                                               for i in range(result.K.shape[0])))
    lines.append("")
    lines.append("Filter-root time constants [s]: "
                 + ", ".join(f"{t:.3f}" for t in result.filter_time_constants_s))
    lines.append("")
    titles = {"open_loop": "open loop", "closed_loop": "closed loop (full state)",
              "no_rotor_feedback": "closed loop, rotor-state gains zeroed",
              "no_fuselage_feedback": "closed loop, fuselage gains zeroed (SAS case)"}
    for key, title in titles.items():
        lines.append(f"Roots, {title}:")
        for group in ("fuselage", "rotor", "filter"):
            lines.append(f"  {group:>8}: {_fmt_roots(result.roots[key].of(group))}")
    return "\n".join(lines)


def run(args) -> int:
    """Design the controller from ``config``; print the report (or JSON), write gains and plots.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when designed; 2 (:data:`EXIT_BAD_INPUT`) for a bad model file or design
        (ConfigError, DesignError), a ``--rate`` not > 0, or a gains file that cannot be written.
    """
    from vibration_controller.design import DesignError, design_from_file
    from vibration_controller.gains import Gains
    try:
        result = design_from_file(args.config)
    except (ConfigError, DesignError) as exc:
        print(f"rsra design: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out:
        rate = args.rate
        if rate is None:
            from rsra_common.paths import config_path
            from rsra_sim.settings import load_simulator_settings
            rate = load_simulator_settings(config_path("simulator.yaml")).step_rate_hz
        if not rate > 0:
            print(f"rsra design: --rate: must be > 0 Hz, got {rate:g}", file=sys.stderr)
            return EXIT_BAD_INPUT
        try:
            Gains.from_design(result, sample_rate_hz=rate).save(args.out)
        except OSError as exc:
            print(f"rsra design: --out {args.out}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    plots = []
    if args.plots:
        from vibration_controller.design_plots import write_design_plots
        plots = [str(p) for p in write_design_plots(result, args.plots)]
    if args.json:
        d = result.to_dict()
        d["plots"] = plots
        d["gains_file"] = args.out
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(format_report(result))
        for p in plots:
            print(f"wrote {p}")
        if args.out:
            print(f"wrote gains {args.out}")
    return 0
