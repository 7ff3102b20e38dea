"""Plant interface and the exactly discretised linear rotor/fuselage plant.

:class:`LinearPlant` integrates the paper's 14-state model ``x' = F x + G u + d(t)`` together
with the yaw angle ``psi' = r``, the higher MBC coordinates of :mod:`rsra_sim.airloads`, and the
airload exosystem ``w' = S w``. The joint system is linear time-invariant, so one matrix
exponential at construction gives the exact zero-order-hold transition over a step:

    X = [x (14); psi (1); q_h (nh); q_h' (nh); w (nw)]
    X_{k+1} = Ad X_k + Bd u_k,     [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt)

The periodic forcing is not sampled: it is part of the state, so the discretisation is exact
for it as well (only u is held).
"""
from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from rsra_common.interfaces import ROTOR_MODEL_FIELDS
from rsra_common.mbc import mbc_names
from rsra_common.model import ACCEL_CHANNELS, RotorcraftModel

from .airloads import AirloadSpec, build_exosystem, higher_mbc_dynamics, higher_mbc_names
from .plant_kernels import linear_step, warm_up

__all__ = ["Plant", "LinearPlant", "RotorPerturbation", "OmegaRamp", "perturbed_model_matrices",
           "BODY_VELOCITY_NAMES"]

#: Velocity states whose derivatives are the six accelerations (ACCEL_FIELDS order).
BODY_VELOCITY_NAMES = tuple(ACCEL_CHANNELS.values())


class Plant(abc.ABC):
    """A plant advanced in fixed steps of ``dt`` [s] with a zero-order-held input ``u`` [rad].

    A second (nonlinear blade-element) plant implements the same interface.
    """

    dt: float
    n_blades: int
    omega: float           #: plant rotor speed [rad/s]
    state_names: tuple     #: names of :attr:`state` entries

    @abc.abstractmethod
    def reset(self, seed: int | None = None) -> None:
        """Return to the initial condition at t = 0 (``seed``: for plants with randomness)."""

    @abc.abstractmethod
    def step(self, u: np.ndarray, evaluate_accelerations: bool = True) -> None:
        """Advance one step with ``u`` (m,) [rad] held over ``[t, t + dt)``.

        ``evaluate_accelerations``: also evaluate :attr:`accelerations` (``x'`` at the start of
        the step with this ``u``); False leaves them as they were.
        """

    @property
    @abc.abstractmethod
    def state(self) -> np.ndarray:
        """Model state x, shape (n,), in ``state_names`` order (a view: do not modify)."""

    @property
    @abc.abstractmethod
    def accelerations(self) -> np.ndarray:
        """State derivative ``x'`` (shape (n,)) at the start of the last step with its u."""

    @abc.abstractmethod
    def state_derivative(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``x' = F x + G u + d(t)`` (n,) at the current state and time with input ``u`` (m,) [rad].

        Written into ``out`` (n,) when given, else into a new array; returned.
        """

    # -- truth channel: the exact continuous accelerations of the step just taken ------------
    truth_points: int      #: M, samples per step of :attr:`truth_accel`

    @property
    @abc.abstractmethod
    def truth_accel(self) -> np.ndarray:
        """Body-axis c.g. accelerations u_dot, v_dot, w_dot [ft/s^2], p_dot, q_dot, r_dot
        [rad/s^2] at the midpoints ``t + (j + 1/2) dt / M`` (j = 0 .. M-1) of M equal parts of
        the step just taken, shape (M, 6).

        Midpoints, so that each sample stands for its part of the step: a harmonic fit over
        them is the midpoint rule of the continuous Fourier integral (error ~ (w dt / M)^2 / 24
        for a smooth signal, and exact for the held command's direct path, which is constant
        over the step). Samples at the part's start would see that staircase with a phase
        error of w dt / (2 M) (0.8 deg at 5/rev, 500 Hz, M = 8), enough to bias a 40-dB
        residual by several dB."""

    @property
    @abc.abstractmethod
    def mean_accel(self) -> np.ndarray:
        """Exact mean of the same accelerations over the step just taken (velocity change /
        dt), shape (6,)."""

    @property
    @abc.abstractmethod
    def body_velocity(self) -> np.ndarray:
        """u, v, w [ft/s], p, q, r [rad/s] at the c.g. now, shape (6,)."""

    @property
    @abc.abstractmethod
    def yaw(self) -> float:
        """Heading psi [rad] = integral of r."""

    @property
    @abc.abstractmethod
    def full_state(self) -> np.ndarray:
        """The plant's whole integration state (view; its layout is the plant's own)."""

    @abc.abstractmethod
    def rotor_mbc(self, out_mbc: np.ndarray | None = None,
                  out_rate: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """All N MBC coordinates [rad] and rates [rad/s], (N,) each, MBC order: ``(mbc, rate)``.

        Written into ``out_mbc`` / ``out_rate`` when given (no allocation), else new arrays.
        """

    @property
    @abc.abstractmethod
    def azimuth(self) -> float:
        """Blade-1 azimuth [rad], unwrapped."""

    @property
    @abc.abstractmethod
    def step_index(self) -> int:
        """Number of steps taken since reset; time is ``step_index * dt`` [s]."""

    @property
    def time(self) -> float:
        """Sim time ``step_index * dt`` [s]."""
        return self.step_index * self.dt


@dataclass(frozen=True)
class RotorPerturbation:
    """Documented rotor-coefficient perturbation (robustness scenarios).

    Attributes
    ----------
    F_scale : float
        Factor on the rotor acceleration rows (beta_0'', beta_1c'', beta_1s'') of F.
    G_scale : float
        Factor on the same rows of G (swashplate effectiveness on flapping).
    omega_rad_s : float or None
        Plant rotor speed [rad/s]; None = the model's (design) Omega. The airloads and the
        higher MBC coordinates always follow it; with ``kinematic_terms`` the rotor's own
        dynamics (rotor rows on rotor states of F) follow it as well (see
        :func:`perturbed_model_matrices`).
    kinematic_terms : bool
        Move the rotor-on-rotor block of F to the plant speed (the name is historical: the
        block holds the kinematic, centrifugal and the rotor's own aerodynamic terms).
    """

    F_scale: float = 1.0
    G_scale: float = 1.0
    omega_rad_s: float | None = None
    kinematic_terms: bool = True


@dataclass(frozen=True)
class OmegaRamp:
    """Linear rotor-speed ramp of the plant: from the plant's initial speed to ``final_rad_s``.

    Attributes
    ----------
    start_s, duration_s : float
        The ramp runs over ``[start_s, start_s + duration_s]`` [s]; the speed is constant
        before and after it.
    final_rad_s : float
        Rotor speed after the ramp [rad/s].
    """

    start_s: float
    duration_s: float
    final_rad_s: float

    def omega(self, t: float, omega0: float) -> float:
        """Rotor speed [rad/s] at sim time ``t`` [s] for a speed ``omega0`` [rad/s] before the ramp.

        ``omega0`` up to ``start_s``, ``final_rad_s`` from ``start_s + duration_s`` (at once for a
        duration <= 0), linear in between.
        """
        if t <= self.start_s:
            return omega0
        if self.duration_s <= 0.0 or t >= self.start_s + self.duration_s:
            return self.final_rad_s
        return omega0 + (self.final_rad_s - omega0) * (t - self.start_s) / self.duration_s


def perturbed_model_matrices(model: RotorcraftModel, pert: RotorPerturbation):
    """F, G of the plant after a :class:`RotorPerturbation`.

    Parameters
    ----------
    model : RotorcraftModel
        With the states beta_0, beta_1c, beta_1s and their ``_dot``.
    pert : RotorPerturbation

    Returns
    -------
    F : ndarray, shape (n, n)
    G : ndarray, shape (n, m)
        New arrays; ``model`` is not modified.

    Raises
    ------
    KeyError
        If the model lacks one of the six rotor states.

    Notes
    -----
    The rotor rows are scaled first (``F_scale``, ``G_scale``). Then, for a plant speed
    ``W' = s W`` with ``kinematic_terms``, the rotor acceleration rows on the rotor states
    move to ``W'``: through the blade equation and the MBC transform
    (:func:`rsra_common.rotor_params.blade_flap_mbc`) each entry of that block is a fixed
    number times ``W^2`` (angle columns) or ``W`` (rate columns) at fixed gamma, nu and
    collective, so the angle columns are scaled by ``s^2`` and the rate columns by ``s``;
    the fitted values stay the design-speed ones. The rotor rows' fuselage columns, the
    fuselage rows and G stay as printed (a first-order approximation; derivation and
    table in ``src/rsra_sim/PHYSICS.md``, "Rotor-speed scenarios").
    """
    F = model.F.copy()
    G = model.G.copy()
    idx = [model.state_index(s) for s in ROTOR_MODEL_FIELDS]
    dd = [model.state_index(s + "_dot") for s in ROTOR_MODEL_FIELDS]
    F[dd] *= pert.F_scale
    G[dd] *= pert.G_scale
    W = model.omega
    Wp = W if pert.omega_rad_s is None else pert.omega_rad_s
    if pert.kinematic_terms and Wp != W:
        s = Wp / W
        F[np.ix_(dd, idx)] *= s * s
        F[np.ix_(dd, dd)] *= s
    return F, G


class LinearPlant(Plant):
    """Exact ZOH discretisation of the linear model + airloads + higher MBC + yaw.

    The methods and properties keep the contracts of :class:`Plant`.

    Parameters
    ----------
    model : RotorcraftModel
        14-state model (names beta_0, beta_1c, beta_1s [, _dot] required).
    airloads : AirloadSpec
    dt : float
        Step [s], > 0; default 1/500.
    perturbation : RotorPerturbation, optional
    initial_state : {'rest', 'forced_steady_state'}
        'forced_steady_state' starts on the periodic response of the bare (open-loop)
        plant to the airloads (no start-up transient of the lightly damped rotor).
    initial_offset : dict, optional
        Added to the initial model state, name -> value (e.g. ``{'phi': 0.02}`` [rad]).
    truth_points : int
        M >= 1 samples per step of the truth accelerations (each exact, at
        ``t + (j + 1/2) dt/M`` with the held input).
    omega_ramp : OmegaRamp, optional
        Time-varying rotor speed: each step is discretised at the speed of its midpoint
        (exact phase for a linear ramp), the airload amplitudes stay those of the initial
        speed (documented approximation, PHYSICS.md).

    Raises
    ------
    ValueError
        If ``dt`` is not > 0, N < 3 blades, ``truth_points`` < 1, or ``initial_state`` is
        not one of the two modes.
    KeyError
        If the model lacks a state the plant needs or ``initial_offset`` names an unknown one.

    Attributes
    ----------
    A, B : ndarray
        Continuous joint system, shapes (nX, nX), (nX, m).
    Ad, Bd : ndarray
        Its exact ZOH discretisation.
    """

    _T: np.ndarray   # truth map on [X; u], (truth_points * 6, nX + m); built by _build

    def __init__(self, model: RotorcraftModel, airloads: AirloadSpec, dt: float = 1.0 / 500.0,
                 perturbation: RotorPerturbation | None = None, initial_state: str = "rest",
                 initial_offset: dict | None = None, truth_points: int = 8,
                 omega_ramp: OmegaRamp | None = None):
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        self.model = model
        self.dt = float(dt)
        self.n_blades = model.n_blades
        if self.n_blades < 3:
            raise ValueError("the 14-state model has 1c/1s coordinates: needs N >= 3 blades")
        self.perturbation = perturbation or RotorPerturbation()
        self.omega = float(self.perturbation.omega_rad_s or model.omega)
        self.airloads = airloads
        self.state_names = model.state_names
        n, m = model.n_states, model.n_controls
        self.omega_ramp = omega_ramp
        self._omega0 = self.omega
        self.exo = build_exosystem(airloads, self.n_blades, self.omega)
        self._S0 = self.exo.S.copy()
        nh = len(higher_mbc_names(self.n_blades))
        nw = self.exo.n_exo
        self._n, self._nh, self._nw, self._m = n, nh, nw, m
        self.i_psi = n
        self.i_qh = n + 1
        self.i_w = n + 1 + 2 * nh
        nX = self.i_w + nw
        if int(truth_points) < 1:
            raise ValueError(f"truth_points must be >= 1, got {truth_points!r}")
        self.truth_points = int(truth_points)
        warm_up()
        vel = [model.state_index(s) for s in BODY_VELOCITY_NAMES]
        self._vel_idx = np.array(vel)
        self._nX = nX
        self._build(self.omega)
        E = self._E
        # hot path: z = [X; u]; X_{k+1} = [Ad Bd] z; x' = [A B][:n] z
        self._Md = np.ascontiguousarray(E[:nX, :])
        self._Mc = np.ascontiguousarray(np.hstack([self.A[:n], self.B[:n]]))
        M = self.truth_points
        self._truth = np.zeros((M, 6))
        self._truth_flat = self._truth.reshape(M * 6)
        self._v0 = np.zeros(6)
        self._mean = np.zeros(6)
        self._vel = np.zeros(6)
        self._z = np.zeros(nX + m)
        self._X = self._z[:nX]
        self._u = self._z[nX:]
        self._tmp = np.empty(nX)
        self._acc = np.zeros(n)
        self._k = 0
        self._X0 = self._initial(initial_state, initial_offset or {})
        self.mbc_names = mbc_names(self.n_blades)
        i_rot = [model.state_index(s) for s in ROTOR_MODEL_FIELDS]
        i_rate = [model.state_index(s + "_dot") for s in ROTOR_MODEL_FIELDS]
        # one take per vector: the MBC coordinates and their rates in X
        self._mbc_take = np.concatenate([i_rot, np.arange(self.i_qh, self.i_qh + nh)])
        self._mbc_rate_take = np.concatenate([i_rate, np.arange(self.i_qh + nh, self.i_w)])
        self.reset()

    def _build(self, omega: float) -> None:
        """Joint A, B at rotor speed ``omega`` [rad/s] and their exact ZOH discretisation."""
        model, n, m, nh, nX = self.model, self._n, self._m, self._nh, self._nX
        pert = RotorPerturbation(self.perturbation.F_scale, self.perturbation.G_scale, omega,
                                 self.perturbation.kinematic_terms)
        self.F, self.G = perturbed_model_matrices(model, pert)
        A = np.zeros((nX, nX))
        B = np.zeros((nX, m))
        A[:n, :n] = self.F
        B[:n] = self.G
        A[n, model.state_index("r")] = 1.0
        # The blade's c (~W) and k (~W^2) are given at the design speed; like the model's rotor
        # block they follow the plant speed when kinematic_terms is on.
        sc = omega / model.omega if self.perturbation.kinematic_terms else 1.0
        A[self.i_qh:self.i_w, self.i_qh:self.i_w] = higher_mbc_dynamics(
            self.n_blades, omega, self.airloads.flap_damping * sc,
            self.airloads.flap_stiffness * sc * sc)
        rows = [model.state_index(s + "_dot") for s in ROTOR_MODEL_FIELDS]
        A[rows, self.i_w:] = self.exo.C_mbc[:3]
        A[model.state_index("w"), self.i_w:] += self.exo.C_w_dot
        A[self.i_qh + nh:self.i_w, self.i_w:] = self.exo.C_mbc[3:]
        # the exosystem's frequencies are multiples of the speed; its output map is per azimuth
        A[self.i_w:, self.i_w:] = self._S0 * (omega / self._omega0)
        self.A, self.B = A, B
        M = np.zeros((nX + m, nX + m))
        M[:nX, :nX] = A * self.dt
        M[:nX, nX:] = B * self.dt
        E = scipy.linalg.expm(M)
        self._E = E
        self.Ad, self.Bd = E[:nX, :nX].copy(), E[:nX, nX:].copy()
        # truth: a_j = C_a (Phi(tau_j) X + Gamma(tau_j) u) + D_a u, tau_j = (j + 1/2) dt / M
        Mt = self.truth_points
        Ca = np.hstack([A[self._vel_idx], B[self._vel_idx]])      # (6, nX + m) on [X; u]
        T = np.zeros((Mt, 6, nX + m))
        for j in range(Mt):
            T[j] = Ca @ scipy.linalg.expm(M * ((j + 0.5) / Mt))
        if hasattr(self, "_T"):
            self._T[:] = T.reshape(Mt * 6, nX + m)
        else:
            self._T = np.ascontiguousarray(T.reshape(Mt * 6, nX + m))
        if hasattr(self, "_Md"):
            self._Md[:] = E[:nX, :]
            self._Mc[:] = np.hstack([A[:n], B[:n]])

    def _initial(self, mode: str, offset: dict) -> np.ndarray:
        X0 = np.zeros(self._X.shape[0])
        X0[self.i_w:] = self.exo.w0
        if mode == "forced_steady_state":
            # Pi S = A_x Pi + A_xw  ->  periodic response x = Pi w of the bare plant (u = 0);
            # the yaw integrator is excluded (0 eigenvalue) and starts at 0.
            keep = [i for i in range(self.i_w) if i != self.i_psi]
            Ax = self.A[np.ix_(keep, keep)]
            Axw = self.A[np.ix_(keep, range(self.i_w, X0.size))]
            Pi = scipy.linalg.solve_sylvester(Ax, -self.exo.S, -Axw)
            X0[keep] = Pi @ self.exo.w0
        elif mode != "rest":
            raise ValueError(f"initial_state must be 'rest' or 'forced_steady_state', got {mode!r}")
        for name, value in offset.items():
            X0[self.model.state_index(name)] += float(value)
        return X0

    # -- Plant interface -------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self._X[:] = self._X0
        self._u[:] = 0.0
        self._acc[:] = 0.0
        self._truth[:] = 0.0
        self._mean[:] = 0.0
        self._k = 0
        self._psi = self.airloads.azimuth0_rad
        if self.omega_ramp is not None and self.omega != self._omega0:
            self.omega = self._omega0
            self._build(self._omega0)
        self._built_omega = self.omega

    def _advance_speed(self, ramp: OmegaRamp) -> None:
        # Ramp: discretise this step at its midpoint speed; omega becomes the speed at t_k+1.
        t = self._k * self.dt
        om = ramp.omega(t + 0.5 * self.dt, self._omega0)
        if om != self._built_omega:
            self._build(om)
            self._built_omega = om
        self._psi += om * self.dt
        self.omega = ramp.omega(t + self.dt, self._omega0)

    def step(self, u: np.ndarray, evaluate_accelerations: bool = True) -> None:
        ramp = self.omega_ramp
        if ramp is not None:
            self._advance_speed(ramp)
        self._u[:] = u
        if evaluate_accelerations:
            np.dot(self._Mc, self._z, out=self._acc)
        linear_step(self._Md, self._T, self._z, self._nX, self._vel_idx, 1.0 / self.dt,
                    self._truth_flat, self._v0, self._tmp, self._mean)
        self._k += 1

    @property
    def truth_accel(self) -> np.ndarray:
        return self._truth

    @property
    def mean_accel(self) -> np.ndarray:
        return self._mean

    @property
    def body_velocity(self) -> np.ndarray:
        return self._X.take(self._vel_idx, out=self._vel)

    def state_derivative(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        self._u[:] = u
        if out is None:
            out = np.empty(self._n)
        np.dot(self._Mc, self._z, out=out)
        return out

    @property
    def state(self) -> np.ndarray:
        return self._X[:self._n]

    @property
    def full_state(self) -> np.ndarray:
        """Joint state ``X = [x; psi; q_h; q_h'; w]``, shape (nX,) (a view)."""
        return self._X

    @property
    def accelerations(self) -> np.ndarray:
        return self._acc

    @property
    def yaw(self) -> float:
        return float(self._X[self.i_psi])

    @property
    def step_index(self) -> int:
        return self._k

    @property
    def azimuth(self) -> float:
        if self.omega_ramp is None:   # the exact product (keeps runs without a ramp bit-identical)
            return self.airloads.azimuth0_rad + self.omega * self._k * self.dt
        return self._psi

    def rotor_mbc(self, out_mbc: np.ndarray | None = None,
                  out_rate: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        N = self.n_blades
        mbc = np.empty(N) if out_mbc is None else out_mbc
        rate = np.empty(N) if out_rate is None else out_rate
        self._X.take(self._mbc_take, out=mbc)
        self._X.take(self._mbc_rate_take, out=rate)
        return mbc, rate

    def forcing(self) -> np.ndarray:
        """Airload forcing ``d(t)`` on the model rows at the current time, shape (n,)."""
        return self.A[:self._n, self.i_w:] @ self._X[self.i_w:]
