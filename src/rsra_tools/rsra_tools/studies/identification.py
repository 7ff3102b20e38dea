"""Least-squares identification of ``x' = F x + G u`` from a recorded run (pure numpy/scipy).

The paper's model came from a least-squares fit to excited runs of its simulation (its ref. 12):
regress the state derivatives on the states and controls. Two estimators are implemented, and
``auto`` (the default) picks between them by what the data are.

``discrete``
    The simulator holds u_k over [t_k, t_k+1) (zero-order hold) and publishes the state at t_k, so
    noise-free samples of a linear plant obey the discrete model exactly::

        x_{k+1} = Ad x_k + Bd u_k + c + sum_h (a_h cos h psi_k + b_h sin h psi_k)

    The last terms absorb the rotor airloads, periodic in the blade-1 azimuth psi (the harmonics
    ``h = 1..H``; the excitation keeps away from them). Every row is fitted by linear least
    squares on the same regressors, then converted exactly with the matrix logarithm::

        [[F, G], [0, 0]] = logm([[Ad, Bd], [0, I]]) / dt

    No derivative has to be estimated: on noise-free linear-plant data the recovery is limited
    by rounding only (1e-14). But measurement noise n_k enters both the increment
    ``x_{k+1} - x_k`` (as ``n_{k+1} - n_k``) and the regressor x_k (as n_k): they are correlated,
    and the bias ``~ sigma^2 / (var x dt)`` is amplified by 1/dt.

``mean``
    The exact mean-over-step relation ``(x_{k+1} - x_k)/dt = F xbar_k + G u_k + dbar_k`` with
    the unknown state mean ``xbar_k`` estimated by the trapezoid ``(x_k + x_{k+1})/2``. White
    measurement noise in the increment, ``n_{k+1} - n_k``, is uncorrelated with the noise of the
    trapezoid, ``(n_k + n_{k+1})/2``, so this fit is robust to it. Where the truth topic gives
    the exact step-mean derivative of a state (``truth``), that row uses it, free of noise. The
    trapezoid costs ``~(w dt)^2 / 12`` at frequency w (measured on the noise-free linear plant:
    <= 0.08 % per row at 500 Hz). Rows are fitted one by one, so a row can use a regressor subset
    (``structure``).

``auto``
    The discrete fit when it reproduces every dynamic row's increments to 1e-6 of their rms
    (the data are exact ZOH samples), else the mean fit.

Kinematic rows (theta' = q, phi' = p, beta' = beta_dot) are definitions, not aerodynamics: the
written model keeps them as identities; the discrete fit's deviation from them is reported as a
check of the data.

Fit quality per row: R^2 of the state increment ``x_{k+1} - x_k``, the residual rms as a
derivative [state unit/s], and the standard errors of F and G entries (least-squares covariance
``sigma^2 (Phi^T Phi)^-1`` propagated to F, G through the Frechet derivative of the logarithm).

A run without enough excitation is refused with :class:`IdentificationError`: the rank and the
condition number of each row's (column-scaled) regressor matrix, and the state/control
directions that were not excited.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.linalg

__all__ = ["IdentificationError", "RowFit", "IdentResult", "identify", "KINEMATIC_ROWS",
           "EXACT_RESIDUAL",
           "harmonic_regressors", "logm_frechet_weights"]

#: Kinematic rows: state -> the state its derivative equals (linearised about hover).
KINEMATIC_ROWS = {"theta": "q", "phi": "p", "beta_0": "beta_0_dot", "beta_1c": "beta_1c_dot",
                  "beta_1s": "beta_1s_dot"}


class IdentificationError(ValueError):
    """The data do not determine the model; ``rows`` holds the per-row diagnostics."""

    def __init__(self, message: str, rows: list | None = None, directions: list | None = None):
        super().__init__(message)
        self.rows = rows or []
        self.directions = directions or []


@dataclass
class RowFit:
    """Fit quality of one model row (the derivative of ``state``)."""

    state: str
    kind: str                 #: 'dynamic' or 'kinematic'
    n_regressors: int
    rank: int
    condition: float          #: of the column-scaled regressor matrix of this row
    identifiable: bool
    r2: float = float("nan")
    residual_rms: float = float("nan")   #: [state unit / s]
    kinematic_deviation: float = float("nan")   #: max |fitted - identity| (discrete only)

    def to_dict(self) -> dict:
        """The row's fit as a JSON-able dict (non-finite floats as ``None``)."""
        return {k: (v if not isinstance(v, float) or np.isfinite(v) else None)
                for k, v in self.__dict__.items()}


@dataclass
class IdentResult:
    """Identified model and its diagnostics.

    Attributes
    ----------
    F, G : ndarray, shapes (n, n), (n, m)
    F_se, G_se : ndarray
        Standard errors of the entries (0 on the kinematic identities).
    rows : list of RowFit
    method : str
    derivative_source : str
    n_samples : int
    condition : float       Condition number of the full (column-scaled) regressor matrix.
    harmonics : tuple of int
    """

    F: np.ndarray
    G: np.ndarray
    F_se: np.ndarray
    G_se: np.ndarray
    rows: list[RowFit]
    method: str
    derivative_source: str
    n_samples: int
    condition: float
    harmonics: tuple[int, ...]
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    dt: float
    notes: list[str] = field(default_factory=list)
    #: per step pair: the fitted rows' left-hand side and the fit's prediction of it,
    #: shape (K-1, n) [state unit / s] (increment / dt, or the truth step mean)
    measured: np.ndarray | None = None
    fitted: np.ndarray | None = None
    #: the controls the fit was given, shape (K, m) [rad] (set by the caller that has them,
    #: for the plots)
    inputs: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The model and diagnostics as a JSON-able dict (no data arrays)."""
        return {"method": self.method, "derivative_source": self.derivative_source,
                "n_samples": self.n_samples, "dt_s": self.dt, "condition": self.condition,
                "harmonics": list(self.harmonics), "state_names": list(self.state_names),
                "control_names": list(self.control_names), "F": self.F.tolist(),
                "G": self.G.tolist(), "F_se": self.F_se.tolist(), "G_se": self.G_se.tolist(),
                "rows": [r.to_dict() for r in self.rows], "notes": list(self.notes)}


def harmonic_regressors(azimuth: np.ndarray, harmonics) -> np.ndarray:
    """The constant and harmonic regressor columns of the blade-1 azimuth.

    Parameters
    ----------
    azimuth : ndarray, shape (n,)
        Blade-1 azimuth psi [rad] per sample.
    harmonics : iterable of int
        The harmonics h.

    Returns
    -------
    ndarray, shape (n, 1 + 2 len(harmonics))
        ``[1, cos h psi, sin h psi for h in harmonics]``.
    """
    cols = [np.ones_like(azimuth)]
    for h in harmonics:
        cols += [np.cos(h * azimuth), np.sin(h * azimuth)]
    return np.column_stack(cols)


def _scaled_svd(Phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column scales (RMS, 1 for an all-zero column), singular values and right singular
    vectors of the scaled regressors."""
    scale = np.sqrt(np.mean(Phi * Phi, axis=0))
    scale[scale == 0] = 1.0
    s, vt = np.linalg.svd(Phi / scale, full_matrices=False)[1:]
    return scale, s, vt


def _rank_cond(s: np.ndarray, rtol: float) -> tuple[int, float]:
    if s.size == 0:
        return 0, 1.0
    rank = int(np.sum(s > rtol * s[0]))
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    return rank, cond


def _unexcited(s: np.ndarray, vt: np.ndarray, names: list, max_condition: float) -> list[str]:
    """Regressor directions with a singular value below s_max / max_condition, by dominant names."""
    out = []
    for sv, v in zip(s, vt):
        if sv * max_condition < s[0]:
            order = np.argsort(-np.abs(v))[:3]
            out.append(" ".join(f"{v[i]:+.2f} {names[i]}" for i in order)
                       + f"  (singular value {sv / s[0]:.1e} of the largest)")
    return out


def logm_frechet_weights(M: np.ndarray, nodes: int = 12):
    """Gauss-Legendre weights and resolvents for the Frechet derivative of the logarithm.

    ``L_log(M, E) = int_0^1 R(t) E R(t) dt`` with ``R(t) = ((M - I) t + I)^-1``, so that
    ``L = sum_q w_q R_q E R_q``. Accurate when the eigenvalues of M are near 1 (M = expm(A dt)
    with small dt).

    Parameters
    ----------
    M : ndarray, shape (n, n)
    nodes : int
        Quadrature nodes.

    Returns
    -------
    w : ndarray, shape (nodes,)
    R : ndarray, shape (nodes, n, n)

    Raises
    ------
    numpy.linalg.LinAlgError
        ``(M - I) t + I`` singular at a node.
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    t = 0.5 * (x + 1.0)
    n = M.shape[0]
    R = np.array([np.linalg.inv((M - np.eye(n)) * ti + np.eye(n)) for ti in t])
    return 0.5 * w, R


def _kinematic(state_names) -> dict:
    return {i: list(state_names).index(KINEMATIC_ROWS[s]) for i, s in enumerate(state_names)
            if s in KINEMATIC_ROWS and KINEMATIC_ROWS[s] in state_names}


#: ``auto`` keeps the discrete fit when it reproduces every dynamic row's increments to this
#: fraction of their rms (the data are exact ZOH samples of a linear system).
EXACT_RESIDUAL = 1e-6


def identify(x: np.ndarray, u: np.ndarray, azimuth: np.ndarray, dt: float, state_names,
             control_names, harmonics=tuple(range(1, 13)), method: str = "auto",
             truth: dict | None = None, structure: np.ndarray | None = None,
             max_condition: float = 1e6) -> IdentResult:
    """Fit ``x' = F x + G u`` to consecutive samples.

    Parameters
    ----------
    x : ndarray, shape (K, n)
        States at t_k = k dt, model order (e.g. u, w, theta, q, v, phi, p, r, beta_0, ...).
    u : ndarray, shape (K, m)
        Applied controls held over [t_k, t_k+1) [rad].
    azimuth : ndarray, shape (K,)
        Blade-1 azimuth at t_k [rad] (for the airload regressors).
    dt : float
        Step [s].
    state_names : sequence of str
        The n state names, in the order of ``x``'s columns.
    control_names : sequence of str
        The m control names, in the order of ``u``'s columns.
    harmonics : sequence of int
        Rotor harmonics h of the nuisance regressors cos/sin(h psi) (empty: none).
    method : {'auto', 'discrete', 'mean'}
        ``auto``: the discrete fit if it reproduces the data to rounding (relative residual
        below :data:`EXACT_RESIDUAL` on every dynamic row: noise-free samples of a linear ZOH
        system), else the mean-over-step fit, whose increment noise is uncorrelated with its
        trapezoid regressor (measurement noise biases the discrete fit by ~ sigma^2 / dt).
    truth : dict state name -> ndarray (K,), optional
        Exact mean derivative of that state over each step (the truth topic, at the c.g.);
        used as the derivative of those rows by the ``mean`` fit.
    structure : ndarray of bool, shape (n, n + m), optional
        Free entries of [F G] per row (``mean`` method); default all.
    max_condition : float
        A row whose column-scaled regressor matrix has a larger condition number is
        unidentifiable.

    Returns
    -------
    IdentResult
        F, G with their standard errors, the per-row fits and the method used.

    Raises
    ------
    IdentificationError
        Too few samples, or rows the data do not determine (message lists them).
    """
    if method not in ("auto", "discrete", "mean"):
        raise ValueError(f"method must be 'auto', 'discrete' or 'mean', got {method!r}")
    kw = dict(harmonics=harmonics, structure=structure, max_condition=max_condition)
    if method != "auto":
        return _identify(x, u, azimuth, dt, state_names, control_names, method=method,
                         truth=truth if method == "mean" else None, **kw)
    res = _identify(x, u, azimuth, dt, state_names, control_names, method="discrete", **kw)
    dx = np.diff(np.asarray(x, float), axis=0)
    worst = max(r.residual_rms * dt / max(float(np.sqrt(np.mean(dx[:, i] ** 2))), 1e-300)
                for i, r in enumerate(res.rows) if r.kind == "dynamic")
    if worst < EXACT_RESIDUAL:
        res.notes.insert(0, f"auto: discrete fit kept, the data obey the ZOH model to "
                            f"{worst:.1e} (relative residual)")
        return res
    res = _identify(x, u, azimuth, dt, state_names, control_names, method="mean", truth=truth,
                    **kw)
    res.notes.insert(0, f"auto: mean-over-step fit chosen, the discrete fit leaves a relative "
                        f"residual of {worst:.1e} (measurement noise or nonlinearity), which "
                        "would bias it")
    return res


class _Fit(NamedTuple):
    """The fitted continuous-time model and what it was fitted to."""

    F: np.ndarray
    G: np.ndarray
    F_se: np.ndarray
    G_se: np.ndarray
    #: the derivatives the rows fit, and the fit's values of them, (N, n)
    measured: np.ndarray
    fitted: np.ndarray


def _identify(x: np.ndarray, u: np.ndarray, azimuth: np.ndarray, dt: float,
              state_names: Sequence[str], control_names: Sequence[str],
              harmonics: Sequence[int] = tuple(range(1, 13)), method: str = "discrete",
              truth: Mapping[str, np.ndarray] | None = None,
              structure: np.ndarray | None = None,
              max_condition: float = 1e6) -> IdentResult:
    """One estimator (see :func:`identify`)."""
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    psi = np.asarray(azimuth, float)
    K, n = x.shape
    m = u.shape[1]
    state_names, control_names = tuple(state_names), tuple(control_names)
    harmonics = tuple(int(h) for h in harmonics)
    if not np.all(np.isfinite(x)) or not np.all(np.isfinite(u)):
        raise IdentificationError("non-finite states or controls in the data")
    nuis = harmonic_regressors(psi[:-1], harmonics)
    p = n + m + nuis.shape[1]
    if K - 1 < 3 * p:
        raise IdentificationError(f"{K - 1} step pairs for {p} regressors per row: need at least "
                                  f"{3 * p} (record a longer run)")
    kin = _kinematic(state_names)
    names = [*state_names, *control_names, "1",
             *[f"{c}({h}psi)" for h in harmonics for c in ("cos", "sin")]]
    dx = x[1:] - x[:-1]
    if method == "discrete":
        Phi = np.hstack([x[:-1], u[:-1], nuis])
        source = "x_{k+1} - x_k of the recorded FuselageState / RotorState MBC states (ZOH-exact)"
    else:
        Phi = np.hstack([0.5 * (x[:-1] + x[1:]), u[:-1], nuis])
        source = "(x_{k+1} - x_k)/dt of the recorded states, trapezoid state mean"
    if structure is None:
        structure = np.ones((n, n + m), dtype=bool)
    structure = np.asarray(structure, bool)
    scale, sv, vt = _scaled_svd(Phi)
    rows, cond = _row_fits(Phi, sv, vt, state_names, kin, structure, method, n + m, names,
                           max_condition)
    notes: list[str] = []
    if method == "discrete":
        fit = _fit_discrete(Phi, scale, dx, rows, kin, n, m, dt)
    else:
        fit = _fit_continuous(Phi, dx, rows, kin, structure, n, m, dt, truth, state_names)
        if truth:
            source = (f"truth /rsra/truth/accel step means for the {', '.join(truth)} rows; "
                      + source + " for the others")
    # kinematic rows: exact identities in the written model
    for i, j in kin.items():
        fit.F[i] = 0.0
        fit.G[i] = 0.0
        fit.F[i, j] = 1.0
        fit.F_se[i] = 0.0
        fit.G_se[i] = 0.0
    if method == "discrete":
        dev = max((r.kinematic_deviation for r in rows if r.kind == "kinematic"), default=0.0)
        notes.append(f"kinematic rows fitted within {dev:.2e} of the identities; written as identities")
    return IdentResult(F=fit.F, G=fit.G, F_se=fit.F_se, G_se=fit.G_se, rows=rows, method=method,
                       derivative_source=source, n_samples=K - 1, condition=cond,
                       harmonics=harmonics, state_names=state_names,
                       control_names=control_names, dt=float(dt), notes=notes,
                       measured=fit.measured, fitted=fit.fitted)


def _row_fits(Phi: np.ndarray, s: np.ndarray, vt: np.ndarray, state_names: tuple[str, ...],
              kin: dict[int, int], structure: np.ndarray, method: str, nm: int,
              names: list[str], max_condition: float) -> tuple[list[RowFit], float]:
    """Each row's regressors, rank and condition, and the whole regression's condition
    number (``s``, ``vt``: the scaled regressors' singular values and right vectors);
    IdentificationError naming the unidentifiable rows and the unexcited directions."""
    p = Phi.shape[1]
    rank, cond = _rank_cond(s, 1e-12)
    rows = []
    dirs = _unexcited(s, vt, names, max_condition)
    for i, sname in enumerate(state_names):
        if i in kin:
            rows.append(RowFit(sname, "kinematic", 1, 1, 1.0, True))
            continue
        if method == "discrete":
            rows.append(RowFit(sname, "dynamic", p, rank, cond, rank == p and cond <= max_condition))
        else:
            cols = np.r_[np.flatnonzero(structure[i]), np.arange(nm, p)]
            _, si, _ = _scaled_svd(Phi[:, cols])
            ri, ci = _rank_cond(si, 1e-12)
            rows.append(RowFit(sname, "dynamic", cols.size, ri, ci,
                               ri == cols.size and ci <= max_condition))
    bad = [r for r in rows if not r.identifiable]
    if bad:
        lines = [f"  {r.state}': rank {r.rank} of {r.n_regressors} regressors, "
                 f"condition number {r.condition:.3g} (limit {max_condition:.3g})" for r in bad]
        msg = ("not enough excitation: these rows are unidentifiable\n" + "\n".join(lines))
        if dirs:
            msg += "\nunexcited regressor directions:\n" + "\n".join(f"  {d}" for d in dirs)
        raise IdentificationError(msg, rows=[r.to_dict() for r in bad], directions=dirs)
    return rows, cond


def _fit_discrete(Phi: np.ndarray, scale: np.ndarray, dx: np.ndarray, rows: list[RowFit],
                  kin: dict[int, int], n: int, m: int, dt: float) -> _Fit:
    """All rows at once on the state increments, the continuous model their matrix
    logarithm, its standard errors through the logarithm's Frechet derivative (fills each
    row's ``r2``, ``residual_rms`` and, kinematic rows, ``kinematic_deviation``)."""
    N, p = Phi.shape
    Phis = Phi / scale
    theta_s, *_ = np.linalg.lstsq(Phis, dx, rcond=None)
    theta = theta_s / scale[:, None]          # (p, n): column i predicts dx_i
    res = dx - Phi @ theta
    measured, fitted = dx / dt, (dx - res) / dt
    sigma2 = np.sum(res * res, axis=0) / (N - p)
    P = np.linalg.pinv(Phis.T @ Phis) / np.outer(scale, scale)   # (Phi^T Phi)^-1
    nm = n + m
    M = np.eye(nm)
    M[:n, :n] += theta[:n].T
    M[:n, n:] = theta[n:nm].T
    L = scipy.linalg.logm(M)
    if np.iscomplexobj(L):
        if np.abs(L.imag).max() > 1e-9 * max(1.0, np.abs(L.real).max()):
            raise IdentificationError("the fitted discrete model has no real logarithm "
                                      "(an eigenvalue on the negative real axis): step too "
                                      "long for the dynamics, or the data are not from a ZOH run")
        L = L.real
    L /= dt
    F, G = L[:n, :n].copy(), L[:n, n:].copy()
    # standard errors: dL = (1/dt) sum_q w_q R_q dM R_q, rows of dM independent with
    # covariance sigma_i^2 P[:nm, :nm]
    w, R = logm_frechet_weights(M)
    Pm = P[:nm, :nm]
    V = np.einsum("q,qai,qjb->abij", w, R[:, :, :n], R) / dt   # (nm, nm, n, nm)
    var = np.einsum("abij,jk,abik,i->ab", V, Pm, V, sigma2)
    se = np.sqrt(np.maximum(var, 0.0))
    F_se, G_se = se[:n, :n].copy(), se[:n, n:].copy()
    for i, r in enumerate(rows):
        ss = np.sum((dx[:, i] - dx[:, i].mean()) ** 2)
        r.r2 = float(1.0 - np.sum(res[:, i] ** 2) / ss) if ss > 0 else float("nan")
        r.residual_rms = float(np.sqrt(np.mean(res[:, i] ** 2)) / dt)
        if i in kin:
            ident = np.zeros(n + m)
            ident[kin[i]] = 1.0
            r.kinematic_deviation = float(np.abs(L[i] - ident).max())
    return _Fit(F, G, F_se, G_se, measured, fitted)


def _fit_continuous(Phi: np.ndarray, dx: np.ndarray, rows: list[RowFit], kin: dict[int, int],
                    structure: np.ndarray, n: int, m: int, dt: float,
                    truth: Mapping[str, np.ndarray] | None,
                    state_names: tuple[str, ...]) -> _Fit:
    """Each dynamic row on its own regressors (``structure``) against the differenced
    derivative, or the truth channel's step means for the rows ``truth`` names (fills each
    row's ``r2`` and ``residual_rms``)."""
    N, p = Phi.shape
    F = np.zeros((n, n))
    G = np.zeros((n, m))
    F_se = np.zeros((n, n))
    G_se = np.zeros((n, m))
    y = dx / dt
    measured = y
    fitted = y.copy()
    if truth:
        for sname, mean in truth.items():
            y[:, state_names.index(sname)] = np.asarray(mean, float)[:-1]
    for i, r in enumerate(rows):
        if i in kin:
            continue
        cols = np.r_[np.flatnonzero(structure[i]), np.arange(n + m, p)]
        A = Phi[:, cols]
        sc = np.sqrt(np.mean(A * A, axis=0))
        sc[sc == 0] = 1.0
        th_s, *_ = np.linalg.lstsq(A / sc, y[:, i], rcond=None)
        th = th_s / sc
        res = y[:, i] - A @ th
        fitted[:, i] = A @ th
        sig2 = np.sum(res ** 2) / (N - cols.size)
        Pi = np.linalg.pinv((A / sc).T @ (A / sc)) / np.outer(sc, sc)
        se = np.sqrt(np.maximum(np.diag(Pi) * sig2, 0.0))
        free = cols[cols < n + m]
        k = free.size
        row = np.zeros(n + m)
        row_se = np.zeros(n + m)
        row[free], row_se[free] = th[:k], se[:k]
        F[i], G[i] = row[:n], row[n:]
        F_se[i], G_se[i] = row_se[:n], row_se[n:]
        ss = np.sum((y[:, i] - y[:, i].mean()) ** 2)
        r.r2 = float(1.0 - np.sum(res ** 2) / ss) if ss > 0 else float("nan")
        r.residual_rms = float(np.sqrt(np.mean(res ** 2)))
    return _Fit(F, G, F_se, G_se, measured, fitted)
