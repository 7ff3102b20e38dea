"""Frequency-shaped LQR design of an N/rev vibration controller (Gupta & Du Val 1981).

The model ``x_dot = F x + G u`` gets undamped second-order filters at ``h * Omega`` (h = N
for the paper's N/rev) on chosen fuselage acceleration channels ``a_c = F[c] x + G[c] u``::

    z1_dot = z2
    z2_dot = -(h Omega)^2 z1 - 2 zeta (h Omega) z2 + g a_c

and a standard LQR is solved on the augmented system with the state weight on the filter
rates ``z2`` (the paper's Eq. 12) and the control weight ``R``. As the filter input is a
measured acceleration, which depends on ``u``, ``B`` gains rows too: ``B_aug = [G; g G[c]]``.

OCR'd ambiguities resolved (evidence in ``docs/design-notes.md``): ``g = 1`` by default
(``filter_input_gain: unity``; others selectable), as the printed ``(5 Omega)^2`` drives the
filter roots to hundreds of 1/s while ``g = 1`` gives the paper's filter time constants and
fuselage. ``K`` is for ``u = -K x`` in the model's units (ft, s; controls in rad).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any
from pathlib import Path

import numpy as np
import scipy.linalg

from rsra_common.model import ACCEL_CHANNELS, DesignSpec, RotorcraftModel, load_model

__all__ = [
    "AugmentedModel", "DesignError", "DesignResult", "augment", "design_lqr", "design_from_file",
    "classify_roots", "filter_state_names", "filter_response", "FEEDBACK_MODES",
    "feedback_mask", "closed_loop_eigenvalues", "spec_with_overrides", "servo_augmented_model",
    "design_with_overrides", "SERVO_PREFIX",
]

#: Name prefixes of the servo states of a servo-augmented model: position, rate.
SERVO_PREFIX = ("srv_", "srv_dot_")

from rsra_common.feedback import FEEDBACK_MODES  # noqa: E402 - mode -> fed-back state groups


class DesignError(ValueError):
    """The design problem is ill-posed; the message names the failing field or mode."""

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


def _short(channel: str) -> str:
    # "q_dot" -> "q": the paper names the filter states z1q, z2q.
    return ACCEL_CHANNELS[channel]


def filter_state_names(spec: DesignSpec) -> list[str]:
    """Filter state names, two per (harmonic, channel), harmonic-major.

    Parameters
    ----------
    spec : DesignSpec
        First harmonic ``z1w, z2w, z1q, ...``; others suffixed by their multiple (``z1q_10``).
    """
    names = []
    for hi, h in enumerate(spec.harmonics):
        suffix = "" if hi == 0 else f"_{h:g}"
        for ch in spec.channels:
            names += [f"z1{_short(ch)}{suffix}", f"z2{_short(ch)}{suffix}"]
    return names


def _input_gain(kind: str, w: float) -> float:
    return {"unity": 1.0, "omega": w, "omega_squared": w * w}[kind]


@dataclass(frozen=True)
class AugmentedModel:
    """The model with its vibration filters appended.

    Attributes
    ----------
    A : ndarray, shape (n + 2 nf, n + 2 nf)
    B : ndarray, shape (n + 2 nf, m)
    Q : ndarray, shape (n + 2 nf, n + 2 nf)
        State weight: ``1/a^2`` (times the harmonic's scale) on each ``z2``.
    R : ndarray, shape (m, m)
    state_names : list of str
        Model states followed by :func:`filter_state_names`.
    groups : dict[str, ndarray]
        Indices of the ``fuselage``, ``rotor`` and ``filter`` states.
    filter_channels : list of (channel, harmonic, omega_f [rad/s], input_gain)
        One entry per filter, in state order.
    """

    model: RotorcraftModel
    spec: DesignSpec
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    state_names: list[str]
    groups: dict[str, np.ndarray]      # fuselage | rotor | filter | servo -> state indices
    filter_channels: list[tuple[str, float, float, float]]   # (channel, harmonic, omega, gain)

    @property
    def n(self) -> int:
        """Number of augmented states."""
        return self.A.shape[0]


def augment(model: RotorcraftModel, spec: DesignSpec) -> AugmentedModel:
    """Append the second-order N/rev filters of Eq. 7-8 to ``model``.

    Parameters
    ----------
    model : RotorcraftModel
    spec : DesignSpec
        One control weight per control and channels with an accel row, else DesignError.
    """
    n, m = model.n_states, model.n_controls
    if len(spec.control_weights) != m:
        raise DesignError("design.control_weights",
                          f"expected {m} entries (one per control), got {len(spec.control_weights)}")
    filters = []
    for hi, h in enumerate(spec.harmonics):
        w = h * model.omega
        for ch in spec.channels:
            try:
                model.accel_row(ch)
            except KeyError as exc:
                raise DesignError(f"design.channels.{ch}", str(exc.args[0])) from None
            filters.append((ch, h, w, _input_gain(spec.filter_input_gain, w),
                            spec.channels[ch] * spec.harmonic_weight_scale[hi]))
    na = n + 2 * len(filters)
    A = np.zeros((na, na))
    B = np.zeros((na, m))
    Q = np.zeros((na, na))
    A[:n, :n] = model.F
    B[:n] = model.G
    zeta = spec.filter_damping
    for k, (ch, _h, w, g, weight) in enumerate(filters):
        i1, i2 = n + 2 * k, n + 2 * k + 1
        row = model.accel_row(ch)
        A[i1, i2] = 1.0
        A[i2, i1] = -w * w
        A[i2, i2] = -2.0 * zeta * w
        A[i2, :n] = g * model.F[row]
        B[i2] = g * model.G[row]
        Q[i2, i2] = weight
    servo_idx = np.array([i for i, s in enumerate(model.state_names) if s.startswith("srv_")],
                         dtype=int)
    groups = {
        "fuselage": np.setdiff1d(model.fuselage_state_indices, servo_idx),
        "rotor": model.rotor_state_indices,
        "filter": np.arange(n, na),
    }
    if servo_idx.size:
        groups["servo"] = servo_idx
    return AugmentedModel(model=model, spec=spec, A=A, B=B, Q=Q,
                          R=np.diag(np.asarray(spec.control_weights, dtype=float)),
                          state_names=list(model.state_names) + filter_state_names(spec),
                          groups=groups,
                          filter_channels=[(ch, h, w, g) for ch, h, w, g, _ in filters])


def _dominant_states(vec: np.ndarray, names: list, count: int = 3) -> str:
    order = np.argsort(-np.abs(vec))[:count]
    return ", ".join(names[i] for i in order)


def _check_stabilizable_detectable(aug: AugmentedModel, rtol: float = 1e-9) -> None:
    """PBH rank tests, the error naming the mode: a stabilizing Riccati solution needs every
    Re >= 0 mode controllable, none unweighted on the imaginary axis (unweighted unstable: fine).
    """
    A, B = aug.A, aug.B
    n = A.shape[0]
    evals, right = np.linalg.eig(A)
    C = np.diag(np.sqrt(np.abs(np.diag(aug.Q))))
    a_norm = max(1.0, float(np.linalg.norm(A, 2)))
    axis_tol = 1e-7 * max(1.0, float(np.abs(evals).max()))
    seen: list[complex] = []
    for i, lam in enumerate(evals):
        if lam.real < -axis_tol or lam.imag < -axis_tol:  # stable, or the conjugate twin
            continue
        if any(abs(lam - mu) <= axis_tol for mu in seen):  # repeated: tested once, by rank
            continue
        seen.append(lam)
        where = (f"mode {lam.real:+.4g}{lam.imag:+.4g}j (mostly "
                 f"{_dominant_states(right[:, i], aug.state_names)})")
        # Rank tests, not eigenvector ones: repeated eigenvalues (filters at one frequency) hold.
        ctrl = np.linalg.svd(np.hstack([lam * np.eye(n) - A, B]), compute_uv=False)
        if ctrl[-1] <= rtol * a_norm:
            raise DesignError("design", f"not stabilizable: {where} cannot be moved by any control")
        if abs(lam.real) <= axis_tol:
            obs = np.linalg.svd(np.vstack([lam * np.eye(n) - A, C]), compute_uv=False)
            if obs[-1] <= rtol * a_norm:
                hint = ""
                if _dominant_states(right[:, i], aug.state_names, 1).startswith("z"):
                    hint = " (a filter channel with zero weight leaves its undamped filter undetectable)"
                raise DesignError("design", f"not detectable: {where} lies on the imaginary axis "
                                            f"and carries no state weight{hint}")


def classify_roots(eigvals: np.ndarray, eigvecs: np.ndarray, groups: dict,
                   left: np.ndarray | None = None) -> list[str]:
    """Label each eigenvalue with its state group of largest participation ``|w_ik v_ik|``.

    Parameters
    ----------
    eigvals, eigvecs : ndarray, shape (N,) and (N, N)
        Eigenvalues and right eigenvectors (columns).
    groups : dict of str to index array
    left : ndarray, shape (N, N), optional
        Left eigenvectors; default ``inv(eigvecs).T``.
    """
    if left is None:
        left = np.linalg.inv(eigvecs).T
    part = np.abs(left * eigvecs)  # part[state, mode]
    labels = []
    for k in range(len(eigvals)):
        shares = {g: part[idx, k].sum() for g, idx in groups.items()}
        labels.append(max(shares, key=lambda g: shares[g]))
    return labels


def feedback_mask(groups: dict, n: int, mode: str) -> np.ndarray:
    """Boolean mask (n,) of the augmented states fed back in ``mode`` (``servo`` always).

    Parameters
    ----------
    groups : dict of str to index array
    n : int
    mode : str
        A key of :data:`FEEDBACK_MODES`; any other raises DesignError.
    """
    if mode not in FEEDBACK_MODES:
        raise DesignError("mode", f"unknown feedback mode {mode!r} (known: {', '.join(FEEDBACK_MODES)})")
    mask = np.zeros(n, dtype=bool)
    for g in FEEDBACK_MODES[mode] + (("servo",) if "servo" in groups else ()):
        mask[groups[g]] = True   # servo states come from the controller's own servo model
    return mask


def closed_loop_eigenvalues(aug: AugmentedModel, K: np.ndarray, mode: str = "full_state") -> np.ndarray:
    """Eigenvalues of ``A - B K_mode``, gains of the states not fed back in ``mode`` zeroed.

    Parameters
    ----------
    aug : AugmentedModel
    K : ndarray, shape (m, n_aug)
    mode : str
        A key of :data:`FEEDBACK_MODES`; any other raises DesignError.
    """
    Km = K * feedback_mask(aug.groups, aug.n, mode)[None, :]
    return np.linalg.eigvals(aug.A - aug.B @ Km)


@dataclass
class RootSet:
    """Eigenvalues of one configuration with their fuselage/rotor/filter labels."""

    eigenvalues: np.ndarray
    labels: list[str]

    def of(self, group: str) -> np.ndarray:
        return np.array([e for e, lab in zip(self.eigenvalues, self.labels) if lab == group])


@dataclass
class DesignResult:
    """Outcome of :func:`design_lqr`.

    Attributes
    ----------
    K : ndarray, shape (m, n_aug)
        Feedback gains, ``u = -K x_aug`` [rad per state unit].
    P : ndarray, shape (n_aug, n_aug)
        Riccati solution.
    roots : dict[str, RootSet]
        ``open_loop``, ``closed_loop``, ``no_rotor_feedback`` (fuselage + filter gains),
        ``no_fuselage_feedback`` (rotor + filter: the paper's simulation, fuselage to a SAS).
    filter_time_constants_s : ndarray
        ``-1/Re(lambda)`` of the closed-loop filter roots, one per filter pair [s].
    solve_time_s : float
        Wall time of augmentation, checks and Riccati solution [s].
    """

    aug: AugmentedModel
    K: np.ndarray
    P: np.ndarray
    roots: dict[str, RootSet]
    filter_time_constants_s: np.ndarray
    solve_time_s: float
    convention: str = "u = -K x"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def state_names(self) -> list:
        """Augmented state names (the columns of ``K``)."""
        return self.aug.state_names

    @property
    def control_names(self) -> list:
        """Control names (the rows of ``K``)."""
        return list(self.aug.model.control_names)

    def to_dict(self) -> dict:
        """A JSON-ready summary (the ``rsra design --json`` object)."""
        def pairs(ev):
            ev = sorted(ev, key=lambda e: (round(e.real, 9), e.imag))
            return [[float(e.real), float(e.imag)] for e in ev]
        model = self.aug.model
        return {
            "model": model.name,
            "state_names": self.state_names,
            "control_names": self.control_names,
            "K": self.K.tolist(),
            "convention": self.convention,
            "omega_rad_s": model.omega,
            "n_blades": model.n_blades,
            "harmonics": list(self.aug.spec.harmonics),
            "filter_input_gain": self.aug.spec.filter_input_gain,
            "filter_damping": self.aug.spec.filter_damping,
            "channels": dict(self.aug.spec.channels),
            "control_weights": list(self.aug.spec.control_weights),
            "filter_time_constants_s": [float(t) for t in self.filter_time_constants_s],
            "eigenvalues": {k: pairs(v.eigenvalues) for k, v in self.roots.items()},
            "root_labels": {k: {g: pairs(v.of(g)) for g in ("fuselage", "rotor", "filter")}
                            for k, v in self.roots.items()},
            "solve_time_s": self.solve_time_s,
        }


def _roots(aug: AugmentedModel, Acl: np.ndarray) -> RootSet:
    ev, vecs = np.linalg.eig(Acl)
    return RootSet(ev, classify_roots(ev, vecs, aug.groups))


def design_lqr(model: RotorcraftModel, spec: DesignSpec) -> DesignResult:
    """Solve the paper's frequency-shaped LQR problem.

    Parameters
    ----------
    model : RotorcraftModel
        Plant ``x_dot = F x + G u`` (n states, m controls).
    spec : DesignSpec
        Filter channels with weights, harmonics, damping, input scaling and control weights.

    Returns
    -------
    DesignResult
        Gains for ``u = -K x_aug`` and the root analysis of the paper's Fig. 3.

    Raises
    ------
    DesignError
        A negative weight, an unknown channel, or a mode that is not
        stabilizable / not detectable (named by its eigenvalue and states).
    """
    t0 = time.perf_counter()
    for ch, wt in spec.channels.items():
        if not wt >= 0:
            raise DesignError(f"design.channels.{ch}", f"weight must be >= 0, got {wt}")
    for i, wt in enumerate(spec.control_weights):
        if not wt > 0:
            raise DesignError(f"design.control_weights[{i}]", f"must be > 0, got {wt}")
    aug = augment(model, spec)
    _check_stabilizable_detectable(aug)
    try:
        P = scipy.linalg.solve_continuous_are(aug.A, aug.B, aug.Q, aug.R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise DesignError("design", f"Riccati equation has no stabilizing solution: {exc}") from None
    K = np.linalg.solve(aug.R, aug.B.T @ P)
    solve_time = time.perf_counter() - t0

    open_loop = _roots(aug, aug.A)
    roots = {"open_loop": open_loop}
    for key, mode in (("closed_loop", "full_state"), ("no_rotor_feedback", "no_rotor_feedback"),
                      ("no_fuselage_feedback", "rotor_and_filter")):
        Km = K * feedback_mask(aug.groups, aug.n, mode)[None, :]
        roots[key] = _roots(aug, aug.A - aug.B @ Km)
    filt = roots["closed_loop"].of("filter")
    filt = filt[filt.imag >= 0] if np.any(filt.imag > 0) else filt
    tau = np.sort(-1.0 / filt.real)
    return DesignResult(aug=aug, K=K, P=P, roots=roots, filter_time_constants_s=tau,
                        solve_time_s=solve_time)


def spec_with_overrides(spec: DesignSpec, overrides: dict, prefix: str = "controller.design"
                        ) -> DesignSpec:
    """``spec`` with ``channels`` merged (weight 0 removes one), ``control_weights`` replaced.

    Parameters
    ----------
    spec : DesignSpec
    overrides : dict
        Another key, a channel not in ``ACCEL_CHANNELS``, a weight not a number >= 0: DesignError.
    prefix : str
        Prefix of the field an error names.
    """
    from dataclasses import replace
    unknown = set(overrides) - {"channels", "control_weights"}
    if unknown:
        raise DesignError(f"{prefix}.{sorted(unknown)[0]}", "unknown design override "
                                                            "(known: channels, control_weights)")
    channels = dict(spec.channels)
    for ch, wt in (overrides.get("channels") or {}).items():
        if ch not in ACCEL_CHANNELS:
            raise DesignError(f"{prefix}.channels.{ch}", f"unknown channel (known: "
                                                         f"{', '.join(ACCEL_CHANNELS)})")
        if not (isinstance(wt, (int, float)) and wt >= 0):
            raise DesignError(f"{prefix}.channels.{ch}", f"weight must be a number >= 0, got {wt!r}")
        if wt == 0:
            channels.pop(ch, None)
        else:
            channels[ch] = float(wt)
    cw = overrides.get("control_weights", spec.control_weights)
    return replace(spec, channels=channels, control_weights=tuple(float(v) for v in cw))


def servo_augmented_model(model: RotorcraftModel, wn_rad_s, zeta) -> RotorcraftModel:
    """The model in series with second-order servos ``s'' = wn^2 (u - s) - 2 zeta wn s'``.

    Parameters
    ----------
    model : RotorcraftModel
        Gets ``srv_<c>`` [rad], ``srv_dot_<c>`` [rad/s]; ``x' = F x + G s`` (no feedthrough).
    wn_rad_s, zeta : float or array_like, shape (m,)
        Natural frequency [rad/s] and damping ratio, per control or one for all.
    """
    from dataclasses import replace
    n, m = model.n_states, model.n_controls
    wn = np.broadcast_to(np.asarray(wn_rad_s, float), (m,))
    ze = np.broadcast_to(np.asarray(zeta, float), (m,))
    Fa = np.zeros((n + 2 * m, n + 2 * m))
    Ga = np.zeros((n + 2 * m, m))
    Fa[:n, :n] = model.F
    Fa[:n, n:n + m] = model.G
    Fa[n:n + m, n + m:] = np.eye(m)
    Fa[n + m:, n:n + m] = -np.diag(wn ** 2)
    Fa[n + m:, n + m:] = -np.diag(2 * ze * wn)
    Ga[n + m:] = np.diag(wn ** 2)
    names = tuple(model.state_names) + tuple(f"srv_{c}" for c in model.control_names) + \
        tuple(f"srv_dot_{c}" for c in model.control_names)
    units = tuple(model.state_units) + ("rad",) * m + ("rad/s",) * m
    return replace(model, F=Fa, G=Ga, state_names=names, state_units=units)


def design_with_overrides(model: RotorcraftModel, spec: DesignSpec, overrides: dict | None,
                          prefix: str = "controller.design") -> DesignResult:
    """:func:`design_lqr` with ``channels``, ``control_weights`` and ``servo`` overrides.

    Parameters
    ----------
    model : RotorcraftModel
    spec : DesignSpec
    overrides : dict or None
        As :func:`spec_with_overrides`, plus ``servo: {natural_frequency_hz, damping}`` (numbers
        > 0, else DesignError): design on the :func:`servo_augmented_model` plant.
    prefix : str
        Prefix of the field a DesignError names (design_lqr's also propagate).
    """
    overrides = dict(overrides or {})
    servo = overrides.pop("servo", None)
    spec = spec_with_overrides(spec, overrides, prefix)
    if servo is not None:
        if not isinstance(servo, dict) or set(servo) != {"natural_frequency_hz", "damping"}:
            raise DesignError(f"{prefix}.servo", "expected {natural_frequency_hz, damping}")
        f, z = servo["natural_frequency_hz"], servo["damping"]
        for key, v in (("natural_frequency_hz", f), ("damping", z)):
            if not (isinstance(v, (int, float)) and v > 0):
                raise DesignError(f"{prefix}.servo.{key}", f"must be a number > 0, got {v!r}")
        model = servo_augmented_model(model, 2 * np.pi * float(f), float(z))
    return design_lqr(model, spec)


def design_from_file(path: str | Path) -> DesignResult:
    """:func:`design_lqr` on a model file's ``design`` section (ConfigError if invalid).

    Parameters
    ----------
    path : str or Path
    """
    model, spec = load_model(path)
    return design_lqr(model, spec)


def filter_response(ratio: np.ndarray, zeta: float = 0.0) -> np.ndarray:
    """Penalty filter ``H = w0 (j w) / (w0^2 - w^2 + 2 j zeta w0 w)``; ``|H|^2`` weighs the channel.

    Parameters
    ----------
    ratio : array_like
        ``w / w0`` (Fig. 1's ``omega / 5 Omega``); ``|H|`` is infinite at 1 when undamped.
    zeta : float
    """
    r = np.asarray(ratio, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (1j * r) / (1.0 - r * r + 2j * zeta * r)
