"""Vibration analysis of a recorded run (pure numpy/scipy; no ROS).

Reproduces the paper's measures (Gupta & Du Val 1981, Figs. 4-6 and 10):
N/rev and 2N/rev amplitude and phase of each fuselage acceleration and
swashplate channel before the vibration controller is switched on and at
steady state after it, the attenuation in dB, the time constant of the N/rev
envelope after switch-on, and Welch PSDs before and after.

Units: time [s], rotor speed [rad/s], amplitudes in the signal's unit
(ft/s^2, rad/s^2, rad); degrees only in ``*_deg`` keys (display). Phases are
of ``A cos(k N psi_1 + phase)`` with ``psi_1`` the recorded blade-1 azimuth
(falls back to ``psi_1 = omega t`` without azimuth data).

The entry point is :func:`analyze` on a :class:`rsra_tools.bagio.RunData`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

AXES = ('u_dot', 'v_dot', 'w_dot', 'p_dot', 'q_dot', 'r_dot')
AXIS_UNITS = {'u_dot': 'ft/s^2', 'v_dot': 'ft/s^2', 'w_dot': 'ft/s^2',
              'p_dot': 'rad/s^2', 'q_dot': 'rad/s^2', 'r_dot': 'rad/s^2'}
#: Report name -> SwashplateCommand field.
CONTROLS = {'B1s': 'b1s', 'theta_C': 'theta_c', 'A1s': 'a1s', 'theta_TR': 'theta_tr'}
TAU_SIGNALS = ('p_dot', 'q_dot', 'w_dot', 'A1s')

ACCEL, ROTOR = '/rsra/fuselage/accel', '/rsra/rotor/state'
APPLIED, VIBRATION = '/rsra/swashplate/applied', '/rsra/swashplate/vibration'
CTRL_STATUS, SIM_STATUS = '/rsra/controller/status', '/rsra/sim/status'


# --------------------------------------------------------------------------
# harmonic fits

@dataclass
class HarmonicFit:
    """Least-squares fit ``y = dc + slope (t - t_mid) + sum_k A_k cos(k w t + phi_k)``.

    Attributes
    ----------
    amplitude : ndarray, shape (n_harmonics,) + y.shape[1:]
        ``A_k`` [unit of y].
    phase : ndarray, same shape
        ``phi_k`` [rad], in (-pi, pi].
    coef : ndarray, complex, same shape
        ``A_k exp(i phi_k)``.
    dc, slope : ndarray, shape y.shape[1:]
    rms_residual : ndarray, shape y.shape[1:]
    """
    amplitude: np.ndarray
    phase: np.ndarray
    coef: np.ndarray
    dc: np.ndarray
    slope: np.ndarray
    rms_residual: np.ndarray


def harmonic_fit(t, y, omega: float, harmonics: Sequence[float] = (1,), *,
                 trend: bool = True, phase0: float = 0.0) -> HarmonicFit:
    """Fit DC, optional linear trend and cos/sin at exact multiples of ``omega``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s] (need not be uniform).
    y : array_like, shape (n,) or (n, m)
        Signal(s); m columns are fitted at once.
    omega : float
        Fundamental [rad/s] (for N/rev: ``N * Omega``).
    harmonics : sequence of float
        Multiples k of ``omega`` to fit (1 = N/rev, 2 = 2N/rev when
        ``omega = N Omega``).
    trend : bool
        Also fit a linear trend (absorbs slow drift, e.g. uncontrolled heave).
    phase0 : float
        Phase of the reference at ``t = 0`` [rad]: phases are of
        ``cos(k (omega t + phase0) + phi_k)``.

    Returns
    -------
    HarmonicFit
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    ks = np.asarray(harmonics, float)
    tm = 0.5 * (t[0] + t[-1]) if len(t) else 0.0
    arg = np.outer(omega * t + phase0, ks)                     # (n, K)
    cols = [np.ones_like(t)] + ([t - tm] if trend else [])
    nb = len(cols)
    X = np.column_stack(cols + [np.cos(arg), np.sin(arg)])    # (n, nb + 2K)
    if X.shape[0] < X.shape[1]:
        raise ValueError(f'{X.shape[0]} samples for {X.shape[1]} parameters')
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    K = len(ks)
    a, b = beta[nb:nb + K], beta[nb + K:]
    coef = a - 1j * b  # a cos + b sin = Re[(a - ib) e^{i arg}]
    resid = y - X @ beta
    return HarmonicFit(np.abs(coef), np.angle(coef), coef, beta[0],
                       beta[1] if trend else np.zeros_like(beta[0]),
                       np.sqrt(np.mean(resid ** 2, axis=0)))


def sliding_harmonic(t, y, omega: float, window_s: float, *, step: int = 1,
                     harmonics: Sequence[float] = (1, 2), phase0: float = 0.0):
    """Harmonic fit over sliding windows (vectorised through cumulative sums).

    Parameters
    ----------
    t, y : array_like, shape (n,)
    omega : float
        Fundamental [rad/s]; the first harmonic's coefficient is returned.
    window_s : float
        Window length [s] (a few cycles of ``omega``).
    step : int
        Window start stride [samples].
    harmonics : sequence of float
        Harmonics fitted in each window (the extra ones keep the first
        unbiased when the window is not a whole number of their cycles).

    Returns
    -------
    t_center : ndarray, shape (n_win,)
        Window mid times [s].
    coef : ndarray, complex, shape (n_win,)
        First-harmonic coefficient ``A exp(i phi)`` per window.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    n = len(t)
    if n < 2:
        return np.empty(0), np.empty(0, complex)
    dt = np.median(np.diff(t))
    w = max(int(round(window_s / dt)), 2 * len(harmonics) + 3)
    if n < w:
        return np.empty(0), np.empty(0, complex)
    t0 = t[0]
    arg = np.outer(omega * t + phase0, harmonics)
    X = np.column_stack([np.cos(arg), np.sin(arg), np.ones(n), (t - t0)])  # (n, p)
    p = X.shape[1]
    # window sums of X^T X and X^T y from prefix sums: O(n p^2) total
    XX = np.concatenate([np.zeros((1, p, p)), np.cumsum(X[:, :, None] * X[:, None, :], 0)])
    Xy = np.concatenate([np.zeros((1, p)), np.cumsum(X * y[:, None], 0)])
    starts = np.arange(0, n - w + 1, step)
    A = XX[starts + w] - XX[starts]
    B = Xy[starts + w] - Xy[starts]
    beta = np.linalg.solve(A, B[:, :, None])[:, :, 0]
    K = len(harmonics)
    coef = beta[:, 0] - 1j * beta[:, K]
    tc = 0.5 * (t[starts] + t[starts + w - 1])
    return tc, coef


@dataclass
class DecayFit:
    """``c(t) = c_inf + (c0 - c_inf) exp(-(t - t_on)/tau)`` fitted to complex N/rev coefficients."""
    tau: float
    c0: complex
    c_inf: complex
    rms_residual: float
    relative_change: float  # |c0 - c_inf| / max(|c0|, |c_inf|)


def fit_decay(tc, coef, t_on: float, *, tau_bounds=(0.005, 20.0)) -> DecayFit | None:
    """Fit a first-order approach to steady state to a coefficient trajectory.

    The complex coefficient (not its magnitude) is fitted so that a phase
    change between the initial and the residual vibration does not bend the
    envelope. For fixed tau the model is linear in ``c_inf`` and ``c0``; tau
    is found by a log-spaced grid search refined by golden-section search
    (no scipy.optimize: importing it costs more than the whole analysis).

    Parameters
    ----------
    tc : array_like, shape (n,)
        Times [s] (>= t_on).
    coef : array_like, complex, shape (n,)
    t_on : float
        Switch-on time [s].

    Returns
    -------
    DecayFit or None
        None if fewer than 6 points.
    """
    tc = np.asarray(tc, float)
    c = np.asarray(coef, complex)
    if len(tc) < 6:
        return None
    s = tc - t_on

    def solve(log_tau):
        x = np.exp(-s / math.exp(log_tau))
        M = np.column_stack([np.ones_like(x), x])  # c = c_inf + d x
        sol, *_ = np.linalg.lstsq(M.astype(complex), c, rcond=None)
        r = c - M @ sol
        return float(np.vdot(r, r).real), sol

    lo, hi = math.log(tau_bounds[0]), math.log(tau_bounds[1])
    grid = np.linspace(lo, hi, 60)
    costs = [solve(g)[0] for g in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = solve(x1)[0], solve(x2)[0]
    while b - a > 1e-7:
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = solve(x1)[0]
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = solve(x2)[0]
    x = 0.5 * (a + b)
    cost, (c_inf, d) = solve(x)
    tau = math.exp(x)
    c0 = c_inf + d * math.exp(s[0] / tau)  # back to t = t_on
    scale = max(abs(c0), abs(c_inf), 1e-300)
    return DecayFit(tau, complex(c0), complex(c_inf), math.sqrt(cost / len(c)),
                    abs(c0 - c_inf) / scale)


# --------------------------------------------------------------------------
# run analysis

def _segment(t, t0, t1):
    return (t >= t0) & (t <= t1)


def _db(num, den):
    if num is None or den is None or not (num > 0 and den > 0):
        return None
    return 20.0 * math.log10(num / den)


def _clean(x):
    """JSON-safe: numpy -> python, non-finite floats -> None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


@dataclass
class Segments:
    """Analysis windows [s]; ``after`` is None for an open-loop run."""
    before: tuple[float, float] | None
    after: tuple[float, float] | None
    t_on: float | None


def switch_on_time(run) -> float | None:
    """Header stamp of the first ControllerStatus with ``enabled`` true, or None."""
    st = run.topics.get(CTRL_STATUS)
    if st is None or 'enabled' not in st.fields:
        return None
    idx = np.flatnonzero(st['enabled'])
    return float(st.t[idx[0]]) if len(idx) else None


def choose_segments(t, t_on, w_nrev, *, skip_s=0.2, before_max_s=None, after_s=1.0,
                    min_cycles=3, warnings=None) -> Segments:
    """Before/after windows from the sample times and the switch-on.

    Before: from ``t[0] + skip_s`` (skip the start-up transient; relaxed if
    that leaves fewer than ``min_cycles`` N/rev cycles) to the switch-on,
    at most ``before_max_s`` long. After: the last ``after_s`` of the run,
    starting no earlier than the switch-on.
    """
    warnings = [] if warnings is None else warnings
    cycle = 2 * math.pi / w_nrev
    t_first, t_last = float(t[0]), float(t[-1])
    end = t_last if t_on is None else t_on
    start = t_first + skip_s
    if before_max_s is not None:
        start = max(start, end - before_max_s)
    if end - start < min_cycles * cycle:
        start = t_first if before_max_s is None else max(t_first, end - before_max_s)
    before = (start, end) if end - start >= min_cycles * cycle else None
    if before is None:
        warnings.append(f'less than {min_cycles} N/rev cycles before '
                        + ('the end of the run' if t_on is None else 'switch-on')
                        + ': no "before" levels')
    if t_on is None:
        return Segments(before, None, None)
    a0 = max(t_on, t_last - after_s)
    after = (a0, t_last) if t_last - a0 >= min_cycles * cycle else None
    if after is None:
        warnings.append(f'less than {min_cycles} N/rev cycles after switch-on: '
                        'no "after" levels')
    elif a0 - t_on < 0.5:
        warnings.append(f'steady-state window starts only {a0 - t_on:.2f} s after '
                        'switch-on: "after" levels may include the transient')
    return Segments(before, after, t_on)


def _levels(t, y, seg, w, phase0):
    """(N/rev amp, N/rev phase [rad], 2N/rev amp) over a window, or Nones."""
    if seg is None:
        return None, None, None
    m = _segment(t, *seg)
    if m.sum() < 8:
        return None, None, None
    f = harmonic_fit(t[m], y[m], w, (1, 2), phase0=phase0)
    return float(f.amplitude[0]), float(f.phase[0]), float(f.amplitude[1])


def rotor_reference(run, warnings) -> tuple[float, int, float]:
    """``(omega [rad/s], n_blades, psi0 [rad])`` from RotorState (median speed)."""
    rs = run.topics[ROTOR]
    omega = float(np.median(rs['omega']))
    nb = rs.fields.get('n_blades')
    n_blades = int(np.median(nb)) if nb is not None else 0
    if n_blades <= 0:
        raise ValueError('RotorState.n_blades is not positive')
    if not omega > 0:
        raise ValueError(f'median RotorState.omega is {omega}: no rotor speed')
    if np.ptp(rs['omega']) > 0.01 * omega:
        warnings.append(f'rotor speed varies by {np.ptp(rs["omega"]):.3g} rad/s; '
                        f'harmonics fitted at the median {omega:.4g} rad/s')
    psi0 = 0.0
    if 'azimuth' in rs.fields:  # blade-1 azimuth at t = 0, robust to wrapping
        psi0 = float(np.angle(np.mean(np.exp(1j * (rs['azimuth'] - omega * rs.t)))))
    return omega, n_blades, psi0


def _psd(t, y, seg, fs, nperseg):
    from scipy.signal import welch
    if seg is None:
        return None
    m = _segment(t, *seg)
    if int(m.sum()) < nperseg:
        return None
    return welch(y[m], fs=fs, nperseg=nperseg, detrend='linear')


def compute_psds(run, result: dict) -> dict[str, dict]:
    """Welch PSDs of each acceleration axis before and after switch-on.

    One segment length for both windows (at most 1 s, so ~1 Hz resolution;
    shorter if a window is shorter) so the two curves share frequencies.

    Returns
    -------
    dict
        ``{axis: {'f': (m,) [Hz], 'before': (m,) or None, 'after': ...}}``,
        PSD in unit^2/Hz (one-sided).
    """
    acc = run.topics[ACCEL]
    fs = 1.0 / float(np.median(np.diff(acc.t)))
    seg = result['segments_s']
    lengths = [int(_segment(acc.t, *s).sum()) for s in seg.values() if s is not None]
    nperseg = max(16, min([int(fs)] + lengths))
    out = {}
    for ax in AXES:
        b = _psd(acc.t, acc[ax], seg['before'], fs, nperseg)
        a = _psd(acc.t, acc[ax], seg['after'], fs, nperseg)
        f = (b or a or (None,))[0]
        out[ax] = {'f': f, 'before': None if b is None else b[1],
                   'after': None if a is None else a[1]}
    return out


def time_constant(t, y, t_on, w, *, cycles=2.0, phase0=0.0, t_end=None):
    """Time constant [s] of the N/rev coefficient's approach to steady state after ``t_on``.

    Sliding harmonic fits over ``cycles`` N/rev cycles (window starts at or
    after ``t_on``) followed by :func:`fit_decay`.

    Returns
    -------
    DecayFit or None
    """
    m = t >= t_on if t_end is None else (t >= t_on) & (t <= t_end)
    window = cycles * 2 * math.pi / w
    dt = float(np.median(np.diff(t)))
    step = max(1, int(round(window / 8 / dt)))
    tc, c = sliding_harmonic(t[m], y[m], w, window, step=step, phase0=phase0)
    return fit_decay(tc, c, t_on)


def analyze(run, *, skip_s: float = 0.2, before_max_s: float | None = None,
            after_s: float = 1.0, min_cycles: int = 3) -> dict:
    """Analyse a run; returns the JSON-ready result of ``rsra analyze --json``.

    Parameters
    ----------
    run : rsra_tools.bagio.RunData
    skip_s : float
        Initial transient skipped before the "before" window [s].
    before_max_s : float, optional
        Longest "before" window [s] (default: all available).
    after_s : float
        Steady-state "after" window: the last ``after_s`` of the run [s].
    min_cycles : int
        Fewest N/rev cycles in a window.

    Returns
    -------
    dict
        ``axes`` {axis: {n_rev_before, n_rev_after, attenuation_db,
        two_n_rev_before, two_n_rev_after, two_n_rev_change_db,
        phase_before_deg, phase_after_deg, unit}}; ``controls`` {A1s, B1s,
        theta_C, theta_TR: {n_rev_before_deg, n_rev_after_deg,
        two_n_rev_before_deg, two_n_rev_after_deg, phase_after_deg,
        vibration_controller: {same} or None}}; ``switch_on_s``;
        ``time_constant_s`` {p_dot, q_dot, w_dot, A1s}; ``messages``;
        ``received``; ``truncated``; ``clock_mode``; ``duration_s``;
        ``omega_rad_s``; ``n_blades``; ``n_rev_hz``; ``open_loop``; ``sim``;
        ``controller``; ``segments_s``; ``warnings``. Amplitudes in the
        signal units (attenuation = 20 log10(before/after), 2N/rev change =
        20 log10(after/before)); None where not computable.
    """
    warnings = list(run.warnings)
    acc = run.topics[ACCEL]
    t = acc.t
    if len(t) < 16:
        raise ValueError(f'only {len(t)} acceleration samples')
    if np.any(np.diff(t) <= 0):
        order = np.argsort(t, kind='stable')  # arrival order != stamp order
        acc = type(acc)(acc.msgtype, t[order], {k: v[order] for k, v in acc.fields.items()})
        t = acc.t
    omega, n_blades, psi0 = rotor_reference(run, warnings)
    w = n_blades * omega
    ph0 = n_blades * psi0  # cos(k N (Omega t + psi0)) = cos(k (w t + N psi0))
    t_on = switch_on_time(run)
    if CTRL_STATUS not in run.topics:
        warnings.append('no /rsra/controller/status: treated as open loop')
    open_loop = t_on is None
    if open_loop:
        warnings.append('controller never enabled (open loop): whole run analysed as one '
                        'segment, reported in the *_before fields')
    seg = choose_segments(t, t_on, w, skip_s=skip_s, before_max_s=before_max_s,
                          after_s=after_s, min_cycles=min_cycles, warnings=warnings)

    axes = {}
    for ax in AXES:
        y = acc[ax]
        b1, bp, b2 = _levels(t, y, seg.before, w, ph0)
        a1, ap, a2 = _levels(t, y, seg.after, w, ph0)
        axes[ax] = {
            'n_rev_before': b1, 'n_rev_after': a1, 'attenuation_db': _db(b1, a1),
            'two_n_rev_before': b2, 'two_n_rev_after': a2,
            'two_n_rev_change_db': _db(a2, b2),
            'phase_before_deg': None if bp is None else math.degrees(bp),
            'phase_after_deg': None if ap is None else math.degrees(ap),
            'unit': AXIS_UNITS[ax],
        }

    def control_levels(topic):
        if topic not in run.topics:
            return None
        td = run.topics[topic]
        out = {}
        for name, fld in CONTROLS.items():
            b1, _bp, b2 = _levels(td.t, td[fld], seg.before, w, ph0)
            a1, ap, a2 = _levels(td.t, td[fld], seg.after, w, ph0)
            deg = (lambda v: None if v is None else math.degrees(v))
            out[name] = {'n_rev_before_deg': deg(b1), 'n_rev_after_deg': deg(a1),
                         'two_n_rev_before_deg': deg(b2), 'two_n_rev_after_deg': deg(a2),
                         'phase_after_deg': deg(ap)}
        return out

    applied = control_levels(APPLIED)
    vib = control_levels(VIBRATION)
    if applied is None:
        warnings.append('no /rsra/swashplate/applied: control levels not available')
    controls = {}
    for name in CONTROLS:
        entry = dict(applied[name]) if applied else dict.fromkeys(
            ('n_rev_before_deg', 'n_rev_after_deg', 'two_n_rev_before_deg',
             'two_n_rev_after_deg', 'phase_after_deg'))
        entry['vibration_controller'] = vib[name] if vib else None
        controls[name] = entry

    taus: dict[str, float | None] = dict.fromkeys(TAU_SIGNALS)
    if t_on is not None:
        sources = {ax: (t, acc[ax]) for ax in ('p_dot', 'q_dot', 'w_dot')}
        cmd = run.topics.get(APPLIED) or run.topics.get(VIBRATION)
        if cmd is not None:
            sources['A1s'] = (cmd.t, cmd['a1s'])
        for name, (tt, yy) in sources.items():
            fit = time_constant(tt, yy, t_on, w, phase0=ph0)
            if fit is None:
                warnings.append(f'time constant of {name}: too little data after switch-on')
            elif fit.relative_change < 0.2:
                warnings.append(f'time constant of {name}: N/rev level changes by only '
                                f'{100 * fit.relative_change:.0f}% after switch-on; not fitted')
            elif not 0.006 < fit.tau < 19.0:
                warnings.append(f'time constant of {name}: fit at its bound ({fit.tau:.3g} s)')
            else:
                taus[name] = fit.tau
                if fit.tau * 3 > float(t[-1]) - t_on:
                    warnings.append(f'time constant of {name} ({fit.tau:.3g} s) is long '
                                    'compared with the run after switch-on')

    sim = None
    if SIM_STATUS in run.topics:
        last = run.topics[SIM_STATUS].last
        sim = {k: getattr(last, k, None) for k in (
            'clock_mode', 'step_rate_hz', 'lockstep_timeouts', 'deadline_misses',
            'rejected_commands', 'stale_commands', 'latency_p99_us', 'diverged', 'message')}
        if sim.get('diverged'):
            warnings.append(f'simulator divergence guard fired: {sim.get("message")}')
    else:
        warnings.append('no /rsra/sim/status: clock mode and timing facts unknown')
    ctrl = None
    if CTRL_STATUS in run.topics:
        cs = run.topics[CTRL_STATUS]
        ctrl = {'mode': getattr(cs.last, 'mode', None)}
        for k in ('saturated', 'rate_limited', 'stale', 'nonfinite_input'):
            if k in cs.fields:
                ctrl[f'{k}_steps'] = int(np.count_nonzero(cs[k]))
        for k in ('stale_events', 'nonfinite_events'):
            if k in cs.fields:
                ctrl[k] = int(cs[k][-1])
        if 'compute_time_us' in cs.fields:
            ctrl['compute_time_us_median'] = float(np.median(cs['compute_time_us']))
            ctrl['compute_time_us_max'] = float(np.max(cs['compute_time_us']))
    if run.truncated:
        warnings.append('truncated bag: results cover the recorded part only')

    result = {
        'axes': axes,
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
        'open_loop': open_loop,
        'sim': sim,
        'controller': ctrl,
        'segments_s': {'before': seg.before, 'after': seg.after},
        'warnings': warnings,
    }
    return _clean(result)
