"""``rsra compare RUN... [--json] [--plots DIR]``: runs and sweeps side by side.

Each RUN is a run directory of ``rsra run`` (its bag is analysed afresh, so every column is
judged by the same analysis), or a sweep directory of ``rsra sweep`` (its ``results.csv``;
one column per controller with the median over its cases and the worst case). The table
gives, per column: the N/rev attenuation of w_dot, p_dot, q_dot [dB], the time to 90 % of
the final attenuation [s after switch-on], the vibration controller's N/rev command
amplitudes [deg], the 2N/rev change [dB]; then the worst case per controller over all the
columns given (the robustness set). ``--plots DIR`` writes ``compare.png`` and
``compare.md``.
"""
from __future__ import annotations

import csv
import json
import math
import statistics
import sys
from pathlib import Path
from typing import Any

from rsra_tools.studies.judge import AXES, CONTROLS

EXIT_BAD_INPUT = 2

METRICS = ([(f"att_db.{a}", f"N/rev {a} attenuation [dB]") for a in AXES]
           + [(f"t90_s.{a}", f"{a} time to 90 % [s]") for a in AXES]
           + [(f"ctrl_nrev_deg.{c}", f"{c} N/rev [deg]") for c in CONTROLS]
           + [(f"two_n_rev_change_db.{a}", f"2N/rev {a} change [dB]") for a in AXES])


def add_arguments(parser) -> None:
    """Add the ``rsra compare`` arguments to ``parser``.

    Arguments: ``runs`` (one or more run or sweep directories), ``--label NAME`` (repeatable:
    one column label per RUN, in order; default from ``run.json``), ``--json``, ``--plots DIR``
    (``compare.png`` and ``compare.md``), ``--allow-low-margin`` (compare runs flown below
    ``loop_check.min_damping``; refused without it), ``--settle S`` (switch-on to each run's
    1-s "after" window; default 1).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("runs", nargs="+", metavar="RUN", help="run or sweep directories")
    parser.add_argument("--label", action="append", metavar="NAME",
                        help="column label per RUN, in order (default from run.json)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plots", metavar="DIR", help="write compare.png and compare.md here")
    parser.add_argument("--allow-low-margin", action="store_true",
                        help="compare runs flown below loop_check.min_damping (their columns "
                             "and the table's first line say so); without it they are refused")
    parser.add_argument("--settle", type=float, default=1.0, metavar="S",
                        help="switch-on to the 1-s 'after' window of each run [s] (default 1; "
                             "a slower controller is judged at its steady state with a longer "
                             "one)")


def _num(v):
    if isinstance(v, str):
        try:
            v = float(v)
        except ValueError:
            return None
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
        else None


def run_column(path: Path, label: str | None, settle_s: float = 1.0) -> dict:
    """One column from a run directory, analysed afresh from its bag.

    Parameters
    ----------
    path : pathlib.Path
        A run directory (its ``bag/`` is read if present, else ``path`` itself as the bag);
        ``run.json`` beside it, if any, gives the scenario, controller and loop check.
    label : str or None
        Column label; default ``<scenario>/<controller>``. Low-margin runs get
        `` (LOW MARGIN)`` appended.
    settle_s : float
        Switch-on to the "after" window [s].

    Returns
    -------
    dict
        ``label``, ``source``, ``kind`` (``"run"``), ``controller``, ``n`` (1), ``row`` (the
        :func:`rsra_tools.studies.judge.summary_row`, with ``controller`` and ``status``),
        ``rows`` ([row]), ``low_margin`` (the loop check's banner or None).

    Raises
    ------
    rsra_tools.bag.read.BagError
        If the bag cannot be read (:func:`rsra_tools.bag.read.read_run`).
    ValueError
        From the analysis (:func:`rsra_tools.analysis.analyze`), e.g. no rotor speed.
    """
    from rsra_tools.analysis import analyze
    from rsra_tools.bag.read import read_run
    from rsra_tools.studies.judge import summary_row
    bag = path / "bag" if (path / "bag").exists() else path
    data = read_run(bag)
    result = analyze(data, settle_s=settle_s)
    row = summary_row(data, result)
    meta = {}
    if (path / "run.json").exists():
        meta = json.loads((path / "run.json").read_text())
    ctrl = meta.get("controller_type") or ("fs_lqr" if meta.get("vibration_controller", True)
                                           else "open_loop")
    row["controller"] = ctrl
    row["status"] = "diverged" if row.get("diverged") else "ok"
    low = (meta.get("loop_check") or {}).get("banner")
    label = label or f"{meta.get('scenario', path.name)}/{ctrl}"
    return {"label": label + (" (LOW MARGIN)" if low else ""), "source": str(path),
            "kind": "run", "controller": ctrl, "n": 1, "row": row, "rows": [row],
            "low_margin": low}


def low_margin_lines(cols: list[dict]) -> list[str]:
    """One line per column (or sweep controller) flown below ``loop_check.min_damping``.

    Parameters
    ----------
    cols : list of dict
        :func:`run_column` / :func:`sweep_columns` output.

    Returns
    -------
    list of str
        Run columns with their banner, then sweep columns with their count of low-margin cases.
    """
    out = [f"{c['source']}: {c['low_margin']}" for c in cols if c.get("low_margin")]
    for c in cols:
        n = sum(1 for r in c.get("rows", []) if c["kind"] == "sweep" and r.get("low_margin"))
        if n:
            out.append(f"{c['source']}:{c['controller']}: {n} case(s) flown with "
                       f"--allow-low-margin (loop damped below loop_check.min_damping)")
    return out


def sweep_columns(path: Path) -> list[dict]:
    """One column per controller of a sweep directory: median over its ok cases.

    Parameters
    ----------
    path : pathlib.Path
        A sweep directory holding ``results.csv``.

    Returns
    -------
    list of dict
        Sorted by controller (``"base"`` when none): ``label``, ``source``, ``kind``
        (``"sweep"``), ``controller``, ``n`` (cases), ``row`` (the median of each of
        :data:`METRICS`, None where no ok case has it), ``rows`` (every case, numbers parsed).

    Raises
    ------
    OSError
        If ``results.csv`` cannot be read.
    """
    with open(path / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    groups: dict[str, list[dict[str, str]]] = {}
    for r in rows:
        groups.setdefault(r.get("controller") or "base", []).append(r)
    cols = []
    for g, rs in sorted(groups.items()):
        ok = [r for r in rs if r.get("status") == "ok"]
        med = {}
        for key, _ in METRICS:
            vals = [v for v in (_num(r.get(key)) for r in ok) if v is not None]
            med[key] = statistics.median(vals) if vals else None
        for r in rs:
            for key, _ in METRICS:
                r[key] = _num(r.get(key))
            for key in list(r):   # the bounds too: the worst case claims a one-sided lower bound
                if key.startswith(("att_ci95_lo_db.", "att_ci95_hi_db.")):
                    r[key] = _num(r[key])
            r["controller"] = g
        cols.append({"label": f"{path.name}:{g} (median of {len(ok)}/{len(rs)})",
                     "source": str(path), "kind": "sweep", "controller": g, "n": len(rs),
                     "row": med, "rows": rs})
    return cols


def worst_by_controller(cols: list[dict]) -> dict:
    """The worst case per controller over every case of the columns.

    Parameters
    ----------
    cols : list of dict
        :func:`run_column` / :func:`sweep_columns` output.

    Returns
    -------
    dict
        :func:`rsra_tools.studies.sweep_plots.worst_case` of all the columns' rows.
    """
    from rsra_tools.studies.sweep_plots import worst_case
    rows = []
    for c in cols:
        for r in c["rows"]:
            rows.append(dict(r, controller=c["controller"], label=c["label"],
                             case=r.get("case") or c["label"]))
    return worst_case(rows)


def _fmt(v):
    v = _num(v)
    return "-" if v is None else (f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}")


def interval_cell(row: dict, ax: str) -> str:
    """The 95 % interval of a row's attenuation on one axis, as a table cell.

    Parameters
    ----------
    row : dict
        A column's row (``att_ci95_lo_db.<ax>``, ``att_ci95_hi_db.<ax>``, ``att_bound.<ax>``).
    ax : str
        Acceleration axis, e.g. ``"q_dot"``.

    Returns
    -------
    str
        ``"[lo, hi]"``, ``"≥ lo (one-sided)"`` at the noise floor, or ``"-"`` where the row has
        none (a sweep's median).
    """
    lo, hi = _num(row.get(f"att_ci95_lo_db.{ax}")), _num(row.get(f"att_ci95_hi_db.{ax}"))
    if lo is None:
        return "-"
    if row.get(f"att_bound.{ax}") == "lower_95" or hi is None:
        return f"≥ {lo:.1f} (one-sided)"
    return f"[{lo:.1f}, {hi:.1f}]"


def table(cols: list[dict], wc: dict) -> str:
    """The Markdown comparison table, then the worst case per controller.

    Parameters
    ----------
    cols : list of dict
        The columns, in order.
    wc : dict
        :func:`worst_by_controller` output.

    Returns
    -------
    str
        One row per metric of :data:`METRICS` (attenuations with their interval row).
    """
    head = "| figure | " + " | ".join(c["label"] for c in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 1)]
    from rsra_tools.studies.judge import attenuation_cell
    for key, name in METRICS:
        if key.startswith("att_db."):   # the bound where the figure is the bound
            ax = key.split(".", 1)[1]
            lines.append(f"| {name} | " + " | ".join(attenuation_cell(c["row"], ax, _fmt)
                                                     for c in cols) + " |")
            lines.append(f"| N/rev {ax} 95 % interval [dB] | "
                         + " | ".join(interval_cell(c["row"], ax) for c in cols) + " |")
            continue
        lines.append(f"| {name} | " + " | ".join(_fmt(c["row"].get(key)) for c in cols) + " |")
    lines += ["", "Worst case per controller over the set (lowest N/rev attenuation):", "",
              "| controller | runs | diverged/failed | " + " | ".join(f"{a} [dB]" for a in AXES)
              + " |", "|---|---|---|" + "---|" * len(AXES)]
    for g, w in sorted(wc.items()):
        lines.append(f"| {g} | {w['cases']} | {w['not_ok']} | "
                     + " | ".join(f"{'≥ ' if (w.get('worst_is_bound') or {}).get(a) else ''}"
                                  f"{_fmt(w['worst'][a])} ({w['worst_case'][a]})"
                                  if w["worst"][a] is not None else "-" for a in AXES) + " |")
    return "\n".join(lines)


def plot(cols: list[dict], wc: dict, path: Path) -> Path:
    """Write ``compare.png``: attenuation, time to 90 % and the worst case per controller.

    Parameters
    ----------
    cols : list of dict
    wc : dict
        :func:`worst_by_controller` output.
    path : pathlib.Path
        Output PNG (its directory must exist).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.6))
    n = len(cols)
    width = 0.8 / max(n, 1)
    for panel, (prefix, ylab) in enumerate((("att_db", "N/rev attenuation [dB]"),
                                            ("t90_s", "time to 90 % of final [s]"))):
        a = axs[panel]
        for i, c in enumerate(cols):
            vals = [_num(c["row"].get(f"{prefix}.{ax}")) or 0.0 for ax in AXES]
            a.bar([j + i * width for j in range(len(AXES))], vals, width, label=c["label"])
        a.set_xticks([j + 0.4 - width / 2 for j in range(len(AXES))], list(AXES))
        a.set_ylabel(ylab)
        a.grid(alpha=0.3, axis="y")
    fig.legend(*axs[0].get_legend_handles_labels(), loc="lower center", ncol=min(n, 4),
               fontsize=7, frameon=False)
    a = axs[2]
    gs = sorted(wc)
    w2 = 0.8 / max(len(gs), 1)
    for i, g in enumerate(gs):
        a.bar([j + i * w2 for j in range(len(AXES))],
              [wc[g]["worst"][ax] or 0.0 for ax in AXES], w2,
              label=f"{g} ({wc[g]['cases']} runs, {wc[g]['not_ok']} diverged/failed)")
    a.set_xticks([j + 0.4 - w2 / 2 for j in range(len(AXES))], list(AXES))
    a.set_ylabel("worst-case attenuation [dB]")
    a.set_title("worst case per controller")
    a.grid(alpha=0.3, axis="y")
    a.legend(fontsize=7)
    fig.tight_layout(rect=(0, 0.04 + 0.035 * ((n - 1) // 4 + 1), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run(args) -> int:
    """``rsra compare RUN...``: one table of several runs or sweeps, side by side.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or :data:`EXIT_BAD_INPUT` (2) for a run or sweep that cannot be read
        (named), labels that do not match the runs, or runs flown below
        ``loop_check.min_damping`` without ``--allow-low-margin``.
    """
    from rsra_tools.bag.read import BagError
    labels = args.label or []
    if labels and len(labels) != len(args.runs):
        print(f"rsra compare: --label: {len(labels)} labels for {len(args.runs)} runs",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    cols = []
    for i, r in enumerate(args.runs):
        p = Path(r)
        try:
            if (p / "results.csv").exists():
                cols += sweep_columns(p)
            elif p.exists():
                cols.append(run_column(p, labels[i] if labels else None, args.settle))
            else:
                raise BagError(f"{p} does not exist")
        except (BagError, ValueError, OSError) as exc:
            print(f"rsra compare: {r}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    low = low_margin_lines(cols)
    if low and not args.allow_low_margin:
        print("rsra compare: runs flown below loop_check.min_damping (pass --allow-low-margin "
              "to compare them):\n  " + "\n  ".join(low), file=sys.stderr)
        return EXIT_BAD_INPUT
    wc = worst_by_controller(cols)
    text = table(cols, wc)
    if low:
        text = "**LOW MARGIN: " + "; ".join(low) + "**\n\n" + text
    out: dict[str, Any] = {"columns": [{k: c[k] for k in ("label", "source", "kind", "controller", "n", "row")}
                       for c in cols], "worst_case": wc}
    if args.plots:
        d = Path(args.plots)
        d.mkdir(parents=True, exist_ok=True)
        out["plots"] = {"figure": str(plot(cols, wc, d / "compare.png"))}
        (d / "compare.md").write_text(
            f"`rsra compare {' '.join(args.runs)}`\n\n{text}\n\n![compare](compare.png)\n")
        out["plots"]["table"] = str(d / "compare.md")
    if args.json:
        json.dump(out, sys.stdout, allow_nan=False, default=str)
        sys.stdout.write("\n")
    else:
        print(text)
    return 0
