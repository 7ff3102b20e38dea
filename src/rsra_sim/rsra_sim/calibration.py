"""Closed-form periodic steady state of plant + SAS under the airloads, and the calibration
that produced the default airload amplitudes in config/simulator.yaml.

The periodic response of the stable plant + SAS to ``w' = S w`` is ``X = Pi w`` with
``A_cl Pi - Pi S = -A_xw`` (Sylvester); each acceleration is then a fixed combination of the
exosystem columns, i.e. a phasor per harmonic. Phasor convention: ``y(t) = Re(Y e^{j h W t})``,
so a (cos, sin) coefficient pair (c, s) is ``Y = c - j s``.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from rsra_common.interfaces import ACCEL_FIELDS
from rsra_common.model import RotorcraftModel

from .airloads import AirloadSpec, Harmonic
from .plant import LinearPlant
from .sas import SasGains, gain_matrices

__all__ = ["steady_state_phasors", "calibrate_airloads"]


def steady_state_phasors(model: RotorcraftModel, airloads: AirloadSpec, gains: SasGains,
                         omega: float | None = None) -> dict:
    """Steady-state acceleration phasors of plant + SAS under the airloads.

    Parameters
    ----------
    model : RotorcraftModel
    airloads : AirloadSpec
    gains : SasGains
        A disabled SAS is taken as zero gains (its roll-rate filter state stays).
    omega : float, optional
        Plant rotor speed [rad/s]; default the model's.

    Returns
    -------
    dict
        ``{(channel, h_per_rev): complex}`` over ACCEL_FIELDS and the exosystem's
        harmonics (h = 0 for a constant), ``y(t) = Re(Y e^{j h W t})``
        [ft/s^2, rad/s^2].

    Raises
    ------
    ValueError
        From :class:`LinearPlant` (fewer than 3 blades).
    scipy.linalg.LinAlgError
        If the Sylvester equation is singular (a closed-loop pole on a forcing
        frequency).
    """
    from .plant import RotorPerturbation
    pl = LinearPlant(model, airloads, dt=1e-3,
                     perturbation=RotorPerturbation(omega_rad_s=omega))
    A, B, n, iw = pl.A, pl.B, model.n_states, pl.i_w
    nX = A.shape[0]
    Kx, kf = gain_matrices(model, gains)
    if not gains.enabled:
        Kx, kf = Kx * 0, kf * 0
    tau = 1.0 / (2.0 * np.pi * gains.roll_rate_lowpass_hz)
    Acl = np.zeros((nX + 1, nX + 1))
    Acl[:nX, :nX] = A
    Acl[:nX, :n] += B @ Kx
    Acl[:nX, nX] = B @ kf
    Acl[nX, model.state_index("p")] = 1.0 / tau
    Acl[nX, nX] = -1.0 / tau
    keep = [i for i in range(nX + 1) if not (iw <= i < nX) and i != pl.i_psi]
    wi = list(range(iw, nX))
    Pi = scipy.linalg.solve_sylvester(Acl[np.ix_(keep, keep)], -pl.exo.S, -Acl[np.ix_(keep, wi)])
    out = {}
    for ch in ACCEL_FIELDS:
        r = model.accel_row(ch)
        row = Acl[r, keep] @ Pi + Acl[r, wi]
        for j, (h, kind) in enumerate(pl.exo.columns):
            if kind == "cos":
                out[(ch, h)] = complex(row[j], -row[j + 1])
            elif kind == "const":
                out[(ch, 0)] = complex(row[j], 0.0)
    return out


def calibrate_airloads(model: RotorcraftModel, gains: SasGains, targets: dict,
                       collective_flap: dict, damping: float = 35.5, stiffness: float = 597.0):
    """Solve the blade airload amplitudes that give target steady-state phasors.

    For each fixed-frame multiple j N/rev (j = 1, 2): the flap harmonics ``jN - 1`` and
    ``jN + 1`` (4 real unknowns) are solved to give the ``p_dot`` and ``q_dot`` phasors,
    with the given collective flap harmonic ``jN`` present, and the hub shear at ``jN``
    (2 unknowns) then sets the ``w_dot`` phasor.

    Parameters
    ----------
    model : RotorcraftModel
    gains : SasGains
    targets : dict
        ``(channel, h) -> complex phasor`` for channels p_dot, q_dot, w_dot at h = N
        and 2N [ft/s^2, rad/s^2].
    collective_flap : dict
        ``h -> (cos, sin)`` of the collective flap harmonic at h = N and 2N [rad/s^2].
    damping, stiffness : float
        Blade flap c [1/s] and k [1/s^2] of the resulting spec.

    Returns
    -------
    AirloadSpec

    Raises
    ------
    KeyError
        If ``targets`` or ``collective_flap`` lacks an entry at N or 2N.
    numpy.linalg.LinAlgError
        If the response matrices are singular.
    """
    N = model.n_blades
    flap, shear = [], []
    for j in (1, 2):
        h = j * N

        def spec_of(params, sh=(0.0, 0.0), coll=True):
            fl = [Harmonic(h - 1, params[0], params[1]), Harmonic(h + 1, params[2], params[3])]
            if coll:
                fl.append(Harmonic(h, *collective_flap[h]))
            return AirloadSpec(flap=tuple(fl), hub_shear=(Harmonic(h, *sh),),
                               flap_damping=damping, flap_stiffness=stiffness)

        def resp(spec):
            ph = steady_state_phasors(model, spec, gains)
            return np.array([ph.get(("p_dot", h), 0j), ph.get(("q_dot", h), 0j),
                             ph.get(("w_dot", h), 0j)])

        base = resp(spec_of(np.zeros(4)))
        M = np.array([resp(spec_of(np.eye(4)[i], coll=False)) for i in range(4)]).T   # (3, 4)
        tgt = np.array([targets[("p_dot", h)], targets[("q_dot", h)]]) - base[:2]
        Mr = np.vstack([M[:2].real, M[:2].imag])
        params = np.linalg.solve(Mr, np.concatenate([tgt.real, tgt.imag]))
        w_flap = base[2] + M[2] @ params
        Sh = np.array([resp(spec_of(np.zeros(4), sh, coll=False))[2]
                       for sh in ((1.0, 0.0), (0.0, 1.0))])
        tw = targets[("w_dot", h)] - w_flap
        cs = np.linalg.solve(np.array([[Sh[0].real, Sh[1].real], [Sh[0].imag, Sh[1].imag]]),
                             [tw.real, tw.imag])
        flap += [Harmonic(h - 1, params[0], params[1]), Harmonic(h, *collective_flap[h]),
                 Harmonic(h + 1, params[2], params[3])]
        shear.append(Harmonic(h, cs[0], cs[1]))
    return AirloadSpec(flap=tuple(flap), hub_shear=tuple(shear), flap_damping=damping,
                       flap_stiffness=stiffness)
