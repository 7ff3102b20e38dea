"""The signals the analysis judges on, as time series (pure numpy).

- *truth*: ``/rsra/truth/accel`` (rsra_msgs/TruthAccel), per step k the exact
  accelerations at the M midpoints ``t_k + (j + 1/2) * sample_period_s``; flattened to one
  series of ``n_steps * M`` samples (vectorised, no per-message work).
- *sensed*: ``/rsra/fuselage/accel``, one accelerometer sample per step.
- the rotor reference (speed, blade count, blade-1 azimuth phase).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import ACCEL, ACCEL_FIELDS as AXES, ROTOR_STATE as ROTOR, TRUTH


@dataclass
class Series:
    """Acceleration time series of one channel.

    Attributes
    ----------
    name : str
        ``'truth'`` or ``'sensed'``.
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    y : dict[str, ndarray]
        Per axis, shape (n,) [ft/s^2 or rad/s^2].
    sample_period_s : float
        Median sample spacing [s].
    points : int
        Samples per simulator step (truth: M; sensed: 1).
    """
    name: str
    t: np.ndarray
    y: dict[str, np.ndarray]
    sample_period_s: float
    points: int = 1

    @property
    def t_end(self) -> float:
        """End of the data: last sample + one sample period [s]."""
        return float(self.t[-1]) + self.sample_period_s


def _sorted(t, ys):
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        order = np.argsort(t, kind='stable')  # arrival order != stamp order
        return t[order], {k: v[order] for k, v in ys.items()}
    return t, ys


def sensed_series(run) -> Series:
    """The accelerometer channel (``/rsra/fuselage/accel``) as a series, sorted by stamp.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
        Must hold the accelerometer topic.

    Returns
    -------
    Series
        ``name='sensed'``, one sample per step, ``points=1``.

    Raises
    ------
    KeyError
        If the run has no accelerometer topic.
    ValueError
        With fewer than 16 samples.
    """
    acc = run.topics[ACCEL]
    if len(acc.t) < 16:
        raise ValueError(f'only {len(acc.t)} acceleration samples')
    t, ys = _sorted(np.asarray(acc.t, float), {ax: np.asarray(acc[ax], float) for ax in AXES})
    return Series('sensed', t, ys, float(np.median(np.diff(t))))


def truth_series(run, warnings: list) -> Series | None:
    """The truth channel flattened to ``n_steps * M`` samples at the step midpoints.

    Sample j of step k is at ``t_k + (j + 1/2) * sample_period_s``.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    warnings : list of str
        Appended with why the channel is not used, when it is not.

    Returns
    -------
    Series or None
        ``name='truth'``, ``points=M``; None if the topic is absent or empty, its sample
        arrays are missing or of varying length, it has no samples per step or no
        ``sample_period_s``, has repeated stamps, or holds fewer than 16 samples.
    """
    tr = run.topics.get(TRUTH)
    if tr is None or len(tr.t) == 0:
        return None
    f = tr.fields
    shapes = {ax: getattr(f.get(ax), 'shape', None) for ax in AXES}
    if any(s is None or len(s) != 2 for s in shapes.values()) or len(set(shapes.values())) != 1:
        warnings.append(f'{TRUTH}: sample arrays missing or of varying length; '
                        'truth channel not used')
        return None
    n, m = np.shape(f['u_dot'])
    if m < 1 or 'sample_period_s' not in f:
        warnings.append(f'{TRUTH}: no samples per step; truth channel not used')
        return None
    order = np.argsort(tr.t, kind='stable')
    tk = np.asarray(tr.t, float)[order]
    if np.any(np.diff(tk) <= 0):
        warnings.append(f'{TRUTH}: repeated stamps; truth channel not used')
        return None
    sp = np.asarray(f['sample_period_s'], float)[order]
    t = (tk[:, None] + sp[:, None] * (np.arange(m)[None, :] + 0.5)).ravel()   # midpoints
    ys = {ax: np.asarray(f[ax], float)[order].ravel() for ax in AXES}
    if n * m < 16:
        warnings.append(f'{TRUTH}: only {n * m} samples; truth channel not used')
        return None
    return Series('truth', t, ys, float(np.median(sp)), int(m))


def rotor_reference(run, warnings) -> tuple[float, int, float]:
    """The rotor reference of a run from RotorState: median speed, blade count, azimuth phase.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
        Must hold ``/rsra/rotor/state``.
    warnings : list of str
        Appended with a note when the speed varies by more than 1 %.

    Returns
    -------
    omega : float
        Median rotor speed [rad/s].
    n_blades : int
        Median blade count.
    psi0 : float
        Blade-1 azimuth at ``t = 0`` [rad], the circular mean of ``psi_1 - omega t``;
        0 without azimuth data.

    Raises
    ------
    KeyError
        If the run has no RotorState topic.
    ValueError
        If the blade count is missing or not positive, or the median speed is not > 0.
    """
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
