"""Accelerometer model: what the aircraft's sensor reports of the continuous accelerations.

The plant hands over, after each step ``[t_{k-1}, t_k)``, the exact continuous accelerations at
M points inside the step (``truth_accel``), their exact mean over the step (``mean_accel`` =
velocity change / dt) and the instantaneous acceleration at the end of the step with the command
that was held (``state_derivative``). From these the sensor forms its output for step k:

``mean_over_step`` (default)
    The mean over the step that just ended, as an integrating accelerometer or an IMU's
    delta-velocity output reports it. Exact for any plant (it is the velocity change / dt).
``anti_alias``
    A 2nd-order low-pass ``wc^2 / (s^2 + 2 zeta wc s + wc^2)`` on the continuous signal, sampled
    at t_k. It is integrated exactly for the signal's first-order-hold interpolation between the
    truth points (the M midpoints of the step's parts, spaced h = dt / M, continuing from the
    previous step's last one) and, for the last half part, the end point. The held command's
    direct path jumps at t_k; the interpolation spreads that jump over one h.

Then, in this order: the lever arm to the sensor point (the linear ``omega_dot x r`` terms), a
bias, white noise given as a one-sided noise density D [unit/sqrt(Hz)] (per-sample standard
deviation ``D sqrt(rate / 2)``: the output averages over one step, a bandwidth of rate / 2),
quantisation to an LSB, and a transport delay of whole steps. Units: ft/s^2 for u_dot, v_dot,
w_dot; rad/s^2 for p_dot, q_dot, r_dot; location in ft, body axes (x forward, y right, z down).

All randomness comes from the caller's ``numpy.random.Generator``: one standard-normal draw of 6
values per step when noise is on (none otherwise), so a seed fixes the stream.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .sensor_kernels import accel_errors, warm_up

__all__ = ["AccelerometerSpec", "Accelerometer", "lever_arm_matrix"]

SAMPLING_MODES = ("mean_over_step", "anti_alias")


@dataclass(frozen=True)
class AccelerometerSpec:
    """Accelerometer package settings (see ``config/simulator.yaml`` ``sensors.accelerometer``).

    Attributes
    ----------
    sampling : {'mean_over_step', 'anti_alias'}
        Output formation (module docstring).
    anti_alias_cutoff_hz : float
        Low-pass natural frequency [Hz] (< Nyquist).
    anti_alias_damping : float
        Its damping ratio.
    noise_density : tuple of 6 float
        [unit/sqrt(Hz)], :data:`rsra_common.interfaces.ACCEL_FIELDS` order.
    bias : tuple of 6 float
        [unit].
    quantisation : tuple of 6 float
        LSB [unit]; 0 = off.
    delay_steps : int
        Transport delay [steps].
    location_ft : tuple of 3 float
        Sensor point relative to the c.g. [ft], body axes.
    frame_id : str
        Name of that point (the messages' ``header.frame_id``).
    """

    sampling: str = "mean_over_step"
    anti_alias_cutoff_hz: float = 100.0
    anti_alias_damping: float = 0.7071
    noise_density: tuple[float, ...] = (0.0,) * 6
    bias: tuple[float, ...] = (0.0,) * 6
    quantisation: tuple[float, ...] = (0.0,) * 6
    delay_steps: int = 0
    location_ft: tuple[float, ...] = (0.0, 0.0, 0.0)   # (x, y, z)
    frame_id: str = "cg"

    def noise_std(self, rate_hz: float) -> np.ndarray:
        """Per-sample noise standard deviation: ``noise_density * sqrt(rate_hz / 2)``.

        Parameters
        ----------
        rate_hz : float
            Step rate [Hz].

        Returns
        -------
        ndarray, shape (6,)
            [unit], ACCEL_FIELDS order.
        """
        return np.asarray(self.noise_density, float) * math.sqrt(0.5 * rate_hz)


def lever_arm_matrix(location_ft) -> np.ndarray:
    """6x6 map from c.g. quantities (u..w, p..r or their rates) to the point ``r``.

    Linear (rigid-body) transfer: ``a_P = a_cg + omega_dot x r``, angular rates unchanged.
    The same matrix moves velocities (``v_P = v_cg + omega x r``). Centripetal
    ``omega x (omega x r)`` is second order in the perturbation and left out, as in the
    linear model.

    Parameters
    ----------
    location_ft : sequence of 3 float
        ``r = (x, y, z)`` [ft], body axes (x forward, y right, z down).

    Returns
    -------
    ndarray, shape (6, 6)
        ``L`` with ``q_P = L @ q_cg``.
    """
    x, y, z = (float(c) for c in location_ft)
    L = np.eye(6)
    # omega_dot x r = (q_dot z - r_dot y, r_dot x - p_dot z, p_dot y - q_dot x)
    L[0, 4], L[0, 5] = z, -y
    L[1, 5], L[1, 3] = x, -z
    L[2, 3], L[2, 4] = y, -x
    return L


def _foh_weights(wc: float, zeta: float, h: float, M: int):
    """Exact M-segment propagation of x' = Ac x + Bc a for a piecewise-linear input.

    Returns (Phi_M (2, 2), W (2, M+1)) with ``x(t0 + M h) = Phi_M x(t0) + W @ a_points`` where
    ``a_points`` are the input at the M + 1 equally spaced points t0, t0 + h, ..., t0 + M h.
    """
    Ac = np.array([[0.0, 1.0], [-wc * wc, -2.0 * zeta * wc]])
    Bc = np.array([0.0, wc * wc])
    X = np.zeros((4, 4))
    X[:2, :2] = Ac * h
    X[:2, 2] = Bc * h
    X[2, 3] = 1.0
    E = scipy.linalg.expm(X)
    Phi, G1, G2 = E[:2, :2], E[:2, 2], E[:2, 3]
    # x_{j+1} = Phi x_j + G1 a_j + G2 (a_{j+1} - a_j) = Phi x_j + (G1 - G2) a_j + G2 a_{j+1}
    W = np.zeros((2, M + 1))
    P = np.eye(2)                      # Phi^(M-1-j) accumulated from the last sub-step back
    for j in range(M - 1, -1, -1):
        W[:, j] += P @ (G1 - G2)
        W[:, j + 1] += P @ G2
        P = P @ Phi
    return P, W                        # P = Phi^M


class Accelerometer:
    """Stateful accelerometer for one run (preallocated; the hot path allocates nothing).

    :meth:`update` is called once per step with the plant's data for the step that ended;
    :attr:`output` (6,) then holds the sensed value for the new step.

    Parameters
    ----------
    spec : AccelerometerSpec
    dt : float
        Step [s].
    truth_points : int
        M, the plant's truth samples per step.

    Raises
    ------
    ValueError
        If ``spec.sampling`` is not one of ``mean_over_step``, ``anti_alias``.

    Attributes
    ----------
    raw : ndarray, shape (6,)
        Sensor-point value before bias, noise, quantisation and delay.
    output : ndarray, shape (6,)
        The sensed value [ft/s^2, rad/s^2].
    """

    def __init__(self, spec: AccelerometerSpec, dt: float, truth_points: int):
        if spec.sampling not in SAMPLING_MODES:
            raise ValueError(f"sampling must be one of {SAMPLING_MODES}, got {spec.sampling!r}")
        warm_up()   # compiled or loaded now, not in the first step
        self.spec = spec
        self.dt = float(dt)
        self.M = int(truth_points)
        self.lever = lever_arm_matrix(spec.location_ft)
        self._lever_T = np.ascontiguousarray(self.lever.T)
        self._identity_lever = bool(np.array_equal(self.lever, np.eye(6)))
        self._std = spec.noise_std(1.0 / self.dt)
        self._noisy = bool(np.any(self._std > 0))
        self._bias = np.asarray(spec.bias, float)
        self._lsb = np.asarray(spec.quantisation, float)
        self._aa = spec.sampling == "anti_alias"
        if self._aa:
            wc = 2.0 * math.pi * spec.anti_alias_cutoff_hz
            h = self.dt / self.M
            # state at the last truth point (midpoint); M segments to the next step's last one,
            # then half a segment to the sampling instant
            self._PhiM, self._W = _foh_weights(wc, spec.anti_alias_damping, h, self.M)
            self._PhiH, self._WH = _foh_weights(wc, spec.anti_alias_damping, 0.5 * h, 1)
            self._xf = np.zeros((2, 6))
            self._pts = np.zeros((self.M + 1, 6))
            self._end = np.zeros((2, 6))
            self._t2 = np.zeros((2, 6))
            self._y2 = np.zeros((2, 6))
        d = int(spec.delay_steps)
        self._ring = np.zeros((d + 1, 6))
        self._head = 0
        self.raw = np.zeros(6)          # sensor-point value before errors and delay
        self.output = np.zeros(6)
        self._noise = np.zeros(6)

    def to_point(self, cg: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Move c.g. quantities to the sensor point (linear lever arm).

        Parameters
        ----------
        cg : ndarray, shape (..., 6)
            c.g. values (accelerations or velocities, ACCEL_FIELDS order).
        out : ndarray, shape (..., 6), optional
            Written in place if given.

        Returns
        -------
        ndarray, shape (..., 6)
            ``out``, or a new array.
        """
        if self._identity_lever:
            if out is None:
                return np.array(cg, dtype=float)
            out[...] = cg
            return out
        return np.dot(cg, self._lever_T, out=out)

    def reset(self, accel_now: np.ndarray, rng: np.random.Generator) -> None:
        """Start the sensor before the first step.

        No step has ended yet, so the history is the instantaneous c.g. acceleration at
        ``t_0`` (a steady start has no better estimate); an anti-alias filter starts settled
        on it, and the delay ring is filled with it.

        Parameters
        ----------
        accel_now : ndarray, shape (6,)
            c.g. acceleration at ``t_0`` [ft/s^2, rad/s^2].
        rng : numpy.random.Generator
            Noise source (one draw of 6 if noise is on).
        """
        self.to_point(accel_now, out=self.raw)
        if self._aa:
            self._xf[0] = accel_now        # settled (filter runs on c.g. values; lever after)
            self._xf[1] = 0.0
            self._pts[self.M] = accel_now
        self._ring[:] = self.raw
        self._head = 0
        self._finish(rng)

    def update(self, truth_accel: np.ndarray, mean_accel: np.ndarray, accel_end: np.ndarray,
               rng: np.random.Generator) -> None:
        """Sense the step that just ended; :attr:`output` then holds the new value.

        Parameters
        ----------
        truth_accel : ndarray, shape (M, 6)
            c.g. accelerations at the step's M points [ft/s^2, rad/s^2].
        mean_accel : ndarray, shape (6,)
            Their exact mean over the step (c.g.).
        accel_end : ndarray, shape (6,)
            c.g. acceleration at the end of the step (held command).
        rng : numpy.random.Generator
            Noise source (one draw of 6 if noise is on).
        """
        if self._aa:
            p = self._pts
            p[0] = p[self.M]               # the previous step's last truth point
            p[1:] = truth_accel
            np.dot(self._PhiM, self._xf, out=self._t2)
            np.dot(self._W, p, out=self._xf)
            self._xf += self._t2
            e = self._end
            e[0] = truth_accel[-1]
            e[1] = accel_end
            np.dot(self._PhiH, self._xf, out=self._t2)
            np.dot(self._WH, e, out=self._y2)
            self._y2 += self._t2
            self.to_point(self._y2[0], out=self.raw)
        else:
            self.to_point(mean_accel, out=self.raw)
        self._finish(rng)

    def _finish(self, rng: np.random.Generator) -> None:
        if self._noisy:
            rng.standard_normal(out=self._noise)
            self._noise *= self._std
        # delay d: the value measured d steps ago (the ring holds d + 1 entries)
        self._head = accel_errors(self.raw, self._bias, self._noise, self._lsb, self._ring,
                                  self._head)
        self.output[:] = self._ring[self._head]
