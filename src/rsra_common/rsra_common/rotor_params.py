"""Blade flap parameters (rotor speed, Lock number, flap frequency) read off a model's F.

In hover each blade of an articulated rotor obeys, in the rotating frame,

    beta'' + c beta' + k beta = f,     c = gamma Omega / 8  [1/s],  k = nu^2 Omega^2  [1/s^2]

(gamma the Lock number, nu the flap frequency [per rev]). Through the multiblade transform
(:mod:`rsra_common.mbc`, ``psi_i' = Omega``) the coning and first-cyclic coordinates obey
``q'' + C q' + K q = f_mbc`` with, in the order (beta_0, beta_1c, beta_1s),

    C = [[c, 0, 0], [0, c, 2 Omega], [0, -2 Omega, c]]
    K = [[k, 0, 0], [0, k - Omega^2, c Omega], [0, -c Omega, k - Omega^2]]

so the model rows ``beta_1c''``, ``beta_1s''`` carry: gyroscopic ``-/+2 Omega`` (kinematic),
direct stiffness ``-(nu^2 - 1) Omega^2`` (centrifugal minus the kinematic Omega^2), damping
``-gamma Omega/8`` and cross-stiffness ``-/+gamma Omega^2/8`` (aerodynamic). The paper's F is a
least-squares identification, so each entry is a fitted number; :func:`derive_flap_parameters`
inverts the relations row by row and reports how well one (gamma, nu, Omega) explains both
cyclic rows and the coning row. Units: rad, s.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .interfaces import ROTOR_MODEL_FIELDS

__all__ = ["FlapRowEstimate", "FlapParameters", "blade_flap_mbc", "derive_flap_parameters"]

def blade_flap_mbc(omega: float, damping: float, stiffness: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form MBC damping and stiffness of the blade equation (module docstring).

    Parameters
    ----------
    omega : float
        Rotor speed Omega [rad/s].
    damping, stiffness : float
        Rotating-frame ``c`` [1/s] and ``k`` [1/s^2].

    Returns
    -------
    C, K : ndarray, shape (3, 3)
        ``q'' + C q' + K q = f`` for ``q = (beta_0, beta_1c, beta_1s)``; the model rows are
        ``F[q'', q] = -K`` and ``F[q'', q'] = -C``.
    """
    W, c, k = float(omega), float(damping), float(stiffness)
    C = np.array([[c, 0.0, 0.0], [0.0, c, 2.0 * W], [0.0, -2.0 * W, c]])
    K = np.array([[k, 0.0, 0.0], [0.0, k - W * W, c * W], [0.0, -c * W, k - W * W]])
    return C, K


@dataclass(frozen=True)
class FlapRowEstimate:
    """What one cyclic row of F says, read through the blade-equation MBC form.

    Attributes
    ----------
    omega_gyro_rad_s : float
        ``|gyroscopic entry| / 2`` [rad/s].
    omega_aero_rad_s : float
        ``|cross-stiffness| / |damping|`` = Omega [rad/s].
    damping_1_s : float
        ``c`` = minus the direct-damping entry [1/s].
    cross_stiffness_1_s2 : float
        ``c Omega`` = magnitude of the cross-stiffness entry [1/s^2].
    direct_stiffness_1_s2 : float
        ``(nu^2 - 1) Omega^2`` = minus the direct-stiffness entry [1/s^2].
    lock_number_damping, lock_number_cross : float
        gamma from ``8 c / Omega`` and ``8 c Omega / Omega^2`` at the reference Omega.
    nu_beta_per_rev : float
        ``sqrt(1 + direct_stiffness / Omega^2)`` at the reference Omega.
    """

    omega_gyro_rad_s: float
    omega_aero_rad_s: float
    damping_1_s: float
    cross_stiffness_1_s2: float
    direct_stiffness_1_s2: float
    lock_number_damping: float
    lock_number_cross: float
    nu_beta_per_rev: float


@dataclass(frozen=True)
class FlapParameters:
    """Blade flap parameters derived from the cyclic rows of F.

    Attributes
    ----------
    omega_rad_s : float
        Reference rotor speed used for gamma and nu (the model's, unless given) [rad/s].
    lock_number : float
        gamma = 8 c / Omega with c the mean cyclic damping.
    nu_beta_per_rev : float
        sqrt(1 + d / Omega^2) with d the mean cyclic direct stiffness.
    damping_1_s, stiffness_1_s2 : float
        The rotating-frame blade ``c = gamma Omega/8`` [1/s] and ``k = nu^2 Omega^2`` [1/s^2].
    rows : dict[str, FlapRowEstimate]
        Per cyclic row (``beta_1c``, ``beta_1s``).
    residuals : dict[str, ndarray]
        F entry minus the blade-equation value at (gamma, nu, Omega): ``beta_1c``/``beta_1s``:
        [direct stiffness, cross-stiffness, damping, gyroscopic] (F's own signs);
        ``beta_0``: [stiffness, damping] of the coning row [1/s^2, 1/s].
    """

    omega_rad_s: float
    lock_number: float
    nu_beta_per_rev: float
    damping_1_s: float
    stiffness_1_s2: float
    rows: dict[str, Any]
    residuals: dict[str, Any]


def _row_entries(F: np.ndarray, r: int, own: int, other: int, own_d: int, other_d: int):
    return F[r, own], F[r, other], F[r, own_d], F[r, other_d]


def derive_flap_parameters(model, omega: float | None = None) -> FlapParameters:
    """Invert the cyclic rows of ``model.F`` for (gamma, nu_beta), see the module docstring.

    Parameters
    ----------
    model : RotorcraftModel
        With states beta_0, beta_1c, beta_1s and their ``_dot`` (rad, rad/s).
    omega : float, optional
        Reference rotor speed [rad/s]; default ``model.omega``.

    Returns
    -------
    FlapParameters

    Raises
    ------
    ValueError
        If ``omega`` is not > 0, or a cyclic row has the wrong signs for the blade form
        (non-positive damping, cross-stiffness or gyroscopic magnitude), naming the row.
    KeyError
        If the model lacks one of the six rotor states.
    """
    W = float(model.omega if omega is None else omega)
    if not W > 0:
        raise ValueError(f"omega must be > 0 rad/s, got {W!r}")
    F = np.asarray(model.F, dtype=float)
    q = [model.state_index(s) for s in ROTOR_MODEL_FIELDS]
    qd = [model.state_index(s + "_dot") for s in ROTOR_MODEL_FIELDS]
    # row beta_1c'': -(k-W^2) b1c - cW b1s - c b1c' - 2W b1s';  beta_1s'': mirrored signs
    spec = {"beta_1c": (qd[1], q[1], q[2], qd[1], qd[2], -1.0),
            "beta_1s": (qd[2], q[2], q[1], qd[2], qd[1], +1.0)}
    rows = {}
    for name, (r, own, other, own_d, other_d, sgn) in spec.items():
        direct, cross, damp, gyro = _row_entries(F, r, own, other, own_d, other_d)
        c, cw, g = -damp, sgn * cross, sgn * gyro
        if not (c > 0 and cw > 0 and g > 0):
            raise ValueError(f"F row {name}_dot: damping {damp:g}, cross-stiffness {cross:g}, "
                             f"gyroscopic {gyro:g} do not have the blade-equation signs")
        d = -direct
        rows[name] = FlapRowEstimate(
            omega_gyro_rad_s=float(g / 2.0), omega_aero_rad_s=float(cw / c),
            damping_1_s=float(c), cross_stiffness_1_s2=float(cw), direct_stiffness_1_s2=float(d),
            lock_number_damping=float(8.0 * c / W), lock_number_cross=float(8.0 * cw / (W * W)),
            nu_beta_per_rev=float(np.sqrt(max(1.0 + d / (W * W), 0.0))))
    c = float(np.mean([r.damping_1_s for r in rows.values()]))
    d = float(np.mean([r.direct_stiffness_1_s2 for r in rows.values()]))
    gamma = 8.0 * c / W
    nu = float(np.sqrt(max(1.0 + d / (W * W), 0.0)))
    k = nu * nu * W * W
    C, K = blade_flap_mbc(W, c, k)
    residuals = {}
    for name, (r, own, other, own_d, other_d, _s) in spec.items():
        i, j = ROTOR_MODEL_FIELDS.index(name), ROTOR_MODEL_FIELDS.index("beta_1s" if name == "beta_1c" else "beta_1c")
        ideal = np.array([-K[i, i], -K[i, j], -C[i, i], -C[i, j]])
        residuals[name] = np.array(_row_entries(F, r, own, other, own_d, other_d)) - ideal
    residuals["beta_0"] = np.array([F[qd[0], q[0]] + K[0, 0], F[qd[0], qd[0]] + C[0, 0]])
    return FlapParameters(omega_rad_s=W, lock_number=gamma, nu_beta_per_rev=nu, damping_1_s=c,
                          stiffness_1_s2=k, rows=rows, residuals=residuals)
