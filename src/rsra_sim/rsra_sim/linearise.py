"""Linearisation of a nonlinear periodic rotorcraft model at a periodic trim (pure numpy/scipy).

For a plant ``y' = f(y, u, t)`` whose blades rotate at ``Omega`` (the blade-1 azimuth is
``psi(t) = psi0 + Omega t``) and a periodic trim trajectory ``y*(t)`` with controls ``u0``:

1. Jacobians ``A(t) = df/dy``, ``B(t) = df/du`` at ``(y*(t), u0, t)`` by central differences,
   the step of each variable scaled to its size: ``h_j = rel_step * max(|y_j|, scale_j)``.
2. Multiblade coordinates, OpenFAST MBC3 style: with ``y = T(psi) q`` (every rotating
   per-blade DOF of :class:`RotorLayout`, flap and lag, replaced by its N MBC coordinates and
   their rates, the non-rotating states left alone; :mod:`rsra_common.mbc`)

       q' = T^-1 (A T - T') q + T^-1 B u,     T' = Omega dT/dpsi.

3. Time-invariant model: the average of the MBC matrices over ``n_psi`` equally spaced azimuths
   of one revolution (exact for periodic terms of fewer than ``n_psi / 2`` harmonics).
4. Reduction to the model states (the paper's 14): the others are truncated, or residualised
   (their derivatives set to zero: fast states such as inflow) when listed in ``residualise``.

Nothing here knows a particular plant; :func:`linearise_blade_element` is the adapter to the
blade-element plant (``rsra_sim.blade_element``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from rsra_common.interfaces import FUSELAGE_FIELDS
from rsra_common.mbc import mbc_inverse_matrix, mbc_matrix, mbc_matrix_derivative, mbc_names

__all__ = ["AtTime", "RotorLayout", "jacobians", "mbc_transform", "periodic_linearisation",
           "reduce_model", "LinearisationResult", "BladePlantMissing", "linearise_plant",
           "linearise_blade_element", "blade_element_plant", "blade_element_state_names",
           "blade_element_layout", "elastic_counts"]


@dataclass(frozen=True)
class RotorLayout:
    """Where the blades sit in the full state ``y``.

    Attributes
    ----------
    n_blades : int
    flap_index, rate_index : tuple of int
        Indices in y of blade i = 1..N's flap angle [rad] and flap rate [rad/s]; blade i sits at
        ``psi + 2 pi (i - 1) / N``.
    lag_index, lag_rate_index : tuple of int, optional
        The same for a second rotating DOF per blade (lag angle and rate), empty without it.
    extra : tuple of (angle indices, rate indices, name prefix), optional
        Further rotating DOFs per blade (the elastic modal coordinates), each transformed to
        multiblade coordinates like the flap.
    """

    n_blades: int
    flap_index: tuple[int, ...]
    rate_index: tuple[int, ...]
    lag_index: tuple[int, ...] = ()
    lag_rate_index: tuple[int, ...] = ()
    extra: tuple[tuple[tuple[int, ...], tuple[int, ...], str], ...] = ()

    def __post_init__(self):
        if len(self.flap_index) != self.n_blades or len(self.rate_index) != self.n_blades:
            raise ValueError("flap_index and rate_index need one entry per blade")
        if len(self.lag_index) not in (0, self.n_blades) or \
                len(self.lag_rate_index) != len(self.lag_index):
            raise ValueError("lag_index and lag_rate_index need one entry per blade (or none)")
        idx = (*self.flap_index, *self.rate_index, *self.lag_index, *self.lag_rate_index)
        for ai, ri, _ in self.extra:
            if len(ai) != self.n_blades or len(ri) != self.n_blades:
                raise ValueError("an extra rotating DOF needs one angle and rate per blade")
            idx = (*idx, *ai, *ri)
        if len(set(idx)) != len(idx):
            raise ValueError("flap, lag and rate indices must be distinct")

    def groups(self):
        """((angle indices, rate indices, name prefix), ...): flap, then lag if present, then
        the extra DOFs."""
        g = [(self.flap_index, self.rate_index, "beta")]
        if self.lag_index:
            g.append((self.lag_index, self.lag_rate_index, "zeta"))
        g.extend(tuple(x) for x in self.extra)
        return g


def jacobians(f: Callable, y: np.ndarray, u: np.ndarray, t: float, y_scale=None, u_scale=None,
              rel_step: float = 1e-6):
    """Central-difference Jacobians of ``f(y, u, t)``: ``A`` (n, n), ``B`` (n, m).

    Parameters
    ----------
    f, y, u, t : callable ``f(y, u, t) -> y'``; the point: array_like (n,), (m,), float [s]
    y_scale, u_scale, rel_step : step of variable j ``rel_step * max(|y_j|, y_scale_j)``
    """
    y = np.asarray(y, float)
    u = np.asarray(u, float)
    n, m = y.size, u.size
    ys = np.ones(n) if y_scale is None else np.asarray(y_scale, float)
    us = np.ones(m) if u_scale is None else np.asarray(u_scale, float)
    A = np.empty((n, n))
    B = np.empty((n, m))
    for j in range(n):
        h = rel_step * max(abs(y[j]), ys[j])
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        A[:, j] = (np.asarray(f(yp, u, t)) - np.asarray(f(ym, u, t))) / (2 * h)
    for j in range(m):
        h = rel_step * max(abs(u[j]), us[j])
        up, um = u.copy(), u.copy()
        up[j] += h
        um[j] -= h
        B[:, j] = (np.asarray(f(y, up, t)) - np.asarray(f(y, um, t))) / (2 * h)
    return A, B


def mbc_transform(layout: RotorLayout | None, n: int, psi: float, omega: float):
    """``T`` with ``y = T q`` and ``T' = dT/dt``, both (n, n), at blade-1 azimuth ``psi`` [rad].

    In q the blade angle slots hold the MBC coordinates (mbc order) and the rate slots their
    time derivatives: ``beta = L q_a``, ``beta' = L q_r + Omega L' q_a``.
    """
    T = np.eye(n)
    Td = np.zeros((n, n))
    if layout is None:
        return T, Td
    N = layout.n_blades
    L = mbc_matrix(N, psi)
    dL = mbc_matrix_derivative(N, psi)
    # second azimuth derivative: harmonic h columns scale by -h^2 (beta_0 / beta_N/2: 0)
    d2L = np.zeros((N, N))
    for h in range(1, (N - 1) // 2 + 1):
        d2L[:, 2 * h - 1] = -h * h * L[:, 2 * h - 1]
        d2L[:, 2 * h] = -h * h * L[:, 2 * h]
    for ai, ri, _ in layout.groups():
        a, r = np.array(ai), np.array(ri)
        T[np.ix_(a, a)] = L
        T[np.ix_(r, r)] = L
        T[np.ix_(r, a)] = omega * dL
        Td[np.ix_(a, a)] = omega * dL
        Td[np.ix_(r, r)] = omega * dL
        Td[np.ix_(r, a)] = omega * omega * d2L
    return T, Td


def _t_inverse(layout: RotorLayout | None, T: np.ndarray, psi: float) -> np.ndarray:
    if layout is None:
        return np.eye(T.shape[0])
    N = layout.n_blades
    Li = mbc_inverse_matrix(N, psi)
    Ti = np.eye(T.shape[0])
    for ai, ri, _ in layout.groups():
        a, r = np.array(ai), np.array(ri)
        Ti[np.ix_(a, a)] = Li
        Ti[np.ix_(r, r)] = Li
        Ti[np.ix_(r, a)] = -Li @ T[np.ix_(r, a)] @ Li     # inverse of [[L, 0], [W dL, L]]
    return Ti


def state_names_mbc(n: int, layout: RotorLayout | None, names: Sequence[str] | None = None):
    """Names of q: ``names`` (default ``y0..``) with the blade slots renamed to MBC names."""
    out = list(names) if names is not None else [f"y{i}" for i in range(n)]
    if layout is not None:
        for ai, ri, prefix in layout.groups():
            mn = [prefix + m[len("beta"):] for m in mbc_names(layout.n_blades)]
            for k, i in enumerate(ai):
                out[i] = mn[k]
            for k, i in enumerate(ri):
                out[i] = mn[k] + "_dot"
    return out


@dataclass
class LinearisationResult:
    """Azimuth-averaged MBC model of the full state, and its spread over the azimuth.

    Attributes
    ----------
    A, B : ndarray (n, n), (n, m)       averaged MBC matrices
    names : list of str                 names of q
    periodic_spread : float             max over azimuth of |A_mbc(psi) - A| / max |A|
    """

    A: np.ndarray
    B: np.ndarray
    names: list[str]
    periodic_spread: float
    n_psi: int
    notes: list[str] = field(default_factory=list)


def periodic_linearisation(f: Callable, trajectory: Callable, u0, omega: float,
                           layout: RotorLayout | None, psi0: float = 0.0, n_psi: int = 60,
                           names: Sequence[str] | None = None, y_scale=None, u_scale=None,
                           rel_step: float = 1e-6) -> LinearisationResult:
    """Azimuth-averaged MBC linearisation of ``y' = f(y, u, t)`` about ``(trajectory(t), u0)``.

    Parameters
    ----------
    f : callable
        ``f(y, u, t) -> y'``.
    trajectory : callable
        ``t -> y`` on the periodic trim orbit (period 2 pi / Omega) [s -> y].
    u0 : array_like, shape (m,)
        Trim controls.
    omega : float
        Rotor speed [rad/s]; blade-1 azimuth ``psi0 + omega t``.
    layout : RotorLayout or None
        The rotating states (None: none).
    psi0 : float
        Blade-1 azimuth at t = 0 [rad].
    n_psi : int
        Azimuth samples per revolution.
    names : sequence of str, optional
        State names (for the MBC names of the result).
    y_scale, u_scale : array_like, optional
        Scales of the finite-difference steps per state and control (default 1).
    rel_step : float
        Relative finite-difference step.

    Returns
    -------
    LinearisationResult
        The averaged A, B in MBC coordinates, their names and the periodic spread.

    Raises
    ------
    ValueError
        If ``omega`` is not > 0 or ``n_psi`` < 2.
    """
    if not omega > 0:
        raise ValueError(f"omega must be > 0, got {omega!r}")
    if n_psi < 2:
        raise ValueError("n_psi must be >= 2")
    u0 = np.asarray(u0, float)
    As, Bs = [], []
    for j in range(n_psi):
        psi = psi0 + 2 * np.pi * j / n_psi
        t = (psi - psi0) / omega
        y = np.asarray(trajectory(t), float)
        A, B = jacobians(f, y, u0, t, y_scale, u_scale, rel_step)
        T, Td = mbc_transform(layout, y.size, psi, omega)
        Ti = _t_inverse(layout, T, psi)
        As.append(Ti @ (A @ T - Td))
        Bs.append(Ti @ B)
    As_, Bs_ = np.array(As), np.array(Bs)
    A, B = As_.mean(axis=0), Bs_.mean(axis=0)
    spread = float(np.abs(As_ - A).max() / max(np.abs(A).max(), 1e-300))
    return LinearisationResult(A=A, B=B, names=state_names_mbc(A.shape[0], layout, names),
                               periodic_spread=spread, n_psi=n_psi)


def reduce_model(A: np.ndarray, B: np.ndarray, keep: Sequence[int],
                 residualise: Sequence[int] = ()):
    """Reduce to the states ``keep`` (in that order): ``residualise`` states are condensed
    (``x_d' = 0``), every other state is truncated. Returns ``(F, G)``.

    Parameters
    ----------
    A, B, keep, residualise : ndarray (n, n), ndarray (n, m); sequences of state indices

    Raises
    ------
    ValueError
        A kept state listed for residualisation, or a singular residualised block.
    """
    keep = list(keep)
    res = list(residualise)
    if set(keep) & set(res):
        raise ValueError("a state cannot be both kept and residualised")
    F = A[np.ix_(keep, keep)].copy()
    G = B[keep].copy()
    if res:
        Add = A[np.ix_(res, res)]
        if np.linalg.matrix_rank(Add) < len(res):
            raise ValueError("residualised block is singular (an integrator such as heading "
                             "cannot be residualised: truncate it)")
        X = np.linalg.solve(Add, np.hstack([A[np.ix_(res, keep)], B[res]]))
        F -= A[np.ix_(keep, res)] @ X[:, :len(keep)]
        G -= A[np.ix_(keep, res)] @ X[:, len(keep):]
    return F, G


# ------------------------------------------------------------------------------------------
# adapter to a plant object


class BladePlantMissing(RuntimeError):
    """The blade-element plant (``rsra_sim.blade_element``) is not installed."""


def _infer_layout(plant, y: np.ndarray, n_blades: int, model_names):
    """Blade slots in y from the Jacobian of ``plant.model_state`` (beta_0: angles, beta_0_dot:
    rates; blade order by the azimuth pattern of the beta_1c/beta_1s rows)."""
    n = y.size
    Z = np.empty((len(model_names), n))
    for j in range(n):
        h = 1e-6 * max(abs(y[j]), 1.0)
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        Z[:, j] = (np.asarray(plant.model_state(yp)) - np.asarray(plant.model_state(ym))) / (2 * h)
    names = list(model_names)

    def cols(row):
        z = Z[names.index(row)]
        c = np.flatnonzero(np.abs(z) > 1e-6 * np.abs(z).max())
        if c.size != n_blades:
            raise ValueError(f"model_state row {row} depends on {c.size} states, expected one "
                             f"per blade ({n_blades}); pass the layout explicitly")
        return c
    a, r = cols("beta_0"), cols("beta_0_dot")
    ang = np.arctan2(Z[names.index("beta_1s"), a], Z[names.index("beta_1c"), a])
    order = np.argsort(np.mod(ang - ang[0], 2 * np.pi))
    angr = np.arctan2(Z[names.index("beta_1s_dot"), r], Z[names.index("beta_1c_dot"), r])
    order_r = np.argsort(np.mod(angr - angr[0], 2 * np.pi))
    return RotorLayout(n_blades, tuple(int(i) for i in a[order]),
                       tuple(int(i) for i in r[order_r])), float(ang[0])


def linearise_plant(plant, y0, u0, omega: float, n_blades: int, model_names, *, layout=None,
                    psi0: float | None = None, residualise: Sequence[int] = (), n_psi: int = 60,
                    rtol: float = 1e-10, azimuth_index: int | None = None):
    """Azimuth-averaged 14-state model of a plant with ``derivative(y, u, t)`` and
    ``model_state(y)`` about the periodic orbit through ``y0`` (at t = 0) with controls ``u0``.

    The orbit is integrated over one revolution (DOP853); the kept states are those of q that
    ``model_state`` selects (checked: its Jacobian in MBC coordinates must be a selection; the
    column of an azimuth state ``azimuth_index``, on which the MBC coordinates depend, is
    left out of the check and truncated). Returns ``(F, G, info)`` with ``info`` holding the
    orbit's periodicity error and the averaged full MBC model.
    """
    from scipy.integrate import solve_ivp
    y0 = np.asarray(y0, float)
    u0 = np.asarray(u0, float)
    if layout is None:
        layout, psi_guess = _infer_layout(plant, y0, n_blades, model_names)
        psi0 = psi_guess if psi0 is None else psi0
    psi0 = 0.0 if psi0 is None else psi0
    period = 2 * np.pi / omega
    sol = solve_ivp(lambda t, y: plant.derivative(y, u0, t), (0.0, period), y0, method="DOP853",
                    rtol=rtol, atol=rtol * max(1.0, np.abs(y0).max()), dense_output=True)
    if not sol.success:
        raise RuntimeError(f"trim orbit integration failed: {sol.message}")
    periodicity = float(np.abs(sol.y[:, -1] - y0).max())
    lin = periodic_linearisation(plant.derivative, sol.sol, u0, omega, layout, psi0, n_psi)
    # which q entries model_state picks: C = d model_state / dy * T (constant selection)
    T, _ = mbc_transform(layout, y0.size, psi0, omega)
    n = y0.size
    Z = np.empty((len(model_names), n))
    for j in range(n):
        h = 1e-6 * max(abs(y0[j]), 1.0)
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        Z[:, j] = (np.asarray(plant.model_state(yp)) - np.asarray(plant.model_state(ym))) / (2 * h)
    C = Z @ T
    if azimuth_index is not None:
        C[:, azimuth_index] = 0.0
    keep = [int(np.argmax(np.abs(row))) for row in C]
    sel = np.zeros_like(C)
    sel[np.arange(len(keep)), keep] = 1.0
    if np.abs(C - sel).max() > 1e-5:
        raise ValueError("model_state is not a selection of fuselage states and MBC coordinates "
                         f"(max deviation {np.abs(C - sel).max():.2e})")
    F, G = reduce_model(lin.A, lin.B, keep, residualise)
    return F, G, {"periodicity_error": periodicity, "layout": layout, "psi0": psi0,
                  "full": lin, "keep": keep}


def elastic_prefixes(n_flap: int = 0, n_lag: int = 0) -> list:
    """Name prefixes of the elastic modal coordinates: ``w1, w2, ..`` (flap), ``v1, ..`` (lag)."""
    return [f"w{k}" for k in range(1, n_flap + 1)] + [f"v{k}" for k in range(1, n_lag + 1)]


def blade_element_state_names(n_blades: int, lag: bool = False, n_flap: int = 0,
                              n_lag: int = 0) -> list:
    """Names of the blade-element kernel state y in kernel order
    (:mod:`rsra_sim.blade_element.packing`): fuselage, flap angles, flap rates, inflow
    (rotor three, tail rotor), then the lag angles and rates when the lag DOF is on, then the
    elastic modal coordinates (``w1_i`` ..) and their rates (``w1_dot_i`` ..)."""
    names = list(FUSELAGE_FIELDS)   # the kernel's first 9 states are FuselageState's fields
    names += [f"beta_{i}" for i in range(1, n_blades + 1)]
    names += [f"beta_dot_{i}" for i in range(1, n_blades + 1)]
    names += ["lambda_0", "lambda_s", "lambda_c", "lambda_TR"]
    if lag:
        names += [f"zeta_{i}" for i in range(1, n_blades + 1)]
        names += [f"zeta_dot_{i}" for i in range(1, n_blades + 1)]
    pre = elastic_prefixes(n_flap, n_lag)
    for suffix in ("", "_dot"):
        names += [f"{c}{suffix}_{i}" for c in pre for i in range(1, n_blades + 1)]
    return names


def blade_element_layout(n_blades: int, lag: bool, n_flap: int = 0,
                         n_lag: int = 0) -> RotorLayout:
    """Rotating DOFs of the blade-element kernel state: flap, lag when on, elastic modes."""
    names = blade_element_state_names(n_blades, lag, n_flap, n_lag)
    ix = lambda pre: tuple(names.index(f"{pre}_{i}") for i in range(1, n_blades + 1))  # noqa: E731
    extra = tuple((ix(c), ix(f"{c}_dot"), c) for c in elastic_prefixes(n_flap, n_lag))
    return RotorLayout(n_blades, ix("beta"), ix("beta_dot"),
                       ix("zeta") if lag else (), ix("zeta_dot") if lag else (), extra)


def elastic_counts(params) -> tuple:
    """(n_flap, n_lag) elastic modes of blade-element parameters (0, 0 for rigid blades)."""
    return (int(getattr(params, "elastic_flap_modes", 0)),
            int(getattr(params, "elastic_lag_modes", 0)))


class AtTime:
    """A plant view whose ``model_state(y)`` is taken at a fixed time (the orbit's start):
    what :func:`linearise_plant` takes of a plant whose model state depends on time.

    Parameters
    ----------
    plant
        Has ``derivative(y, u, t)`` and ``model_state(y, t)`` (the blade-element plant).
    t0 : float
        The time [s] every ``model_state`` is taken at.
    """

    def __init__(self, plant: Any, t0: float = 0.0):
        self._p, self._t0 = plant, float(t0)

    def derivative(self, y: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        """The plant's state derivative at time ``t``."""
        return self._p.derivative(y, u, t)

    def model_state(self, y: np.ndarray) -> np.ndarray:
        """The plant's model state of ``y`` at ``t0``."""
        return self._p.model_state(y, self._t0)



def blade_element_plant(speed_kt: float = 0.0, file: str | None = None,
                        overrides: dict | None = None, initial=None):
    """Trim the blade-element plant at ``speed_kt`` [kt] and build it on that trim.

    Returns ``(plant, trim_result)``; raises ``TrimError`` (a RuntimeError) when trim fails,
    ``ConfigError`` for bad parameters, :class:`BladePlantMissing` without the module.
    """
    import importlib
    try:
        importlib.import_module("rsra_sim.blade_element.plant")
    except ModuleNotFoundError as exc:
        if exc.name not in ("rsra_sim.blade_element", "rsra_sim.blade_element.plant", "rsra_sim"):
            raise   # the plant is there but one of its imports is broken: show it
        raise BladePlantMissing("the blade-element plant (rsra_sim.blade_element) is not "
                                f"installed in this build ({exc}); linearisation needs it") from None
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.blade_element.plant import BladeElementPlant
    from rsra_sim.blade_element.trim import trim
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    params = load_blade_element_params(file or None, model_omega=model.omega,
                                       overrides=overrides or None)
    tr = trim(params, float(speed_kt), initial=initial)
    return BladeElementPlant(params, model, trim_result=tr), tr


def linearise_blade_element(speed_kt: float = 0.0, n_psi: int = 60,
                            residualise_names: Sequence[str] = (), file: str | None = None,
                            overrides: dict | None = None):
    """Linearise ``rsra_sim.blade_element`` at its trim for ``speed_kt`` [kt].

    The plant is trimmed (:func:`rsra_sim.blade_element.trim.trim`), then linearised about
    the periodic orbit through ``TrimResult.y0`` with ``TrimResult.controls`` held, using
    ``BladeElementPlant.derivative(y, u, t)`` and ``model_state(y, t)`` (perturbation model
    states, so F, G describe increments about trim, as the plant's ``u`` is). States not in the
    paper's 14 (heading, the inflow states) are truncated unless named in
    ``residualise_names`` (kernel names: ``lambda_0``, ``lambda_s``, ``lambda_c``,
    ``lambda_TR``; see :func:`blade_element_state_names`).

    Raises
    ------
    BladePlantMissing
        The module is not installed.
    """
    plant, tr = blade_element_plant(speed_kt, file, overrides)
    names = tuple(plant.model.state_names)
    full_names = blade_element_state_names(plant.n_blades, plant.params.lag_enabled,
                                           *elastic_counts(plant.params))
    missing = [n for n in residualise_names if n not in full_names]
    if missing:
        raise ValueError(f"cannot residualise unknown plant states {missing} "
                         f"(kernel states: {', '.join(full_names)})")
    res_idx = [full_names.index(n) for n in residualise_names]
    layout = blade_element_layout(int(plant.n_blades), bool(plant.params.lag_enabled),
                                  *elastic_counts(plant.params))
    F, G, info = linearise_plant(AtTime(plant), tr.y0, tr.controls, float(plant.omega),
                                 int(plant.n_blades), names, layout=layout,
                                 residualise=res_idx, n_psi=n_psi, psi0=plant.psi0)
    info["trim"] = tr
    info["plant"] = plant
    info["names"] = names
    return F, G, info
