"""The blade-element kernel's packed inputs: parameter vector layout, state and scratch sizes.

One place defines how :class:`~rsra_sim.blade_element.params.BladeElementParams` becomes the
plain arrays the numba kernels read (:func:`pack`), how long the state is (:func:`n_state`)
and how long the kernel's scratch buffer must be (:func:`scratch_size`, from the layout
constants the kernel indexes with: numba does not check bounds, so the kernel also refuses a
shorter buffer itself). numba caches a kernel by its own file's time stamp, not by the
globals it imports from here: after changing a constant of this module, touch dynamics.py
(or clear the numba cache) so the kernels recompile.

State y (n_y = 13 + 2 N [+ 2 N] [+ 2 E N]): u, v, w [ft/s], p, q, r [rad/s], phi, theta,
psi [rad], beta_1..N [rad], beta_dot_1..N [rad/s], lambda_0, lambda_s, lambda_c (Pitt-Peters,
on Omega R), lambda_TR (tail-rotor induced inflow, on Omega_TR R_TR) [, zeta_1..N [rad],
zeta_dot_1..N [rad/s] with the lag DOF] [, with E = n_flap + n_lag elastic modes: the modal
coordinates q_{c,i} [ft of tip deflection] at ``13 + 2 n_rigid + c N + i`` (mode c: the
elastic flap modes, then the elastic lag modes; blade i), then their rates at ``+ E N``]. Controls uc (4): B1s, theta_C, A1s, theta_TR [rad],
absolute (trim + increments).
"""
from __future__ import annotations

import numpy as np

__all__ = ["pack", "n_state", "scratch_size", "elastic_dofs", "n_elastic", "state_size",
           "scratch_size_of", "NP", "NAUX", "AUX", "MODE_FREE", "MODE_FROZEN",
           "MODE_PRESCRIBED", "W_FIXED", "W_PER_BLADE"]

# indices into the packed parameter vector P
(_N, _R, _C, _TW, _E, _OM, _DPH, _HX, _HY, _HZ, _A, _AST, _ABL, _CD0, _CD1, _CD2, _RHO, _G, _MF,
 _IXX, _IYY, _IZZ, _IXZ, _FX, _FY, _FZ, _TRR, _TRS, _TRO, _TRA, _TRX, _TRY, _TRZ, _DYN, _HS, _RX,
 _MB, _SB, _IB, _KB, _CB, _PSI0, _MODE, _LAG, _KZ, _CZ, _MZMAX, _NEF, _NEZ, _NQP) = range(50)
NP = 50     #: base length of P; with elastic modes the block of :mod:`.modal` follows
MODE_FREE, MODE_FROZEN, MODE_PRESCRIBED = 0.0, 1.0, 2.0

#: auxiliary outputs of the derivative (aux[i])
AUX = ("Fx_rotor", "Fy_rotor", "Fz_rotor", "L_rotor", "M_rotor", "N_rotor", "C_T", "Q_rotor",
       "T_tail", "res_X", "res_Y", "res_Z", "res_L", "res_M", "res_N", "lambda_total", "Fs", "Fc")
NAUX = len(AUX)

#: scratch layout of the derivative: the 6 x 6 mass matrix (36) and its right side (6), the
#: fuselage accelerations (6) = W_FIXED; per blade the coupling vectors of its flap and lag
#: DOFs (12), their generalised forces (2) and masses (2), its hub force (3) and moment (3)
W_FIXED = 36 + 6 + 6
W_PER_BLADE = 12 + 2 + 2 + 3 + 3


def elastic_dofs(n_flap: int, n_lag: int, lag: bool) -> int:
    """DOFs per blade of the elastic kernel: beta, zeta (if lag), the elastic modes.

    Parameters
    ----------
    n_flap, n_lag : int
        Elastic flap and lag modes.
    lag : bool
        Whether the lag hinge is on.

    Returns
    -------
    int
    """
    return 1 + (1 if lag else 0) + int(n_flap) + int(n_lag)


def scratch_size(n_blades: int, n_elastic: int = 0, lag: bool = True) -> int:
    """Length [floats] of the scratch buffer W of the derivative for N blades; with
    ``n_elastic`` = n_flap + n_lag > 0 elastic modes that of :func:`.elastic.derivative_elastic`
    (per blade its loads (6), mass matrix, generalised forces and coupling (7 per DOF) and
    their solution (7 per DOF), the DOF directions at a point (3 per DOF)).

    Parameters
    ----------
    n_blades : int
    n_elastic : int
        Elastic modes per blade (0: the rigid kernel's size).
    lag : bool
        Whether the lag hinge is on (elastic kernel only).

    Returns
    -------
    int
    """
    base = W_FIXED + W_PER_BLADE * int(n_blades)
    if n_elastic <= 0:
        return base
    nb = 1 + (1 if lag else 0) + int(n_elastic)
    return max(base, W_FIXED + int(n_blades) * (6 + nb * nb + 17 * nb))


def n_state(n_blades: int, lag: bool, n_elastic: int = 0) -> int:
    """Length of the kernel state: 13 + 2 N (+ 2 N lag angles and rates when enabled)
    (+ 2 E N modal coordinates and rates of E = n_flap + n_lag elastic modes).

    Parameters
    ----------
    n_blades : int
    lag : bool
    n_elastic : int
        E, elastic modes per blade.

    Returns
    -------
    int
    """
    return 13 + (4 if lag else 2) * n_blades + 2 * int(n_elastic) * n_blades


def n_elastic(p) -> int:
    """Elastic modes per blade (flap + lag) of :class:`BladeElementParams` p (0: rigid).

    Parameters
    ----------
    p : BladeElementParams
        Missing ``elastic_*`` attributes count as 0.

    Returns
    -------
    int
    """
    return int(getattr(p, "elastic_flap_modes", 0)) + int(getattr(p, "elastic_lag_modes", 0))


def state_size(p) -> int:
    """:func:`n_state` of :class:`BladeElementParams` p.

    Parameters
    ----------
    p : BladeElementParams

    Returns
    -------
    int
    """
    return n_state(p.n_blades, p.lag_enabled, n_elastic(p))


def scratch_size_of(p) -> int:
    """:func:`scratch_size` of :class:`BladeElementParams` p.

    Parameters
    ----------
    p : BladeElementParams

    Returns
    -------
    int
    """
    return scratch_size(p.n_blades, n_elastic(p), p.lag_enabled)


def pack(p, mode: float = MODE_FREE, psi0: float = 0.0):
    """(P, seg, harm) arrays for the kernel from :class:`BladeElementParams`.

    Parameters
    ----------
    p : BladeElementParams
    mode : float
        ``MODE_FREE``, ``MODE_FROZEN`` or ``MODE_PRESCRIBED`` (stored in P, not checked).
    psi0 : float
        Blade-1 azimuth at t = 0 [rad].

    Returns
    -------
    P : ndarray (NP,) or (NP + block size,)
        Packed parameters; with elastic modes the :func:`.modal.modal_block` follows.
    seg : ndarray (3, n_seg)
        Quadrature points r/R, weights, (r/R)^radial_exponent.
    harm : ndarray (nh, 3)
        ``p.harmonics`` as rows.
    """
    P = np.zeros(NP)
    P[_N] = p.n_blades
    P[_R] = p.radius
    P[_C] = p.chord
    P[_TW] = p.twist
    P[_E] = p.hinge_offset * p.radius
    P[_OM] = p.omega
    P[_DPH] = p.swash_phase
    P[_HX:_HZ + 1] = p.hub
    P[_A], P[_AST], P[_ABL] = p.lift_slope, p.stall_angle, p.stall_blend
    P[_CD0], P[_CD1], P[_CD2] = p.cd0, p.cd1, p.cd2
    P[_RHO], P[_G] = p.rho, p.g
    P[_MF] = p.mass_fuselage
    P[_IXX:_IXZ + 1] = p.inertia
    P[_FX:_FZ + 1] = p.drag_area
    P[_TRR], P[_TRS], P[_TRO], P[_TRA] = p.tr_radius, p.tr_solidity, p.tr_omega, p.tr_lift_slope
    P[_TRX:_TRZ + 1] = p.tr_position
    P[_DYN] = 1.0 if p.dynamic_inflow else 0.0
    P[_HS], P[_RX] = p.harmonic_scale, p.radial_exponent
    P[_MB], P[_SB], P[_IB] = p.m_blade, p.S_beta, p.I_beta
    P[_KB], P[_CB] = p.flap_spring, p.flap_damper
    P[_PSI0] = psi0
    P[_MODE] = mode
    P[_LAG] = 1.0 if p.lag_enabled else 0.0
    P[_KZ], P[_CZ] = p.lag_spring, p.lag_damper
    P[_MZMAX] = p.lag_damper_limit
    harm = np.array(p.harmonics, dtype=float).reshape(-1, 3)
    seg = np.ascontiguousarray(np.vstack([p.r_seg, p.w_seg, p.r_seg ** p.radial_exponent]))
    if n_elastic(p) > 0:
        from .modal import N_POINTS, modal_block
        P[_NEF], P[_NEZ], P[_NQP] = p.elastic_flap_modes, p.elastic_lag_modes, N_POINTS
        P = np.concatenate([P, modal_block(p)])
    return P, seg, harm
