"""``rsra trim --speed-kt V [--json]``: the blade-element plant's trim at airspeed V [kt].

Trims the blade-element plant (``config/blade_element.yaml`` or ``--file``, ``--overrides``)
with ``rsra_sim.blade_element.trim.trim`` and prints its table (degrees) and every scalar/array
field of the ``TrimResult`` (SI: rad, ft/s). A trim that does not converge exits 2 naming the
residual of every equation; without the blade-element plant it says so and exits 2.
"""
from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np

EXIT_BAD_INPUT = 2
EXIT_NO_PLANT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra trim`` options to ``parser``.

    Options: ``--speed-kt V`` (true airspeed [kt]; default 0, hover), ``--file`` (blade-element
    YAML; default ``config/blade_element.yaml``), ``--overrides YAML`` (mapping merged into the
    file), ``--json`` (one JSON object on stdout).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--speed-kt", type=float, default=0.0, metavar="V",
                        help="true airspeed [kt] (default 0: hover)")
    parser.add_argument("--file", default="", help="blade-element YAML (default config/blade_element.yaml)")
    parser.add_argument("--overrides", default="", metavar="YAML",
                        help="mapping merged into the blade-element file")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    if isinstance(v, (int, float, str, bool)) or v is None:
        return v
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    return None   # objects (the plant itself, solvers): not printed


def trim_dict(result) -> dict:
    """The printable fields of a trim result.

    Parameters
    ----------
    result : TrimResult or object
        Its ``to_dict()`` if it has one, else its dataclass fields (or public attributes).

    Returns
    -------
    dict
        JSON-ready values (arrays as lists, numpy scalars as Python ones); without ``to_dict``,
        fields that are other objects (the plant, solvers) are left out.
    """
    if hasattr(result, "to_dict"):
        return _plain(result.to_dict())
    if dataclasses.is_dataclass(result):
        items = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)}
    else:
        items = {k: v for k, v in vars(result).items() if not k.startswith("_")}
    return {k: p for k, v in items.items() if (p := _plain(v)) is not None}


def run(args) -> int:
    """Trim the blade-element plant at ``--speed-kt`` and print the trim (or its JSON).

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when trimmed; 2 (:data:`EXIT_BAD_INPUT`) for a speed outside [0, 200] kt,
        ``--overrides`` not a YAML mapping, a bad file, or a trim that fails (ConfigError,
        ValueError, RuntimeError, YAML error); 2 (:data:`EXIT_NO_PLANT`) without the
        blade-element plant.
    """
    if not 0.0 <= args.speed_kt <= 200.0:
        print(f"rsra trim: --speed-kt must be in [0, 200] kt, got {args.speed_kt:g}", file=sys.stderr)
        return EXIT_BAD_INPUT
    import yaml
    from rsra_common.config import ConfigError
    from rsra_sim.linearise import BladePlantMissing, blade_element_plant
    try:
        over = yaml.safe_load(args.overrides) if args.overrides.strip() else None
        if over is not None and not isinstance(over, dict):
            raise ValueError("--overrides must be a YAML mapping")
        _, result = blade_element_plant(args.speed_kt, args.file or None, over)
    except BladePlantMissing as exc:
        print(f"rsra trim: {exc}", file=sys.stderr)
        return EXIT_NO_PLANT
    except (ConfigError, ValueError, RuntimeError, yaml.YAMLError) as exc:
        print(f"rsra trim: trim at {args.speed_kt:g} kt failed: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    d = trim_dict(result)
    d.pop("y0", None)   # the full periodic kernel state: not a trim value
    d.setdefault("speed_kt", args.speed_kt)
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(result.table())
    print("Fields (rsra_sim.blade_element.trim.TrimResult, SI-ish units: rad, ft/s, lb):")
    w = max(len(k) for k in d)
    for k, v in d.items():
        if isinstance(v, list):
            flat = np.asarray(v, dtype=float).ravel() if all(
                isinstance(x, (int, float)) for x in np.ravel(np.asarray(v, dtype=object))) else None
            v = " ".join(f"{x:.6g}" for x in flat) if flat is not None else v
        elif isinstance(v, float):
            v = f"{v:.6g}"
        print(f"  {k:>{w}}: {v}")
    return 0
