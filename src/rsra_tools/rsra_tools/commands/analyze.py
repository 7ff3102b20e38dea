"""``rsra analyze BAG|RUNDIR [--json] [--plots DIR] [--report FILE] [window options]``: analyse a run.

Reads the bag with :func:`rsra_tools.bag.read.read_run` (rosbags; no ROS
needed), runs :func:`rsra_tools.analysis.analyze` (judged on the truth channel
when recorded, else on the sensed one), and prints a table or, with
``--json``, exactly one JSON object on stdout (warnings go to stderr).
Exit status: 0 ok (also when a window does not fit: its levels are null and a
warning says what is missing), 2 bad input (missing/empty/corrupt bag, missing
topics, window options shorter than a revolution).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``rsra analyze`` arguments to ``parser``.

    Arguments: ``bag`` (rosbag2 MCAP bag directory or ``.mcap`` file, or the run directory of
    ``rsra run --out DIR``), ``--json`` (one JSON object on stdout, warnings on stderr),
    ``--plots DIR`` (time-history and PSD PNGs), ``--report FILE`` (Markdown report; plots
    beside it unless ``--plots``), ``--before S`` (default 1.0), ``--settle S`` (default 1.0),
    ``--settle-tau K`` (settle = K times the longest fitted N/rev time constant; overrides
    ``--settle``), ``--after S`` (default 1.0), ``--skip S`` (clip the "before" window to data
    start + S; default 0), ``--run-window S`` (consecutive whole-run windows; default 5, 0:
    none), ``--judge-on {truth,sensed}`` (default truth), ``--foxglove`` (the live view's
    derived channels to ``foxglove.mcap`` beside the bag), ``--foxglove-prefix /A`` (with
    ``--foxglove``: every topic under this prefix, to ``foxglove-A.mcap``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument('bag', help='rosbag2 MCAP bag directory (or .mcap file), or the run '
                        'directory `rsra run --out DIR` wrote (its bag/)')
    parser.add_argument('--json', action='store_true',
                        help='print one JSON object on stdout (warnings to stderr)')
    parser.add_argument('--plots', metavar='DIR',
                        help='write time-history and PSD plots (PNG) into DIR')
    parser.add_argument('--report', metavar='FILE',
                        help='write a Markdown report (plots embedded by relative path; '
                             'implies plots next to FILE unless --plots is given)')
    parser.add_argument('--before', type=float, default=1.0, metavar='S',
                        help='"before" window: the last S seconds before switch-on, floored '
                             'to whole revolutions (open loop: the last S s of the run; '
                             'default 1.0)')
    parser.add_argument('--settle', type=float, default=1.0, metavar='S',
                        help='"after" window starts S seconds after switch-on (default 1.0)')
    parser.add_argument('--settle-tau', type=float, default=None, metavar='K',
                        help='settle = K times the longest fitted N/rev time constant of '
                             'p_dot, q_dot, w_dot (overrides --settle; e.g. 5)')
    parser.add_argument('--after', type=float, default=1.0, metavar='S',
                        help='"after" window length [s], floored to whole revolutions '
                             '(default 1.0)')
    parser.add_argument('--skip', type=float, default=0.0, metavar='S',
                        help='clip the "before" window to data start + S seconds (default 0)')
    parser.add_argument('--run-window', type=float, default=5.0, metavar='S',
                        help='a run longer than its fixed windows also gets consecutive '
                             'windows of S seconds over the whole run (floored to whole '
                             'revolutions; default 5; 0: none)')
    parser.add_argument('--judge-on', choices=('truth', 'sensed'), default='truth',
                        help='channel judged on (default truth; falls back to sensed '
                             'when the bag has no truth topic)')
    parser.add_argument('--foxglove', action='store_true',
                        help="also write the live view's derived channels (N/rev envelopes) "
                             'to foxglove.mcap beside the bag, for the Foxglove layouts')
    parser.add_argument('--foxglove-prefix', metavar='/A', default='',
                        help='with --foxglove: every topic under this prefix, plus per-step '
                             'copies of accelerations and commands (foxglove-A.mcap; for '
                             'docs/foxglove/rsra_compare.json)')


def summary_table(result: dict) -> str:
    """The analysis of one run as the text ``rsra analyze`` and ``rsra run`` print.

    Parameters
    ----------
    result : dict
        What :func:`rsra_tools.analysis.analyze` returned (``analysis.json``).

    Returns
    -------
    str
        The header (bag, duration, clock, rotor), the verdict lines and the tables of
        levels, truth and sensed, commands and the run's windows, one per line.
    """
    from rsra_tools.analysis.report import (axes_table, command_age_line, controls_table,
                                            judgement_lines, sensed_table)
    from rsra_tools.analysis.off_harmonic_report import format_off_harmonic
    from rsra_tools.analysis.run_windows import format_run_windows
    r = result
    head = [f'bag: {r.get("bag", "")}',
            f'duration {r["duration_s"]:.3f} s, clock {r.get("clock_mode") or "unknown"}, '
            f'omega {r["omega_rad_s"]:.4g} rad/s, N = {r["n_blades"]}, '
            f'N/rev {r["n_rev_hz"]:.2f} Hz',
            'open loop: levels over one level window (the "before" columns)' if r['open_loop']
            else f'switch-on at {r["switch_on_s"]:.3f} s']
    if r['truncated']:
        head.append('TRUNCATED bag: analysed as far as it goes')
    from rsra_tools.analysis.verdict import header_lines      # real time, data lost
    head += [line.replace('**', '') for line in header_lines(r) + judgement_lines(r) if line]
    taus = ', '.join(f'{k} {"–" if v is None else f"{v:.3f}"}'
                     for k, v in r['time_constant_s'].items())
    msgs = '\n'.join(f'  {t}: {n}' for t, n in r['messages'].items())
    sensed = [''] + sensed_table(r) if r.get('judged_on') == 'truth' else []
    age = command_age_line(r)
    whole = format_run_windows(r.get('run_windows'))
    ring = format_off_harmonic(r['axes'], 'off-harmonic lines, after window to the end')
    return '\n'.join(head + [''] + axes_table(r) + sensed + [''] + ring + [''] + controls_table(r)
                     + ['', f'time constants [s]: {taus}'] + ([age] if age else [])
                     + ([''] + whole if whole else []) + ['messages:', msgs])


def run(args: argparse.Namespace) -> int:
    """``rsra analyze BAG``: analyse a recorded run and print (or ``--json``) the result.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or 2 when the bag cannot be read or analysed, or for a bad
        ``--foxglove-prefix`` (the reason printed).
    """
    from rsra_tools.analysis import analyze
    from rsra_tools.bag.read import BagError, read_run, resolve_bag
    prog = 'rsra analyze'
    try:
        args.bag = str(resolve_bag(args.bag))   # a run directory: its bag/
        data = read_run(args.bag)
        result = analyze(data, before_s=args.before, settle_s=args.settle,
                         settle_tau=args.settle_tau, after_s=args.after, skip_s=args.skip,
                         judge_on=args.judge_on, run_window_s=args.run_window or None)
    except BagError as err:
        print(f'{prog}: {err}', file=sys.stderr)
        return 2
    except ValueError as err:  # e.g. no rotor speed, too few samples, a run window < 1 rev
        print(f'{prog}: cannot analyse {args.bag}: {err}', file=sys.stderr)
        return 2
    result = {'bag': str(args.bag), **result}
    plot_dir = args.plots
    if args.report and not plot_dir:
        plot_dir = str(Path(args.report).resolve().parent / (Path(args.report).stem + '_plots'))
    plots = {}
    if plot_dir:
        from rsra_tools.analysis.report import write_plots
        plots = write_plots(data, result, plot_dir)
    if args.report:
        from rsra_tools.analysis.report import markdown_report
        rep = Path(args.report)
        rel = {k: os.path.relpath(p, rep.resolve().parent) for k, p in plots.items()}
        rep.write_text(markdown_report(result, bag=str(args.bag), plots=rel))
    if args.foxglove or args.foxglove_prefix:
        from rsra_tools.live.offline import foxglove_path, write_foxglove_mcap
        try:
            fox = write_foxglove_mcap(data, foxglove_path(args.bag, args.foxglove_prefix),
                                      prefix=args.foxglove_prefix)
        except ValueError as err:
            print(f'{prog}: --foxglove-prefix: {err}', file=sys.stderr)
            return 2
        print(f'{prog}: Foxglove derived channels: {fox}', file=sys.stderr)
    for w in result['warnings']:
        print(f'{prog}: warning: {w}', file=sys.stderr)
    if args.json:
        sys.stdout.write(json.dumps(result, allow_nan=False) + '\n')
    else:
        print(summary_table(result))
    return 0
