"""Frequency-shaped LQR design of an N/rev vibration controller (Gupta & Du Val 1981).

The model ``x_dot = F x + G u`` is augmented with undamped second-order filters
tuned to ``h * Omega`` (h = N for the paper's N/rev) on chosen fuselage
acceleration channels ``a_c = F[c] x + G[c] u``::

    z1_dot = z2
    z2_dot = -(h Omega)^2 z1 - 2 zeta (h Omega) z2 + g a_c

and a standard LQR is solved on the augmented system with the state weight on
the filter rates ``z2`` (the paper's Eq. 12) and the control weight ``R``.
Because the filter input is a measured acceleration, which depends on ``u``,
the augmented ``B`` gains rows too: ``B_aug = [G; g G[c]]``.

Resolution of the OCR'd ambiguities (evidence in ``docs/design-notes.md``):

* Filter input scale ``g``. Eq. 7 prints ``(5 Omega)^2`` on the input. With the
  appendix weights as printed, that scale (and ``g = 5 Omega``) drives the
  filter roots to hundreds of 1/s and moves every fuselage root, contradicting
  the paper's stated result. ``g = 1`` (the filter ``z1'' + (5 Omega)^2 z1 = a``)
  reproduces both statements: filter-root time constants 0.09-0.17 s (the paper
  tuned to 0.1-0.25 s) and a fuselage whose only change is that the unstable
  roots are reflected into the left half plane. ``g = 1`` is therefore the
  default (``filter_input_gain: unity``); the others remain selectable.
* Sign convention: this module returns ``K`` for ``u = -K x``.

All quantities are in the model's units (ft, s, rad); ``K`` maps augmented
states to controls in rad.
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

#: Feedback modes of the controller and the state groups each one feeds back.
from rsra_common.feedback import FEEDBACK_MODES  # noqa: E402 - the one mode table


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
    """Names of the filter states in augmented order.

    The primary harmonic gives the paper's names ``z1w, z2w, z1q, ...``; further
    harmonics are suffixed with their multiple, e.g. ``z1q_10``.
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
        return self.A.shape[0]


def augment(model: RotorcraftModel, spec: DesignSpec) -> AugmentedModel:
    """Append the second-order N/rev filters of Eq. 7-8 to the model."""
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
    """Eigenvector (PBH) tests; the error names the offending mode and its states.

    A stabilizing Riccati solution exists iff every mode with Re >= 0 can be
    moved by the controls (stabilizability) and no mode on the imaginary axis
    is invisible to the state weight. Unweighted *unstable* modes are allowed:
    the LQR reflects them into the left half plane at least control cost,
    which is exactly what the paper reports for the RSRA fuselage roots.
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
        # Rank tests (not eigenvector tests), so repeated eigenvalues such as
        # several filters tuned to the same frequency are judged correctly.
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
    """Label each eigenvalue ``fuselage``, ``rotor`` or ``filter`` by modal participation.

    Participation factors ``|w_ik v_ik|`` (left and right eigenvectors) are
    independent of state units, unlike raw eigenvector entries.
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
    """Boolean mask over the augmented states fed back in ``mode`` (see :data:`FEEDBACK_MODES`)."""
    if mode not in FEEDBACK_MODES:
        raise DesignError("mode", f"unknown feedback mode {mode!r} (known: {', '.join(FEEDBACK_MODES)})")
    mask = np.zeros(n, dtype=bool)
    for g in FEEDBACK_MODES[mode] + (("servo",) if "servo" in groups else ()):
        mask[groups[g]] = True   # servo states come from the controller's own servo model
    return mask


def closed_loop_eigenvalues(aug: AugmentedModel, K: np.ndarray, mode: str = "full_state") -> np.ndarray:
    """Eigenvalues of ``A - B K_mode`` with the gains of the unused state groups zeroed."""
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
        ``open_loop``, ``closed_loop``, ``no_rotor_feedback`` (fuselage + filter
        gains), ``no_fuselage_feedback`` (rotor + filter gains: the paper's
        simulation setup, fuselage left to a SAS).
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
        return self.aug.state_names

    @property
    def control_names(self) -> list:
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
    """``spec`` with ``overrides`` applied: ``channels`` (merged: a channel -> weight, e.g. the
    tail-rotor channel ``{r_dot: 25.0, v_dot: 0.5}``; weight 0 removes a channel) and
    ``control_weights`` (replaced). Anything else is refused, naming the key."""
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

    States: the model's, then ``srv_<control>`` [rad] and ``srv_dot_<control>`` [rad/s] per
    control. The plant sees the servo positions: ``x' = F x + G s``; the accelerations have no
    direct feedthrough from ``u`` any more (their rows of the new G are zero).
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
    """Design with the controller's ``design`` overrides: ``channels``, ``control_weights``
    (see :func:`spec_with_overrides`) and ``servo: {natural_frequency_hz, damping}`` (design on
    the servo-augmented plant, :func:`servo_augmented_model`)."""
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
    """Load a model file (``config/rsra_hover_model.yaml``) and design from its ``design`` section."""
    model, spec = load_model(path)
    return design_lqr(model, spec)


def filter_response(ratio: np.ndarray, zeta: float = 0.0) -> np.ndarray:
    """Normalised frequency-shaped penalty filter ``H(j w) = w0 (j w) / (w0^2 - w^2 + 2 j zeta w0 w)``.

    ``ratio`` is ``w / w0`` (the paper's Fig. 1 abscissa ``omega / 5 Omega``).
    ``|H|^2`` is the weight the cost puts on the channel at that frequency
    (times ``1/a^2``); it is infinite at ``w = w0`` for the undamped filter.
    """
    r = np.asarray(ratio, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (1j * r) / (1.0 - r * r + 2j * zeta * r)
