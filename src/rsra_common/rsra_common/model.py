"""The linear rotor/fuselage model and the vibration-controller design spec.

One YAML file (``config/rsra_hover_model.yaml``) holds both: the plant matrices
F (n x n) and G (n x m) of ``x_dot = F x + G u`` with names and units, the rotor
(number of blades N, speed Omega) and the frequency-shaped design weights.
The simulator and the design read the same file, so they can never disagree.

Units are the paper's: ft, s, rad.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .config import (ConfigError, check_keys, get_choice, get_int, get_matrix, get_name_list,
                     get_number, get_number_list, get_str, load_yaml)
from .interfaces import ACCEL_FIELDS

__all__ = ["RotorcraftModel", "DesignSpec", "load_model", "model_from_dict",
           "ACCEL_CHANNELS", "FILTER_INPUT_GAINS"]

#: Acceleration channels a filter may be put on: measured derivative -> state it differentiates.
ACCEL_CHANNELS = {f: f.removesuffix("_dot") for f in ACCEL_FIELDS}

#: Scalings of the filter input, see :mod:`vibration_controller.design` for the evidence.
FILTER_INPUT_GAINS = ("unity", "omega", "omega_squared")



@dataclass(frozen=True)
class RotorcraftModel:
    """Linear time-invariant rotorcraft model ``x_dot = F x + G u``.

    Attributes
    ----------
    F : ndarray, shape (n, n)
        State matrix [1/s and mixed units, see ``state_units``].
    G : ndarray, shape (n, m)
        Control matrix.
    state_names, control_names : tuple of str
        Names in matrix order (the paper's Eq. 4 and 5 for the RSRA).
    n_blades : int
        Number of main-rotor blades N.
    omega : float
        Rotor speed Omega [rad/s].
    """

    name: str
    F: np.ndarray
    G: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    state_units: tuple[str, ...]
    control_units: tuple[str, ...]
    n_blades: int
    omega: float
    description: str = ""

    @property
    def n_states(self) -> int:
        """Number of states n (rows of ``F``)."""
        return self.F.shape[0]

    @property
    def n_controls(self) -> int:
        """Number of controls m (columns of ``G``)."""
        return self.G.shape[1]

    def state_index(self, name: str) -> int:
        """Position of a state in ``state_names`` (row and column of ``F``).

        Parameters
        ----------
        name : str
            State name, e.g. ``'beta_1c'``.

        Returns
        -------
        int

        Raises
        ------
        KeyError
            If ``name`` is not a state of the model (the message lists the states).
        """
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"unknown state {name!r}; states are {', '.join(self.state_names)}") from None

    def control_index(self, name: str) -> int:
        """Position of a control in ``control_names`` (column of ``G``).

        Parameters
        ----------
        name : str
            Control name.

        Returns
        -------
        int

        Raises
        ------
        KeyError
            If ``name`` is not a control of the model.
        """
        try:
            return self.control_names.index(name)
        except ValueError:
            raise KeyError(f"unknown control {name!r}") from None

    def accel_row(self, channel: str) -> int:
        """Row of F and G whose product with (x, u) is the acceleration ``channel``.

        Parameters
        ----------
        channel : str
            An acceleration channel of :data:`ACCEL_CHANNELS`, e.g. ``'q_dot'``.

        Returns
        -------
        int
            Index of the state that ``channel`` differentiates (``q`` for ``q_dot``).

        Raises
        ------
        KeyError
            If ``channel`` is not in :data:`ACCEL_CHANNELS`, or the model has no state it
            differentiates.
        """
        if channel not in ACCEL_CHANNELS:
            raise KeyError(f"unknown acceleration channel {channel!r}; "
                           f"channels are {', '.join(ACCEL_CHANNELS)}")
        return self.state_index(ACCEL_CHANNELS[channel])

    @property
    def rotor_state_indices(self) -> np.ndarray:
        """Indices of the rotor (multiblade-coordinate, ``beta*``) states, shape (k,)."""
        return np.array([i for i, s in enumerate(self.state_names) if s.startswith("beta")], dtype=int)

    @property
    def fuselage_state_indices(self) -> np.ndarray:
        """Indices of the fuselage rigid-body (non-``beta``) states, shape (n - k,)."""
        return np.array([i for i, s in enumerate(self.state_names) if not s.startswith("beta")],
                        dtype=int)

    def with_omega(self, omega: float) -> "RotorcraftModel":
        """A copy of the model with another rotor speed; ``F`` and ``G`` are unchanged.

        Parameters
        ----------
        omega : float
            Rotor speed Omega [rad/s]; not validated.

        Returns
        -------
        RotorcraftModel
        """
        return replace(self, omega=float(omega))


@dataclass(frozen=True)
class DesignSpec:
    """Frequency-shaped LQR design of the paper (Eqs. 6-12).

    Attributes
    ----------
    channels : dict[str, float]
        Filtered acceleration channel -> weight ``1/a^2`` on its filter rate state z2
        (the paper: ``w_dot 0.14, q_dot 400, p_dot 6.25``) [1/(channel unit)^2].
    harmonics : tuple of float
        Filter tunings as multiples of Omega; the first is the primary (N/rev).
    harmonic_weight_scale : tuple of float
        Weight multiplier for each harmonic (1 for the primary).
    filter_damping : float
        Damping ratio zeta of the filters; 0 is the paper's undamped filter.
    filter_input_gain : str
        Scaling of the filter input: ``"unity"`` (default), ``"omega"`` or ``"omega_squared"``.
    control_weights : tuple of float
        Diagonal of the control weight B of Eq. 6 [1/rad^2].
    """

    channels: dict[str, Any] = field(default_factory=dict)
    harmonics: tuple[float, ...] = (5.0,)
    harmonic_weight_scale: tuple[float, ...] = (1.0,)
    filter_damping: float = 0.0
    filter_input_gain: str = "unity"
    control_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)


def _fuselage_rotor_check(state_names: list[str], prefix: str) -> None:
    # The design's feedback-mode split relies on this naming convention.
    missing = [s for s in ACCEL_CHANNELS.values() if s not in state_names]
    if missing:
        raise ConfigError(f"{prefix}state_names", f"must include the fuselage states {missing}")


def _parse_design(d: Mapping, model: RotorcraftModel, prefix: str = "design") -> DesignSpec:
    check_keys(d, {"harmonic", "harmonics", "harmonic_weight_scale", "filter_damping",
                   "filter_input_gain", "channels", "control_weights"}, prefix)
    if "harmonics" in d and "harmonic" in d:
        raise ConfigError(f"{prefix}.harmonics", "give either 'harmonic' or 'harmonics', not both")
    if "harmonics" in d:
        harmonics = get_number_list(d, "harmonics", prefix, minimum=0.0)
        if not harmonics:
            raise ConfigError(f"{prefix}.harmonics", "must list at least one harmonic")
    else:
        harmonics = [get_number(d, "harmonic", prefix, float(model.n_blades), minimum=0.0,
                                exclusive_minimum=True)]
    for i, h in enumerate(harmonics):
        if h <= 0:
            raise ConfigError(f"{prefix}.harmonics[{i}]", f"must be > 0, got {h:g}")
    if len(set(harmonics)) != len(harmonics):
        raise ConfigError(f"{prefix}.harmonics", "harmonics must be distinct")
    scale = get_number_list(d, "harmonic_weight_scale", prefix, [1.0] * len(harmonics),
                            length=len(harmonics), minimum=0.0)
    channels_raw = d.get("channels")
    if not isinstance(channels_raw, Mapping) or not channels_raw:
        raise ConfigError(f"{prefix}.channels", "expected a mapping channel -> weight, e.g. {q_dot: 400}")
    channels = {}
    for name in channels_raw:
        if name not in ACCEL_CHANNELS:
            raise ConfigError(f"{prefix}.channels.{name}",
                              f"unknown channel (known: {', '.join(ACCEL_CHANNELS)})")
        channels[name] = get_number(channels_raw, name, f"{prefix}.channels", minimum=0.0)
    damping = get_number(d, "filter_damping", prefix, 0.0, minimum=0.0, maximum=1.0)
    gain = get_choice(d, "filter_input_gain", FILTER_INPUT_GAINS, prefix, "unity")
    cw = get_number_list(d, "control_weights", prefix, [1.0] * model.n_controls,
                         length=model.n_controls)
    for i, w in enumerate(cw):
        if not w > 0:
            raise ConfigError(f"{prefix}.control_weights[{i}]",
                              f"must be > 0 (R must be positive definite), got {w:g}")
    return DesignSpec(channels=channels, harmonics=tuple(harmonics),
                      harmonic_weight_scale=tuple(scale), filter_damping=damping,
                      filter_input_gain=gain, control_weights=tuple(cw))


def model_from_dict(d: Mapping, source: str | None = None) -> tuple[RotorcraftModel, DesignSpec]:
    """Build and validate the model and design spec from a parsed YAML mapping.

    Parameters
    ----------
    d : Mapping
        The model file's top-level mapping (schema of ``config/rsra_hover_model.yaml``).
    source : str, optional
        File name put into a ConfigError that names no file.

    Returns
    -------
    model : RotorcraftModel
    design : DesignSpec

    Raises
    ------
    ConfigError
        Naming the field, for: an unknown key; missing or non-unique ``state_names``
        or ``control_names``; state names without every fuselage state of
        :data:`ACCEL_CHANNELS`; ``state_units``/``control_units`` of the wrong length;
        ``F`` not n x n or ``G`` not n x m; ``n_blades`` not an integer in [2, 12];
        ``omega_rad_s`` not > 0; and in the ``design`` section: an unknown key, both
        ``harmonic`` and ``harmonics``, an empty, non-positive or repeated harmonic,
        ``harmonic_weight_scale`` of the wrong length or negative, ``channels`` missing,
        empty or naming an unknown channel or a negative weight, ``filter_damping``
        outside [0, 1], ``filter_input_gain`` not in :data:`FILTER_INPUT_GAINS`, and
        ``control_weights`` not m entries all > 0.
    """
    try:
        check_keys(d, {"name", "description", "n_blades", "omega_rad_s", "state_names",
                       "state_units", "control_names", "control_units", "F", "G", "design"})
        state_names = get_name_list(d, "state_names")
        n = len(state_names)
        _fuselage_rotor_check(state_names, "")
        control_names = get_name_list(d, "control_names")
        m = len(control_names)
        state_units = tuple(get_name_list(d, "state_units", "", ["?"] * n, length=n,
                                          unique=False))
        control_units = tuple(get_name_list(d, "control_units", "", ["rad"] * m, length=m,
                                            unique=False))
        model = RotorcraftModel(
            name=get_str(d, "name", "", "model"),
            description=str(d.get("description", "")),
            F=get_matrix(d, "F", (n, n)),
            G=get_matrix(d, "G", (n, m)),
            state_names=tuple(state_names),
            control_names=tuple(control_names),
            state_units=state_units,
            control_units=control_units,
            n_blades=get_int(d, "n_blades", minimum=2, maximum=12),
            omega=get_number(d, "omega_rad_s", minimum=0.0, exclusive_minimum=True),
        )
        design = _parse_design(d.get("design", {}) or {}, model)
    except ConfigError as exc:
        if source and exc.source is None:
            raise ConfigError(exc.field, exc.reason, source) from None
        raise
    return model, design


def load_model(path: str | Path) -> tuple[RotorcraftModel, DesignSpec]:
    """Load and validate a model file.

    Parameters
    ----------
    path : str or Path
        A model YAML file.

    Returns
    -------
    model : RotorcraftModel
    design : DesignSpec

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed (:func:`~rsra_common.config.load_yaml`), or
        a field is invalid (:func:`model_from_dict`); the error names the file and field.
    """
    return model_from_dict(load_yaml(path), source=str(path))
