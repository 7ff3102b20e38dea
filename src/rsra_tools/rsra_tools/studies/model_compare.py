"""Compare linear models entry by entry and by eigenvalues (pure numpy).

Dominant terms
    Row i of the reference model's F (resp. G) is dominated by the entries with
    ``|F_ij| >= threshold * max_j |F_ij|`` (default threshold 0.05); F and G are judged
    separately because their columns carry different units. Kinematic identities
    (theta' = q, ...) count as dominant entries like any other.

Row error (the norm of the identification acceptance test)
    ``e_i = ||[F_i,D - F*_i,D, G_i,D - G*_i,D]||_2 / ||[F*_i,D, G*_i,D]||_2``: the relative
    Euclidean (row-wise Frobenius) error over the dominant entries D of the reference row
    (reference values starred).

Eigenvalues
    Of F, each labelled ``fuselage`` or ``rotor`` by modal participation, exactly as
    :func:`vibration_controller.design.classify_roots` labels the design's roots.
"""
from __future__ import annotations

import numpy as np

__all__ = ["dominant_masks", "row_errors", "classified_eigenvalues", "compare_models"]


def dominant_masks(F: np.ndarray, G: np.ndarray, threshold: float = 0.05):
    """Boolean masks of the dominant entries of each row of F and of G (see the module docstring).

    Parameters
    ----------
    F : ndarray, shape (n, n)
    G : ndarray, shape (n, m)
    threshold : float
        An entry is dominant at ``|A_ij| >= threshold * max_j |A_ij|`` (an all-zero row has
        none); in (0, 1].

    Returns
    -------
    mask_F : ndarray of bool, shape (n, n)
    mask_G : ndarray of bool, shape (n, m)

    Raises
    ------
    ValueError
        ``threshold`` outside (0, 1].
    """
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold!r}")

    def mask(A):
        big = np.abs(A).max(axis=1, keepdims=True)
        return (np.abs(A) >= threshold * big) & (big > 0)
    return mask(np.asarray(F)), mask(np.asarray(G))


def row_errors(F_ref, G_ref, F, G, threshold: float = 0.05) -> np.ndarray:
    """Per-row relative error over the reference's dominant entries (see the module docstring).

    Parameters
    ----------
    F_ref, G_ref : ndarray, shapes (n, n), (n, m)
        The reference model; its dominant entries are compared.
    F, G : ndarray, same shapes
        The model compared.
    threshold : float
        As :func:`dominant_masks`.

    Returns
    -------
    ndarray, shape (n,)
        NaN for a row with no dominant entry (or a zero one).

    Raises
    ------
    ValueError
        ``threshold`` outside (0, 1].
    """
    mF, mG = dominant_masks(F_ref, G_ref, threshold)
    out = np.full(F_ref.shape[0], np.nan)
    for i in range(F_ref.shape[0]):
        ref = np.r_[F_ref[i, mF[i]], G_ref[i, mG[i]]]
        if ref.size and np.linalg.norm(ref) > 0:
            d = np.r_[F[i, mF[i]], G[i, mG[i]]] - ref
            out[i] = np.linalg.norm(d) / np.linalg.norm(ref)
    return out


def classified_eigenvalues(model) -> dict:
    """Eigenvalues of F [1/s] grouped by modal participation (Im >= 0 only, sorted by real part).

    Parameters
    ----------
    model : rsra_common.model.Model
        Its F and its fuselage and rotor state indices.

    Returns
    -------
    dict
        ``{'fuselage': [complex, ...], 'rotor': [complex, ...]}``.
    """
    from vibration_controller.design import classify_roots
    ev, vec = np.linalg.eig(model.F)
    groups = {"fuselage": model.fuselage_state_indices, "rotor": model.rotor_state_indices}
    labels = classify_roots(ev, vec, groups)
    out = {}
    for g in groups:
        e = np.array([v for v, lab in zip(ev, labels) if lab == g])
        e = e[e.imag >= -1e-9] if e.size else e
        out[g] = sorted(e.tolist(), key=lambda z: (z.real, z.imag))
    return out


def compare_models(models, threshold: float = 0.05) -> dict:
    """Entry-by-entry comparison of ``models`` (the first is the reference) plus their eigenvalues.

    Parameters
    ----------
    models : sequence of rsra_common.model.Model
        At least one; all with the same state and control names.
    threshold : float
        As :func:`dominant_masks`.

    Returns
    -------
    dict
        ``models`` (names), ``threshold``, ``state_names``, ``entries`` (one per dominant
        entry of the reference: matrix, row, column, values per model, relative difference to
        the reference per other model), ``row_errors`` (per other model, per row) and
        ``eigenvalues`` (per model, per group, ``[re, im]``).

    Raises
    ------
    ValueError
        Models whose state or control names differ, or ``threshold`` outside (0, 1].
    IndexError
        No model.
    """
    ref = models[0]
    for mdl in models[1:]:
        if mdl.state_names != ref.state_names or mdl.control_names != ref.control_names:
            raise ValueError(f"model {mdl.name!r} has other states/controls than {ref.name!r}")
    mF, mG = dominant_masks(ref.F, ref.G, threshold)
    entries = []
    for mat, mask, cols in (("F", mF, ref.state_names), ("G", mG, ref.control_names)):
        for i, j in zip(*np.nonzero(mask)):
            vals = [float(getattr(mdl, mat)[i, j]) for mdl in models]
            r = vals[0]
            entries.append({"matrix": mat, "row": ref.state_names[i], "column": cols[j],
                            "values": vals,
                            "rel_diff": [(v - r) / abs(r) for v in vals[1:]]})
    errs = {mdl.name: row_errors(ref.F, ref.G, mdl.F, mdl.G, threshold).tolist()
            for mdl in models[1:]}
    eig = {mdl.name: {g: [[z.real, z.imag] for z in v]
                      for g, v in classified_eigenvalues(mdl).items()} for mdl in models}
    return {"models": [mdl.name for mdl in models], "threshold": threshold,
            "state_names": list(ref.state_names), "entries": entries, "row_errors": errs,
            "eigenvalues": eig}
