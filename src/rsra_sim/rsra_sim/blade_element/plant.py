"""BladeElementPlant: the nonlinear blade-element RSRA behind the :class:`rsra_sim.plant.Plant`
interface (the paper's GENHEL role).

The swashplate input ``u`` of :meth:`step` is the increment about the trim controls (as for
the linear perturbation plant); the plant adds its trim. Its :attr:`state` is the paper's 14
model states in the model file's order: fuselage perturbations from trim (u, w, theta, q, v,
phi, p, r) and beta_0, beta_1c, beta_1s and their rates formed from the N blades through the
MBC transform (minus their trim means). Integration: ``substeps`` RK4 sub-steps per step with
``u`` held; the truth channel has M >= 8 samples per step (:func:`truth_points_of`), each the
mean of the acceleration at the ends of its dt/M interval: the exact derivatives at the
sub-step ends, and between them the derivative of the cubic Hermite through the sub-step's end
velocities and derivatives (:func:`.kernel.truth_samples`; docs/notes/speed.md).
"""
from __future__ import annotations

import numpy as np

from rsra_common.config import ConfigError
from rsra_common.interfaces import MODEL_STATES  # the hover model's states (re-exported)
from rsra_common.mbc import mbc_names
from rsra_common.model import RotorcraftModel

from ..plant import Plant
from . import kernel as K
from .params import BladeElementParams
from .trim import TrimResult, trim

__all__ = ["BladeElementPlant", "MODEL_STATES", "truth_points_of", "MIN_TRUTH_POINTS"]

#: Truth samples per step at least (TruthAccel ``points``: M >= 8, as the linear plant's).
MIN_TRUTH_POINTS = 8


def truth_points_of(substeps: int) -> int:
    """M truth samples per step for ``substeps`` RK4 sub-steps: the smallest multiple of
    substeps that is at least :data:`MIN_TRUTH_POINTS`.

    Parameters
    ----------
    substeps : int
        RK4 sub-steps per plant step (>= 1; 0 raises ZeroDivisionError).

    Returns
    -------
    int
    """
    n = int(substeps)
    return n * -(-MIN_TRUTH_POINTS // n)


class BladeElementPlant(Plant):
    """Nonlinear blade-element plant.

    Parameters
    ----------
    params : BladeElementParams
    model : RotorcraftModel
        Supplies the state names (must be the 14 paper states) and n_blades check.
    dt : float
        Step [s].
    trim_result : TrimResult, optional
        Computed at ``params.trim_speed_kt`` when not given.
    initial_offset : dict, optional
        Model state -> value added to the trimmed initial state (fuselage states only).
    azimuth0_rad : float
        Blade-1 azimuth at t = 0.
    """

    def __init__(self, params: BladeElementParams, model: RotorcraftModel,
                 dt: float = 1.0 / 500.0, trim_result: TrimResult | None = None,
                 initial_offset: dict | None = None, azimuth0_rad: float = 0.0):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        if tuple(model.state_names) != MODEL_STATES:
            raise ValueError(f"the model's states must be {MODEL_STATES}")
        self.params = params
        self.model = model
        self.dt = float(dt)
        self.n_blades = N = params.n_blades
        if N != model.n_blades:
            raise ValueError(f"blade_element rotor.n_blades = {N} but the model has "
                             f"{model.n_blades} blades")
        self.omega = float(params.omega)
        self.state_names = model.state_names
        self.mbc_names = mbc_names(N)
        self.psi0 = float(azimuth0_rad)
        self.P, self.seg, self.harm = K.pack(params, mode=K.MODE_FREE, psi0=self.psi0)
        self.trim_result = trim_result or trim(params, params.trim_speed_kt, psi0=self.psi0)
        tr = self.trim_result
        self.u_trim = np.asarray(tr.controls, float).copy()
        self.ny = K.state_size(params)
        self._kern = K.kernels_of(self.P)     # rigid or elastic kernels
        self.nsub = params.substeps
        self.h = self.dt / self.nsub
        self.truth_points = truth_points_of(self.nsub)
        self._W = np.zeros(K.scratch_size_of(params))
        self._aux = np.zeros(K.NAUX)
        self._samples = np.zeros((self.nsub, self.ny))
        self._knots = np.zeros((self.nsub, 6))
        self._truth = np.zeros((self.truth_points, 6))
        self._dy_end = np.zeros(self.ny)
        self._dy = np.zeros(self.ny)
        self._uc = np.zeros(4)
        self._bdd = np.zeros(1)
        # trim references of the model states
        self._ref = np.zeros(14)
        self._ref[[0, 1, 4]] = tr.body_velocity[[0, 2, 1]]
        self._ref[2] = tr.theta
        self._ref[5] = tr.phi
        self._ref[8:11] = tr.mbc_mean[:3]
        self._mbc_ref = tr.mbc_mean.copy()
        y0 = tr.y0.copy()
        kmap = {"u": 0, "v": 1, "w": 2, "p": 3, "q": 4, "r": 5, "phi": 6, "theta": 7}
        for name, value in (initial_offset or {}).items():
            if name not in kmap:
                raise ConfigError(f"initial_state.offset.{name}", "only fuselage states can "
                                  "be offset on the blade-element plant (it starts on its trim)")
            y0[kmap[name]] += float(value)
        self._y0 = y0
        self._y = np.zeros(self.ny)
        self._y_prev = np.zeros(self.ny)
        self._mbc_now, self._rate_now = np.zeros(N), np.zeros(N)
        self._s1, self._s2, self._s3 = np.zeros(N), np.zeros(N), np.zeros(N)
        self._x = np.zeros(14)
        self._acc = np.zeros(14)
        self._mean = np.zeros(6)
        self.reset()

    # -- pure functions for identification / linearisation ----------------------------------
    def derivative(self, y: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        """Full-state derivative ``y' = f(y, u, t)``, u = absolute controls (4,) [rad].

        Parameters
        ----------
        y : ndarray (ny,)
            Kernel state (:attr:`full_state` layout).
        u : ndarray (4,)
            Absolute controls [rad] (not increments on trim).
        t : float
            Time [s]; the azimuth is ``psi0 + omega t``.

        Returns
        -------
        ndarray (ny,)
            A new array.
        """
        dy = np.zeros(self.ny)
        self._kern.derivative(float(t), np.asarray(y, float), np.asarray(u, float), self.P, self.seg,
                     self.harm, self._bdd, dy, np.zeros(K.NAUX), np.zeros_like(self._W))
        return dy

    def model_state(self, y: np.ndarray, t: float, dy: np.ndarray | None = None,
                    out: np.ndarray | None = None) -> np.ndarray:
        """The 14 paper states of full state y at time t (perturbations from trim).

        Parameters
        ----------
        y : ndarray (ny,)
            Kernel state.
        t : float
            Time [s] (sets the azimuth of the MBC transform).
        dy : ndarray (ny,), optional
            The full-state derivative at y: then the model-state derivative is returned.
        out : ndarray (14,), optional
            Filled and returned (default: a new array).

        Returns
        -------
        ndarray (14,)
        """
        N = self.n_blades
        x = np.empty(14) if out is None else out
        s1, s2, s3 = np.empty(N), np.empty(N), np.empty(N)
        use = dy is not None
        K.model_states(self.psi0 + self.omega * t, np.asarray(y, float),
                       np.asarray(dy if use else y, float), use, N, self.omega, self._ref,
                       self._mbc_ref, x, s1, s2, s3)
        return x

    # -- Plant interface -------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Back to the trimmed initial state at step 0.

        Parameters
        ----------
        seed : int, optional
            Unused (the plant is deterministic).
        """
        self._y[:] = self._y0
        self._k = 0
        self._acc[:] = 0.0
        self._mean[:] = 0.0
        self._samples[:] = 0.0
        self._truth[:] = 0.0
        self._update()

    def _update(self):
        K.model_states(self.azimuth, self._y, self._y, False, self.n_blades, self.omega,
                       self._ref, self._mbc_ref, self._x, self._mbc_now, self._rate_now, self._s3)

    def step(self, u: np.ndarray, evaluate_accelerations: bool = True) -> None:
        """Advance one step ``dt`` (``substeps`` RK4 sub-steps) with ``u_trim + u`` held.

        Parameters
        ----------
        u : ndarray (4,)
            Control increments on trim [rad].
        evaluate_accelerations : bool
            Also evaluate :attr:`accelerations` (at the step's start).
        """
        uc = self._uc
        uc[:] = self.u_trim
        uc += u
        self._kern.plant_step(self._k * self.dt, self.dt, self.azimuth, self._y, self._y_prev, uc,
                     self.nsub, self.P, self.seg, self.harm, self._samples, self._aux, self._W,
                     self._mean, evaluate_accelerations, self._acc, self._x, self._mbc_now,
                     self._rate_now, self._ref, self._mbc_ref, self._s1, self._s2, self._s3,
                     self._knots, (self._k + 1) * self.dt, self._dy_end, self._truth)
        self._k += 1

    def state_derivative(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Model-state derivative (14,) now, under ``u_trim + u``.

        Parameters
        ----------
        u : ndarray (4,)
            Control increments on trim [rad].
        out : ndarray (14,), optional
            Filled and returned (default: a new array).

        Returns
        -------
        ndarray (14,)
        """
        uc = self._uc
        uc[:] = self.u_trim
        uc += u
        x = np.empty(14) if out is None else out
        self._kern.state_derivative(self._k * self.dt, self.azimuth, self._y, uc, self.P, self.seg,
                           self.harm, self._bdd, self._dy, self._aux, self._W, self._ref,
                           self._mbc_ref, x, self._s1, self._s2, self._s3)
        return x

    @property
    def state(self) -> np.ndarray:
        """The 14 model states now (perturbations from trim; a buffer)."""
        return self._x

    @property
    def full_state(self) -> np.ndarray:
        """Kernel state (view): u..r, phi, theta, psi, blades, blade rates, inflow."""
        return self._y

    @property
    def accelerations(self) -> np.ndarray:
        """(14,) model-state derivative at the start of the last step (if evaluated)."""
        return self._acc

    @property
    def yaw(self) -> float:
        """Heading psi [rad]."""
        return float(self._y[8])

    @property
    def step_index(self) -> int:
        """Steps taken since reset."""
        return self._k

    @property
    def azimuth(self) -> float:
        """Blade-1 azimuth ``psi0 + omega k dt`` [rad] (not wrapped)."""
        return self.psi0 + self.omega * self._k * self.dt

    def rotor_mbc(self, out_mbc: np.ndarray | None = None,
                  out_rate: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """All N MBC coordinates (minus their trim means) and rates, from the blades.

        Parameters
        ----------
        out_mbc, out_rate : ndarray (N,), optional
            Filled and returned (default: new arrays).

        Returns
        -------
        mbc : ndarray (N,)
            [rad], :attr:`mbc_names` order.
        rate : ndarray (N,)
            [rad/s].
        """
        N = self.n_blades
        mbc = np.empty(N) if out_mbc is None else out_mbc
        rate = np.empty(N) if out_rate is None else out_rate
        mbc[:] = self._mbc_now
        rate[:] = self._rate_now
        return mbc, rate

    # -- truth API (see COMMON.md): the step just taken -------------------------------------
    @property
    def truth_accel(self) -> np.ndarray:
        """(M, 6) u_dot, v_dot, w_dot [ft/s^2], p_dot, q_dot, r_dot [rad/s^2] at the c.g. at
        the midpoints t_k + (j + 1/2) dt/M of M equal parts of the step
        (:func:`truth_points_of`, :func:`.kernel.truth_samples`)."""
        return self._truth

    @property
    def mean_accel(self) -> np.ndarray:
        """(6,) exact mean over the last step (velocity change / dt)."""
        return self._mean

    @property
    def body_velocity(self) -> np.ndarray:
        """(6,) u, v, w [ft/s], p, q, r [rad/s] now."""
        return self._y[:6]

    @property
    def blade_flap(self) -> np.ndarray:
        """Blade flap angles [rad] and rates [rad/s] (views)."""
        return self._y[9:9 + self.n_blades]

    @property
    def blade_flap_rate(self) -> np.ndarray:
        """Blade flap rates [rad/s] (view)."""
        return self._y[9 + self.n_blades:9 + 2 * self.n_blades]

    @property
    def n_elastic(self) -> int:
        """Elastic modes per blade (flap, then lag); 0 for rigid blades."""
        return K.n_elastic(self.params)

    def elastic_mbc(self) -> tuple[np.ndarray, np.ndarray]:
        """Multiblade coordinates of the elastic modal coordinates now: (E, N) coordinates
        [ft of tip deflection] and (E, N) rates [ft/s], mode c (flap modes, then lag) in row
        c, columns in :attr:`mbc_names` order (``m = L^-1 q``, ``m' = L^-1 (q' - Omega L' m)``);
        (0, N) arrays for rigid blades."""
        from rsra_common.mbc import mbc_inverse_matrix, mbc_matrix_derivative
        N, E = self.n_blades, self.n_elastic
        ie = 13 + (4 if self.params.lag_enabled else 2) * N
        q = self._y[ie:ie + E * N].reshape(E, N)
        qd = self._y[ie + E * N:ie + 2 * E * N].reshape(E, N)
        Li = mbc_inverse_matrix(N, self.azimuth)
        dL = mbc_matrix_derivative(N, self.azimuth)
        m = q @ Li.T
        return m, (qd - self.omega * m @ dL.T) @ Li.T

