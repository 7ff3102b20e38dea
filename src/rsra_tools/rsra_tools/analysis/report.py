"""Plots in the paper's style and a Markdown report of an analysed run.

Figures (matplotlib, Agg backend, no display):

- ``time_histories.png``: roll and pitch acceleration [deg/s^2], vertical
  acceleration [ft/s^2] and lateral cyclic A1s [deg] against time with the
  controller switch-on and the analysis windows marked (Figs. 4-6); sensed
  channel in black, truth channel (when recorded) in orange;
- ``psd.png``: Welch PSD overlays before/after switch-on per axis, pitch
  first (Fig. 10), of the judged channel, with the sensed "after" PSD dashed
  when judged on truth.

Amplitudes are converted to degrees here only, for display.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from rsra_tools.analysis import (ACCEL, APPLIED, AXES, AXIS_UNITS, CONTROLS, VIBRATION, compute_psds,
                       truth_series)
from rsra_tools.analysis.off_harmonic_report import format_off_harmonic
from rsra_tools.analysis.run_windows import format_run_windows
from rsra_tools.analysis.verdict import header_lines

LABELS = {'u_dot': 'longitudinal u̇', 'v_dot': 'lateral v̇', 'w_dot': 'vertical ẇ',
          'p_dot': 'roll ṗ', 'q_dot': 'pitch q̇', 'r_dot': 'yaw ṙ'}


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _display(ax_name, y):
    """Display units: angular accelerations in deg/s^2, linear in ft/s^2."""
    if AXIS_UNITS[ax_name] == 'rad/s^2':
        return np.degrees(y), 'deg/s²'
    return y, 'ft/s²'


def plot_time_histories(run, result: dict, path: str | os.PathLike) -> Path:
    """Figs. 4-6: roll, pitch, vertical acceleration and A1s against time, as a PNG.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
        Needs the accelerometer topic; A1s comes from the applied (else the vibration) command
        and is left out without either; the truth is overlaid when judged on it.
    result : dict
        The :func:`rsra_tools.analysis.analyze` result (switch-on, windows, N/rev).
    path : str or os.PathLike
        Output PNG (its directory must exist).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    KeyError
        If the run has no accelerometer topic.
    """
    plt = _plt()
    acc = run.topics[ACCEL]
    cmd = run.topics.get(APPLIED) or run.topics.get(VIBRATION)
    rows = [('p_dot', 'Roll acceleration ṗ'), ('q_dot', 'Pitch acceleration q̇'),
            ('w_dot', 'Vertical acceleration ẇ')]
    n = len(rows) + (cmd is not None)
    fig, axs = plt.subplots(n, 1, figsize=(8, 2.0 * n + 0.6), sharex=True)
    t_on = result.get('switch_on_s')
    truth = truth_series(run, []) if result.get('judged_on') == 'truth' else None
    win = result.get('windows') or {}
    for a, (name, title) in zip(axs, rows):
        y, unit = _display(name, acc[name])
        a.plot(acc.t, y, lw=0.6, color='k', label='sensed')
        if truth is not None:
            yt, _ = _display(name, truth.y[name])
            a.plot(truth.t, yt, lw=0.4, color='tab:orange', alpha=0.8, label='truth')
        a.set_ylabel(unit)
        a.set_title(title, fontsize=9, loc='left')
    if truth is not None:
        axs[0].legend(fontsize=7, loc='upper right')
    if cmd is not None:
        a = axs[len(rows)]
        a.plot(cmd.t, np.degrees(cmd['a1s']), lw=0.6, color='k')
        a.set_ylabel('deg')
        src = 'applied' if APPLIED in run.topics else 'vibration controller'
        a.set_title(f'Lateral swashplate deflection A1s ({src})', fontsize=9, loc='left')
    for a in axs:
        a.grid(True, lw=0.3, alpha=0.6)
        if t_on is not None:
            a.axvline(t_on, color='tab:red', lw=1.0, ls='--')
        for key in ('before', 'after'):
            if win.get(key):
                a.axvspan(*win[key], color='tab:blue', alpha=0.07, lw=0)
    if t_on is not None:
        axs[0].annotate(f'controller on, {t_on:.2f} s', (t_on, 1.0),
                        xycoords=('data', 'axes fraction'), xytext=(4, -10),
                        textcoords='offset points', color='tab:red', fontsize=8)
    axs[-1].set_xlabel('time [s]')
    title = 'open loop (controller never switched on)' if result.get('open_loop') else (
        f'{result["n_blades"]}/rev = {result["n_rev_hz"]:.1f} Hz; controller switched at '
        f'{t_on:.2f} s')
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_psds(run, result: dict, path: str | os.PathLike, psds: dict | None = None) -> Path:
    """Fig. 10: PSD before/after switch-on per axis (pitch first), log scale, as a PNG.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.
    path : str or os.PathLike
        Output PNG (its directory must exist).
    psds : dict, optional
        :func:`rsra_tools.analysis.compute_psds` of the judged channel, if already computed.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    plt = _plt()
    psds = compute_psds(run, result) if psds is None else psds
    judged = result.get('judged_on', 'sensed')
    sensed = compute_psds(run, result, 'sensed') if judged == 'truth' else None
    order = ['q_dot', 'p_dot', 'w_dot', 'r_dot', 'u_dot', 'v_dot']   # the panels, pitch first
    fig, axs = plt.subplots(3, 2, figsize=(10, 8))
    nrev = result['n_rev_hz']
    for a, name in zip(axs.ravel(), order):
        d = psds[name]
        scale = math.degrees(1) ** 2 if AXIS_UNITS[name] == 'rad/s^2' else 1.0
        unit = '(deg/s²)²/Hz' if scale != 1.0 else '(ft/s²)²/Hz'
        label_before = 'open loop' if result.get('open_loop') else 'before switch-on'
        if d['before'] is not None:
            a.semilogy(d['f'], d['before'] * scale, color='k', lw=0.9, label=label_before)
        if d['after'] is not None:
            a.semilogy(d['f'], d['after'] * scale, color='tab:blue', lw=0.9,
                       label='controller on (steady state)')
        if sensed is not None and sensed[name]['after'] is not None:
            a.semilogy(sensed[name]['f'], sensed[name]['after'] * scale, color='0.5', lw=0.7,
                       ls='--', label='sensed, controller on')
        peaks = [np.max(v) * scale for v in (d['before'], d['after']) if v is not None]
        if peaks and max(peaks) > 0:  # 8 decades below the peak: noise-free runs stay legible
            a.set_ylim(bottom=max(peaks) * 1e-8)
        for k in (1, 2):
            a.axvline(k * nrev, color='0.6', lw=0.6, ls=':')
        a.set_xlim(0, min(d['f'][-1], 4.5 * nrev) if d['f'] is not None else 1)
        a.set_title(f'{LABELS[name]} acceleration', fontsize=9, loc='left')
        a.set_ylabel(unit, fontsize=8)
        a.grid(True, lw=0.3, alpha=0.6, which='both')
    for a in axs[-1]:
        a.set_xlabel('frequency [Hz]')
    axs[0, 0].legend(fontsize=8)
    fig.suptitle(f'Power spectral densities, {judged} channel (dotted: N/rev, 2N/rev at '
                 f'{nrev:.1f}, {2 * nrev:.1f} Hz)', fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _f(v, fmt='{:.4g}'):
    return '–' if v is None else fmt.format(v)


def attenuation_text(entry: dict) -> str:
    """An attenuation as text for the tables.

    Parameters
    ----------
    entry : dict
        An axis entry of the result (``attenuation_db``, ``attenuation_ci95_db``, ``bound``).

    Returns
    -------
    str
        ``'25.9 [24.1, 27.8]'`` (point estimate and 95 % interval), ``'≥ 42.1 at 95 %'`` (the
        after level not distinguishable from zero: the one-sided bound), ``'–'`` (or ``'–
        (before at floor)'``); an entry without an interval gives ``'25.9'`` or ``'≥ 25.9,
        floor'``.
    """
    att = entry.get('attenuation_db')
    if att is None:
        return '– (before at floor)' if entry.get('before_floor_limited') else '–'
    ci = entry.get('attenuation_ci95_db')
    if ci is None:          # an analysis.json from before the intervals
        return f'≥ {att:.1f}, floor' if entry.get('floor_limited') else f'{att:.1f}'
    if entry.get('bound') == 'lower_95' or ci[1] is None:
        return f'≥ {ci[0]:.1f} at 95 %'
    return f'{att:.1f} [{ci[0]:.1f}, {ci[1]:.1f}]'


def _level(v, se, k):
    if v is None:
        return '–'
    return f'{v * k:.4g} ± {se * k:.2g}' if se is not None else f'{v * k:.4g}'


def axes_table(result: dict) -> list[str]:
    """Markdown rows of the per-axis levels in display units (deg/s² for the angular axes).

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.

    Returns
    -------
    list of str
        Header, rule and one row per axis: N/rev before and after, attenuation on the judged
        channel, the sensed attenuation beside it when judged on truth, the 2N/rev levels.
    """
    judged = result.get('judged_on', 'sensed')
    side = judged == 'truth'
    lines = [f'| axis | unit | N/rev before ({judged}) | N/rev after ({judged}) | '
             f'attenuation [dB] ({judged}) | ' + ('sensed attenuation [dB] | ' if side else '')
             + '2N/rev before | 2N/rev after | 2N/rev change [dB] |',
             '|---|---|---|---|---|' + ('---|' if side else '') + '---|---|---|']
    for name in AXES:
        r = result['axes'][name]
        sen = r.get('sensed') or {}
        k = math.degrees(1) if r['unit'] == 'rad/s^2' else 1.0
        unit = 'deg/s²' if k != 1.0 else 'ft/s²'
        sc = (lambda v: None if v is None else v * k)
        lines.append(f'| {LABELS[name]} | {unit} | {_level(r["n_rev_before"], r.get("n_rev_before_se"), k)} | '
                     f'{_level(r["n_rev_after"], r.get("n_rev_after_se"), k)} | {attenuation_text(r)} | '
                     + (f'{attenuation_text(sen) if sen else "–"} | ' if side else '')
                     + f'{_f(sc(r["two_n_rev_before"]))} | {_f(sc(r["two_n_rev_after"]))} | '
                     f'{_f(r["two_n_rev_change_db"], "{:+.1f}")} |')
    return lines


def sensed_table(result: dict) -> list[str]:
    """Markdown rows of the sensed channel's levels (shown beside a truth judgement).

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.

    Returns
    -------
    list of str
        Header, rule and one row per axis, with the noise-floor column.
    """
    lines = ['| axis | unit | N/rev before (sensed) | N/rev after (sensed) | '
             'attenuation [dB] (sensed) | floor [dB] (sensed) |', '|---|---|---|---|---|---|']
    for name in AXES:
        r = result['axes'][name].get('sensed') or {}
        k = math.degrees(1) if result['axes'][name]['unit'] == 'rad/s^2' else 1.0
        unit = 'deg/s²' if k != 1.0 else 'ft/s²'
        lines.append(f'| {LABELS[name]} | {unit} | {_level(r.get("n_rev_before"), r.get("n_rev_before_se"), k)} | '
                     f'{_level(r.get("n_rev_after"), r.get("n_rev_after_se"), k)} | '
                     f'{attenuation_text(r) if r else "–"} | {_f(r.get("floor_db"), "{:.1f}")} |')
    return lines


def judgement_lines(result: dict) -> list[str]:
    """What was judged on and how the windows were defined, as sentences.

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.

    Returns
    -------
    list of str
        One paragraph each: the channel, the windows, how to read levels and intervals.
    """
    r = result
    w = r.get('windows') or {}
    rev = w.get('revolution_s')
    out = []
    if r.get('judged_on') == 'truth':
        out.append('Judged on the **truth** channel (/rsra/truth/accel: exact accelerations at '
                   'M points per step); the sensed accelerometer channel is shown beside it.')
    else:
        out.append('Judged on the **sensed** channel (/rsra/fuselage/accel): the bag has no '
                   'truth topic (recorded before the truth channel existed).')
    span = (lambda s: '–' if not s else f'[{s[0]:.3f}, {s[1]:.3f}) s')
    revs = w.get('revolutions') or {}
    if r.get('open_loop'):
        out.append(f'Open loop: level window {span(w.get("before"))} = the last '
                   f'{w.get("before_s", 1.0):g} s of the run floored to whole revolutions '
                   f'({revs.get("before", 0)} × {rev:.4f} s).'
                   if rev else 'Open loop.')
    elif rev:
        out.append(f'Before = {span(w.get("before"))}: the last {w.get("before_s", 1.0):g} s '
                   'before switch-on floored '
                   f'to whole revolutions ({revs.get("before", 0)} × {rev:.4f} s). After = '
                   f'{span(w.get("after"))}: from switch-on + settle ({w.get("settle_rule")}), '
                   f'{w.get("after_s", 1.0):g} s floored to whole revolutions '
                   f'({revs.get("after", 0)}).')
    out.append('Levels are amplitude ± standard error (from the residual PSD near the '
               'harmonic). Attenuations are the point estimate with its 95 % confidence '
               'interval [lo, hi] carrying both windows\' uncertainty (Rice at small SNR); '
               'where the after level cannot be told from zero the attenuation is only '
               'bounded, "≥ lo dB at 95 %". The floor column, 20 log10(before / (3 se_after)), '
               'is the noise floor, not a bound.')
    return out


def controls_table(result: dict) -> list[str]:
    """Markdown rows of the swashplate N/rev amplitudes [deg].

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.

    Returns
    -------
    list of str
        Header, rule and one row per control: applied before and after, and the vibration
        controller's own after.
    """
    lines = ['| control | N/rev before [deg] | N/rev after [deg] | '
             'vibration controller N/rev after [deg] |', '|---|---|---|---|']
    for name in CONTROLS:
        c = result['controls'][name]
        v = c.get('vibration_controller') or {}
        lines.append(f'| {name} | {_f(c["n_rev_before_deg"])} | {_f(c["n_rev_after_deg"])} | '
                     f'{_f(v.get("n_rev_after_deg"))} |')
    return lines


def command_age_line(result: dict) -> str:
    """How late the applied commands were over the run (SimulatorStatus counts).

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.

    Returns
    -------
    str
        The counts of 0, 1 and 2+ steps late and the late share, or ``''`` when the
        simulator facts lack any of them.
    """
    sim = result.get('sim') or {}
    a = []
    for k in ('0', '1', '2plus'):
        v = sim.get(f'command_age_{k}')
        if v is None:
            return ''
        a.append(int(v))
    n = max(sum(a), 1)
    return (f'command age (steps late past the schedule): 0: {a[0]}, 1: {a[1]}, 2+: {a[2]} '
            f'({100.0 * (a[1] + a[2]) / n:.2f} % late)')


def markdown_report(result: dict, *, bag: str = '', plots: dict[str, str] | None = None) -> str:
    """The Markdown report of an analysed run.

    Parameters
    ----------
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.
    bag : str
        Bag name for the title (none if empty).
    plots : dict of str to str, optional
        Caption -> PNG path relative to the report.

    Returns
    -------
    str
        The report, ending in one newline.
    """
    r = result
    out = [f'# rsra-hil run analysis{": " + bag if bag else ""}', '']
    out += header_lines(r)      # the real-time verdict and any data lost (.verdict)
    if r['open_loop']:
        out += ['**Open loop:** the controller was never switched on; the levels are over '
                'one level window (the "before" columns).', '']
    else:
        out += [f'Controller switched on at **{r["switch_on_s"]:.3f} s**.', '']
    for line in judgement_lines(r):
        out += [line, '']
    if r['truncated']:
        out += ['**Truncated bag:** the recording ended without its index; results cover '
                'the recorded part only.', '']
    out += [f'Rotor speed {r["omega_rad_s"]:.4g} rad/s, {r["n_blades"]} blades: N/rev = '
            f'{r["n_rev_hz"]:.2f} Hz.', '', '## Vibration levels', ''] + axes_table(r)
    if r.get('judged_on') == 'truth':
        out += ['', '### Sensed channel', ''] + sensed_table(r)
    ring = format_off_harmonic(r['axes'], 'Off-harmonic lines, after window to the end')
    if ring:
        out += ['', '## Off-harmonic lines (a loop ringing or growing)', '', '```text'] + ring + ['```']
    if r.get('stations'):
        from .stations import station_table
        out += ['', '## Vibration at every station (truth)', ''] + station_table(r['stations'])
    out += ['', 'Attenuation = 20 log10(before/after); 2N/rev change = '
            '20 log10(after/before).', '', '## Time constants (N/rev after switch-on)', '',
            '| signal | τ [s] |', '|---|---|']
    out += [f'| {k} | {_f(v, "{:.3f}")} |' for k, v in r['time_constant_s'].items()]
    out += ['', '## Swashplate N/rev amplitudes (applied total)', ''] + controls_table(r)
    sim = r.get('sim') or {}
    ctrl = r.get('controller') or {}
    out += ['', '## Run facts', '', f'- duration: {r["duration_s"]:.3f} s',
            f'- clock mode: {r.get("clock_mode") or "unknown"}',
            f'- lockstep timeouts: {sim.get("lockstep_timeouts", "–")}, '
            f'deadline misses: {sim.get("deadline_misses", "–")}, '
            f'rejected commands: {sim.get("rejected_commands", "–")}']
    age = command_age_line(r)
    if age:
        out.append('- ' + age)
    if ctrl:
        out.append('- controller: ' + ', '.join(f'{k} {v}' for k, v in ctrl.items()))
    whole = format_run_windows(r.get('run_windows'))
    if whole:
        out += ['', '## The whole run', '', '```text'] + whole + ['```']
    out += ['', '| topic | messages | received by recorder | published |', '|---|---|---|---|']
    rec = r.get('received') or {}
    pub = r.get('completeness') or {}
    out += [f'| `{t}` | {n} | {rec.get(t, "–")} | {pub.get(t, {}).get("published", "–")} |'
            for t, n in r['messages'].items()]
    if r['warnings']:
        out += ['', '## Warnings', ''] + [f'- {w}' for w in r['warnings']]
    if plots:
        out += ['', '## Plots', '']
        for caption, rel in plots.items():
            out += [f'![{caption}]({rel})', '']
    return '\n'.join(out).rstrip() + '\n'


def write_plots(run, result: dict, plot_dir: str | os.PathLike) -> dict[str, Path]:
    """Write both figures into ``plot_dir`` (created if missing).

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    result : dict
        The :func:`rsra_tools.analysis.analyze` result.
    plot_dir : str or os.PathLike

    Returns
    -------
    dict of str to pathlib.Path
        Caption -> ``time_histories.png`` and ``psd.png``.
    """
    d = Path(plot_dir)
    d.mkdir(parents=True, exist_ok=True)
    return {'Time histories (Figs. 4-6)': plot_time_histories(run, result,
                                                              d / 'time_histories.png'),
            'PSD before/after (Fig. 10)': plot_psds(run, result, d / 'psd.png')}
