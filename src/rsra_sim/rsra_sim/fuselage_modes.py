"""Elastic fuselage as a modal model driven by the rotor hub and the tail rotor.

Each elastic mode k has a frequency omega_k, a damping ratio zeta_k, a generalized mass M_k and
a shape: the translation per unit modal coordinate q_k [ft/ft] at named stations (x, y, z body
axes) and at the forcing points, plus the rotation [rad/ft] at the hub (where the rotor also
applies moments). The modal equations

    M_k (q_k'' + 2 zeta_k omega_k q_k' + omega_k^2 q_k) = phi_hub,k . [F_hub; M_hub]
                                                          + phi_tr,k . F_tr

are those of free-free elastic modes, mass-orthogonal to the rigid-body motion, which the
plant integrates as today. An accelerometer at station s reads

    a_s = a_cg + omega_dot x r_s  (the rigid lever arm the plant uses for the pilot station)
          + sum_k phi_s,k q_k''.

:func:`state_space` gives (A, B, C, D) with states [q, q'], inputs
[u_dot, v_dot, w_dot, p_dot, q_dot, r_dot, F_hub (3), M_hub (3), F_tr (3)] and outputs the
three axes of every station, so it can be appended to the plant and to its linearisation.
Values: ``config/fuselage_modes.yaml`` (class values, sources there). Units: ft, s, slug, lb.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from rsra_common.config import (ConfigError, check_keys, get_number, get_number_list, get_str,
                                parse_yaml_file)
from rsra_common.interfaces import ACCEL_FIELDS

from .accelerometer import lever_arm_matrix

__all__ = ["FuselageModes", "modes_from_dict", "load_fuselage_modes", "with_frequency",
           "state_space", "input_names", "output_names", "harmonic_response", "FORCING_POINTS",
           "ACCEL_INPUTS"]

FORCING_POINTS = ("hub", "tail_rotor")
ACCEL_INPUTS = tuple(ACCEL_FIELDS)     #: the c.g. accelerations, the plant's order
_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class FuselageModes:
    """Validated modal data.

    Attributes
    ----------
    names : tuple of str                    mode names
    frequency_hz, damping_ratio, generalized_mass : ndarray (k,)   [Hz], [-], [slug]
    stations : tuple of str                 accelerometer station names
    station_location : ndarray (s, 3)       from the c.g. [ft], body axes
    station_shape : ndarray (k, s, 3)       translation per unit q [ft/ft]
    hub_location, tail_rotor_location : ndarray (3,)   [ft]
    hub_shape : ndarray (k, 6)              translation [ft/ft], rotation [rad/ft]
    tail_rotor_shape : ndarray (k, 3)       translation [ft/ft]
    """

    names: tuple
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    generalized_mass: np.ndarray
    stations: tuple
    station_location: np.ndarray
    station_shape: np.ndarray
    hub_location: np.ndarray
    tail_rotor_location: np.ndarray
    hub_shape: np.ndarray
    tail_rotor_shape: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies [rad/s]."""
        return 2.0 * np.pi * self.frequency_hz

    def forcing_shape(self) -> np.ndarray:
        """(k, 9): generalized force per [F_hub, M_hub, F_tr] (lb, ft lb, lb)."""
        return np.concatenate([self.hub_shape, self.tail_rotor_shape], axis=1)


def _point(d: Mapping, key: str, prefix: str) -> np.ndarray:
    sec = check_keys(d.get(key), _AXES, f"{prefix}.{key}")
    return np.array([get_number(sec, a, f"{prefix}.{key}") for a in _AXES])


def _mode(d: Mapping, i: int, stations: tuple) -> tuple:
    p = f"modes[{i}]"
    m = check_keys(d, ("name", "frequency_hz", "damping_ratio", "generalized_mass_slug",
                       "shape"), p)
    shape = check_keys(m.get("shape"), stations + FORCING_POINTS, f"{p}.shape")
    rows = []
    for name in stations + FORCING_POINTS:
        n = 6 if name == "hub" else 3
        rows.append(np.array(get_number_list(shape, name, f"{p}.shape", length=n)))
    return (get_str(m, "name", p),
            get_number(m, "frequency_hz", p, minimum=0.0, exclusive_minimum=True, maximum=200.0),
            get_number(m, "damping_ratio", p, minimum=0.0, maximum=0.5),
            get_number(m, "generalized_mass_slug", p, minimum=0.0, exclusive_minimum=True),
            rows)


def modes_from_dict(d: Mapping) -> FuselageModes:
    """Validate a parsed fuselage_modes.yaml (see the file for the layout).

    Parameters
    ----------
    d : mapping
        Keys ``stations`` (name -> {x, y, z} [ft]), ``forcing`` (hub, tail_rotor points)
        and ``modes`` (list of name, frequency_hz, damping_ratio, generalized_mass_slug,
        shape).

    Returns
    -------
    FuselageModes

    Raises
    ------
    ConfigError
        On an unknown or missing key, no station or one named ``hub``/``tail_rotor``, an
        empty mode list, duplicate mode names, a shape row of the wrong length, or a value
        out of range (frequency in (0, 200] Hz, damping in [0, 0.5], mass > 0).
    """
    check_keys(d, ("stations", "forcing", "modes"))
    st = check_keys(d.get("stations"), [str(k) for k in (d.get("stations") or {})], "stations")
    stations = tuple(str(k) for k in st)
    if not stations or set(stations) & set(FORCING_POINTS):
        raise ConfigError("stations", f"needs at least one station, none named {FORCING_POINTS}")
    loc = np.array([_point(st, s, "stations") for s in stations])
    fo = check_keys(d.get("forcing"), FORCING_POINTS, "forcing")
    items = d.get("modes")
    if not isinstance(items, list) or not items:
        raise ConfigError("modes", "expected a non-empty list of modes")
    parsed = [_mode(m, i, stations) for i, m in enumerate(items)]
    names = tuple(p[0] for p in parsed)
    if len(set(names)) != len(names):
        raise ConfigError("modes", "mode names must be unique")
    ns = len(stations)
    return FuselageModes(
        names=names, frequency_hz=np.array([p[1] for p in parsed]),
        damping_ratio=np.array([p[2] for p in parsed]),
        generalized_mass=np.array([p[3] for p in parsed]), stations=stations,
        station_location=loc, station_shape=np.array([p[4][:ns] for p in parsed]),
        hub_location=_point(fo, "hub", "forcing"),
        tail_rotor_location=_point(fo, "tail_rotor", "forcing"),
        hub_shape=np.array([p[4][ns] for p in parsed]),
        tail_rotor_shape=np.array([p[4][ns + 1] for p in parsed]))


def load_fuselage_modes(path: str | Path | None = None) -> FuselageModes:
    """Load and validate ``path`` (default: the shipped config/fuselage_modes.yaml).

    Parameters
    ----------
    path : str or Path, optional
        The YAML file (empty or None: the shipped one).

    Returns
    -------
    FuselageModes

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed, or :func:`modes_from_dict` refuses it (the
        error names the file).
    """
    from rsra_common.paths import config_path
    path = Path(path) if path else config_path("fuselage_modes.yaml")
    return parse_yaml_file(path, modes_from_dict)


def with_frequency(modes: FuselageModes, name: str, frequency_hz: float) -> FuselageModes:
    """The same modes with mode ``name`` retuned to ``frequency_hz`` (e.g. near N/rev).

    Parameters
    ----------
    modes : FuselageModes
        Left unchanged.
    name : str
        The mode to retune.
    frequency_hz : float
        Its new natural frequency [Hz] (not range-checked).

    Returns
    -------
    FuselageModes
        A copy with that one frequency replaced.

    Raises
    ------
    KeyError
        If no mode has that name.
    """
    if name not in modes.names:
        raise KeyError(f"no fuselage mode {name!r} (have {', '.join(modes.names)})")
    f = modes.frequency_hz.copy()
    f[modes.names.index(name)] = float(frequency_hz)
    return replace(modes, frequency_hz=f)


def input_names() -> list[str]:
    """Names of the state-space inputs, in order."""
    return (list(ACCEL_INPUTS) + [f"hub_F{a}" for a in _AXES] + [f"hub_M{a}" for a in _AXES]
            + [f"tail_rotor_F{a}" for a in _AXES])


def output_names(modes: FuselageModes) -> list[str]:
    """``<station>.<axis>`` for every station and axis, the order of the outputs.

    Parameters
    ----------
    modes : FuselageModes

    Returns
    -------
    list of str (3 s,)
    """
    return [f"{s}.{a}" for s in modes.stations for a in _AXES]


def state_space(modes: FuselageModes):
    """(A, B, C, D) of the modal model: x = [q (k), q' (k)], inputs :func:`input_names`,
    outputs :func:`output_names` [ft/s^2].

    Parameters
    ----------
    modes : FuselageModes
        k modes, s stations.

    Returns
    -------
    A : ndarray (2k, 2k)
    B : ndarray (2k, 15)
        Inputs: the 6 c.g. accelerations, hub force [lb] and moment [ft lb], tail-rotor
        force [lb].
    C : ndarray (3s, 2k)
    D : ndarray (3s, 15)
        Rigid-body lever-arm terms and the direct modal force feedthrough.
    """
    k = len(modes.names)
    w = modes.omega
    A = np.zeros((2 * k, 2 * k))
    A[:k, k:] = np.eye(k)
    A[k:, :k] = -np.diag(w ** 2)
    A[k:, k:] = -np.diag(2.0 * modes.damping_ratio * w)
    Bf = modes.forcing_shape() / modes.generalized_mass[:, None]          # (k, 9)
    B = np.zeros((2 * k, 6 + 9))
    B[k:, 6:] = Bf
    Phi = modes.station_shape.transpose(1, 2, 0).reshape(-1, k)           # (3 s, k)
    C = Phi @ A[k:, :]                                                    # q'' rows
    D = np.zeros((Phi.shape[0], 15))
    D[:, 6:] = Phi @ Bf
    for i, loc in enumerate(modes.station_location):
        D[3 * i:3 * i + 3, :6] = lever_arm_matrix(loc)[:3]
    return A, B, C, D


def harmonic_response(modes: FuselageModes, omega: float, u: np.ndarray) -> np.ndarray:
    """Complex station accelerations (3 s,) for the complex input amplitudes ``u`` (15,) at
    frequency ``omega`` [rad/s]: ``C (i omega I - A)^-1 B u + D u``.

    Parameters
    ----------
    modes : FuselageModes
    omega : float
        Frequency [rad/s].
    u : ndarray (15,), complex
        Input amplitudes in :func:`input_names` order.

    Returns
    -------
    ndarray (3s,), complex
        Station accelerations [ft/s^2] in :func:`output_names` order.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``i omega I - A`` is singular (an undamped mode at exactly ``omega``).
    """
    A, B, C, D = state_space(modes)
    x = np.linalg.solve(1j * omega * np.eye(A.shape[0]) - A, B @ u)
    return C @ x + D @ u
