"""``rsra airspeed-sweep [--speeds 0:140:10] [--scenario NAME] [--duration S] [--out DIR]
[--overrides YAML] [--json]``: vibration against airspeed on the blade-element plant.

Trims at each speed (continuing from the previous speed's trim), runs the base scenario in
process (default ``forward_120kt_open_loop``: SAS only; ``forward_120kt`` flies the hover
controller too and adds the attenuation) with the plant on that trim, judges it on the truth
channel with the ``rsra analyze`` core (with a vibration controller also ``rsra run``'s discrete
closed-loop check at that speed; a speed it would refuse is still flown and named), prints one
line per speed and writes
``DIR/airspeed_sweep.json`` and ``DIR/airspeed_sweep.png``. A speed whose trim fails is
reported and the sweep goes on. Exit 0 when at least one speed ran, 1 when none did, 2 bad input.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

EXIT_BAD_INPUT = 2


def add_arguments(parser) -> None:
    """Add the ``rsra airspeed-sweep`` options to ``parser``.

    Options: ``--speeds A:B:STEP`` (airspeeds [kt], start:stop:step with stop included, or a
    comma list; default ``0:140:10``), ``--scenario`` (base scenario, its trim speed replaced;
    default ``forward_120kt_open_loop``), ``--duration S`` (simulated seconds per speed; default
    the scenario's), ``--overrides YAML`` (mapping merged into every case's blade-element
    parameters), ``--out DIR`` (default ``runs/airspeed_sweep``), ``--json``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--speeds", default="0:140:10", metavar="A:B:STEP",
                        help="airspeeds [kt]: start:stop:step (stop included) or a comma list "
                             "(default 0:140:10)")
    parser.add_argument("--scenario", default="forward_120kt_open_loop",
                        help="base scenario (its trim speed is replaced; default "
                             "forward_120kt_open_loop)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated seconds per speed (default the scenario's)")
    parser.add_argument("--overrides", default="", metavar="YAML",
                        help="mapping merged into the blade-element parameters of every case")
    parser.add_argument("--out", default="runs/airspeed_sweep", metavar="DIR",
                        help="output directory (default runs/airspeed_sweep)")
    parser.add_argument("--json", action="store_true", help="print the rows as one JSON object")


def run(args) -> int:
    """Sweep the airspeeds, write ``DIR/airspeed_sweep.json`` and ``.png``, print the rows.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        0 when at least one speed ran, 1 when none did, 2 (:data:`EXIT_BAD_INPUT`) for bad input
        (a ConfigError or YAML error: bad ``--speeds``, ``--overrides`` not a YAML mapping,
        ``--duration`` below 1 s, or one the sweep raises, e.g. for the scenario). Other
        exceptions propagate (``rsra`` reports them, exit 1).
    """
    import yaml
    from rsra_common.config import ConfigError
    from rsra_tools.studies.airspeed_sweep import parse_speeds, plot_sweep, sweep_airspeed
    prog = "rsra airspeed-sweep"
    try:
        speeds = parse_speeds(args.speeds)
        over = yaml.safe_load(args.overrides) if args.overrides.strip() else None
        if over is not None and not isinstance(over, dict):
            raise ConfigError("--overrides", "expected a YAML mapping")
        if args.duration is not None and not args.duration >= 1.0:
            raise ConfigError("--duration", "needs >= 1 s (a level window of whole revolutions)")
        log = None if args.json else (lambda m: print(m, flush=True))
        rows = sweep_airspeed(speeds, args.scenario, args.duration, over, log=log)
    except (ConfigError, yaml.YAMLError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"scenario": args.scenario, "speeds_kt": speeds, "overrides": over, "rows": rows}
    (out / "airspeed_sweep.json").write_text(json.dumps(doc, indent=1) + "\n")
    png = plot_sweep(rows, out / "airspeed_sweep.png",
                     f"truth N/rev against airspeed ({args.scenario}, blade-element plant)")
    failed = [r for r in rows if not r["ok"]]
    if args.json:
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    else:
        for r in failed:
            print(f"not flown at {r['speed_kt']:g} kt: {r['error']}")
        for r in rows:
            if r.get("note"):
                print(f"at {r['speed_kt']:g} kt: {r['note']}")
            if (r.get("loop") or {}).get("verdict") == "REFUSED":
                roots = ", ".join(f"{a:+.3f} +- {b:.3f}j" for a, b in r["loop"]["unstable"])
                print(f"at {r['speed_kt']:g} kt: `rsra run` would refuse this scenario: the "
                      f"vibration controller makes the discrete closed loop unstable "
                      f"(spectral radius {r['loop']['spectral_radius']:.5f}; s = {roots}; SAS "
                      f"only: {len(r['loop']['unstable_sas_only'])} unstable pair(s))")
        print(f"wrote {out / 'airspeed_sweep.json'} and {png}")
    return 0 if len(failed) < len(rows) else 1
