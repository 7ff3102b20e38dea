"""``rsra identify-t``: identify the HHC's T matrix offline, in process on the simulator core.

    rsra identify-t [--scenario hover] [--out T.yaml] [--amplitude RAD] [--settle-revs N]
                    [--measure-revs N] [--nominal] [--json]

N/rev cosine and sine steps per swashplate output (see :mod:`rsra_tools.studies.t_matrix`); the
T file (YAML, ``rsra-tmatrix/1``) names Omega, the harmonic, the step rate, the channels and
controls, and is what ``hhc.t_file`` (config/hhc.yaml or a scenario's ``hhc:``) points at.
"""
from __future__ import annotations

import json
import sys

import numpy as np

from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra identify-t`` options to ``parser``.

    Options: ``--scenario`` (name or YAML path; default ``hover``), ``--out FILE`` (T file;
    default ``T.yaml``), ``--amplitude RAD`` (harmonic amplitude of each step; default 0.002),
    ``--settle-revs N`` (default 2), ``--measure-revs N`` (default 2), ``--seed`` (noise seed),
    ``--rate HZ`` (step rate), ``--nominal`` (identify on the nominal plant, no rotor
    perturbation, as ``rsra run --controller hhc`` does), ``--json`` (print the T file as JSON).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--scenario", default="hover", help="scenario name or YAML path")
    parser.add_argument("--out", default="T.yaml", metavar="FILE", help="T file (default T.yaml)")
    parser.add_argument("--amplitude", type=float, default=0.002, metavar="RAD",
                        help="harmonic amplitude of each step [rad] (default 0.002)")
    parser.add_argument("--settle-revs", type=int, default=2, metavar="N")
    parser.add_argument("--measure-revs", type=int, default=2, metavar="N")
    parser.add_argument("--seed", type=int, help="noise seed")
    parser.add_argument("--rate", type=float, metavar="HZ", help="step rate [Hz]")
    parser.add_argument("--nominal", action="store_true",
                        help="identify on the scenario's nominal plant (no rotor perturbation), "
                             "as `rsra run --controller hhc` does")
    parser.add_argument("--json", action="store_true", help="print the T file as JSON")


def run(args) -> int:
    """Identify the T matrix, save it to ``--out`` and print it (or its JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when written; 2 (:data:`EXIT_BAD_INPUT`) for ``--settle-revs`` < 0 or
        ``--measure-revs`` < 1, or a ConfigError / ValueError from the scenario or the
        identification. Other exceptions propagate (``rsra`` reports them, exit 1).
    """
    from rsra_tools.studies.t_matrix import identify_t, nominal_scenario
    from rsra_tools.runs.scenario import load_scenario
    try:
        if args.settle_revs < 0 or args.measure_revs < 1:
            raise ConfigError("--measure-revs", "need --settle-revs >= 0 and --measure-revs >= 1")
        sc = load_scenario(args.scenario, seed=args.seed, step_rate_hz=args.rate)
        if args.nominal:
            sc = nominal_scenario(sc)
        tm = identify_t(sc, sc.hhc_settings, amplitude_rad=args.amplitude,
                        settle_revs=args.settle_revs, measure_revs=args.measure_revs)
    except (ConfigError, ValueError) as exc:
        print(f"rsra identify-t: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    tm.save(args.out)
    if args.json:
        json.dump(tm.to_dict(), sys.stdout)
        sys.stdout.write("\n")
        return 0
    np.set_printoptions(precision=4, suppress=False, linewidth=140)
    print(f"T ({len(tm.channels) * 2} x {len(tm.controls) * 2}) at {tm.harmonic}/rev, "
          f"Omega {tm.omega_rad_s:g} rad/s, {tm.step_rate_hz:g} Hz -> {args.out}")
    print(f"  rows {', '.join(tm.to_dict()['rows'])}\n  cols {', '.join(tm.to_dict()['columns'])}")
    print(tm.T)
    print(f"  condition number {np.linalg.cond(tm.T):.4g}; baseline drift "
          f"{tm.meta['z0_drift']:.2e}; {tm.meta['simulated_s']:.1f} s simulated in "
          f"{tm.meta['wall_s']:.2f} s")
    return 0
