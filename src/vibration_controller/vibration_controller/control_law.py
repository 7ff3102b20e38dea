"""Discrete N/rev filters and the constant-gain vibration control law (pure numpy).

Per control period ``T`` the controller receives the fuselage accelerations
measured at ``t_k``, the rotor multiblade states and (for ``full_state``) the
fuselage state, updates its filters and outputs ``u_k = -K_mode x_aug,k``.

Filter discretization
---------------------
Each continuous filter ``z' = L z + D a`` (``L = [[0, 1], [-w^2, -2 zeta w]]``,
``D = [0, g]``) is integrated with the trapezoidal rule (the bilinear
transform) with its step prewarped to ``h = 2 tan(w T / 2) / w``::

    z_k = Phi z_{k-1} + Gamma (a_{k-1} + a_k)
    Phi = (I - h L/2)^-1 (I + h L/2),  Gamma = (I - h L/2)^-1 D h/2

Prewarping maps ``s = j w`` exactly onto ``z = exp(j w T)``: an undamped
filter keeps its poles exactly at the tuned ``5 Omega`` (on the unit circle),
so a sampled disturbance at exactly that frequency is rejected completely
(internal model), and the discrete frequency response equals the continuous
one at ``5 Omega`` itself. Away from it the response is that of the continuous
filter at the warped frequency ``(2/h) tan(omega T/2)``; see
:func:`filter_response_error`. Because ``z_k`` uses ``a_k`` (the trapezoid's
current sample) the filters add no sample of delay, unlike a ZOH discretization.

The hot path (:meth:`ControlLaw.step`) allocates nothing: it works on
preallocated arrays with ``out=`` arguments.
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common.feedback import CONTROLLER_MODES, FEEDBACK_MODES
from rsra_common.interfaces import ACCEL_FIELDS

from .gains import Gains
from .kernels import filter_step, law_output

__all__ = ["FilterBank", "AzimuthFilterBank", "ControlLaw", "MODES", "mode_mask",
           "filter_response_error", "FILTER_DOMAINS", "azimuth_filter_matrices", "phase_compensate"]

#: Independent variable of the N/rev filters.
FILTER_DOMAINS = ("time", "azimuth")

#: Feedback modes the controller runs: which state groups it feeds back
#: (from the one table, :data:`rsra_common.feedback.FEEDBACK_MODES`).
MODES = {m: FEEDBACK_MODES[m] for m in CONTROLLER_MODES}


def _discrete_filter(w: float, zeta: float, g: float, T: float) -> tuple[np.ndarray, np.ndarray]:
    h = 2.0 * math.tan(w * T / 2.0) / w
    L = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
    D = np.array([0.0, g])
    M = np.eye(2) - 0.5 * h * L
    Phi = np.linalg.solve(M, np.eye(2) + 0.5 * h * L)
    Gamma = np.linalg.solve(M, 0.5 * h * D)
    return Phi, Gamma


def filter_response_error(w: float, zeta: float, T: float, omegas: np.ndarray) -> np.ndarray:
    """Complex ratio of the discrete to the continuous filter response ``a -> z2``.

    1 means no gain or phase error. At ``omegas == w`` the ratio is exactly 1 in exact
    arithmetic (prewarping); for an undamped filter it is computed there from the limit.

    Parameters
    ----------
    w : float
        Filter tuning [rad/s], > 0.
    zeta : float
        Damping ratio of the filter.
    T : float
        Control period [s], > 0 (``w T < pi``).
    omegas : array_like
        Frequencies to evaluate [rad/s] (a scalar is taken as one frequency).

    Returns
    -------
    ndarray, complex, shape (len(omegas),)

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``exp(j omega T)`` is a pole of the discrete filter for a given frequency
        other than ``w`` itself.
    """
    Phi, Gamma = _discrete_filter(w, zeta, 1.0, T)
    out = []
    for om in np.atleast_1d(omegas):
        if math.isclose(om, w) and zeta == 0.0:
            om = w * (1 + 1e-7)  # both responses are infinite at w; take the limit
        zk = np.exp(1j * om * T)
        # z(zk) = (zk I - Phi)^-1 Gamma (zk + 1) a
        zd = np.linalg.solve(zk * np.eye(2) - Phi, Gamma * (zk + 1.0))[1]
        s = 1j * om
        zc = s / (s * s + 2 * zeta * w * s + w * w)
        out.append(zd / zc)
    return np.array(out)


class FilterBank:
    """All N/rev filters of a gains set in the time domain, stepped together.

    Parameters
    ----------
    gains : Gains
        Its ``filters`` give each filter's channel, tuning [rad/s], damping and input gain.
    period_s : float
        Control period T [s]; the filters are discretised at it (prewarped trapezoid).

    Attributes
    ----------
    z : ndarray, shape (2 nf,)
        Filter states ``(z1, z2)`` per filter, in ``gains.filters`` order.
    primed : bool
        False until the first sample after construction or :meth:`reset`.
    """

    def __init__(self, gains: Gains, period_s: float):
        nf = len(gains.filters)
        self._src = np.array([ACCEL_FIELDS.index(f.channel) for f in gains.filters], dtype=int)
        self.Phi = np.zeros((2 * nf, 2 * nf))
        self.Gamma = np.zeros((2 * nf, nf))
        for i, f in enumerate(gains.filters):
            Phi, Gamma = _discrete_filter(f.omega_rad_s, f.damping, f.input_gain, period_s)
            self.Phi[2 * i:2 * i + 2, 2 * i:2 * i + 2] = Phi
            self.Gamma[2 * i:2 * i + 2, i] = Gamma
        self.z = np.zeros(2 * nf)
        self._a_prev = np.zeros(nf)
        self._tmp = np.zeros(2 * nf)
        self.primed = False

    def reset(self) -> None:
        """Zero the filter states; the next sample starts the trapezoid afresh."""
        self.z[:] = 0.0
        self.primed = False

    def step(self, accel: np.ndarray, dpsi: float | None = None) -> np.ndarray:
        """Advance the filters one control period.

        The first sample after a reset starts at rest with ``a_{-1} = a_0`` (the trapezoid of
        a signal switched on at ``t_0``).

        Parameters
        ----------
        accel : ndarray, shape (6,)
            Measured accelerations in :data:`ACCEL_FIELDS` order [ft/s^2, rad/s^2].
        dpsi : float, optional
            Not used: the time-domain filters are discretised at the fixed period (the
            parameter keeps one call for both banks).

        Returns
        -------
        ndarray, shape (2 nf,)
            The filter states :attr:`z` (the same array, updated in place).
        """
        if not self.primed:
            # First sample after a reset: the filter starts at rest with a_{-1} = a_0,
            # which is the trapezoid of a signal switched on at t_0.
            np.take(accel, self._src, out=self._a_prev)
            self.primed = True
        filter_step(accel, self._src, self._a_prev, self.Phi, self.Gamma, self.z, self._tmp)
        return self.z


def azimuth_filter_matrices(harmonic: float, zeta: float, g: float, omega0: float,
                            dpsi: float) -> tuple[float, float, float, float, float, float]:
    """Trapezoidal (prewarped) step of one azimuth-domain filter over ``dpsi``.

    The filter is the time filter of the design rewritten with blade azimuth ``psi`` as the
    independent variable, its states scaled so that at the design speed ``omega0`` they
    are exactly the design's ``z1``, ``z2 = dz1/dt``::

        dz1/dpsi = z2 / omega0
        dz2/dpsi = -h^2 omega0 z1 - 2 zeta h z2 + (g / omega0) a

    (frequency ``h`` rad/rad = h/rev). The step is prewarped at ``h``, so the poles of an
    undamped filter lie exactly at ``exp(+-i h dpsi)`` whatever the rotor speed. Closed form
    of ``Phi = (I - q L)^-1 (I + q L)``, ``Gamma = (I - q L)^-1 D q`` with
    ``q = tan(h dpsi/2)/h``.

    Parameters
    ----------
    harmonic : float
        Filter tuning ``h`` [per rev], > 0.
    zeta : float
        Damping ratio.
    g : float
        Input gain of the filter.
    omega0 : float
        Design rotor speed [rad/s], > 0.
    dpsi : float
        Azimuth increment of the step [rad], > 0 with ``h dpsi < pi``.

    Returns
    -------
    tuple of 6 float
        ``(p11, p12, p21, p22, g1, g2)``: ``z_k = Phi z_{k-1} + Gamma (a_{k-1} + a_k)``.

    Raises
    ------
    ZeroDivisionError
        If ``harmonic`` or ``omega0`` is 0. Nothing else is validated.
    """
    q = math.tan(0.5 * harmonic * dpsi) / harmonic
    b = 1.0 / omega0
    c = -harmonic * harmonic * omega0
    e = -2.0 * zeta * harmonic
    qqbc = q * q * b * c
    inv = 1.0 / ((1.0 - q * e) - qqbc)
    gq = g / omega0 * q * inv
    return ((1.0 - q * e + qqbc) * inv, 2.0 * q * b * inv, 2.0 * q * c * inv,
            (1.0 + q * e + qqbc) * inv, gq * q * b, gq)


class AzimuthFilterBank:
    """The N/rev filters in the azimuth domain, discretised every step with the measured ``dpsi``.

    Same states, input and interface as :class:`FilterBank` plus :meth:`step` taking the
    azimuth increment. At ``dpsi = omega0 T`` it equals the time-domain bank (same
    prewarped trapezoid); at another rotor speed its poles follow the rotor. Plain Python
    floats: a few 2x2 filters per step are cheaper than numpy calls.

    Parameters
    ----------
    gains : Gains
        Its ``filters`` (channel, harmonic, damping, input gain) and ``omega_rad_s``
        (the design speed ``omega0`` [rad/s]).
    """

    def __init__(self, gains: Gains):
        self._src = [ACCEL_FIELDS.index(f.channel) for f in gains.filters]
        self._spec = [(f.harmonic, f.damping, f.input_gain) for f in gains.filters]
        self.omega0 = float(gains.omega_rad_s)
        nf = len(gains.filters)
        self.z = np.zeros(2 * nf)
        self._zl = [0.0] * (2 * nf)
        self._a_prev = [0.0] * nf
        self._cache_dpsi: float | None = None
        self._mats: list[tuple[float, ...]] = [()] * nf   # filled by the first matrices()
        self.primed = False

    def reset(self) -> None:
        """Zero the filter states; the next sample starts the trapezoid afresh."""
        self.z[:] = 0.0
        self._zl = [0.0] * len(self._zl)
        self.primed = False

    def matrices(self, dpsi: float) -> list[tuple[float, ...]]:
        """Per filter ``(p11, p12, p21, p22, g1, g2)`` for the step ``dpsi`` (cached).

        Parameters
        ----------
        dpsi : float
            Azimuth increment [rad]; the matrices are recomputed only when it changes.

        Returns
        -------
        list of tuple of 6 float
            One per filter, in ``gains.filters`` order (see :func:`azimuth_filter_matrices`);
            the list is reused by the next call.
        """
        if dpsi != self._cache_dpsi:
            memo = {}
            for i, sp in enumerate(self._spec):
                if sp not in memo:
                    memo[sp] = azimuth_filter_matrices(sp[0], sp[1], sp[2], self.omega0, dpsi)
                self._mats[i] = memo[sp]
            self._cache_dpsi = dpsi
        return self._mats

    def step(self, accel: np.ndarray, dpsi: float | None = None) -> np.ndarray:
        """Advance the filters over the azimuth increment ``dpsi``.

        Parameters
        ----------
        accel : ndarray, shape (6,)
            Measured accelerations in :data:`ACCEL_FIELDS` order [ft/s^2, rad/s^2].
        dpsi : float
            Azimuth increment since the last step [rad], > 0 (checked by the caller).

        Returns
        -------
        ndarray, shape (2 nf,)
            The filter states :attr:`z` (the same array, updated in place).

        Raises
        ------
        ValueError
            If ``dpsi`` is None.
        """
        if dpsi is None:
            raise ValueError("azimuth-domain filters need the azimuth increment dpsi")
        mats = self.matrices(dpsi)
        z = self._zl
        a_prev = self._a_prev
        if not self.primed:
            for i, j in enumerate(self._src):
                a_prev[i] = float(accel[j])
            self.primed = True
        for i, j in enumerate(self._src):
            a = float(accel[j])
            p11, p12, p21, p22, g1, g2 = mats[i]
            s_ = a_prev[i] + a
            z1, z2 = z[2 * i], z[2 * i + 1]
            z[2 * i] = p11 * z1 + p12 * z2 + g1 * s_
            z[2 * i + 1] = p21 * z1 + p22 * z2 + g2 * s_
            a_prev[i] = a
        self.z[:] = z
        return self.z


def mode_mask(gains: Gains, mode: str, rotor_idx, fuselage_idx) -> np.ndarray:
    """Boolean mask over the gains' states that ``mode`` feeds back.

    The servo states of a servo-augmented design are fed back in every mode.

    Parameters
    ----------
    gains : Gains
    mode : str
        A key of :data:`MODES`.
    rotor_idx, fuselage_idx : array_like of int
        Indices of the rotor and fuselage states among the model states.

    Returns
    -------
    ndarray of bool, shape (len(gains.state_names),)

    Raises
    ------
    ValueError
        If ``mode`` is not in :data:`MODES`.
    """
    if mode not in MODES:
        raise ValueError(f"mode: unknown feedback mode {mode!r} (known: {', '.join(MODES)})")
    n = len(gains.state_names)
    mask = np.zeros(n, dtype=bool)
    groups = {"fuselage": fuselage_idx, "rotor": rotor_idx,
              "filter": np.arange(gains.n_model_states, n)}
    for g in MODES[mode]:
        mask[groups[g]] = True
    # servo-augmented gains: the servo states (the controller's own servo model) in every mode
    mask[gains.n_model_states - gains.n_servo_states:gains.n_model_states] = True
    return mask


def phase_compensate(K: np.ndarray, gains: Gains, lead_s: float) -> np.ndarray:
    """Filter-state gains rotated to lead by ``w lead_s`` at each filter's tuning w.

    Parameters
    ----------
    K : ndarray, shape (m, n_aug)
        Gains, columns in ``gains.state_names`` order.
    gains : Gains
        Gives the filters' frequencies and the filter columns.
    lead_s : float
        Delay to compensate [s]; 0 returns a copy of K unchanged.

    Returns
    -------
    ndarray, shape (m, n_aug)
        A new array; only the filter columns differ from ``K``.

    Notes
    -----
    At its tuning frequency a filter's states are in quadrature, ``z2 = j w z1``, so a pair
    of gains (c1, c2) acts as the complex gain ``C = c1 + j w c2`` on z1. Multiplying C by
    ``exp(j w lead_s)`` advances the command's phase at w by that angle and leaves its gain
    there unchanged: it cancels a pure loop delay ``lead_s`` at N/rev (half a step of
    zero-order hold, half a step of the accelerometer's averaging, and its transport
    delay), which the continuous design did not see. Away from N/rev the filter states are
    small (undamped resonators driven at N/rev), so the low-frequency loop is barely
    touched; the discrete closed-loop eigenvalues (``rsra design --sample``) check that.
    """
    Kc = np.array(K, dtype=float)
    if lead_s == 0.0:
        return Kc
    n0 = gains.n_model_states
    for i, f in enumerate(gains.filters):
        w = f.omega_rad_s
        c1, c2 = Kc[:, n0 + 2 * i].copy(), Kc[:, n0 + 2 * i + 1].copy()
        C = (c1 + 1j * w * c2) * np.exp(1j * w * lead_s)
        Kc[:, n0 + 2 * i] = C.real
        Kc[:, n0 + 2 * i + 1] = C.imag / w
    return Kc


class ControlLaw:
    """``u = -K_mode [x_model; z]`` with the N/rev filter bank.

    Parameters
    ----------
    gains : Gains
    period_s : float
        Control period [s].
    mode : str
        One of :data:`MODES`.
    rotor_idx, fuselage_idx : array of int
        Indices of the rotor and fuselage states among the model states.
    filter_domain : {"time", "azimuth"}
        :class:`FilterBank` (discretised at ``period_s``) or :class:`AzimuthFilterBank`
        (discretised each step at the measured azimuth increment).
    loop_delay_steps : float
        Loop delay at N/rev [control periods] that the filter gains are rotated to
        compensate (:func:`phase_compensate`); 0 = the continuous design's gains as they are.

    Raises
    ------
    ValueError
        If ``filter_domain`` is not in :data:`FILTER_DOMAINS` or ``mode`` not in
        :data:`MODES`.

    Notes
    -----
    The fuselage and rotor state vectors passed to :meth:`step` are in the model's state
    order restricted to those indices.
    """

    def __init__(self, gains: Gains, period_s: float, mode: str,
                 rotor_idx: np.ndarray, fuselage_idx: np.ndarray, filter_domain: str = "time",
                 loop_delay_steps: float = 0.0):
        if filter_domain not in FILTER_DOMAINS:
            raise ValueError(f"filter_domain must be one of {', '.join(FILTER_DOMAINS)}, "
                             f"got {filter_domain!r}")
        self.gains = gains
        self.period_s = float(period_s)
        self.filter_domain = filter_domain
        self.loop_delay_steps = float(loop_delay_steps)
        self.K_design = phase_compensate(gains.K, gains, self.loop_delay_steps * self.period_s)
        self.filters = (FilterBank(gains, period_s) if filter_domain == "time"
                        else AzimuthFilterBank(gains))
        self.rotor_idx = np.asarray(rotor_idx, dtype=int)
        self.fuselage_idx = np.asarray(fuselage_idx, dtype=int)
        self.n_model = gains.n_model_states
        self._x = np.zeros(len(gains.state_names))
        #: servo states of a servo-augmented design (written by the caller before each step)
        self.x_servo = self._x[self.n_model - gains.n_servo_states:self.n_model]
        self._u = np.zeros(len(gains.control_names))
        self._no_fuselage = np.zeros(self.fuselage_idx.size)
        self.set_mode(mode)

    def set_mode(self, mode: str) -> None:
        """Switch the feedback mode: ``K`` becomes ``-K_design`` masked by :func:`mode_mask`.

        Parameters
        ----------
        mode : str
            One of :data:`MODES`.

        Raises
        ------
        ValueError
            If ``mode`` is not in :data:`MODES` (the law is left unchanged).
        """
        mask = mode_mask(self.gains, mode, self.rotor_idx, self.fuselage_idx)
        self.mode = mode
        self.K = -self.K_design * mask[None, :]  # folded sign: u = K x
        self.needs_fuselage = "fuselage" in MODES[mode]

    def reset(self) -> None:
        """Reset the filter bank (zero states; the next sample primes it)."""
        self.filters.reset()

    def step(self, accel: np.ndarray, rotor: np.ndarray,
             fuselage: np.ndarray | None = None, dpsi: float | None = None) -> np.ndarray:
        """One control period: step the filters and return ``u = K x``.

        Parameters
        ----------
        accel : ndarray, shape (6,)
            Measured accelerations in :data:`ACCEL_FIELDS` order [ft/s^2, rad/s^2].
        rotor : ndarray, shape (len(rotor_idx),)
            The rotor MBC states [rad, rad/s], model order.
        fuselage : ndarray, shape (len(fuselage_idx),), optional
            The fuselage states, model order; None leaves the fuselage entries of the state
            vector as they were (zero unless set before).
        dpsi : float, optional
            Azimuth increment since the last step [rad] (azimuth-domain filters only).

        Returns
        -------
        ndarray, shape (m,)
            ``u`` [rad], an array reused on the next call.

        Raises
        ------
        ValueError
            If the filters are azimuth-domain and ``dpsi`` is None.
        """
        z = self.filters.step(accel, dpsi)
        use_fus = fuselage is not None
        law_output(self.K, self._x, rotor, self.rotor_idx,
                   fuselage if use_fus else self._no_fuselage, self.fuselage_idx, use_fus, z,
                   self.n_model, self._u)
        return self._u
