"""Steady-state discrete Kalman filter for the rotor states (the paper's LQG; pure numpy/scipy).

The estimator replaces the blade sensors: from the sensed fuselage accelerations, the SAS's
rate gyros (p, q, r) and the applied swashplate input it estimates the model state, of which
the controller feeds back the rotor MBC states (mode ``estimated_rotor``).

Model
-----
The design model ``x' = F x + G u`` discretised at the control period ``T`` with the input held
(``Phi = e^{F T}``, ``Gam = int_0^T e^{F s} ds G``). The estimator's state is the model state
one step back, ``s_k = x_{k-1}``, because the sensed accelerations of step k may be the mean
over the step that ended at ``t_k``, which depends on ``x_{k-1}`` and ``u_{k-1}``::

    s_{k+1} = Phi s_k + Gam u_{k-1} + w_k            (w: process noise, covariance Qd)
    y_k     = C s_k + D u_{k-1} + v_k                (v: sensor noise, covariance R)

Accelerations (channels u_dot..r_dot = rows ``c`` of F, G):

* ``mean_over_step``: ``y = F_c (I1 s + I2 u) / T + G_c u`` with ``I1 = int_0^T e^{F s} ds``,
  ``I2 = int_0^T int_0^s e^{F r} dr G ds`` (exact mean of ``F_c x(t) + G_c u`` over the step);
* ``instantaneous``: ``y = F_c x_k + G_c u_{k-1} = F_c (Phi s + Gam u) + G_c u`` (the sample at
  ``t_k`` with the previous input: the simulator's sensor model without an accelerometer
  section).

Rate gyros: ``y = x_k[p, q, r] = (Phi s + Gam u)[p, q, r]``.

One step (steady-state gain ``L``, prediction covariance ``P`` of the filter DARE)::

    s+ = s- + L (y_k - C s- - D u_{k-1});   x_hat_k = Phi s+ + Gam u_{k-1} = s-_{k+1}

folded into ``x_hat_k = Ae x_hat_{k-1} + By y_k + Bu u_{k-1}``, one matrix-vector product.
``P`` is computed by the structured doubling algorithm (independent of scipy's DARE solver,
against which the tests check it).

Noise
-----
Sensor variances per sample from noise densities ``n`` [unit/sqrt(Hz)] at the step rate
``f``: ``sigma^2 = n^2 f / 2`` (white noise band-limited to Nyquist), or a per-sample standard
deviation where the sensor model gives one. Process noise: white accelerations of density
``q`` on the rotor-acceleration rows (the airloads the design model does not know) and on the
fuselage velocity rows, discretised exactly (Van Loan).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from rsra_common.interfaces import ROTOR_MODEL_FIELDS
from rsra_common.model import ACCEL_CHANNELS, RotorcraftModel

__all__ = ["EstimatorError", "EstimatorNoise", "RotorEstimator", "doubling_dare",
           "MEASUREMENTS", "ACCEL_STATES", "GYRO_STATES"]

MEASUREMENTS = ("instantaneous", "mean_over_step")
#: Model states whose derivatives the accelerometers sense, in ACCEL_FIELDS order (the body
#: velocities: the fuselage process noise drives them).
ACCEL_STATES = tuple(ACCEL_CHANNELS.values())
GYRO_STATES = ("p", "q", "r")
_ROTOR_RATES = tuple(f"{s}_dot" for s in ROTOR_MODEL_FIELDS)


class EstimatorError(ValueError):
    """The estimator design failed.

    Attributes
    ----------
    field : str
        The config key to change (``"estimator.measurement"``, ``"period_s"``, ...).
    reason : str
        The cause.
    """

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


@dataclass(frozen=True)
class EstimatorNoise:
    """Noise description of the estimator (all per-sample variances > 0).

    Attributes
    ----------
    accel_var : tuple of 6 floats
        Per-sample variance of u_dot, v_dot, w_dot [ft^2/s^4], p_dot, q_dot, r_dot [rad^2/s^4].
    gyro_var : tuple of 3 floats
        Per-sample variance of p, q, r [rad^2/s^2].
    rotor_process_density : float
        Density of the unknown rotor (flap) accelerations [rad/s^2/sqrt(Hz)].
    fuselage_process_density : float
        Density of the unknown fuselage accelerations [ft/s^2 or rad/s^2 per sqrt(Hz)].
    measurement : str
        One of :data:`MEASUREMENTS`.
    sources : dict
        Where each number came from (for the log and the run record).
    lever_arm_ft : tuple of 3 floats
        Accelerometer point relative to the c.g. [ft], body axes (x fwd, y right, z down): the
        sensed linear accelerations are ``a_cg + omega_dot x r`` (linear rigid-body transfer).
    """

    accel_var: tuple[float, ...]
    gyro_var: tuple[float, ...]
    rotor_process_density: float
    fuselage_process_density: float
    measurement: str = "instantaneous"
    sources: dict[str, Any] | None = None
    lever_arm_ft: tuple[float, ...] = (0.0, 0.0, 0.0)


def doubling_dare(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray,
                  tol: float = 1e-13, max_iter: int = 200) -> np.ndarray:
    """Stabilising solution of the filter DARE by the structured doubling algorithm.

    ``P = A P A' - A P C' (C P C' + R)^-1 C P A' + Q``, the steady-state prediction
    covariance; quadratic convergence when the stabilising solution exists.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State transition.
    C : ndarray, shape (p, n)
        Measurement matrix.
    Q : ndarray, shape (n, n)
        Process noise covariance (symmetric, >= 0).
    R : ndarray, shape (p, p)
        Measurement noise covariance (symmetric, > 0).
    tol : float
        Relative change of the iterate at which it has converged.
    max_iter : int
        Most doubling steps.

    Returns
    -------
    ndarray, shape (n, n)
        ``P``, symmetrised.

    Raises
    ------
    EstimatorError
        If the iterate becomes non-finite (no stabilising solution) or has not converged
        in ``max_iter`` steps.
    numpy.linalg.LinAlgError
        If ``R`` or an intermediate ``I + G_k H_k`` is singular.
    """
    n = A.shape[0]
    Ak = A.T.copy()
    Gk = C.T @ np.linalg.solve(R, C)
    Hk = Q.copy()
    eye = np.eye(n)
    for _ in range(max_iter):
        W = eye + Gk @ Hk
        WiA = np.linalg.solve(W, Ak)            # W^-1 A_k
        WiG = np.linalg.solve(W, Gk)            # W^-1 G_k
        H_new = Hk + Ak.T @ Hk @ WiA
        Gk = Gk + Ak @ WiG @ Ak.T
        Ak = Ak @ WiA
        if not np.all(np.isfinite(H_new)):
            raise EstimatorError("estimator", "Riccati doubling diverged (no stabilising solution)")
        done = np.linalg.norm(H_new - Hk) <= tol * max(1.0, float(np.linalg.norm(H_new)))
        Hk = H_new
        if done:
            return 0.5 * (Hk + Hk.T)
    raise EstimatorError("estimator", f"Riccati doubling did not converge in {max_iter} iterations")


def _van_loan(F: np.ndarray, Qc: np.ndarray, T: float) -> np.ndarray:
    n = F.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -F * T
    M[:n, n:] = Qc * T
    M[n:, n:] = F.T * T
    E = scipy.linalg.expm(M)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return 0.5 * (Qd + Qd.T)


class RotorEstimator:
    """Steady-state Kalman filter of the design model's state from accelerations and gyros.

    Parameters
    ----------
    model : RotorcraftModel
        Design model (F, G).
    period_s : float
        Control period T [s], > 0.
    noise : EstimatorNoise

    Raises
    ------
    EstimatorError
        If ``period_s`` is not > 0; ``noise.measurement`` is not in :data:`MEASUREMENTS`;
        a sensor variance or a process density is not > 0 or not finite; a mode of
        ``Phi`` on or outside the unit circle is undetectable (named by its eigenvalue
        and states); the Riccati equation has no stabilising solution; or the error
        dynamics are not stable.
    KeyError
        If the model lacks a state the estimator needs (the fuselage velocities and
        rates, the rotor rates).

    Attributes
    ----------
    L : ndarray, shape (n, 9)
        Steady-state filter gain.
    P : ndarray, shape (n, n)
        Steady-state prediction error covariance (of ``x_{k-1}`` given y up to k-1).
    Ae, By, Bu : ndarray
        The folded one-step recursion.
    x_hat : ndarray, shape (n,)
        Current estimate of the model state at ``t_k``.
    spectral_radius : float
        Of ``Ae`` (< 1).
    """

    def __init__(self, model: RotorcraftModel, period_s: float, noise: EstimatorNoise):
        T = float(period_s)
        if not T > 0:
            raise EstimatorError("period_s", f"must be > 0, got {period_s!r}")
        if noise.measurement not in MEASUREMENTS:
            raise EstimatorError("estimator.measurement",
                                 f"must be one of {', '.join(MEASUREMENTS)}, got {noise.measurement!r}")
        for name, vals in (("accel", noise.accel_var), ("gyro", noise.gyro_var)):
            for i, v in enumerate(vals):
                if not (v > 0 and math.isfinite(v)):
                    raise EstimatorError(f"estimator.{name}_noise[{i}]",
                                         f"sensor noise covariance must be positive, got {v!r} "
                                         f"(source: {(noise.sources or {}).get(name, '?')})")
        for key in ("rotor_process_density", "fuselage_process_density"):
            v = getattr(noise, key)
            if not (v > 0 and math.isfinite(v)):
                raise EstimatorError(f"estimator.{key}", f"process noise must be positive, got {v!r}")
        self.model = model
        self.period_s = T
        self.noise = noise
        F, G = model.F, model.G
        n, m = model.n_states, model.n_controls
        self.n, self.m = n, m
        # Phi, Gam, I1 = int e^{Fs}, I2 = int int e^{Fr} G over one step: one block exponential.
        M = np.zeros((2 * n + m, 2 * n + m))
        M[:n, :n] = F
        M[:n, n:n + m] = G
        M[n + m:, :n] = np.eye(n)
        E = scipy.linalg.expm(M * T)
        Phi, Gam = E[:n, :n], E[:n, n:n + m]
        I1, I2 = E[n + m:, :n], E[n + m:, n:n + m]
        ia = [model.state_index(s) for s in ACCEL_STATES]
        ig = [model.state_index(s) for s in GYRO_STATES]
        Fc, Gc = F[ia], G[ia]
        if noise.measurement == "mean_over_step":
            Ca = Fc @ I1 / T
            Da = Fc @ I2 / T + Gc
        else:
            Ca = Fc @ Phi
            Da = Fc @ Gam + Gc
        x_, y_, z_ = (float(c) for c in noise.lever_arm_ft)
        lever = np.eye(6)   # omega_dot x r = (q_dot z - r_dot y, r_dot x - p_dot z, p_dot y - q_dot x)
        lever[0, 4], lever[0, 5] = z_, -y_
        lever[1, 5], lever[1, 3] = x_, -z_
        lever[2, 3], lever[2, 4] = y_, -x_
        Ca, Da = lever @ Ca, lever @ Da
        C = np.vstack([Ca, Phi[ig]])
        D = np.vstack([Da, Gam[ig]])
        R = np.diag(np.concatenate([noise.accel_var, noise.gyro_var]).astype(float))
        Qc = np.zeros((n, n))
        for s in _ROTOR_RATES:
            i = model.state_index(s)
            Qc[i, i] = noise.rotor_process_density ** 2
        for s in ACCEL_STATES:
            i = model.state_index(s)
            Qc[i, i] = noise.fuselage_process_density ** 2
        Qd = _van_loan(F, Qc, T)
        self.Phi, self.Gam, self.C, self.D, self.R, self.Qd = Phi, Gam, C, D, R, Qd
        self._check_detectable()
        P = doubling_dare(Phi, C, Qd, R)
        S = C @ P @ C.T + R
        L = np.linalg.solve(S, C @ P).T           # filter (update) gain, P C' S^-1
        self.P, self.L = P, L
        IminusLC = np.eye(n) - L @ C
        self.Ae = Phi @ IminusLC
        self.By = Phi @ L
        self.Bu = Gam - Phi @ L @ D
        rho = float(np.max(np.abs(np.linalg.eigvals(self.Ae))))
        if not rho < 1.0:
            raise EstimatorError("estimator", f"estimator error dynamics not stable "
                                              f"(spectral radius {rho:.6g})")
        self.spectral_radius = rho
        # hot path: x_hat = [Ae By Bu] [x_hat; y; u]
        self._M = np.ascontiguousarray(np.hstack([self.Ae, self.By, self.Bu]))
        self._v = np.zeros(n + C.shape[0] + m)
        self._x = self._v[:n]
        self._y = self._v[n:n + C.shape[0]]
        self._u = self._v[n + C.shape[0]:]
        self.x_hat = np.zeros(n)

    def _check_detectable(self, rtol: float = 1e-9) -> None:
        """PBH rank test of every mode of Phi on or outside the unit circle."""
        Phi, C = self.Phi, self.C
        n = Phi.shape[0]
        evals, vecs = np.linalg.eig(Phi)
        names = list(self.model.state_names)
        for i, lam in enumerate(evals):
            if abs(lam) < 1.0 - 1e-9:
                continue
            sv = np.linalg.svd(np.vstack([lam * np.eye(n) - Phi, C]), compute_uv=False)
            if sv[-1] <= rtol * max(1.0, float(np.linalg.norm(Phi, 2))):
                order = np.argsort(-np.abs(vecs[:, i]))[:3]
                raise EstimatorError("estimator", "not detectable: mode "
                                     f"{lam.real:+.6g}{lam.imag:+.6g}j (mostly "
                                     f"{', '.join(names[j] for j in order)}) is invisible to "
                                     "the accelerometers and rate gyros")

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Set the estimate to ``x0`` (zero if None).

        Parameters
        ----------
        x0 : ndarray, shape (n,), optional
            Model state [model units].
        """
        self.x_hat[:] = 0.0 if x0 is None else x0

    def step(self, accel: np.ndarray, gyro: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        """One estimator update with step k's measurements.

        Parameters
        ----------
        accel : ndarray, shape (6,)
            Sensed accelerations in ACCEL_FIELDS order [ft/s^2, rad/s^2].
        gyro : ndarray, shape (3,)
            Rate gyros p, q, r [rad/s].
        u_prev : ndarray, shape (m,)
            Input applied over the previous step [rad].

        Returns
        -------
        ndarray, shape (n,)
            ``x_hat_k``, the model-state estimate at ``t_k`` (an array reused on the next
            call).
        """
        self._x[:] = self.x_hat
        self._y[:6] = accel
        self._y[6:] = gyro
        self._u[:] = u_prev
        np.dot(self._M, self._v, out=self.x_hat)
        return self.x_hat
