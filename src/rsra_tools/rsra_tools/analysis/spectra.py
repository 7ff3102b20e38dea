"""Welch PSDs of the acceleration channels over the analysis windows (for the plots)."""
from __future__ import annotations

from .channels import AXES
from .levels import in_window


def _psd(t, y, window, fs, nperseg):
    from scipy.signal import welch
    if window is None:
        return None
    m = in_window(t, window)
    if int(m.sum()) < nperseg:
        return None
    return welch(y[m], fs=fs, nperseg=nperseg, detrend='linear')


def series_psds(series, windows: dict) -> dict[str, dict]:
    """Welch PSDs of every acceleration axis of one channel over the before and after windows.

    One segment length for both windows: the sample rate's worth of samples (a ~1 Hz
    resolution), shortened to the shorter window, at least 16; linear detrend.

    Parameters
    ----------
    series : Series
        The channel.
    windows : dict
        ``{'before': (t0, t1) or None, 'after': (t0, t1) or None}`` [s].

    Returns
    -------
    dict
        ``{axis: {'f': (k,) [Hz] or None, 'before': (k,) or None, 'after': (k,) or
        None}}``, one-sided PSD [unit^2/Hz]; None for a window that is missing or
        shorter than the segment.
    """
    fs = 1.0 / series.sample_period_s
    lengths = [int(in_window(series.t, w).sum()) for w in windows.values() if w is not None]
    nperseg = max(16, min([int(fs)] + lengths))
    out = {}
    for ax in AXES:
        b = _psd(series.t, series.y[ax], windows.get('before'), fs, nperseg)
        a = _psd(series.t, series.y[ax], windows.get('after'), fs, nperseg)
        f = (b or a or (None,))[0]
        out[ax] = {'f': f, 'before': None if b is None else b[1],
                   'after': None if a is None else a[1]}
    return out


def compute_psds(run, result: dict, channel: str | None = None) -> dict[str, dict]:
    """Welch PSDs of each acceleration axis before and after switch-on.

    Parameters
    ----------
    run : RunData
    result : dict
        :func:`analyze`'s result (its ``windows``, or ``segments_s`` of an older result).
    channel : {'truth', 'sensed'}, optional
        Default: the judged channel (``result['judged_on']``); the sensed channel when
        the truth channel is absent or unusable.

    Returns
    -------
    dict
        ``{axis: {'f': (m,) [Hz], 'before': (m,) or None, 'after': ...}}``,
        PSD in unit^2/Hz (one-sided).

    Raises
    ------
    KeyError
        If ``result`` has neither ``windows`` nor ``segments_s``, or the sensed channel
        is needed and the run has no accelerometer topic.
    ValueError
        If the sensed channel is needed and has fewer than 16 samples.
    """
    from .channels import sensed_series, truth_series
    channel = channel or result.get('judged_on', 'sensed')
    series = truth_series(run, []) if channel == 'truth' else None
    series = series or sensed_series(run)
    win = result.get('windows') or result['segments_s']
    return series_psds(series, {'before': win['before'], 'after': win['after']})
