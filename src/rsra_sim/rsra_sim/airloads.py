"""Blade-level periodic flap airloads and their exact exosystem representation.

Each blade i = 1..N at azimuth ``psi_i = psi_0 + Omega t + 2 pi (i-1)/N`` [rad] carries

* a flap forcing (generalised flap moment per unit flap inertia) [rad/s^2]
  ``f_i = sum_h a_h cos(h psi_i) + b_h sin(h psi_i)``, and
* a vertical hub shear [ft/s^2 contribution to w_dot, positive down (+w)]
  ``s_i = sum_h c_h cos(h psi_i) + d_h sin(h psi_i)``.

Summed over the blades they force (see PHYSICS.md for the derivation):

* the model's rotor rows: ``beta_0'' += (1/N) sum f_i``,
  ``beta_1c'' += (2/N) sum f_i cos psi_i``, ``beta_1s'' += (2/N) sum f_i sin psi_i``;
* the higher MBC coordinates that the 14-state model lacks (``beta_nc, beta_ns`` for
  ``2 <= n <= (N-1)/2`` and the reactionless ``beta_N/2`` for even N), modelled as the uncoupled
  blade flap equation ``beta'' + c beta' + k beta = f`` transformed to MBC;
* the fuselage: ``w_dot += sum s_i``.

Because ``sum_i cos(m psi_i)`` is ``N cos(m psi_1)`` when N divides m and 0 otherwise, only
multiples of N/rev reach the model rows (fuselage and the 0/1c/1s rotor rows).

All of it is a trigonometric polynomial in t, represented exactly as an autonomous linear
exosystem ``d(t) = C_d w(t)``, ``w' = S w``, ``w = [1?, cos(w_1 t), sin(w_1 t), ...]``, with S
block-diagonal rotation generators ``[[0, -w_j], [w_j, 0]]``. The plant can then be discretised
exactly (matrix exponential of the joint [x; w] system).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rsra_common.mbc import blade_azimuths, mbc_inverse_matrix, mbc_names

__all__ = ["Harmonic", "AirloadSpec", "Exosystem", "higher_mbc_names", "higher_mbc_dynamics",
           "build_exosystem", "blade_flap_forcing", "blade_hub_shear"]


@dataclass(frozen=True)
class Harmonic:
    """One rotating-frame harmonic ``cos * cos(h psi) + sin * sin(h psi)``.

    Attributes
    ----------
    harmonic : int
        h [per rev], integer >= 0.
    cos, sin : float
        Amplitudes in the unit of the load (rad/s^2 for flap forcing, ft/s^2 for hub
        shear).
    """

    harmonic: int
    cos: float = 0.0
    sin: float = 0.0


@dataclass(frozen=True)
class AirloadSpec:
    """Blade airloads and the higher-MBC blade model.

    Attributes
    ----------
    flap : tuple of Harmonic
        Flap forcing per blade [rad/s^2].
    hub_shear : tuple of Harmonic
        Vertical hub shear per blade [ft/s^2 into w_dot].
    flap_damping : float
        c of the uncoupled blade flap equation [1/s] (model beta_0 row: 35.5).
    flap_stiffness : float
        k of the uncoupled blade flap equation [1/s^2] (model beta_0 row: 597).
    azimuth0_rad : float
        Azimuth of blade 1 at t = 0 [rad].
    """

    flap: tuple[Harmonic, ...] = ()
    hub_shear: tuple[Harmonic, ...] = ()
    flap_damping: float = 35.5
    flap_stiffness: float = 597.0
    azimuth0_rad: float = 0.0


def blade_flap_forcing(spec: AirloadSpec, n_blades: int, psi1: float) -> np.ndarray:
    """Flap forcing of each blade at a blade-1 azimuth.

    Parameters
    ----------
    spec : AirloadSpec
        Its ``flap`` harmonics.
    n_blades : int
        N.
    psi1 : float
        Blade-1 azimuth [rad].

    Returns
    -------
    ndarray, shape (N,)
        ``f_i`` [rad/s^2], blade 1 first.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    return _blade_sum(spec.flap, blade_azimuths(n_blades, psi1))


def blade_hub_shear(spec: AirloadSpec, n_blades: int, psi1: float) -> np.ndarray:
    """Vertical hub shear of each blade at a blade-1 azimuth.

    Parameters
    ----------
    spec : AirloadSpec
        Its ``hub_shear`` harmonics.
    n_blades : int
        N.
    psi1 : float
        Blade-1 azimuth [rad].

    Returns
    -------
    ndarray, shape (N,)
        ``s_i`` [ft/s^2 into w_dot, positive down], blade 1 first.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    return _blade_sum(spec.hub_shear, blade_azimuths(n_blades, psi1))


def _blade_sum(harmonics, psi: np.ndarray) -> np.ndarray:
    out = np.zeros_like(psi)
    for hm in harmonics:
        out += hm.cos * np.cos(hm.harmonic * psi) + hm.sin * np.sin(hm.harmonic * psi)
    return out


def higher_mbc_names(n_blades: int) -> list[str]:
    """MBC coordinates beyond beta_0, beta_1c, beta_1s.

    Parameters
    ----------
    n_blades : int
        N.

    Returns
    -------
    list of str
        ``mbc_names(N)[3:]``: ``[]`` for N = 3 (and N = 2).

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    return mbc_names(n_blades)[3:]


def higher_mbc_dynamics(n_blades: int, omega: float, damping: float, stiffness: float) -> np.ndarray:
    """State matrix of the higher MBC coordinates, state ``[q; q_dot]`` with q = higher_mbc_names.

    From ``beta_i'' + c beta_i' + k beta_i = f_i`` with
    ``beta_i = ... + beta_nc cos(n psi_i) + beta_ns sin(n psi_i)`` and ``psi_i' = Omega``::

        beta_nc'' = -(k - n^2 W^2) beta_nc - c n W beta_ns - c beta_nc' - 2 n W beta_ns' + f_nc
        beta_ns'' = -(k - n^2 W^2) beta_ns + c n W beta_nc - c beta_ns' + 2 n W beta_nc' + f_ns
        beta_N/2'' = -k beta_N/2 - c beta_N/2' + f_N/2

    Parameters
    ----------
    n_blades : int
        N.
    omega : float
        Rotor speed W [rad/s].
    damping : float
        Blade flap c [1/s].
    stiffness : float
        Blade flap k [1/s^2].

    Returns
    -------
    A : ndarray, shape (2 nh, 2 nh)
        With nh = N - 3 (N >= 3) [1/s, 1/s^2].

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.

    Notes
    -----
    n = 1 with the coning-row c = 35.5, k = 597 does not reproduce the model's cyclic
    rows: only the kinematic 2 Omega agrees; the cyclic-row blade is c = 26.95,
    k = 533.8, see PHYSICS.md and :func:`rsra_common.rotor_params.derive_flap_parameters`.
    """
    names = higher_mbc_names(n_blades)
    nh = len(names)
    A = np.zeros((2 * nh, 2 * nh))
    A[:nh, nh:] = np.eye(nh)
    c, k, W = damping, stiffness, omega
    for j, name in enumerate(names):
        r = nh + j
        A[r, nh + j] = -c
        if name.endswith("c"):
            n = int(name[5:-1])
            A[r, j] = -(k - n * n * W * W)
            A[r, j + 1] = -c * n * W
            A[r, nh + j + 1] = -2.0 * n * W
        elif name.endswith("s"):
            n = int(name[5:-1])
            A[r, j] = -(k - n * n * W * W)
            A[r, j - 1] = c * n * W
            A[r, nh + j - 1] = 2.0 * n * W
        else:  # reactionless beta_N/2: no azimuth dependence
            A[r, j] = -k
    return A


@dataclass
class Exosystem:
    """Exact generator of the periodic forcing: ``w' = S w``, ``d = C w``.

    Attributes
    ----------
    frequencies_rad_s : ndarray, shape (nf,)
        Fixed-frame frequencies present (0 = a constant) [rad/s].
    harmonics_per_rev : ndarray, shape (nf,)
        The same as integer multiples of Omega.
    S : ndarray, shape (nw, nw)
        Block-diagonal rotation generators [rad/s].
    w0 : ndarray, shape (nw,)
        Exosystem state at t = 0: 1 for a constant, (1, 0) for each (cos, sin) pair.
    C_mbc : ndarray, shape (N, nw)
        Forcing of all N MBC coordinate equations [rad/s^2].
    C_w_dot : ndarray, shape (nw,)
        Summed hub shear into w_dot [ft/s^2].
    """

    omega: float
    n_blades: int
    frequencies_rad_s: np.ndarray
    harmonics_per_rev: np.ndarray
    S: np.ndarray
    w0: np.ndarray
    C_mbc: np.ndarray
    C_w_dot: np.ndarray
    #: (harmonic per rev, 'const'|'cos'|'sin') of each column
    columns: list[tuple[int, str]] = field(default_factory=list)

    @property
    def n_exo(self) -> int:
        """Number of exosystem states nw."""
        return self.S.shape[0]

    def state(self, t: float) -> np.ndarray:
        """Exosystem state ``w(t)`` in closed form.

        Parameters
        ----------
        t : float
            Time since t = 0 [s].

        Returns
        -------
        ndarray, shape (nw,)
            1 for a constant column, ``cos``/``sin`` of ``h omega t`` for the others.
        """
        out = np.empty(self.n_exo)
        for j, (h, kind) in enumerate(self.columns):
            ang = h * self.omega * t
            out[j] = 1.0 if kind == "const" else (np.cos(ang) if kind == "cos" else np.sin(ang))
        return out


def _mbc_forcing_direct(spec: AirloadSpec, n: int, omega: float, t: np.ndarray):
    """MBC forcing (N, len t) and summed hub shear (len t,) by the explicit blade sum."""
    f = np.empty((n, t.size))
    s = np.empty(t.size)
    for j, tj in enumerate(t):
        psi1 = spec.azimuth0_rad + omega * tj
        f[:, j] = mbc_inverse_matrix(n, psi1) @ blade_flap_forcing(spec, n, psi1)
        s[j] = blade_hub_shear(spec, n, psi1).sum()
    return f, s


def build_exosystem(spec: AirloadSpec, n_blades: int, omega: float, tol: float = 1e-12) -> Exosystem:
    """Exosystem of the blade-summed airloads at rotor speed ``omega``.

    The MBC forcing is a trigonometric polynomial in t with integer per-rev frequencies up
    to ``h_max + N/2``; it is sampled over one revolution with more points than the
    Nyquist count and projected onto the (orthogonal) basis, which is exact to round-off.
    Frequencies whose coefficients vanish (``|.| < tol * max``) are dropped, so the test of
    which harmonics reach the fuselage reads directly off ``columns``.

    Parameters
    ----------
    spec : AirloadSpec
    n_blades : int
        N.
    omega : float
        Rotor speed [rad/s], nonzero (not checked).
    tol : float
        Relative threshold below which a coefficient is zero.

    Returns
    -------
    Exosystem

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = int(n_blades)
    hmax = max([hm.harmonic for hm in spec.flap + spec.hub_shear] + [0])
    fmax = hmax + n // 2 + 1
    m = 2 * fmax + 4
    t = np.arange(m) * (2.0 * np.pi / omega) / m
    cols = [(0, "const")]
    for h in range(1, fmax + 1):
        cols += [(h, "cos"), (h, "sin")]
    basis = np.empty((m, len(cols)))
    for j, (h, kind) in enumerate(cols):
        ang = h * omega * t
        basis[:, j] = 1.0 if kind == "const" else (np.cos(ang) if kind == "cos" else np.sin(ang))
    f, s = _mbc_forcing_direct(spec, n, omega, t)
    data = np.vstack([f, s[None, :]])                    # (N + 1, m)
    coef = np.linalg.lstsq(basis, data.T, rcond=None)[0].T  # (N + 1, ncols)
    scale = max(np.abs(coef).max(), 1e-300)
    coef[np.abs(coef) < tol * scale] = 0.0
    keep_h = sorted({h for j, (h, _k) in enumerate(cols) if np.any(coef[:, j] != 0.0)})
    keep = [j for j, (h, _k) in enumerate(cols) if h in keep_h]
    columns = [cols[j] for j in keep]
    nw = len(columns)
    S = np.zeros((nw, nw))
    w0 = np.zeros(nw)
    for j, (h, kind) in enumerate(columns):
        if kind in ("const", "cos"):
            w0[j] = 1.0
        if kind == "cos":  # d/dt cos = -w sin, d/dt sin = w cos
            S[j, j + 1] = -h * omega
            S[j + 1, j] = h * omega
    C = coef[:, keep]
    return Exosystem(omega=float(omega), n_blades=n,
                     frequencies_rad_s=np.array([h * omega for h in keep_h], dtype=float),
                     harmonics_per_rev=np.array(keep_h, dtype=int), S=S, w0=w0,
                     C_mbc=C[:n].copy(), C_w_dot=C[n].copy(), columns=columns)
