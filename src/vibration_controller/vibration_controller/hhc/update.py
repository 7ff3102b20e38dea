"""The HHC update and its convergence, checked against a T the controller does not fly.

Update (relaxed Newton step on ``J = z' W_z z + u' W_u u + du' W_du du``, ``du = u+ - u``
Johnson's rate weighting, from the measured point ``(u_m, z)``)::

    u+ = u_m - alpha D^-1 (T' W_z z + W_u u_m),     D = T' W_z T + W_u + W_du
       = u_m - K z - L u_m

On a plant whose true matrix is ``T_p`` the error map per update is
``A = I - K T_p - L``; it converges iff ``rho(A) < 1``. With ``T_p = T`` (the T checked
against itself) and no weights this is ``|1 - alpha|`` for ANY T, so that check says nothing
about the plant: :func:`check_convergence` also evaluates ``rho`` against an independent
reference (the model's own T, :func:`model_t`, or a T identified on the run's plant) and
against T perturbed by its stated standard errors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .settings import HhcSettings

__all__ = ["weights", "rate_weight", "update_matrices", "convergence_radius",
           "predicted_updates", "model_t", "ConvergenceCheck", "check_convergence"]


def weights(settings: HhcSettings, m_out: int) -> tuple[np.ndarray, np.ndarray]:
    """The output and control weights of the update.

    Parameters
    ----------
    settings : HhcSettings
        Its ``z_scale`` (one per channel, the channel's unit) and ``control_weight`` over
        ``u_scale_rad`` [rad].
    m_out : int
        Number of controls m.

    Returns
    -------
    Wz : ndarray, shape (2n, 2n)
        ``diag(1 / z_scale^2)`` on the cosine and the sine rows.
    Wu : ndarray, shape (2m, 2m)
        ``control_weight / u_scale^2 I``.
    """
    wz = 1.0 / np.square(np.asarray(settings.z_scale, float))
    Wz = np.diag(np.concatenate([wz, wz]))
    Wu = np.eye(2 * m_out) * settings.control_weight / settings.u_scale_rad ** 2
    return Wz, Wu


def rate_weight(settings: HhcSettings, m_out: int) -> np.ndarray:
    """Johnson's rate weight on the update step.

    Parameters
    ----------
    settings : HhcSettings
        Its ``rate_weight`` and ``u_scale_rad`` [rad].
    m_out : int
        Number of controls m.

    Returns
    -------
    ndarray, shape (2m, 2m)
        ``W_du = rate_weight / u_scale^2 I``.
    """
    return np.eye(2 * m_out) * settings.rate_weight / settings.u_scale_rad ** 2


def update_matrices(T: np.ndarray, Wz: np.ndarray, Wu: np.ndarray, alpha: float,
                    Wdu: np.ndarray | None = None):
    """The gains of the update ``u+ = u - K z - L u``.

    ``K = alpha D^-1 T' W_z``, ``L = alpha D^-1 W_u``, ``D = T' W_z T + W_u + W_du``.

    Parameters
    ----------
    T : ndarray, shape (2n, 2m)
        The T the update flies (rows ``[z_c; z_s]``, columns ``[u_c; u_s]``).
    Wz : ndarray, shape (2n, 2n)
        Output weight.
    Wu : ndarray, shape (2m, 2m)
        Control weight.
    alpha : float
        Relaxation of the Newton step (1 = the full step).
    Wdu : ndarray, shape (2m, 2m), optional
        Rate weight on the step; None for none.

    Returns
    -------
    K : ndarray, shape (2m, 2n)
    L : ndarray, shape (2m, 2m)

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``D`` is singular (condition number over 1e14: T rank deficient and no control
        or rate weight).
    """
    D = T.T @ Wz @ T + Wu
    if Wdu is not None:
        D = D + Wdu
    if np.linalg.cond(D) > 1e14:
        raise np.linalg.LinAlgError(f"T'W_z T + W_u is singular (condition number "
                                    f"{np.linalg.cond(D):.3g}): T is rank deficient; add a "
                                    f"control_weight")
    K = alpha * np.linalg.solve(D, T.T @ Wz)
    L = alpha * np.linalg.solve(D, Wu)
    return K, L


def _radius(K: np.ndarray, L: np.ndarray, T_plant: np.ndarray) -> float:
    A = np.eye(K.shape[0]) - K @ T_plant - L
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def convergence_radius(T_model: np.ndarray, T_plant: np.ndarray, Wz, Wu, alpha: float,
                       Wdu: np.ndarray | None = None) -> float:
    """Spectral radius of the update's error map on a plant whose true T is ``T_plant``.

    Parameters
    ----------
    T_model : ndarray, shape (2n, 2m)
        The T the update's gains are computed from.
    T_plant : ndarray, shape (2n, 2m)
        The plant's true T.
    Wz, Wu, alpha, Wdu
        As :func:`update_matrices`.

    Returns
    -------
    float
        ``rho(I - K T_plant - L)``; below 1 the iteration converges.

    Raises
    ------
    numpy.linalg.LinAlgError
        If the update of ``T_model`` is singular (:func:`update_matrices`).
    """
    K, L = update_matrices(T_model, Wz, Wu, alpha, Wdu)
    return _radius(K, L, T_plant)


def predicted_updates(radius: float, attenuation_db: float) -> int:
    """Updates until the error falls by ``attenuation_db`` at a contraction ``radius`` per update.

    Parameters
    ----------
    radius : float
        Spectral radius of the error map (:func:`convergence_radius`), >= 0.
    attenuation_db : float
        The fall wanted [dB].

    Returns
    -------
    int
        The smallest count k with ``radius^k <= 10^(-attenuation_db / 20)``; 1 at radius 0.

    Raises
    ------
    ValueError
        If ``radius >= 1`` (no convergence).
    """
    if radius <= 0.0:
        return 1
    if radius >= 1.0:
        raise ValueError(f"no convergence at spectral radius {radius:g}")
    return int(math.ceil(math.log(10.0 ** (-attenuation_db / 20.0)) / math.log(radius) - 1e-12))


def model_t(model, channels, controls, harmonic: int, period_s: float,
            sampling: str = "mean_over_step") -> np.ndarray:
    """The linear model's own quasi-static T at ``harmonic`` x Omega, in closed form.

    ``X = (j w I - F)^-1 G`` per unit input held over the step (ZOH factor
    ``zoh = (1 - e^{-j w T}) / (j w T)``); the accelerometer reads ``x'`` as its mean over the
    step (``mean_over_step``: ``H = j w X zoh^2``) or at the step (``instantaneous``:
    ``H = F X zoh + G e^{-j w T}``). Rows/columns as a T file: ``z_c - j z_s = H (u_c - j u_s)``.
    The SAS is not in it (slow against N/rev: about 1 % on the hover model).

    Parameters
    ----------
    model : RotorcraftModel
        F, G, the state and control names and Omega [rad/s].
    channels : sequence of str
        Acceleration names, each a state name + ``_dot`` (``w_dot``, ``p_dot``, ...).
    controls : sequence of str
        Control names of the model (``B1s``, ``theta_C``, ...).
    harmonic : int
        The harmonic N (T at N Omega).
    period_s : float
        Control period [s].
    sampling : {"mean_over_step", "instantaneous"}
        How the accelerometer reads ``x'``.

    Returns
    -------
    ndarray, shape (2 n_channels, 2 n_controls)

    Raises
    ------
    ValueError
        If ``sampling`` is neither of the two; a channel or control name the model does not
        have raises ValueError from ``list.index``.
    """
    F, G = np.asarray(model.F, float), np.asarray(model.G, float)
    names = list(model.state_names)
    ch = [names.index(c[:-4]) for c in channels]
    co = [list(model.control_names).index(c) for c in controls]
    w = harmonic * model.omega
    n = F.shape[0]
    X = np.linalg.solve(1j * w * np.eye(n) - F, G)
    zoh = (1 - np.exp(-1j * w * period_s)) / (1j * w * period_s)
    if sampling == "mean_over_step":
        H = 1j * w * X * zoh * zoh
    elif sampling == "instantaneous":
        H = F @ X * zoh + G * np.exp(-1j * w * period_s)
    else:
        raise ValueError(f"no closed form for accelerometer sampling {sampling!r}")
    H = H[np.ix_(ch, co)]
    return np.block([[H.real, H.imag], [-H.imag, H.real]])


@dataclass
class ConvergenceCheck:
    """Spectral radii of the update with the T in use.

    Attributes
    ----------
    radius_self : float           against the T in use itself (``|1 - alpha|`` unweighted)
    reference : str               what the reference T is ("model", a file, "none")
    radius_reference : float|None against the reference T (the plant as known independently)
    radius_perturbed : float|None worst over ``draws`` corners of T +- k se (None: no se)
    k_se, draws : the perturbation
    """

    radius_self: float
    reference: str
    radius_reference: float | None
    radius_perturbed: float | None
    k_se: float
    draws: int

    def describe(self) -> str:
        parts = [f"rho {self.radius_self:.3g} (own T)"]
        if self.radius_reference is not None:
            parts.append(f"rho {self.radius_reference:.3g} against the {self.reference} T")
        if self.radius_perturbed is not None:
            parts.append(f"worst rho {self.radius_perturbed:.3g} over {self.draws} corners of "
                         f"T +- {self.k_se:g} se")
        return ", ".join(parts)


def check_convergence(T_use: np.ndarray, Wz, Wu, alpha: float, Wdu=None, *,
                      T_ref: np.ndarray | None = None, reference: str = "none",
                      T_se: np.ndarray | None = None, k_se: float = 2.0, draws: int = 200,
                      seed: int = 0) -> ConvergenceCheck:
    """Radii of the update of ``T_use`` against itself, the reference and T's uncertainty.

    The perturbed plants are ``T_use + k_se T_se * E`` with ``E`` seeded random sign
    matrices (corners of the stated uncertainty box).

    Parameters
    ----------
    T_use : ndarray, shape (2n, 2m)
        The T the update flies.
    Wz, Wu, alpha, Wdu
        As :func:`update_matrices`.
    T_ref : ndarray, shape (2n, 2m), optional
        An independent reference T (the model's own, or one identified on the run's plant).
    reference : str
        What ``T_ref`` is, for the report ("model", a file name, "none").
    T_se : ndarray, shape (2n, 2m), optional
        Standard errors of ``T_use``; no perturbed radius without it.
    k_se : float
        Corners at ``k_se`` standard errors.
    draws : int
        Number of random corners.
    seed : int
        Seed of the corners (PCG64).

    Returns
    -------
    ConvergenceCheck

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``T_use`` gives a singular update.
    """
    K, L = update_matrices(T_use, Wz, Wu, alpha, Wdu)
    r_self = _radius(K, L, T_use)
    r_ref = _radius(K, L, np.asarray(T_ref, float)) if T_ref is not None else None
    r_pert = None
    if T_se is not None and draws > 0 and k_se > 0 and np.any(np.asarray(T_se) > 0):
        rng = np.random.Generator(np.random.PCG64(seed))
        E = rng.choice((-1.0, 1.0), size=(draws,) + T_use.shape)
        plants = T_use[None] + k_se * np.asarray(T_se, float)[None] * E
        A = np.eye(K.shape[0])[None] - K[None] @ plants - L[None]
        r_pert = float(np.max(np.abs(np.linalg.eigvals(A))))
    return ConvergenceCheck(r_self, reference, r_ref, r_pert, float(k_se), int(draws))
