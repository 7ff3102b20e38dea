"""The elastic fuselage coupled to a plant step: modal states and station accelerations.

The modal model of :mod:`rsra_sim.fuselage_modes` (states ``x = [q, q']``, forcing
``f = [F_hub (3), M_hub (3), F_tr (3)]``, body axes, lb and ft lb, the hub moment about the
hub) is advanced with every plant step. Over a step the forcing is taken linear in time
between its values at the step's start and end under the held command (first-order hold), and
the modal equations, linear and time invariant, are integrated exactly for that input
(one matrix exponential per sub-interval at construction). The truth of each station is

    a_s(t) = L_s a_cg(t) + Phi_s q''(t)

with ``L_s`` the rigid lever arm (:func:`rsra_sim.accelerometer.lever_arm_matrix`) applied
to the plant's c.g. truth samples, and the elastic part as the exact mean of ``q''`` over
each of the M parts of the step, ``Phi_s (q'(t_{j+1}) - q'(t_j)) / h``; the step mean is
``Phi_s (q'(t_k + dt) - q'(t_k)) / dt``, exact.

One-way coupling: the elastic motion of the hub does not feed back into the rotor (the hub's
elastic displacement is small against the blade motion; stated in docs/notes/flexible.md).

Where the forcing comes from is the plant's (:mod:`rsra_sim.fuselage_loads`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.linalg

from rsra_common.config import ConfigError, check_keys, get_bool, get_number, get_str

from .accelerometer import lever_arm_matrix
from .fuselage_modes import FuselageModes, load_fuselage_modes, state_space, with_frequency

__all__ = ["ElasticFuselageSpec", "spec_from_dict", "load_modes_for", "foh_propagator",
           "ElasticFuselage", "N_FORCING"]

N_FORCING = 9      #: F_hub (3), M_hub (3), F_tr (3)


@dataclass(frozen=True)
class ElasticFuselageSpec:
    """``elastic_fuselage`` in config/simulator.yaml.

    Attributes
    ----------
    enabled : bool                 off (default): the plant and its bag are today's
    file : str                     fuselage modes file ('' = config/fuselage_modes.yaml)
    frequencies_hz : dict          mode name -> retuned frequency [Hz]
    """

    enabled: bool = False
    file: str = ""
    frequencies_hz: tuple = ()


def spec_from_dict(d: Mapping | None) -> ElasticFuselageSpec:
    """Validate the ``elastic_fuselage`` section (None or absent: off).

    Parameters
    ----------
    d : mapping or None
        Keys ``enabled`` (bool), ``file`` (str), ``frequencies_hz`` (mode name -> Hz,
        each in (0, 200]).

    Returns
    -------
    ElasticFuselageSpec
        When enabled, its modes file has been loaded (and retuned) once to check it.

    Raises
    ------
    ConfigError
        An unknown key or a bad value, named ``elastic_fuselage.<key>``; when enabled, also
        what :func:`load_modes_for` raises.
    """
    if d is None:
        return ElasticFuselageSpec()
    p = "elastic_fuselage"
    d = check_keys(d, ("enabled", "file", "frequencies_hz"), p)
    fr = d.get("frequencies_hz") or {}
    if not isinstance(fr, Mapping):
        raise ConfigError(f"{p}.frequencies_hz", "expected a mapping mode name -> Hz")
    freqs = tuple((str(k), get_number(fr, k, f"{p}.frequencies_hz", minimum=0.0,
                                      exclusive_minimum=True, maximum=200.0)) for k in fr)
    spec = ElasticFuselageSpec(enabled=get_bool(d, "enabled", p),
                               file=get_str(d, "file", p) if d.get("file") else "",
                               frequencies_hz=freqs)
    if spec.enabled:
        load_modes_for(spec)      # a bad file or mode name fails at load, not in a run
    return spec


def load_modes_for(spec: ElasticFuselageSpec) -> FuselageModes:
    """The modes ``spec`` names, retuned as it asks.

    Parameters
    ----------
    spec : ElasticFuselageSpec
        Its ``file`` ('' = the shipped one) and ``frequencies_hz``.

    Returns
    -------
    FuselageModes

    Raises
    ------
    ConfigError
        A mode name in ``frequencies_hz`` that the file does not have, or a file that
        :func:`rsra_sim.fuselage_modes.load_fuselage_modes` refuses.
    """
    modes = load_fuselage_modes(spec.file or None)
    for name, hz in spec.frequencies_hz:
        try:
            modes = with_frequency(modes, name, hz)
        except KeyError as exc:
            raise ConfigError(f"elastic_fuselage.frequencies_hz.{name}", str(exc)) from None
    return modes


def foh_propagator(A: np.ndarray, B: np.ndarray, tau: float, dt: float):
    """Exact response at ``tau`` of ``x' = A x + B f`` with ``f`` linear over a step ``dt``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, m)
    tau : float
        Time into the step [s], 0 <= tau.
    dt : float
        Step [s] over which f goes linearly from f0 to f1.

    Returns
    -------
    (Phi, G0, G1) : ndarrays (n, n), (n, m), (n, m)
        ``x(tau) = Phi x0 + G0 f0 + G1 f1``.
    """
    n, m = B.shape
    Z = np.zeros((n + 2 * m, n + 2 * m))
    Z[:n, :n] = A * tau
    Z[:n, n:n + m] = B * tau
    Z[n:n + m, n + m:] = np.eye(m)
    E = scipy.linalg.expm(Z)
    Phi, Gz, Gr = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    # f(s) = f0 + (f1 - f0) s / dt: the ramp block integrates (s / tau) over [0, tau]
    ramp = Gr * (tau / dt)
    return Phi, Gz - ramp, ramp


class ElasticFuselage:
    """Modal states advanced with the plant, and the station accelerations of each step.

    Parameters
    ----------
    modes : FuselageModes
    dt : float
        Plant step [s].
    truth_points : int
        M, the plant's truth samples per step.

    After :meth:`step`, :attr:`samples` (M, 3 s) holds each station's x, y, z acceleration
    [ft/s^2] over the M parts of the step (``station.axis`` order of
    :func:`rsra_sim.fuselage_modes.output_names`), :attr:`mean` (3 s,) their exact step mean
    and :attr:`end` (3 s,) the value at the step's end under the held command.
    """

    def __init__(self, modes: FuselageModes, dt: float, truth_points: int):
        self.modes = modes
        self.dt = float(dt)
        self.M = int(truth_points)
        A, B, _, _ = state_space(modes)
        k = len(modes.names)
        self.k = k
        self._A = A
        self._Bf = B[:, 6:]                                              # (2k, 9)
        self._Phi = modes.station_shape.transpose(1, 2, 0).reshape(-1, k)  # (3 s, k)
        self._lever = np.concatenate([lever_arm_matrix(r)[:3] for r in modes.station_location])
        h = self.dt / self.M
        props = [foh_propagator(A, self._Bf, j * h, self.dt) for j in range(1, self.M + 1)]
        # rows of q' at the M part ends: q'(t_j) = P x0 + Q0 f0 + Q1 f1 (j = 1 .. M)
        self._Px = np.array([p[0][k:] for p in props])       # (M, k, 2k)
        self._P0 = np.array([p[1][k:] for p in props])       # (M, k, 9)
        self._P1 = np.array([p[2][k:] for p in props])
        self._Ad, self._G0, self._G1 = props[-1]
        self.x = np.zeros(2 * k)
        self.samples = np.zeros((self.M, 3 * len(modes.stations)))
        self.mean = np.zeros(3 * len(modes.stations))
        self.end = np.zeros(3 * len(modes.stations))
        self._qd = np.zeros((self.M + 1, k))

    @property
    def n_outputs(self) -> int:
        """3 x the number of stations."""
        return self.samples.shape[1]

    def static_state(self, f: np.ndarray) -> np.ndarray:
        """The modal state at rest under the constant forcing ``f`` (9,): q = B f / omega^2.

        Parameters
        ----------
        f : ndarray (9,)
            F_hub [lb], M_hub [ft lb], F_tr [lb].

        Returns
        -------
        ndarray (2k,)
            [q, q' = 0].
        """
        k = self.k
        x = np.zeros(2 * k)
        x[:k] = (self._Bf[k:] @ f) / self.modes.omega ** 2
        return x

    def reset(self, f0: np.ndarray) -> None:
        """Start at rest under the forcing ``f0`` (9,) (the trim loads: no starting ring).

        Parameters
        ----------
        f0 : array_like (9,)
            The forcing at the start (see :meth:`static_state`); samples, mean, end -> NaN.
        """
        self.x[:] = self.static_state(np.asarray(f0, float))
        self.samples[:] = np.nan
        self.mean[:] = np.nan
        self.end[:] = np.nan

    def elastic_accel(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Elastic station accelerations ``Phi q''`` (3 s,) at state x under forcing f.

        Parameters
        ----------
        x : ndarray (2k,)
            Modal state [q, q'].
        f : ndarray (9,)
            Forcing (see :meth:`static_state`).

        Returns
        -------
        ndarray (3s,)
            [ft/s^2], no rigid-body part.
        """
        k = self.k
        return self._Phi @ (self._A[k:] @ x + self._Bf[k:] @ f)

    def step(self, f0: np.ndarray, f1: np.ndarray, truth_cg: np.ndarray, mean_cg: np.ndarray,
             end_cg: np.ndarray | None = None) -> None:
        """Advance one step with the forcing linear from ``f0`` to ``f1`` (9,) and form the
        station truth from the plant's c.g. truth ``truth_cg`` (M, 6), ``mean_cg`` (6,) and,
        if given, ``end_cg`` (6,) the c.g. acceleration at the step's end.

        Parameters
        ----------
        f0, f1 : ndarray (9,)
            Forcing at the step's start and end (see :meth:`static_state`).
        truth_cg : ndarray (M, 6)
            The plant's c.g. accelerations at the M truth points.
        mean_cg : ndarray (6,)
            Their exact step mean.
        end_cg : ndarray (6,), optional
            The c.g. acceleration at the step's end; None leaves :attr:`end` as it was.
        """
        k = self.k
        qd = self._qd
        qd[0] = self.x[k:]
        qd[1:] = self._Px @ self.x + self._P0 @ f0 + self._P1 @ f1
        x1 = self._Ad @ self.x + self._G0 @ f0 + self._G1 @ f1
        h = self.dt / self.M
        el = (qd[1:] - qd[:-1]) @ self._Phi.T / h                     # (M, 3 s)
        np.dot(truth_cg, self._lever.T, out=self.samples)
        self.samples += el
        self.mean[:] = self._lever @ mean_cg + self._Phi @ (qd[-1] - qd[0]) / self.dt
        self.x[:] = x1
        if end_cg is not None:
            self.end[:] = self._lever @ end_cg + self.elastic_accel(x1, f1)
