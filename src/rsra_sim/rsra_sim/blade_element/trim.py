"""Trim of the blade-element plant: level flight at a given airspeed (hover at 0 kt).

Unknowns: collective theta_C, cyclics A1s, B1s, tail-rotor pitch theta_TR, pitch and roll
attitude theta, phi. Equations: the six fuselage equations (X, Y, Z [lb], L, M, N [ft lb])
averaged over one rotor revolution with the fuselage held in its trim state (velocity along
the flight path, no rates), the blades, inflow and tail-rotor inflow on their periodic
solution. The periodic solution is found by marching the rotor (its modes decay within a few
revolutions: flap ~ gamma/16 Omega, inflow ~ 14 1/s in hover); Newton on the six unknowns with
a finite-difference Jacobian. Residuals are normalised by W (forces) and W R (moments).

Yaw is not a trim unknown (heading free, psi = 0) and sideslip is zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .params import BladeElementParams, TrimError

__all__ = ["TrimResult", "TrimError", "trim", "EQUATIONS", "UNKNOWNS"]

EQUATIONS = ("X", "Y", "Z", "L", "M", "N")
UNKNOWNS = ("theta_C", "A1s", "B1s", "theta_TR", "theta", "phi")
KT = 1.6878098571   # ft/s per knot
_STEPS_PER_REV = 256     # RK4 steps per revolution: the orbit agrees with 1024 to 1e-8 deg
_CONTINUATION_KT = 30.0  # a cold trim above this speed continues from hover in these steps


@dataclass(frozen=True)
class TrimResult:
    """Trimmed level flight.

    Attributes
    ----------
    speed_kt : float
    controls : ndarray (4,)   B1s, theta_C, A1s, theta_TR [rad] (simulator control order)
    theta, phi : float        pitch and roll attitude [rad]
    body_velocity : ndarray (3,)  u, v, w [ft/s]
    power_hp : float          main-rotor shaft power [hp]
    thrust_coefficient : float  C_T (aerodynamic, along the shaft)
    tail_thrust_lb : float
    residual : dict           equation -> revolution-averaged imbalance [lb | ft lb]
    residual_normalised : float   max of |forces|/W, |moments|/(W R)
    y0 : ndarray (n_y,)       periodic state at t = 0 (blade 1 at psi0)
    mbc_mean : ndarray (N,)   revolution mean of the MBC coordinates (the trim flapping)
    iterations : int
    jacobian : ndarray (6, 6) or None   d(normalised residual)/d(unknowns) last used by Newton
        (a nearby trim can start from it: ``trim(..., initial=this)``)
    """

    speed_kt: float
    controls: np.ndarray
    theta: float
    phi: float
    body_velocity: np.ndarray
    power_hp: float
    thrust_coefficient: float
    tail_thrust_lb: float
    residual: dict
    residual_normalised: float
    y0: np.ndarray
    mbc_mean: np.ndarray
    iterations: int
    jacobian: np.ndarray | None = None

    def table(self) -> str:
        """Human-readable trim table (degrees for display)."""
        d = np.degrees
        c = self.controls
        lines = [f"trim at {self.speed_kt:g} kt ({self.iterations} Newton iterations)",
                 f"  theta_C  {d(c[1]):8.3f} deg   (theta_0.75 = theta_C + 0.75 twist)",
                 f"  A1s      {d(c[2]):8.3f} deg",
                 f"  B1s      {d(c[0]):8.3f} deg",
                 f"  theta_TR {d(c[3]):8.3f} deg",
                 f"  theta    {d(self.theta):8.3f} deg",
                 f"  phi      {d(self.phi):8.3f} deg",
                 "  beta_0, beta_1c, beta_1s  " + ", ".join(f"{d(b):.3f}" for b in
                                                             self.mbc_mean[:3]) + " deg",
                 f"  C_T {self.thrust_coefficient:.5f}, tail-rotor thrust "
                 f"{self.tail_thrust_lb:.1f} lb, main-rotor power {self.power_hp:.0f} hp",
                 "  residual  " + ", ".join(f"{k} {v:+.2e}" for k, v in self.residual.items())
                 + f"  (max normalised {self.residual_normalised:.2e})"]
        return "\n".join(lines)


def body_velocity(speed_ft_s: float, theta: float, phi: float) -> np.ndarray:
    """Body-axis velocity of level flight along +x_earth (heading 0)."""
    V = speed_ft_s
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    # body = R_x(phi) R_y(theta) [V, 0, 0]
    return np.array([ct * V, sp * st * V, cp * st * V])


class _Marcher:
    """Periodic rotor solution with the fuselage held (kernel mode 1)."""

    def __init__(self, params: BladeElementParams, psi0: float, steps: int = _STEPS_PER_REV,
                 orbit_tolerance: float = 1e-11):
        self.p = params
        self.P, self.seg, self.harm = K.pack(params, mode=K.MODE_FROZEN, psi0=psi0)
        self.N = params.n_blades
        self.ny = K.state_size(params)
        self.kern = K.kernels_of(self.P)
        self.T = 2.0 * np.pi / params.omega
        self.steps = int(steps)
        self.tol = float(orbit_tolerance)
        self.h = self.T / self.steps
        self.W = np.zeros(K.scratch_size_of(params))
        self.samples = np.zeros((self.steps, self.ny))
        self.auxs = np.zeros((self.steps, K.NAUX))
        self.ys = np.zeros((self.steps, self.ny))
        self.y = self.initial_guess()

    def initial_guess(self):
        y = np.zeros(self.ny)
        ct = self.p.weight / self.p.thrust_scale()
        y[9 + 2 * self.N] = np.sqrt(ct / 2.0)
        y[9:9 + self.N] = 0.05
        return y

    def periodic(self, x, speed, max_revs=60):
        """March to the periodic orbit for unknowns x; returns the mean aux over one rev."""
        thC, A1s, B1s, thTR, th, ph = x
        uc = np.array([B1s, thC, A1s, thTR])
        y = self.y
        y[0:3] = body_velocity(speed, th, ph)
        y[3:6] = 0.0
        y[6], y[7], y[8] = ph, th, 0.0
        rot = slice(9, self.ny)
        for _ in range(max_revs):
            y_start = y[rot].copy()
            self.kern.march_rev(0.0, y, uc, self.h, self.steps, self.P, self.seg, self.harm,
                        self.samples, self.auxs, self.W, self.ys)
            if np.max(np.abs(y[rot] - y_start)) < self.tol:
                break
        return self.auxs.mean(axis=0), uc


def trim(params: BladeElementParams, speed_kt: float = 0.0, psi0: float = 0.0,
         tolerance: float | None = None, max_iterations: int | None = None,
         verbose: bool = False, initial: "TrimResult | None" = None,
         steps_per_rev: int = _STEPS_PER_REV, orbit_tolerance: float = 1e-11) -> TrimResult:
    """Trim level flight at ``speed_kt`` [kt]; see the module docstring.

    Parameters
    ----------
    params : BladeElementParams
    speed_kt : float
        Airspeed [kt]; above the continuation step without ``initial``, trimmed by
        continuation from hover.
    psi0 : float
        Blade-1 azimuth at t = 0 [rad].
    tolerance : float, optional
        Normalised residual bound (fraction of W, W R; default ``params.trim_tolerance``).
    max_iterations : int, optional
        Newton iterations (default ``params.trim_max_iterations``).
    verbose : bool
        Print each Newton iteration.
    initial : TrimResult, optional
        A trim at a nearby speed (or of nearby parameters) to start from (controls,
        attitudes, rotor state and its Newton Jacobian); sweeping the speed this way keeps
        Newton on the attached-flow branch at high speed.
    steps_per_rev : int
        RK4 steps per revolution of the periodic orbit.
    orbit_tolerance : float
        Max change of the rotor state over a revolution that counts as periodic; coarser
        values trade accuracy for speed (calibration loops).

    Returns
    -------
    TrimResult
        Controls [rad] in control order, attitudes, residuals, orbit start ``y0``.

    Raises
    ------
    TrimError
        When Newton does not bring the normalised residual below ``tolerance`` within
        ``max_iterations``; the message names the residual of every equation.
    """
    tol = params.trim_tolerance if tolerance is None else tolerance
    mit = params.trim_max_iterations if max_iterations is None else max_iterations
    if initial is None and speed_kt > _CONTINUATION_KT:
        # Newton from the momentum guess can leave the attached-flow branch at high speed:
        # continue from hover in steps of _CONTINUATION_KT instead
        for v in np.arange(0.0, float(speed_kt), _CONTINUATION_KT):
            initial = trim(params, float(v), psi0, tol, mit, verbose, initial, steps_per_rev,
                           orbit_tolerance)
    V = float(speed_kt) * KT
    m = _Marcher(params, psi0, steps_per_rev, orbit_tolerance)
    W, R = params.weight, params.radius
    scale = np.array([W, W, W, W * R, W * R, W * R])

    def F(x):
        aux, uc = m.periodic(x, V)
        return aux[9:15] / scale, aux

    x = _initial_unknowns(params, initial, m)
    J0 = None if initial is None or initial.jacobian is None else initial.jacobian.copy()
    x, r, aux, J, it = _newton(F, m, x, J0, tol, mit, verbose)
    res = dict(zip(EQUATIONS, (r * scale).tolist()))
    if not np.max(np.abs(r)) < tol:
        raise TrimError(f"trim at {speed_kt:g} kt did not converge in {mit} iterations "
                        f"(tolerance {tol:g} of W, W R)", res)
    return _result(params, m, x, r, aux, J, it, res, float(speed_kt), V, psi0)


def _initial_unknowns(params: BladeElementParams, initial: "TrimResult | None",
                      m: _Marcher) -> np.ndarray:
    """Newton's start: momentum collective, no cyclic, a tail-rotor pitch for the momentum
    torque; or a nearby trim's controls and attitudes (its rotor state copied into m)."""
    ct = params.weight / params.thrust_scale()
    sig, a = params.solidity, params.lift_slope
    lam = np.sqrt(ct / 2.0)
    th75 = 6.0 * ct / (sig * a) + 1.5 * lam
    x = np.array([th75 - 0.75 * params.twist, 0.0, 0.0, 0.1, 0.0, 0.0])
    if initial is not None:
        c = initial.controls
        x = np.array([c[1], c[2], c[0], c[3], initial.theta, initial.phi])
        if initial.y0.size == m.y.size:
            m.y[:] = initial.y0
    return x


def _newton(F, m: _Marcher, x: np.ndarray, J, tol: float, mit: int, verbose: bool):
    """Newton on the six unknowns, finite-difference Jacobian (renewed every 4 iterations),
    steps limited to 0.1 rad. Returns (x, normalised residual, mean aux, J, iterations)."""
    r, aux = F(x)
    it = 0
    for it in range(1, mit + 1):
        if np.max(np.abs(r)) < tol:
            it -= 1
            break
        if J is None or it % 4 == 0:
            J = np.empty((6, 6))
            y_save = m.y.copy()
            for j in range(6):
                dx = np.zeros(6)
                dx[j] = 1e-5
                m.y[:] = y_save
                rj, _ = F(x + dx)
                J[:, j] = (rj - r) / 1e-5
            m.y[:] = y_save
        step = np.linalg.solve(J, -r)
        lim = 0.1
        if np.max(np.abs(step)) > lim:
            step *= lim / np.max(np.abs(step))
        x = x + step
        r, aux = F(x)
        if verbose:
            print(f"trim it {it}: max |res| {np.max(np.abs(r)):.3e}")
        if np.max(np.abs(r)) < tol:
            break
    return x, r, aux, J, it


def _result(params: BladeElementParams, m: _Marcher, x, r, aux, J, it: int, res: dict,
            speed_kt: float, V: float, psi0: float) -> TrimResult:
    """The trim result at the solution: one more revolution for the mean MBC flapping, the
    periodic state at t = 0."""
    from rsra_common.mbc import mbc_inverse_matrix
    y0 = m.y.copy()
    thC, A1s, B1s, thTR, th, ph = x
    N = params.n_blades
    psi = psi0 + params.omega * m.h * np.arange(m.steps)
    yt = y0.copy()
    uc = np.array([B1s, thC, A1s, thTR])
    m.kern.march_rev(0.0, yt, uc, m.h, m.steps, m.P, m.seg, m.harm, m.samples, m.auxs, m.W,
                     m.ys)
    yy = m.ys
    mbc = np.array([mbc_inverse_matrix(N, ps) @ yy[k, 9:9 + N] for k, ps in enumerate(psi)])
    power = aux[7] * params.omega / 550.0
    return TrimResult(speed_kt=speed_kt, controls=uc, theta=float(th), phi=float(ph),
                      body_velocity=body_velocity(V, th, ph), power_hp=float(power),
                      thrust_coefficient=float(aux[6]), tail_thrust_lb=float(aux[8]),
                      residual=res, residual_normalised=float(np.max(np.abs(r))), y0=y0,
                      mbc_mean=mbc.mean(axis=0), iterations=it,
                      jacobian=None if J is None else J.copy())


def steady_cyclic_response(params: BladeElementParams, tr: TrimResult, step: float = 0.01):
    """Steady hub force and disc tilt per cyclic input with the fuselage held in its trim
    state (kernel mode 1, the rotor marched to its periodic orbit, revolution means).

    Returns ``{"A1s": (dF, dbeta), "B1s": (dF, dbeta)}``: dF (2,) the change of the rotor's
    in-plane hub force (x, y body axes) per unit aircraft weight, dbeta (2,) the change of
    (beta_1c, beta_1s) [rad], both per ``step`` [rad] of input. A thrust vector that tilts
    with the disc gives |dF| = |dbeta| along (-dbeta_1c, +dbeta_1s)."""
    from rsra_common.mbc import mbc_inverse_matrix
    m = _Marcher(params, 0.0)
    c = tr.controls
    x0 = np.array([c[1], c[2], c[0], c[3], tr.theta, tr.phi])
    V = tr.speed_kt * KT
    N = params.n_blades
    psi = params.omega * m.h * np.arange(m.steps)
    Li = np.array([mbc_inverse_matrix(N, ps) for ps in psi])

    def mean(x):
        m.y[:] = tr.y0
        aux, _ = m.periodic(x, V)
        mb = np.einsum("kij,kj->ki", Li, m.ys[:, 9:9 + N]).mean(axis=0)
        return aux[0:2] / params.weight, mb[1:3]
    F0, b0 = mean(x0)
    out = {}
    for name, k in (("A1s", 1), ("B1s", 2)):
        x = x0.copy()
        x[k] += step
        F, b = mean(x)
        out[name] = (F - F0, b - b0)
    return out
