"""Rotating-beam modes of one blade by finite elements (flap or in-plane bending).

Euler-Bernoulli beam from the root (the hinge of an articulated blade, at ``r_ft[0]`` from the
shaft) to the tip ``r_ft[-1]``, rotating at ``Omega`` about the shaft, with non-uniform mass
per length m(r) and bending stiffness EI(r), both piecewise linear in r between the table
stations. The out-of-plane (flap) deflection w(r, t) obeys

    (EI w'')'' - (T w')' + m w_tt = 0,     T(r) = Omega^2 integral_r^R m(rho) rho d rho,

and the in-plane (lag) deflection the same with ``- m Omega^2 w`` added (the centrifugal force
has a component along the in-plane deflection). Root ``hinged``: w = 0 and EI w'' = K_h w'
(a rotational hinge spring, 0 for a free hinge), so the rigid rotation about the hinge is the
first mode (``nu^2 = 1 + e S/I + K_h/(I Omega^2)`` in flap, ``e S/I + ...`` in lag, exactly so
for a rigid blade); ``clamped``: w = w' = 0. Tip free.

Discretisation: cubic Hermite elements (nodal w, w'), consistent mass, geometric
(centrifugal) stiffness ``integral T N' N'^T``; the mesh holds every table station, so m, EI are
linear and T cubic in each element and the 4-point Gauss rule integrates every matrix exactly.
The tension is integrated in closed form (Simpson is exact for the quadratic ``m rho``).
Independent check: :mod:`rsra_sim.blade_element.beam_ritz` (polynomial Rayleigh-Ritz, the
centrifugal term as the work on the radial foreshortening instead of the tension).
Units: ft, slug, lb, s, rad.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["RotatingBeam", "BeamModes", "tension", "fe_matrices", "solve_modes", "shapes_at",
           "modal_mass_integrals", "coriolis_integrals", "ROOTS"]

ROOTS = ("hinged", "clamped")
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class RotatingBeam:
    """One blade's structural description for a bending direction.

    Attributes
    ----------
    r_ft : ndarray (n,)
        Table stations, distance from the shaft [ft], strictly increasing; ``r_ft[0]`` is the
        root (hinge) and ``r_ft[-1]`` the tip.
    mass_slug_ft : ndarray (n,)
        Mass per length at the stations [slug/ft], > 0; linear between stations.
    ei_lb_ft2 : ndarray (n,)
        Bending stiffness at the stations [lb ft^2], >= 0; linear between stations.
    root : {'hinged', 'clamped'}
    hinge_spring_ft_lb_rad : float
        Rotational spring at a hinged root [ft lb/rad].
    in_plane : bool
        True for lag (in-plane) bending: adds the ``- m Omega^2`` softening.
    """

    r_ft: np.ndarray
    mass_slug_ft: np.ndarray
    ei_lb_ft2: np.ndarray
    root: str = "hinged"
    hinge_spring_ft_lb_rad: float = 0.0
    in_plane: bool = False

    def __post_init__(self) -> None:
        r = np.asarray(self.r_ft, float)
        m = np.asarray(self.mass_slug_ft, float)
        ei = np.asarray(self.ei_lb_ft2, float)
        if r.ndim != 1 or r.size < 2 or m.shape != r.shape or ei.shape != r.shape:
            raise ValueError("r_ft, mass_slug_ft and ei_lb_ft2 must be 1-D of one length >= 2")
        if np.any(np.diff(r) <= 0) or r[0] < 0:
            raise ValueError("r_ft must be >= 0 and strictly increasing")
        if np.any(m <= 0) or np.any(ei < 0):
            raise ValueError("mass must be > 0 and EI >= 0 at every station")
        if self.root not in ROOTS:
            raise ValueError(f"root must be one of {ROOTS}, got {self.root!r}")
        if self.hinge_spring_ft_lb_rad < 0:
            raise ValueError("hinge_spring_ft_lb_rad must be >= 0")
        object.__setattr__(self, "r_ft", r)
        object.__setattr__(self, "mass_slug_ft", m)
        object.__setattr__(self, "ei_lb_ft2", ei)

    @property
    def length(self) -> float:
        """Root-to-tip length of the table [ft]."""
        return float(self.r_ft[-1] - self.r_ft[0])

    def mass_at(self, r: np.ndarray) -> np.ndarray:
        """Mass per length [slug/ft] at radii ``r``, linear between stations.

        Parameters
        ----------
        r : ndarray
            Radii [ft] (held at the end values outside the table).

        Returns
        -------
        ndarray
            Shape of ``r``.
        """
        return np.interp(r, self.r_ft, self.mass_slug_ft)

    def ei_at(self, r: np.ndarray) -> np.ndarray:
        """Bending stiffness EI [lb ft^2] at radii ``r``, linear between stations.

        Parameters
        ----------
        r : ndarray
            Radii [ft] (held at the end values outside the table).

        Returns
        -------
        ndarray
            Shape of ``r``.
        """
        return np.interp(r, self.r_ft, self.ei_lb_ft2)


@dataclass(frozen=True)
class BeamModes:
    """Rotating modes at one rotor speed.

    Attributes
    ----------
    omega_rotor : float            rotor speed [rad/s]
    frequency_rad_s : ndarray (k,) natural frequencies, ascending [rad/s]
    node_r_ft : ndarray (n,)       FE node radii [ft]
    shape : ndarray (k, n)         deflection at the nodes, tip = +1 [ft per unit q]
    slope : ndarray (k, n)         its radial derivative [1/ft]
    generalized_mass : ndarray (k,) ``integral m phi^2 dr`` with that scaling [slug]
    """

    omega_rotor: float
    frequency_rad_s: np.ndarray
    node_r_ft: np.ndarray
    shape: np.ndarray
    slope: np.ndarray
    generalized_mass: np.ndarray

    @property
    def per_rev(self) -> np.ndarray:
        """Frequencies per rev (omega / Omega); inf at Omega = 0."""
        with np.errstate(divide="ignore"):
            return self.frequency_rad_s / self.omega_rotor

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.frequency_rad_s / (2.0 * np.pi)


def tension(beam: RotatingBeam, omega: float, r: np.ndarray) -> np.ndarray:
    """Centrifugal tension ``T(r) = Omega^2 integral_r^tip m rho d rho`` [lb], exact for the
    piecewise-linear m (Simpson's rule on each piece), shape of ``r``.

    Parameters
    ----------
    beam : RotatingBeam
    omega : float
        Rotor speed [rad/s].
    r : array_like
        Radii [ft], clipped to the beam's root and tip.

    Returns
    -------
    ndarray
        Tension [lb], shape of ``r`` (0 at the tip).
    """
    rt = beam.r_ft
    r = np.clip(np.asarray(r, float), rt[0], rt[-1])

    def piece(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        c = 0.5 * (a + b)
        f = [beam.mass_at(x) * x for x in (a, b, c)]
        return (b - a) / 6.0 * (f[0] + f[1] + 4.0 * f[2])

    whole = piece(rt[:-1], rt[1:])
    outboard = np.concatenate([np.cumsum(whole[::-1])[::-1], [0.0]])   # from station i to tip
    k = np.clip(np.searchsorted(rt, r, side="right") - 1, 0, rt.size - 2)
    return omega ** 2 * (piece(r, rt[k + 1]) + outboard[k + 1])


def _mesh(beam: RotatingBeam, n_elements: int) -> np.ndarray:
    uniform = np.linspace(beam.r_ft[0], beam.r_ft[-1], n_elements + 1)
    nodes = np.union1d(uniform, beam.r_ft)
    keep = np.concatenate([[True], np.diff(nodes) > 1e-9 * beam.length])
    return nodes[keep]


def _hermite(xi: np.ndarray, h: float):
    """Cubic Hermite functions and their first and second r-derivatives at xi in [0, 1]."""
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, h * (-xi**2 + xi**3)])
    dN = np.array([-6 * xi + 6 * xi**2, h * (1 - 4 * xi + 3 * xi**2),
                   6 * xi - 6 * xi**2, h * (-2 * xi + 3 * xi**2)]) / h
    d2N = np.array([-6 + 12 * xi, h * (-4 + 6 * xi), 6 - 12 * xi, h * (-2 + 6 * xi)]) / h**2
    return N, dN, d2N


def fe_matrices(beam: RotatingBeam, omega: float, n_elements: int = 40):
    """Assembled FE matrices over every nodal DOF (w_0, w'_0, w_1, ...), no constraints.

    Parameters
    ----------
    beam : RotatingBeam
    omega : float
        Rotor speed [rad/s] (tension; in-plane softening).
    n_elements : int
        Uniform elements before the table stations are added as nodes.

    Returns
    -------
    nodes : ndarray (n,)     node radii [ft]
    M : ndarray (2n, 2n)     consistent mass [slug]
    K_elastic : ndarray      bending stiffness (with the hinge spring on w'_0) [lb/ft]
    K_rotation : ndarray     centrifugal stiffening (tension), minus ``Omega^2 M`` in plane
    """
    nodes = _mesh(beam, n_elements)
    ndof = 2 * nodes.size
    M = np.zeros((ndof, ndof))
    KE = np.zeros((ndof, ndof))
    KT = np.zeros((ndof, ndof))
    xi = 0.5 * (_GAUSS_X + 1.0)
    for e in range(nodes.size - 1):
        h = nodes[e + 1] - nodes[e]
        r = nodes[e] + xi * h
        w = 0.5 * _GAUSS_W * h
        N, dN, d2N = _hermite(xi, h)
        s = slice(2 * e, 2 * e + 4)
        M[s, s] += (N * (w * beam.mass_at(r))) @ N.T
        KE[s, s] += (d2N * (w * beam.ei_at(r))) @ d2N.T
        KT[s, s] += (dN * (w * tension(beam, omega, r))) @ dN.T
    KE[1, 1] += beam.hinge_spring_ft_lb_rad if beam.root == "hinged" else 0.0
    if beam.in_plane:
        KT -= omega ** 2 * M
    return nodes, M, KE, KT


def _coordinates(beam: RotatingBeam, nodes: np.ndarray, KE: np.ndarray):
    """(T, KE_y): nodal DOFs = T y, and the bending stiffness in y.

    Clamped root: y is the nodal DOFs without w_0, w'_0. Hinged root: y = [beta, u] with
    ``w = beta (r - r_0) + u`` and u clamped at the root, so the rigid rotation is a coordinate
    of its own; its bending stiffness is zero by construction (only the hinge spring), not a
    difference of large rounded numbers, and the rigid frequency keeps its precision for a
    stiff blade at low rotor speed.
    """
    n = 2 * nodes.size
    T = np.zeros((n, n - 2 + (beam.root == "hinged")))
    T[2:, -(n - 2):] = np.eye(n - 2)
    KE_y = np.zeros((T.shape[1], T.shape[1]))
    KE_y[-(n - 2):, -(n - 2):] = KE[2:, 2:]
    if beam.root == "hinged":
        T[0::2, 0] = nodes - nodes[0]
        T[1::2, 0] = 1.0
        KE_y[0, 0] = beam.hinge_spring_ft_lb_rad
    return T, KE_y


def solve_modes(beam: RotatingBeam, omega: float, n_modes: int = 4,
                n_elements: int = 40) -> BeamModes:
    """The ``n_modes`` lowest rotating modes at rotor speed ``omega`` [rad/s].

    Parameters
    ----------
    beam : RotatingBeam
    omega : float
        Rotor speed [rad/s].
    n_modes : int
        Modes wanted (a hinged root's rigid rotation counts as one).
    n_elements : int
        Uniform elements of the mesh (see :func:`fe_matrices`).

    Returns
    -------
    BeamModes
        Ascending frequencies, shapes scaled to tip deflection +1.

    Raises
    ------
    ValueError
        If the mesh has fewer free DOFs than ``n_modes``.
    """
    nodes, M, KE, KT = fe_matrices(beam, omega, n_elements)
    if M.shape[0] - 2 < n_modes - (beam.root == "hinged"):
        raise ValueError(f"{M.shape[0] - 2} elastic DOFs cannot give {n_modes} modes")
    T, KE_y = _coordinates(beam, nodes, KE)
    K_y, M_y = KE_y + T.T @ KT @ T, T.T @ M @ T
    # inverted, shifted problem M y = mu (K - sigma M) y, mu = 1/(lambda - sigma): the lowest
    # modes are the largest mu, solved to full relative precision however stiff the blade
    sigma = -max(omega ** 2, 1.0)
    size = M_y.shape[0]
    mu, vec = scipy.linalg.eigh(M_y, K_y - sigma * M_y, subset_by_index=[size - n_modes, size - 1])
    lam = sigma + 1.0 / mu[::-1]
    full = T @ vec[:, ::-1]
    tip = full[-2]
    full = full / np.where(np.abs(tip) > 1e-12, tip, 1.0)   # tip deflection +1
    gm = np.einsum("ik,ij,jk->k", full, M, full)
    return BeamModes(omega_rotor=float(omega),
                     frequency_rad_s=np.sqrt(np.clip(lam, 0.0, None)),
                     node_r_ft=nodes, shape=full[0::2].T.copy(), slope=full[1::2].T.copy(),
                     generalized_mass=gm)


def shapes_at(modes: BeamModes, r_ft: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Mode shapes (``derivative=0``) or their slopes (1) at radii ``r_ft``, Hermite
    interpolation of the FE solution, shape (k, len(r)) [ft/ft] or [1/ft].

    Parameters
    ----------
    modes : BeamModes
    r_ft : array_like (p,)
        Radii [ft], clipped to the mesh.
    derivative : int
        0: shapes, 1: slopes, 2: curvatures (the Hermite second derivative).

    Returns
    -------
    ndarray (k, p)
    """
    r = np.clip(np.asarray(r_ft, float), modes.node_r_ft[0], modes.node_r_ft[-1])
    nodes = modes.node_r_ft
    e = np.clip(np.searchsorted(nodes, r, side="right") - 1, 0, nodes.size - 2)
    h = nodes[e + 1] - nodes[e]
    xi = (r - nodes[e]) / h
    N = _hermite(xi, h)[derivative]       # h is per point: broadcast
    w, s = modes.shape, modes.slope
    return N[0] * w[:, e] + N[1] * s[:, e] + N[2] * w[:, e + 1] + N[3] * s[:, e + 1]


def modal_mass_integrals(beam: RotatingBeam, modes: BeamModes) -> dict:
    """The mass integrals of each mode that couple it to the hub (for the kernel coupling).

    Parameters
    ----------
    beam : RotatingBeam
        The beam the modes were solved for.
    modes : BeamModes

    Returns
    -------
    dict of ndarray (k,)
        ``generalized_mass`` ``integral m phi^2 dr`` [slug]; ``shear`` ``integral m phi dr``
        [slug] (hinge shear per unit modal acceleration); ``moment`` ``integral m (r - r_0) phi
        dr`` [slug ft] (hinge moment per unit modal acceleration). Exact for the FE shapes
        (the consistent mass against the nodal vectors of 1 and r - r_0).

    Raises
    ------
    ValueError
        If the modes were not solved on a mesh of this beam.
    """
    nodes, M, _, _ = fe_matrices(beam, modes.omega_rotor, _elements_of(beam, modes.node_r_ft))
    full = np.zeros((M.shape[0], modes.shape.shape[0]))
    full[0::2], full[1::2] = modes.shape.T, modes.slope.T
    one = np.zeros(M.shape[0])
    one[0::2] = 1.0
    arm = np.zeros(M.shape[0])
    arm[0::2], arm[1::2] = nodes - nodes[0], 1.0
    return {"generalized_mass": np.einsum("ik,ij,jk->k", full, M, full),
            "shear": full.T @ M @ one, "moment": full.T @ M @ arm}


def _elements_of(beam: RotatingBeam, nodes: np.ndarray) -> int:
    """The ``n_elements`` whose mesh is ``nodes`` (table stations added to a uniform mesh)."""
    for n in range(max(1, nodes.size - beam.r_ft.size), nodes.size):
        if _mesh(beam, n).size == nodes.size and np.allclose(_mesh(beam, n), nodes):
            return n
    raise ValueError("the modes were not solved on a mesh of this beam")


def coriolis_integrals(beam: RotatingBeam, lag: BeamModes, flap: BeamModes) -> np.ndarray:
    """Flap-lag Coriolis coupling of the modes, ``C[j, k, l]`` [slug/ft].

    Flapping shortens the blade radially, ``u(r) = -1/2 integral_{r_0}^r w'^2``; its rate in
    the rotating frame gives the in-plane Coriolis force ``-2 m Omega u_t`` per length, whose
    generalized force on lag mode j is ``2 Omega sum_kl C[j, k, l] q_k q_l'`` with

        C[j, k, l] = integral m phi_lag,j(r) [integral_{r_0}^r phi_k' phi_l' d rho] dr

    (flap modes k, l; symmetric in k, l). For the rigid blade (``phi = (r - r_0)/L``) it is
    ``I_beta / L^3``, the plant's ``2 Omega beta beta'`` term. Gauss quadrature on the FE
    mesh (5 points per element, the inner integral accumulated exactly element by element).

    Parameters
    ----------
    beam : RotatingBeam
        Its mass per length weights the integral.
    lag : BeamModes
        The in-plane modes j.
    flap : BeamModes
        The flap modes k, l.

    Returns
    -------
    ndarray (n_lag, n_flap, n_flap)

    Raises
    ------
    ValueError
        If the two mode sets were not solved on the same mesh.
    """
    nodes = flap.node_r_ft
    if lag.node_r_ft.shape != nodes.shape or not np.allclose(lag.node_r_ft, nodes):
        raise ValueError("lag and flap modes must share the FE mesh")
    g, gw = np.polynomial.legendre.leggauss(5)
    xi = 0.5 * (g + 1.0)
    nk = flap.shape.shape[0]
    C = np.zeros((lag.shape.shape[0], nk, nk))
    inner = np.zeros((nk, nk))                    # integral_{r_0}^{node e} phi_k' phi_l'
    for e in range(nodes.size - 1):
        h = nodes[e + 1] - nodes[e]
        N, dN, _ = _hermite(xi, h)
        dof_f = np.stack([flap.shape[:, e], flap.slope[:, e], flap.shape[:, e + 1],
                          flap.slope[:, e + 1]], axis=1)               # (k, 4)
        dof_z = np.stack([lag.shape[:, e], lag.slope[:, e], lag.shape[:, e + 1],
                          lag.slope[:, e + 1]], axis=1)
        dphi = dof_f @ dN                          # (k, points)
        phi_z = dof_z @ N
        # inner integral up to each Gauss point: exact (the integrand is a polynomial of
        # degree 4 in xi, so a 5-point rule on [0, xi_p] integrates it exactly)
        part = np.empty((nk, nk, xi.size))
        for p, x in enumerate(xi):
            s = x * xi
            _, dNs, _ = _hermite(s, h)
            d = dof_f @ dNs
            part[:, :, p] = (d[:, None, :] * d[None, :, :] * (0.5 * gw * x * h)).sum(axis=2)
        G = inner[:, :, None] + part
        m = beam.mass_at(nodes[e] + xi * h) * 0.5 * gw * h
        C += np.einsum("jp,klp,p->jkl", phi_z, G, m)
        inner = inner + (dphi[:, None, :] * dphi[None, :, :] * (0.5 * gw * h)).sum(axis=2)
    return C
