"""Elastic blade modes packed for the kernel (``elastic:`` in config/blade_element.yaml).

The rotating modes of the plant's own blade (:func:`.blade_structure.blade_beams`: its mass,
hinge offset and springs, the bending stiffness of config/blade_structure.yaml) are solved by
:func:`.beam_modes.solve_modes` at the rotor speed; the elastic ones (the rigid flap and lag
are the kernel's beta and zeta) are handed to :func:`.elastic.derivative_elastic` as a block
appended to the packed parameter vector P (layout: :func:`block_layout`):

* structural quadrature points along the span (Gauss-Legendre, :data:`N_POINTS`): distance s
  from the hinge, mass times weight, the elastic flap and lag shapes there and the
  foreshortening integrals ``G_kl(s) = integral_0^s phi_k' phi_l'`` (flap, then lag);
* at every aerodynamic segment the shapes and their slopes;
* the bending stiffness in modal coordinates ``Phi^T K_EI Phi`` (EI only: the centrifugal
  stiffening is the kernel's own, the centrifugal force working on the foreshortening) and
  the structural damping ``2 zeta omega_k M_k`` (diagonal).

Units: ft, slug, lb, s, rad.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .beam_modes import BeamModes, RotatingBeam, fe_matrices, shapes_at, solve_modes

__all__ = ["N_POINTS", "ElasticModes", "elastic_modes", "modal_block", "block_layout"]

N_POINTS = 24        #: structural quadrature points along the span (Gauss-Legendre)
_G_GRID = 8001       #: grid of the foreshortening integrals (trapezoid; 1e-7 relative)


@dataclass(frozen=True)
class ElasticModes:
    """The elastic modes the kernel carries (beyond the rigid flap and lag).

    Attributes
    ----------
    flap, lag : BeamModes           the solved modes, rigid first (index 0)
    flap_beam, lag_beam : RotatingBeam
    n_flap, n_lag : int             elastic modes kept (indices 1..n of each)
    frequency_rad_s : ndarray (n_flap + n_lag,)  rotating frequencies, flap then lag
    generalized_mass : ndarray (n_flap + n_lag,) [slug], tip-normalised shapes
    damping_ratio : float
    """

    flap: BeamModes
    lag: BeamModes
    flap_beam: RotatingBeam
    lag_beam: RotatingBeam
    n_flap: int
    n_lag: int
    frequency_rad_s: np.ndarray
    generalized_mass: np.ndarray
    damping_ratio: float


def elastic_modes(params, structure=None) -> ElasticModes:
    """Solve the plant's blade modes at ``params.omega`` for ``params.elastic_*``.

    Parameters
    ----------
    params : BladeElementParams
        Rotor speed, blade mass, springs, ``elastic_flap_modes``, ``elastic_lag_modes``,
        ``elastic_damping_ratio``.
    structure : BladeStructure, optional
        The EI tables (default: the shipped config/blade_structure.yaml).

    Returns
    -------
    ElasticModes

    Raises
    ------
    ConfigError
        If the default structure file is refused (:func:`.blade_structure.load_blade_structure`).
    ValueError
        If the mesh cannot give the modes asked for (:func:`.beam_modes.solve_modes`).
    """
    from .blade_structure import blade_beams, load_blade_structure
    st = structure if structure is not None else load_blade_structure()
    fb, lb = blade_beams(params, st)
    nf, nz = int(params.elastic_flap_modes), int(params.elastic_lag_modes)
    fm = solve_modes(fb, params.omega, 1 + max(nf, 1), st.n_elements)
    lm = solve_modes(lb, params.omega, 1 + max(nz, 1), st.n_elements)
    freq = np.concatenate([fm.frequency_rad_s[1:1 + nf], lm.frequency_rad_s[1:1 + nz]])
    gm = np.concatenate([fm.generalized_mass[1:1 + nf], lm.generalized_mass[1:1 + nz]])
    return ElasticModes(fm, lm, fb, lb, nf, nz, freq, gm, float(params.elastic_damping_ratio))


def block_layout(n_flap: int, n_lag: int, n_seg: int, n_points: int = N_POINTS) -> dict:
    """Offsets (from the block start) and strides of the packed elastic block.

    Parameters
    ----------
    n_flap, n_lag : int
        Elastic flap and lag modes (E = n_flap + n_lag).
    n_seg : int
        Aerodynamic segments per blade.
    n_points : int
        Structural quadrature points.

    Returns
    -------
    dict of str -> int
        ``point_stride``, ``points``, ``segment_stride``, ``segments``, ``stiffness``,
        ``damping`` offsets/strides [floats] and the block ``size``.
    """
    E = n_flap + n_lag
    sp = 2 + E + n_flap ** 2 + n_lag ** 2
    lay = {"point_stride": sp, "points": 0, "segment_stride": 2 * E,
           "segments": n_points * sp}
    lay["stiffness"] = lay["segments"] + n_seg * 2 * E
    lay["damping"] = lay["stiffness"] + E * E
    lay["size"] = lay["damping"] + E * E
    return lay


def _foreshortening(modes: BeamModes, idx: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``G_kl(r) = integral_{r_0}^r phi_k' phi_l' dr`` (k, l in idx) at radii r, (len(r), k, k)."""
    grid = np.linspace(modes.node_r_ft[0], modes.node_r_ft[-1], _G_GRID)
    d = shapes_at(modes, grid, derivative=1)[idx]
    f = d[:, None, :] * d[None, :, :]
    cum = np.concatenate([np.zeros(f.shape[:2] + (1,)),
                          np.cumsum(0.5 * (f[..., 1:] + f[..., :-1]) * np.diff(grid), axis=2)],
                         axis=2)
    return np.stack([[np.interp(r, grid, cum[k, m]) for m in range(idx.size)]
                     for k in range(idx.size)]).transpose(2, 0, 1)


def _bending_stiffness(beam: RotatingBeam, modes: BeamModes, idx: np.ndarray) -> np.ndarray:
    """``Phi^T K_EI Phi`` of the modes idx, the hinge spring left out (it acts on the kernel's
    rigid angle only)."""
    from .beam_modes import _elements_of
    nodes, _, KE, _ = fe_matrices(beam, modes.omega_rotor, _elements_of(beam, modes.node_r_ft))
    KE = KE.copy()
    KE[1, 1] -= beam.hinge_spring_ft_lb_rad
    full = np.zeros((KE.shape[0], idx.size))
    full[0::2], full[1::2] = modes.shape[idx].T, modes.slope[idx].T
    return full.T @ KE @ full


def modal_block(params, em: ElasticModes | None = None, n_points: int = N_POINTS
                ) -> np.ndarray:
    """The packed elastic block (:func:`block_layout`) for ``params``.

    Parameters
    ----------
    params : BladeElementParams
    em : ElasticModes, optional
        The modes (default: solved, :func:`elastic_modes`).
    n_points : int
        Gauss-Legendre points along the span.

    Returns
    -------
    ndarray (size,)
        Per point s [ft], m w, shapes, foreshortening integrals; per segment shapes and
        slopes; the modal stiffness and damping matrices (E x E each).
    """
    em = em if em is not None else elastic_modes(params)
    nf, nz = em.n_flap, em.n_lag
    E = nf + nz
    fi, li = np.arange(1, 1 + nf), np.arange(1, 1 + nz)
    R, e = params.radius, params.hinge_offset * params.radius
    L = R - e
    xg, wg = np.polynomial.legendre.leggauss(n_points)
    s = 0.5 * L * (xg + 1.0)
    r = e + s
    lay = block_layout(nf, nz, params.n_seg, n_points)
    blk = np.zeros(lay["size"])
    pts = np.zeros((n_points, lay["point_stride"]))
    pts[:, 0] = s
    pts[:, 1] = em.flap_beam.mass_at(r) * 0.5 * L * wg
    pts[:, 2:2 + nf] = shapes_at(em.flap, r)[fi].T
    pts[:, 2 + nf:2 + E] = shapes_at(em.lag, r)[li].T
    pts[:, 2 + E:2 + E + nf * nf] = _foreshortening(em.flap, fi, r).reshape(n_points, -1)
    pts[:, 2 + E + nf * nf:] = _foreshortening(em.lag, li, r).reshape(n_points, -1)
    blk[:lay["segments"]] = pts.ravel()
    rs = params.r_seg * R
    sg = np.concatenate([shapes_at(em.flap, rs)[fi], shapes_at(em.flap, rs, 1)[fi],
                         shapes_at(em.lag, rs)[li], shapes_at(em.lag, rs, 1)[li]]).T
    blk[lay["segments"]:lay["stiffness"]] = sg.ravel()
    K = np.zeros((E, E))
    K[:nf, :nf] = _bending_stiffness(em.flap_beam, em.flap, fi)
    K[nf:, nf:] = _bending_stiffness(em.lag_beam, em.lag, li)
    blk[lay["stiffness"]:lay["damping"]] = K.ravel()
    C = np.diag(2.0 * em.damping_ratio * em.frequency_rad_s * em.generalized_mass)
    blk[lay["damping"]:] = C.ravel()
    return blk
