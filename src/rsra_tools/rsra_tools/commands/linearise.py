"""``rsra linearise [--speed-kt V] --out MODEL.yaml [--n-psi 60] [--residualise NAME ...]``.

Linearises the blade-element plant at its trim (:func:`rsra_sim.linearise.linearise_blade_element`):
central-difference Jacobians on the periodic trim orbit, MBC transform, average over the rotor
azimuth, reduction to the paper's 14 states. The model file has the schema of
``config/rsra_hover_model.yaml`` (units and design section from ``--template``), so
``rsra design MODEL.yaml`` runs on it. Without the blade-element plant it says so and exits 2.
"""
from __future__ import annotations

import json
import sys

import numpy as np
import yaml

from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra linearise`` options to ``parser``.

    Options: ``--speed-kt V`` (airspeed [kt]; default 0), ``--out MODEL.yaml`` (write the model),
    ``--template MODEL`` (names, units and design section; default
    ``config/rsra_hover_model.yaml``), ``--n-psi`` (azimuth samples per revolution; default 60),
    ``--residualise STATE ...`` (plant states to condense instead of truncating), ``--file``
    (blade-element YAML; default ``config/blade_element.yaml``), ``--overrides YAML`` (mapping
    merged into the blade-element file), ``--json`` (one JSON object on stdout).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--speed-kt", type=float, default=0.0, metavar="V", help="airspeed [kt]")
    parser.add_argument("--out", metavar="MODEL.yaml", help="write the model here")
    parser.add_argument("--template", metavar="MODEL",
                        help="names, units and design section (default config/rsra_hover_model.yaml)")
    parser.add_argument("--n-psi", type=int, default=60, help="azimuth samples per revolution")
    parser.add_argument("--residualise", nargs="*", default=[], metavar="STATE",
                        help="plant states to condense (e.g. inflow states) instead of truncating")
    parser.add_argument("--file", default="", help="blade-element YAML (default config/blade_element.yaml)")
    parser.add_argument("--overrides", default="", metavar="YAML",
                        help="mapping merged into the blade-element file, e.g. "
                             "\"{inflow: {harmonic_scale: 0}}\"")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def model_from_linearisation(F, G, names, template_path, omega, n_blades, name, description):
    """A RotorcraftModel of a linearisation, in the template's state order.

    Parameters
    ----------
    F, G : ndarray, shape (n, n) and (n, m)
        The linearisation, states in the order of ``names``.
    names : sequence of str
        Its state names; must hold every state of the template.
    template_path : str or Path
        Model file giving the state order, names, units and control names.
    omega : float
        Rotor speed [rad/s].
    n_blades : int
    name, description : str
        Of the new model.

    Returns
    -------
    rsra_common.model.RotorcraftModel

    Raises
    ------
    ConfigError
        If the template does not load (:func:`rsra_common.model.load_model`).
    ValueError
        If a template state is missing from ``names``.
    """
    from rsra_common.model import RotorcraftModel, load_model
    tm, _ = load_model(template_path)
    if tuple(names) != tuple(tm.state_names):
        idx = [list(names).index(s) for s in tm.state_names]
        F, G = F[np.ix_(idx, idx)], G[idx]
    return RotorcraftModel(name=name, F=np.asarray(F), G=np.asarray(G),
                           state_names=tm.state_names, control_names=tm.control_names,
                           state_units=tm.state_units, control_units=tm.control_units,
                           n_blades=n_blades, omega=omega, description=description)


def run(args) -> int:
    """Linearise the blade-element plant at trim; write ``--out``, print the comparison or JSON.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when linearised (and written); 2 (:data:`EXIT_BAD_INPUT`) for ``--n-psi`` < 8,
        ``--overrides`` not a YAML mapping, no blade-element plant, or a ConfigError,
        ValueError, RuntimeError or YAML error from the trim, linearisation or template.
    """
    from rsra_common.model_write import template_design, write_model
    from rsra_common.paths import config_dir
    from rsra_sim.linearise import BladePlantMissing, linearise_blade_element
    if args.n_psi < 8:
        print("rsra linearise: --n-psi must be >= 8", file=sys.stderr)
        return EXIT_BAD_INPUT
    template = args.template or str(config_dir() / "rsra_hover_model.yaml")
    try:
        over = yaml.safe_load(args.overrides) if args.overrides.strip() else None
        if over is not None and not isinstance(over, dict):
            raise ValueError("--overrides must be a YAML mapping")
        F, G, info = linearise_blade_element(args.speed_kt, args.n_psi, args.residualise,
                                             file=args.file or None, overrides=over)
        plant = info["plant"]
        model = model_from_linearisation(
            F, G, info["names"], template, float(plant.omega), int(plant.n_blades),
            f"blade_element_{args.speed_kt:g}kt",
            f"blade-element plant linearised at {args.speed_kt:g} kt (azimuth-averaged MBC)")
    except BladePlantMissing as exc:
        print(f"rsra linearise: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ConfigError, ValueError, RuntimeError, yaml.YAMLError) as exc:
        print(f"rsra linearise: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out:
        header = (f"Linearised by: rsra linearise --speed-kt {args.speed_kt:g} --n-psi {args.n_psi}\n"
                  f"trim orbit periodicity error {info['periodicity_error']:.2e}; MBC matrices "
                  f"vary over the azimuth by {info['full'].periodic_spread:.2e} of max |A| "
                  "(averaged out)")
        write_model(args.out, model, template_design(template), header)
    d = {"speed_kt": args.speed_kt, "F": model.F.tolist(), "G": model.G.tolist(),
         "periodicity_error": info["periodicity_error"],
         "periodic_spread": info["full"].periodic_spread, "model_file": args.out}
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
    else:
        from rsra_tools.commands.compare_models import format_table
        from rsra_tools.studies.model_compare import compare_models
        from rsra_common.model import load_model
        paper, _ = load_model(template)
        print(format_table(compare_models([paper, model])))
        if args.out:
            print(f"wrote {args.out}")
    return 0
