"""``rsra modes [--out PNG] [--json]``: the blade's rotating modes and fan plot.

Solves the rotating flap and lag modes of the plant's blade (config/blade_element.yaml's mass
and hinge, config/blade_structure.yaml's stiffness) from 0 to 110 % of the rotor speed with the
finite-element solve, checks each against the independent Rayleigh-Ritz solve, writes the fan
plot (default docs/figures/fan_plot.png) and prints the table at 100 % speed (or one JSON
object). A bad config value exits 2 naming the field.
"""
from __future__ import annotations

import json
import sys

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra modes`` options to ``parser``.

    Options: ``--out PNG`` (fan plot; default ``docs/figures/fan_plot.png``), ``--blade-file``
    (blade-element YAML; default the shipped one), ``--structure-file`` (blade structure YAML;
    default ``config/blade_structure.yaml``), ``--json`` (one JSON object on stdout).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--out", default="docs/figures/fan_plot.png", metavar="PNG",
                        help="fan plot image (default docs/figures/fan_plot.png)")
    parser.add_argument("--blade-file", default=None, help="blade-element YAML (default shipped)")
    parser.add_argument("--structure-file", default=None,
                        help="blade structure YAML (default config/blade_structure.yaml)")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def run(args) -> int:
    """Solve the rotating modes, draw the fan plot, print the table at 100 % speed (or JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when drawn; 2 (:data:`EXIT_BAD_INPUT`) for a bad config value (ConfigError, named).
        Other exceptions propagate (``rsra`` reports them, exit 1).
    """
    from pathlib import Path

    from rsra_common.config import ConfigError
    from rsra_tools.studies.fan_plot import draw, fan_plot, table_markdown
    try:
        fan = fan_plot(args.blade_file, args.structure_file)
    except ConfigError as exc:
        print(f"rsra modes: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    draw(fan, args.out)
    worst = fan.worst_disagreement()
    if args.json:
        i = int(abs(fan.omega - fan.omega_nominal).argmin())
        print(json.dumps({
            "omega_rad_s": fan.omega_nominal,
            "flap_per_rev": (fan.flap_rad_s[i] / fan.omega_nominal).tolist(),
            "lag_per_rev": (fan.lag_rad_s[i] / fan.omega_nominal).tolist(),
            "southwell_flap": fan.southwell_flap.tolist(),
            "southwell_lag": fan.southwell_lag.tolist(),
            "worst_fe_ritz_disagreement": worst, "figure": args.out}))
    else:
        print(table_markdown(fan))
        print(f"worst FE / Rayleigh-Ritz disagreement, 0-{100 * fan.omega[-1] / fan.omega_nominal:.0f} "
              f"% speed: {100 * worst:.3f} %")
        print(f"wrote {args.out}")
    return 0
