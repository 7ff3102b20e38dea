"""``rsra margins``: damping, disk margins and destabilising perturbations of a scenario's loop.

    rsra margins --scenario S [--controller fs_lqr|hhc] [--json] [--out DIR] [--no-table]
                 [--only NAME,...] [--clock lockstep|realtime] [--airspeeds 0,30,...]

The loop is the scenario's controller (as designed) on its plant's linearisation, in the
discrete loop the run flies: lockstep, and real time with its pipeline and compensation
(:mod:`rsra_tools.stability`). It prints the least damping ratio and its mode, the
multi-loop disk margin at the swashplate input (every channel at once) and per loop, then the
smallest one-at-a-time plant change in each direction that destabilises the loop (the table
on ``--clock``, default lockstep). An HHC scenario gets its update's convergence radius under
the perturbations instead. ``--out DIR`` writes ``margins.json``, ``margins.md`` and the
plots (disk margin against frequency per clock, the tornado chart).

``--airspeeds 0,30,60``: the scenario's gains AND the plant's own gains designed at each
speed, each on the plant trimmed there (:mod:`rsra_tools.stability.airspeed`); no table.

Exit codes: 0 done, 2 bad input (a scenario, option or perturbation name).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from rsra_common.config import ConfigError

from rsra_tools.console import say

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra margins`` options to ``parser``.

    Options: ``--scenario`` (name or YAML path; default ``hover_blade_element``),
    ``--controller {fs_lqr,hhc}`` (default the scenario's), ``--json``, ``--out DIR``
    (``margins.json``, ``margins.md``, plots), ``--no-table`` (damping and disk margins only),
    ``--only NAME,...`` (perturbations to search; default all of
    ``rsra_tools.stability.perturb.PERTURBATIONS``), ``--clock {lockstep,realtime}`` (the loop
    the table is searched on; default lockstep), ``--airspeeds V,...`` (margins of the
    scenario's gains and of gains designed at each airspeed [kt]).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--scenario", default="hover_blade_element",
                        help="scenario name or YAML path (default hover_blade_element)")
    parser.add_argument("--controller", choices=("fs_lqr", "hhc"),
                        help="vibration controller (default: the scenario's)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--out", metavar="DIR", help="write margins.json, margins.md, plots")
    parser.add_argument("--no-table", action="store_true",
                        help="skip the perturbation table (damping and disk margins only)")
    parser.add_argument("--only", metavar="NAME,...",
                        help="perturbations to search (default all; see "
                             "rsra_tools.stability.perturb.PERTURBATIONS)")
    parser.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep",
                        help="the loop the perturbation table is searched on")
    parser.add_argument("--airspeeds", metavar="V,...",
                        help="margins of the scenario's gains and of gains designed at each "
                             "airspeed [kt], e.g. 0,30,60,90,120,140")


def _names(text: str | None):
    from rsra_tools.stability.perturb import PERTURBATIONS
    if not text:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in PERTURBATIONS]
    if bad:
        raise ConfigError("--only", f"unknown perturbation(s) {', '.join(bad)} (known: "
                                    f"{', '.join(PERTURBATIONS)})")
    return names


def run(args) -> int:
    """Assess the scenario's loop (or each airspeed's); print the report, write ``--out``.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when assessed; 2 (:data:`EXIT_BAD_INPUT`) for an unknown ``--only`` perturbation, a
        bad ``--airspeeds`` or a ConfigError / ValueError from the scenario or the assessment.
    """
    from rsra_tools.stability.assess import assess, markdown
    try:
        names = _names(args.only)
        if args.airspeeds:
            return _run_airspeeds(args)
        report, curves = assess(args.scenario, controller_type=args.controller,
                                table=not args.no_table, table_clock=args.clock,
                                names=names, progress=lambda s: say(args.json, s))
    except (ConfigError, ValueError) as exc:
        print(f"rsra margins: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    text = markdown(report)
    if args.out:
        report["files"] = _write(Path(args.out), report, curves, text)
    if args.json:
        json.dump(report, sys.stdout, allow_nan=False, default=str)
        sys.stdout.write("\n")
    else:
        print(text)
    return 0


def _write(out: Path, report: dict, curves: dict, text: str) -> dict:
    from rsra_tools.stability.assess import CHANNELS
    from rsra_tools.stability.perturb import PERTURBATIONS
    from rsra_tools.stability.plots import plot_disk_margin, plot_tornado
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for clock, dm in curves.items():
        files[f"disk_margin_{clock}"] = str(plot_disk_margin(
            dm, out / f"disk_margin_{clock}.png", f"{report['scenario']} ({clock}): disk "
            f"margins at the plant input", CHANNELS))
    if report.get("perturbations"):
        by = {(r["name"], r["direction"]): r for r in report["perturbations"]}
        rows = [{"label": f"{p.label} [{p.unit}]", "down": by[(n, -1)], "up": by[(n, 1)]}
                for n, p in PERTURBATIONS.items() if (n, -1) in by]
        files["tornado"] = str(plot_tornado(rows, out / "tornado.png",
                                            f"{report['scenario']}: smallest destabilising "
                                            f"change ({report['table_clock']})"))
    (out / "margins.md").write_text(text + "".join(
        f"\n![{k}]({Path(v).name})\n" for k, v in files.items()))
    (out / "margins.json").write_text(json.dumps(report, indent=1, allow_nan=False,
                                                 default=str) + "\n")
    files["json"], files["markdown"] = str(out / "margins.json"), str(out / "margins.md")
    return files


def _run_airspeeds(args) -> int:
    from rsra_tools.stability.airspeed import margins_across_airspeed, airspeed_markdown
    from rsra_tools.studies.airspeed_sweep import parse_speeds
    speeds = parse_speeds(args.airspeeds)
    rows = margins_across_airspeed(args.scenario, speeds, progress=lambda s: say(args.json, s))
    text = airspeed_markdown(args.scenario, rows)
    if args.out:
        from rsra_tools.stability.airspeed import plot_airspeed
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        fig = plot_airspeed(rows, out / "margins_airspeed.png", args.scenario)
        (out / "margins_airspeed.md").write_text(text + f"\n![airspeed]({fig.name})\n")
        (out / "margins_airspeed.json").write_text(json.dumps(rows, indent=1, default=str))
    if args.json:
        json.dump({"scenario": args.scenario, "rows": rows}, sys.stdout, default=str)
        sys.stdout.write("\n")
    else:
        print(text)
    return 0
