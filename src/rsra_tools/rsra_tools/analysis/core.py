"""``analyze``: a recorded run -> the JSON-ready result of ``rsra analyze --json``.

Orchestration only, in four steps: fit (:func:`time_constants` and the :func:`settle_time`
they may set), windows (:func:`.windows.fixed_windows`), levels in the windows
(:func:`axis_levels`, :func:`control_entries`) and the :func:`report` with the run facts.
See the package docstring for the measures.
"""
from __future__ import annotations

import math

from rsra_common.interfaces import CMD_APPLIED as APPLIED, CMD_VIBRATION as VIBRATION

from .channels import AXES, TRUTH, rotor_reference, sensed_series, truth_series
from .facts import CTRL_STATUS, clean, controller_facts, sim_facts
from .harmonics import time_constant
from .levels import CONTROLS, FLOOR_SIGMAS, channel_axes, control_levels
from .off_harmonic import run_off_harmonic
from .run_windows import DEFAULT_WINDOW_S, run_windows
from .stations import run_stations
from .verdict import add_verdict
from .windows import fixed_windows, switch_on_time

TAU_SIGNALS = ('p_dot', 'q_dot', 'w_dot', 'A1s')
#: Acceleration axes whose N/rev envelope sets a tau-based settle time.
SETTLE_TAU_AXES = ('p_dot', 'q_dot', 'w_dot')


def judged_series(run, warnings, prefer_truth: bool = True):
    """The judged and the sensed acceleration series of a run.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    warnings : list of str
        Appended with why the sensed channel is judged, when the truth was asked for but is
        missing or unusable (and with :func:`.channels.truth_series`'s own warnings).
    prefer_truth : bool
        Judge on the truth channel when it is recorded and usable.

    Returns
    -------
    judged, sensed : Series
        ``judged`` is the truth series, or ``sensed`` itself.

    Raises
    ------
    KeyError
        If the run has no accelerometer topic (:func:`.channels.sensed_series`).
    """
    sensed = sensed_series(run)
    truth = truth_series(run, warnings) if prefer_truth else None
    if truth is None and prefer_truth:
        why = (f'no {TRUTH} in the bag (recorded before the truth channel)'
               if TRUTH not in run.topics else f'{TRUTH} unusable (see above)')
        warnings.append(f'{why}: judged on the sensed accelerations (judged_on = "sensed")')
    return (sensed if truth is None else truth), sensed


def _tau_series(series):
    """One sample per step for the sliding fits (truth: the point samples at t_k)."""
    m = series.points
    return series.t[::m], {ax: v[::m] for ax, v in series.y.items()}


def time_constants(run, series, t_on, w, ph0, warnings) -> dict:
    """N/rev time constants of the approach to steady state after switch-on.

    Fits p_dot, q_dot, w_dot of ``series`` (one sample per step) and the applied (or, without
    it, the vibration) command's ``a1s``. A fit is kept only if the N/rev level changes by at
    least 20 % and tau lies in (0.006, 19) s; each refusal is a warning, as is a tau longer
    than a third of the run after switch-on.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    series : Series
        The judged channel.
    t_on : float or None
        Switch-on [s]; None (open loop): no fit.
    w : float
        N/rev frequency [rad/s].
    ph0 : float
        Reference phase at ``t = 0`` [rad].
    warnings : list of str
        Appended with the refused fits.

    Returns
    -------
    dict
        ``{signal: tau [s] or None}`` for each of :data:`TAU_SIGNALS`.
    """
    taus = dict.fromkeys(TAU_SIGNALS)
    if t_on is None:
        return taus
    tt, ys = _tau_series(series)
    sources = {ax: (tt, ys[ax]) for ax in ('p_dot', 'q_dot', 'w_dot')}
    cmd = run.topics.get(APPLIED) or run.topics.get(VIBRATION)
    if cmd is not None:
        sources['A1s'] = (cmd.t, cmd['a1s'])
    t_last = float(series.t[-1])
    for name, (t, y) in sources.items():
        fit = time_constant(t, y, t_on, w, phase0=ph0)
        if fit is None:
            warnings.append(f'time constant of {name}: too little data after switch-on')
        elif fit.relative_change < 0.2:
            warnings.append(f'time constant of {name}: N/rev level changes by only '
                            f'{100 * fit.relative_change:.0f}% after switch-on; not fitted')
        elif not 0.006 < fit.tau < 19.0:
            warnings.append(f'time constant of {name}: fit at its bound ({fit.tau:.3g} s)')
        else:
            taus[name] = fit.tau
            if fit.tau * 3 > t_last - t_on:
                warnings.append(f'time constant of {name} ({fit.tau:.3g} s) is long '
                                'compared with the run after switch-on')
    return taus


def analyze(run, *, before_s: float = 1.0, settle_s: float = 1.0, after_s: float = 1.0,
            settle_tau: float | None = None, skip_s: float = 0.0,
            judge_on: str = 'truth', run_window_s: float | None = DEFAULT_WINDOW_S) -> dict:
    """Analyse a run; returns the JSON-ready result of ``rsra analyze --json``.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    before_s : float
        Nominal "before" window: the last ``before_s`` before switch-on [s],
        floored to whole revolutions (open loop: the last ``before_s`` of the run).
    settle_s : float
        Switch-on to the start of the "after" window [s].
    after_s : float
        Nominal "after" window length [s], floored to whole revolutions.
    settle_tau : float, optional
        If given, settle = ``settle_tau`` times the longest fitted N/rev time
        constant of p_dot, q_dot, w_dot on the judged channel (``settle_s``
        if none could be fitted).
    skip_s : float
        The before window is clipped to data start + ``skip_s`` [s].
    judge_on : {'truth', 'sensed'}
        Channel judged on; 'truth' falls back to 'sensed' without a truth topic.
    run_window_s : float or None
        A run longer than its fixed windows also gets consecutive windows of this length
        over the whole run (:mod:`.run_windows`; None: not).

    Returns
    -------
    dict
        ``axes`` {axis: {n_rev_before, n_rev_before_se, n_rev_after,
        n_rev_after_se, n_rev_before_ci95, n_rev_after_ci95 ([lo, hi]),
        attenuation_db (point estimate), attenuation_ci95_db ([lo, hi], hi None when
        one-sided), bound ('two_sided' | 'lower_95'), floor_db (noise-floor diagnostic),
        floor_limited (bound == 'lower_95'),
        before_floor_limited, two_n_rev_before(_se), two_n_rev_after(_se),
        two_n_rev_change_db, phase_before_deg, phase_after_deg, unit,
        off_harmonic (:func:`.off_harmonic.run_off_harmonic`: the largest line off N/rev
        from the after window to the end, or None),
        sensed: {same keys, sensed channel}}}; ``off_harmonic_flagged`` [axes]; ``judged_on`` ('truth' or
        'sensed'); ``windows`` {before: [t0, t1], after: [t0, t1], settle_s,
        settle_rule, revolution_s, revolutions, level_window, switch_on_s};
        ``controls``; ``switch_on_s``; ``time_constant_s``; ``messages``;
        ``received``; ``truncated``; ``clock_mode``; ``duration_s``;
        ``omega_rad_s``; ``n_blades``; ``n_rev_hz``; ``open_loop``; ``sim``;
        ``controller``; ``segments_s`` (= windows before/after); ``warnings``;
        ``run_windows`` (:func:`.run_windows.run_windows`, None for a short run);
        ``completeness`` and ``realtime`` (:mod:`.verdict`); ``stations`` (only for a
        run with station accelerometers: :func:`.stations.station_levels` on their truth).
    """
    if judge_on not in ('truth', 'sensed'):
        raise ValueError(f"judge_on must be 'truth' or 'sensed', got {judge_on!r}")
    warnings = list(run.warnings)
    judged, sensed = judged_series(run, warnings, prefer_truth=judge_on == 'truth')
    omega, n_blades, w, ph0, t_on = run_reference(run, before_s, warnings)
    # fit: the N/rev time constants after switch-on, which may set the settle time
    taus = time_constants(run, judged, t_on, w, ph0, warnings)
    settle_s, rule = settle_time(taus, t_on, settle_s, settle_tau, warnings)
    # windows
    t_first = max(float(judged.t[0]), float(sensed.t[0])) + skip_s
    t_end = min(judged.t_end, sensed.t_end)
    win = fixed_windows(t_first, t_end, t_on, omega, before_s=before_s, settle_s=settle_s,
                        after_s=after_s, settle_rule=rule, warnings=warnings)
    # levels in the windows: the c.g. axes, the loop's own lines, the controls, the stations
    axes = axis_levels(judged, sensed, win, w, ph0, warnings)
    ringing = run_off_harmonic(run, judged, win, w, axes)   # the loop's own lines (.off_harmonic)
    controls = control_entries(run, win, w, ph0, warnings)
    stations = run_stations(run, win, w, ph0, warnings)      # None: no station accelerometers
    # report
    out = report(run, judged, sensed, win, axes, controls, taus, t_on, omega, n_blades,
                 warnings)
    out['off_harmonic_flagged'] = ringing
    if stations is not None:
        out['stations'] = clean(stations)
    # the whole run, for a run longer than its fixed windows
    out['run_windows'] = clean(run_windows(run, judged, win, w, ph0, window_s=run_window_s)
                               if run_window_s else None)
    add_verdict(run, out)       # completeness and the real-time verdict (.verdict)
    return clean(out)


def run_reference(run, before_s: float, warnings: list) -> tuple:
    """The rotor reference and switch-on time of a run.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    before_s : float
        Only quoted in the open-loop warning [s].
    warnings : list of str
        Appended for an open loop (no switch-on) or a missing controller status.

    Returns
    -------
    tuple
        ``(omega [rad/s], n_blades, N/rev w = n_blades omega [rad/s], phase0 = n_blades psi0
        [rad], switch-on [s] or None)``.

    Raises
    ------
    KeyError, ValueError
        From :func:`.channels.rotor_reference`: no RotorState, or no blade count or speed.
    """
    omega, n_blades, psi0 = rotor_reference(run, warnings)
    t_on = switch_on_time(run)
    if CTRL_STATUS not in run.topics:
        warnings.append('no /rsra/controller/status: treated as open loop')
    if t_on is None:
        warnings.append(f'controller never enabled (open loop): levels over the last '
                        f'{before_s:g} s of the run (whole revolutions), reported in the '
                        '*_before fields')
    # cos(k N (Omega t + psi0)) = cos(k (w t + N psi0))
    return omega, n_blades, n_blades * omega, n_blades * psi0, t_on


def settle_time(taus: dict, t_on, settle_s: float, settle_tau: float | None,
                warnings: list) -> tuple[float, str | None]:
    """The settle time between switch-on and the "after" window, and its rule.

    Parameters
    ----------
    taus : dict
        :func:`time_constants` output.
    t_on : float or None
        Switch-on [s]; None: ``settle_s``.
    settle_s : float
        Plain settle time [s], also the fallback.
    settle_tau : float or None
        Multiple of the longest fitted time constant of :data:`SETTLE_TAU_AXES`; None: plain.
    warnings : list of str
        Appended when ``settle_tau`` is asked but nothing was fitted.

    Returns
    -------
    settle : float
        [s].
    rule : str or None
        ``"<settle_tau> tau (tau = ... s)"``, or None for the plain ``settle_s``.
    """
    if settle_tau is None or t_on is None:
        return settle_s, None
    fitted = [taus[a] for a in SETTLE_TAU_AXES if taus[a] is not None]
    if not fitted:
        warnings.append(f'settle = {settle_tau:g} tau asked but no time constant was '
                        f'fitted: settle = {settle_s:g} s')
        return settle_s, None
    return settle_tau * max(fitted), f'{settle_tau:g} tau (tau = {max(fitted):.3f} s)'


def axis_levels(judged, sensed, win, w: float, ph0: float, warnings: list) -> dict:
    """N/rev levels per acceleration axis on the judged channel, the sensed channel's beside them.

    Parameters
    ----------
    judged, sensed : Series
    win : Windows
        The fixed before/after windows (:func:`.windows.fixed_windows`).
    w : float
        N/rev frequency [rad/s].
    ph0 : float
        Reference phase at ``t = 0`` [rad].
    warnings : list of str
        Appended for each axis whose "before" level is at the noise floor.

    Returns
    -------
    dict
        ``{axis: entry}`` (:func:`.levels.channel_axes`), each with a ``sensed`` entry.
    """
    axes = channel_axes(judged, win, w, ph0, AXES)
    side = axes if judged is sensed else channel_axes(sensed, win, w, ph0, AXES)
    for ax in AXES:
        axes[ax]['sensed'] = dict(side[ax])
        e = axes[ax]
        if e['before_floor_limited']:
            warnings.append(f'{ax}: N/rev before is below {FLOOR_SIGMAS:g}x its standard error '
                            '(noise floor): no attenuation')
    return axes


def control_entries(run, win, w: float, ph0: float, warnings: list) -> dict:
    """N/rev levels of the controls: the applied command's, the vibration controller's beside.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    win : Windows
    w : float
        N/rev frequency [rad/s].
    ph0 : float
        Reference phase at ``t = 0`` [rad].
    warnings : list of str
        Appended when the applied command is not recorded.

    Returns
    -------
    dict
        ``{control: levels}`` for each of ``CONTROLS`` (levels None-valued without the applied
        command), each with ``vibration_controller`` (None without that topic).
    """
    applied = control_levels(run.topics[APPLIED], win, w, ph0) if APPLIED in run.topics else None
    vib = control_levels(run.topics[VIBRATION], win, w, ph0) if VIBRATION in run.topics else None
    if applied is None:
        warnings.append('no /rsra/swashplate/applied: control levels not available')
    controls = {}
    for name in CONTROLS:
        entry = dict(applied[name]) if applied else dict.fromkeys(
            ('n_rev_before_deg', 'n_rev_after_deg', 'two_n_rev_before_deg',
             'two_n_rev_after_deg', 'phase_after_deg'))
        entry['vibration_controller'] = vib[name] if vib else None
        controls[name] = entry
    return controls


def report(run, judged, sensed, win, axes: dict, controls: dict, taus: dict, t_on,
           omega: float, n_blades: int, warnings: list) -> dict:
    """The JSON-ready result (see :func:`analyze`) of the levels, with the run's facts.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    judged, sensed : Series
    win : Windows
    axes, controls : dict
        :func:`axis_levels` and :func:`control_entries` output.
    taus : dict
        :func:`time_constants` output.
    t_on : float or None
        Switch-on [s]; None: open loop.
    omega : float
        Rotor speed [rad/s].
    n_blades : int
    warnings : list of str
        Appended (truncated bag, simulator facts), then reported as ``warnings``.

    Returns
    -------
    dict
        Cleaned for JSON (:func:`.facts.clean`).
    """
    sim = sim_facts(run, warnings)
    ctrl = controller_facts(run)
    if run.truncated:
        warnings.append('truncated bag: results cover the recorded part only')
    t = sensed.t
    w = n_blades * omega
    result = {
        'axes': axes,
        'judged_on': judged.name,
        'windows': win.as_dict(),
        'controls': controls,
        'switch_on_s': t_on,
        'time_constant_s': taus,
        'messages': dict(run.messages),
        'received': run.received,
        'truncated': bool(run.truncated),
        'clock_mode': sim.get('clock_mode') if sim else None,
        'duration_s': float(t[-1] - t[0]),
        'omega_rad_s': omega,
        'n_blades': n_blades,
        'n_rev_hz': w / (2 * math.pi),
        'open_loop': t_on is None,
        'sim': sim,
        'controller': ctrl,
        'segments_s': {'before': win.before, 'after': win.after},
        'warnings': warnings,
    }
    return clean(result)
