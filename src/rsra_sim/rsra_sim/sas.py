"""Stability augmentation system (SAS) core: pure numpy, discrete at the step rate.

Control law (signed gains, increments about trim) [rad]:

    B1s      = k_q q + k_theta theta          (pitch)
    A1s      = k_p p_f + k_phi phi            (roll; p_f = 2-Hz low-passed roll rate)
    theta_TR = k_r r                          (yaw)
    theta_C  = k_w w                          (0 by default: the paper had no collective SAS)

with ``tau p_f' = p - p_f``, ``tau = 1 / (2 pi f_c)``, ``f_c = 2 Hz``: the low-pass the RSRA
needed on the roll-rate feedback so that the regressing flap mode does not drive the roll SAS
unstable (paper, "Vibration controller without rotor-state feedback"). The discrete filter is the
exact ZOH update ``p_f += (1 - exp(-dt/tau)) (p - p_f)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import CONTROL_NAMES
from rsra_common.model import RotorcraftModel

__all__ = ["SasGains", "Sas", "gain_matrices", "sas_closed_loop_matrix", "sas_closed_loop_eigenvalues",
           "sas_vibration_closed_loop"]


@dataclass(frozen=True)
class SasGains:
    """SAS gains and filter (signed, increments about trim).

    Attributes
    ----------
    k_p, k_q, k_r : float
        Rate gains [rad of swashplate per rad/s] (roll on the low-passed rate p_f).
    k_phi, k_theta : float
        Attitude gains [rad per rad].
    k_w : float
        Collective gain [rad per ft/s] (0 by default).
    roll_rate_lowpass_hz : float
        Cut-off f_c of the roll-rate low-pass [Hz], > 0.
    enabled : bool
        False: the SAS commands zero.
    """

    k_p: float = 0.0
    k_phi: float = 0.0
    k_q: float = 0.0
    k_theta: float = 0.0
    k_r: float = 0.0
    k_w: float = 0.0
    roll_rate_lowpass_hz: float = 2.0
    enabled: bool = True


_CH = {"B1s": 0, "theta_C": 1, "A1s": 2, "theta_TR": 3}


def gain_matrices(model: RotorcraftModel, g: SasGains) -> tuple[np.ndarray, np.ndarray]:
    """The SAS as matrices: ``u = Kx x + kf p_f`` (``p_f`` the low-passed roll rate).

    Parameters
    ----------
    model : RotorcraftModel
        Names the states and controls (rows and columns by name).
    g : SasGains
        The six gains.

    Returns
    -------
    Kx : ndarray, shape (m, n)
        Swashplate [rad] per state unit.
    kf : ndarray, shape (m,)
        Swashplate [rad] per rad/s of filtered roll rate.
    """
    m, n = model.n_controls, model.n_states
    Kx = np.zeros((m, n))
    kf = np.zeros(m)
    ci = {c: model.control_index(c) for c in _CH}
    si = model.state_index
    Kx[ci["B1s"], si("q")] = g.k_q
    Kx[ci["B1s"], si("theta")] = g.k_theta
    Kx[ci["A1s"], si("phi")] = g.k_phi
    Kx[ci["theta_TR"], si("r")] = g.k_r
    Kx[ci["theta_C"], si("w")] = g.k_w
    kf[ci["A1s"]] = g.k_p
    return Kx, kf


def sas_closed_loop_matrix(model: RotorcraftModel, gains: SasGains,
                           F: np.ndarray | None = None, G: np.ndarray | None = None) -> np.ndarray:
    """Continuous plant + SAS, state ``[x (n); p_f]``.

    Parameters
    ----------
    model : RotorcraftModel
    gains : SasGains
        A disabled SAS is taken as zero gains (the filter state stays).
    F, G : ndarray, optional
        Plant matrices to use instead of the model's (a perturbed plant), shapes
        (n, n), (n, m).

    Returns
    -------
    ndarray, shape (n + 1, n + 1)
        [1/s and mixed units].

    Raises
    ------
    KeyError
        If the model lacks a SAS control (B1s, theta_C, A1s, theta_TR) or state
        (p, q, r, phi, theta, w).
    """
    F = model.F if F is None else F
    G = model.G if G is None else G
    n = model.n_states
    Kx, kf = gain_matrices(model, gains)
    if not gains.enabled:
        Kx, kf = 0 * Kx, 0 * kf
    tau = 1.0 / (2.0 * np.pi * gains.roll_rate_lowpass_hz)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = F + G @ Kx
    A[:n, n] = G @ kf
    A[n, model.state_index("p")] = 1.0 / tau
    A[n, n] = -1.0 / tau
    return A


def sas_closed_loop_eigenvalues(model: RotorcraftModel, gains: SasGains) -> np.ndarray:
    """Eigenvalues of plant + SAS (low-pass as a state), sorted by real part.

    Parameters
    ----------
    model : RotorcraftModel
    gains : SasGains

    Returns
    -------
    ndarray, complex, shape (n + 1,)
        [1/s].

    Raises
    ------
    KeyError
        If the model lacks a SAS control (B1s, theta_C, A1s, theta_TR) or state
        (p, q, r, phi, theta, w).
    """
    ev = np.linalg.eigvals(sas_closed_loop_matrix(model, gains))
    return ev[np.argsort(ev.real)]


def sas_vibration_closed_loop(model: RotorcraftModel, gains: SasGains, K: np.ndarray,
                              A_aug: np.ndarray, B_aug: np.ndarray, groups: dict,
                              mode: str = "rotor_and_filter") -> np.ndarray:
    """Continuous plant + SAS + vibration controller, state ``[x_aug; p_f]``.

    The SAS acts on the model states (enabled or not: ``gains.enabled`` is not read
    here); the vibration controller ``u = -K x_aug`` on the state groups its mode feeds back.

    Parameters
    ----------
    model : RotorcraftModel
    gains : SasGains
    K : ndarray, shape (m, na)
        Vibration-controller gains, ``u = -K x_aug``.
    A_aug, B_aug : ndarray, shapes (na, na), (na, m)
        Filter-augmented plant.
    groups : dict
        Group name (``fuselage``, ``rotor``, ``filter``) -> indices into ``x_aug``.
    mode : str
        A key of :data:`rsra_common.feedback.FEEDBACK_MODES`: which groups K feeds back
        (the others' columns are zeroed).

    Returns
    -------
    ndarray, shape (na + 1, na + 1)

    Raises
    ------
    KeyError
        If ``mode`` is unknown or ``groups`` lacks one of its groups, or as
        :func:`sas_closed_loop_matrix` for the model.
    """
    from rsra_common.feedback import FEEDBACK_MODES
    keep = FEEDBACK_MODES[mode]
    na = A_aug.shape[0]
    mask = np.zeros(na, dtype=bool)
    for g in keep:
        mask[groups[g]] = True
    Km = K * mask[None, :]
    n = model.n_states
    Kx, kf = gain_matrices(model, gains)
    Ksas = np.zeros((model.n_controls, na))
    Ksas[:, :n] = Kx
    tau = 1.0 / (2.0 * np.pi * gains.roll_rate_lowpass_hz)
    A = np.zeros((na + 1, na + 1))
    A[:na, :na] = A_aug + B_aug @ (Ksas - Km)
    A[:na, na] = B_aug @ kf
    A[na, model.state_index("p")] = 1.0 / tau
    A[na, na] = -1.0 / tau
    return A


class Sas:
    """Discrete SAS at step ``dt``.

    Parameters
    ----------
    gains : SasGains
    dt : float
        Step [s].
    control_names : sequence of str
        Order of the command vector; must contain B1s, theta_C, A1s, theta_TR.

    Raises
    ------
    ValueError
        If ``control_names`` lacks one of the four SAS controls.

    Attributes
    ----------
    p_f : float
        Low-passed roll rate [rad/s].
    """

    def __init__(self, gains: SasGains, dt: float, control_names=CONTROL_NAMES):
        self.gains = gains
        self.dt = float(dt)
        tau = 1.0 / (2.0 * np.pi * gains.roll_rate_lowpass_hz)
        self._alpha = 1.0 - np.exp(-self.dt / tau)
        self._i = [list(control_names).index(c) for c in CONTROL_NAMES]
        self._u = np.zeros(len(control_names))
        self.p_f = 0.0

    def reset(self) -> None:
        """Zero the roll-rate filter state and the command."""
        self.p_f = 0.0
        self._u[:] = 0.0

    def command(self, p: float, q: float, r: float, phi: float, theta: float,
                w: float = 0.0) -> np.ndarray:
        """The SAS command for this step, then one step of the roll-rate filter.

        The output uses the filter state at ``t_k`` (as the continuous model), then the
        filter steps with ``p``.

        Parameters
        ----------
        p, q, r : float
            Body rates [rad/s].
        phi, theta : float
            Roll and pitch attitude [rad].
        w : float
            Vertical velocity [ft/s].

        Returns
        -------
        ndarray, shape (len(control_names),)
            Increments [rad] in ``control_names`` order (zero when disabled); a
            preallocated array overwritten on the next call.
        """
        g = self.gains
        u = self._u
        if not g.enabled:
            u[:] = 0.0
            return u
        # output uses the filter state at t_k (as the continuous model), then the filter steps
        ib, ic, ia, it = self._i
        u[ib] = g.k_q * q + g.k_theta * theta
        u[ia] = g.k_p * self.p_f + g.k_phi * phi
        u[it] = g.k_r * r
        u[ic] = g.k_w * w
        self.p_f += self._alpha * (p - self.p_f)
        return u

