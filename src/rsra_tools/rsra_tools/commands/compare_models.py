"""``rsra compare-models A.yaml B.yaml [C.yaml ...] [--threshold 0.05] [--json]``.

Entry by entry for the dominant terms of the first model's F and G, the per-row relative error
of each other model over those terms, and the eigenvalues of each F labelled fuselage/rotor
(see :mod:`rsra_tools.studies.model_compare`).
"""
from __future__ import annotations

import json
import sys

from rsra_common.config import ConfigError

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra compare-models`` arguments to ``parser``.

    Arguments: ``models`` (two or more model files, the first the reference), ``--threshold``
    (an entry is dominant if ``|a_ij| >= threshold * max_j |a_ij|`` of its row in the reference,
    F and G separately; default 0.05), ``--json`` (one JSON object on stdout).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("models", nargs="+", metavar="MODEL.yaml",
                        help="model files; the first is the reference (at least two)")
    parser.add_argument("--threshold", type=float, default=0.05,
                        help="an entry is dominant if |a_ij| >= threshold x max_j |a_ij| of its "
                             "row in the reference (F and G separately; default 0.05)")
    parser.add_argument("--json", action="store_true", help="print one JSON object to stdout")


def _fmt(z) -> str:
    re, im = z
    return f"{re:8.3f}{im:+8.3f}j" if abs(im) > 1e-9 else f"{re:8.3f}         "


def format_table(d: dict) -> str:
    """The text tables of a model comparison.

    Parameters
    ----------
    d : dict
        :func:`rsra_tools.studies.model_compare.compare_models` output (``models``,
        ``threshold``, ``entries``, ``state_names``, ``row_errors``, ``eigenvalues``).

    Returns
    -------
    str
        Dominant entries with relative differences [%], row errors [%] and the eigenvalues of
        each F [1/s] by group; no trailing newline.
    """
    names = d["models"]
    w = max(12, *(len(n) for n in names))
    lines = [f"Dominant entries of {names[0]} (|a_ij| >= {d['threshold']:g} x row max, F and G "
             "separately); rel. diff = (model - ref) / |ref|", ""]
    head = f"{'entry':>28} " + " ".join(f"{n:>{w}}" for n in names) + " " + " ".join(
        f"{'d ' + n:>{w}}" for n in names[1:])
    lines.append(head)
    for e in d["entries"]:
        label = f"{e['matrix']}[{e['row']}', {e['column']}]"
        lines.append(f"{label:>28} " + " ".join(f"{v:>{w}.4g}" for v in e["values"]) + " "
                     + " ".join(f"{100 * r:>{w - 1}.2f}%" for r in e["rel_diff"]))
    lines.append("")
    lines.append("Row error over the dominant entries, ||row - ref|| / ||ref|| [%]:")
    lines.append(f"{'row':>14} " + " ".join(f"{n:>{w}}" for n in names[1:]))
    for i, s in enumerate(d["state_names"]):
        lines.append(f"{s + chr(39):>14} " + " ".join(
            f"{100 * d['row_errors'][n][i]:>{w}.3f}" for n in names[1:]))
    lines.append("")
    lines.append("Eigenvalues of F [1/s] (Im >= 0), labelled by modal participation:")
    for n in names:
        for g in ("fuselage", "rotor"):
            roots = d["eigenvalues"][n][g]
            lines.append(f"  {n:>{w}} {g:>8}: " + "  ".join(_fmt(z) for z in roots))
    return "\n".join(lines)


def run(args) -> int:
    """``rsra compare-models MODEL...``: the dominant F and G entries of two or more models
    and their eigenvalues, against the first.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or :data:`EXIT_BAD_INPUT` (2) for fewer than two models or one that
        does not load.
    """
    from rsra_common.model import load_model
    from rsra_tools.studies.model_compare import compare_models
    if len(args.models) < 2:
        print("rsra compare-models: give at least two model files", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        models = []
        seen: dict[str, int] = {}
        for path in args.models:
            mdl, _ = load_model(path)
            if mdl.name in seen:   # keep columns apart when two files share a name
                seen[mdl.name] += 1
                from dataclasses import replace
                mdl = replace(mdl, name=f"{mdl.name}#{seen[mdl.name]}")
            else:
                seen[mdl.name] = 1
            models.append(mdl)
        d = compare_models(models, args.threshold)
    except (ConfigError, ValueError) as exc:
        print(f"rsra compare-models: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    d["files"] = list(args.models)
    if args.json:
        json.dump(d, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(format_table(d))
    return 0
