"""Rotating-beam frequencies by Rayleigh-Ritz with a polynomial basis: the independent check
of :mod:`rsra_sim.blade_element.beam_modes`.

Same physics, different route. Basis over the whole span, ``x = (r - r_0)/L``:
``x P_k(2x - 1)`` (hinged root: w(0) = 0, the moment condition is natural) or
``x^2 P_k(2x - 1)`` (clamped), P_k Legendre. Integrals by composite Gauss-Legendre that
ignores the table stations. The centrifugal stiffening is not formed from the tension: it is
the work of the centrifugal force on the radial foreshortening
``u(rho) = -1/2 integral_0^rho w'^2 dr``, i.e.

    U_c = 1/2 Omega^2 integral m(rho) rho [integral_{r_0}^{rho} w'(r)^2 dr] d rho,

with the inner integral the exact antiderivative of the basis polynomials (integrating by
parts gives the FE's ``1/2 integral T w'^2``, so the two agree only if both are right).
Units: ft, slug, lb, s, rad.
"""
from __future__ import annotations

import functools

import numpy as np
import scipy.linalg
from numpy.polynomial import Legendre

from .beam_modes import RotatingBeam

__all__ = ["ritz_frequencies"]


def _basis(n_terms: int, root: str, L: float) -> list[Legendre]:
    """Legendre series on [0, L] in s = r - r_0 [ft] (stable products and integrals)."""
    x = Legendre([0.5, 0.5], domain=[0.0, L])          # s / L
    lift = x if root == "hinged" else x * x
    return [lift * Legendre([0.0] * k + [1.0], domain=[0.0, L]) for k in range(n_terms)]


def _quadrature(L: float, pieces: int = 64, points: int = 8):
    g, w = np.polynomial.legendre.leggauss(points)
    edges = np.linspace(0.0, L, pieces + 1)
    h = np.diff(edges)
    s = (edges[:-1, None] + 0.5 * h[:, None] * (g[None, :] + 1.0)).ravel()
    ws = (0.5 * h[:, None] * w[None, :]).ravel()
    return s, ws


@functools.lru_cache(maxsize=8)
def _basis_integrals(n_terms: int, root: str, L: float):
    """Quadrature points s and weights, basis values, second derivatives, the foreshortening
    integrals ``G_ij(s) = integral_0^s phi_i' phi_j'`` and the root slopes (independent of the
    blade's distributions and of Omega, so computed once per geometry)."""
    basis = _basis(n_terms, root, L)
    d1 = [p.deriv() for p in basis]
    s, ws = _quadrature(L)
    phi = np.array([p(s) for p in basis])
    B = np.array([p.deriv(2)(s) for p in basis])
    G = np.empty((n_terms, n_terms, s.size))
    for i in range(n_terms):
        for j in range(i, n_terms):
            G[i, j] = G[j, i] = (d1[i] * d1[j]).integ(lbnd=0.0)(s)
    slope0 = np.array([p(0.0) for p in d1])
    return s, ws, phi, B, G, slope0


def ritz_frequencies(beam: RotatingBeam, omega: float, n_modes: int = 4,
                     n_terms: int = 14) -> np.ndarray:
    """The ``n_modes`` lowest frequencies [rad/s] at rotor speed ``omega`` [rad/s].

    Parameters
    ----------
    beam : RotatingBeam
    omega : float
        Rotor speed [rad/s].
    n_modes : int
        Frequencies wanted.
    n_terms : int
        Polynomial terms of the Rayleigh-Ritz basis.

    Returns
    -------
    ndarray (n_modes,)
        Ascending [rad/s] (negative eigenvalues clipped to 0).

    Raises
    ------
    ValueError
        If ``n_terms < n_modes``.
    """
    if n_terms < n_modes:
        raise ValueError("n_terms must be >= n_modes")
    r0, L = float(beam.r_ft[0]), beam.length
    s, ws, phi, B, G, slope0 = _basis_integrals(n_terms, beam.root, L)
    m = beam.mass_at(r0 + s)
    ei = beam.ei_at(r0 + s)
    M = (phi * (ws * m)) @ phi.T
    K = (B * (ws * ei)) @ B.T
    K += omega ** 2 * np.einsum("ijs,s->ij", G, ws * m * (r0 + s))
    if beam.in_plane:
        K -= omega ** 2 * M
    if beam.root == "hinged":
        K += beam.hinge_spring_ft_lb_rad * np.outer(slope0, slope0)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(np.clip(lam, 0.0, None))
