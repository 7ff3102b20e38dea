"""The blade-element plant's linearisation as a discrete model at the step rate (pure
numpy/scipy): what the closed-loop check and the margins fly the loop on.
"""
from __future__ import annotations

import numpy as np

from .linearise import (AtTime, blade_element_layout, blade_element_state_names, elastic_counts,
                        linearise_plant, state_names_mbc)

__all__ = ["blade_element_loop_model", "discrete_loop_model"]


def blade_element_loop_model(plant, dt: float, n_psi: int = 20):
    """Discrete linear model of a :class:`~rsra_sim.blade_element.plant.BladeElementPlant`
    about its own trim, for closed-loop checks: the full azimuth-averaged MBC linearisation
    (lag, higher flap coordinates and inflow kept; heading dropped, nothing depends on it),
    zero-order hold over ``dt`` [s].

    Parameters
    ----------
    plant : BladeElementPlant
        A trimmed plant (its ``trim_result``).
    dt : float
        Step [s] of the zero-order hold.
    n_psi : int
        Azimuths the periodic linearisation is averaged over.

    Returns
    -------
    Ad : ndarray, shape (n, n)
    Bd : ndarray, shape (n, 4)
        In the plant's control order.
    names : list of str
        The first 14 are the plant's model states in model order (perturbations from trim,
        as ``plant.state``), then the others.
    spread : float
        The periodic spread of the averaged model (how far from time-invariant the trim
        orbit is).
    """
    tr = plant.trim_result
    p = plant.params
    lay = blade_element_layout(p.n_blades, p.lag_enabled, *elastic_counts(p))
    model_names = list(plant.model.state_names)
    _, _, info = linearise_plant(AtTime(plant), tr.y0, tr.controls, float(plant.omega),
                                 p.n_blades, model_names, layout=lay, n_psi=n_psi,
                                 psi0=plant.psi0)
    lin = info["full"]
    names = state_names_mbc(lin.A.shape[0], lay, blade_element_state_names(
        p.n_blades, p.lag_enabled, *elastic_counts(p)))
    Ad, Bd, order = discrete_loop_model(lin.A, lin.B, names, model_names, dt)
    return Ad, Bd, order, lin.periodic_spread


def discrete_loop_model(A, B, names, model_names, dt: float):
    """ZOH discretisation of a full linear model, the model's states first, the heading dropped.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    names : sequence of str
        The n state names of ``A``.
    model_names : sequence of str
        The states to put first, in this order (each must be in ``names``).
    dt : float
        Step [s].

    Returns
    -------
    Ad : ndarray
    Bd : ndarray
    ordered_names : list of str
        ``model_names``, then the other states but ``psi``.

    Raises
    ------
    ValueError
        If a model state is not among ``names``.
    """
    from scipy.linalg import expm
    names = list(names)
    head = [names.index(s) for s in model_names]
    rest = [i for i in range(len(names)) if i not in head and names[i] != "psi"]
    order = head + rest
    Ao = A[np.ix_(order, order)]
    Bo = B[order]
    n, m = Bo.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = Ao * dt, Bo * dt
    E = expm(M)
    return E[:n, :n], E[:n, n:], [names[i] for i in order]
