"""Gains files: the interface between ``rsra design --out`` and the controller node.

A gains file is JSON (exact float round trip, readable in any language)::

    {"format": "rsra-gains/1", "convention": "u = -K x",
     "state_names": [...], "control_names": [...], "K": [[...], ...],
     "omega_rad_s": 22.0, "n_blades": 5,
     "filters": [{"channel": "w_dot", "harmonic": 5, "omega_rad_s": 110.0,
                  "input_gain": 1.0, "damping": 0.0}, ...],
     "sample_rate_hz": 500.0, "plant_sha256": "...", ...}

``sample_rate_hz`` is the control rate the gains are meant for (``rsra design
--rate``, ``rsra run``: the step rate); the controller refuses them at any other
rate. null (older files) means any rate. ``plant_sha256`` identifies the plant
matrices F and G the design used (:func:`plant_hash`); gains designed for
another plant are refused even when the state names agree. Absent (older
files): not checked.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsra_common.model import ACCEL_CHANNELS, RotorcraftModel

__all__ = ["FilterSpec", "Gains", "GainsError", "FORMAT", "plant_hash"]

FORMAT = "rsra-gains/1"


def plant_hash(F, G) -> str:
    """SHA-256 of the plant matrices, identifying the plant a design used.

    Parameters
    ----------
    F : array_like, shape (n, n)
    G : array_like, shape (n, m)

    Returns
    -------
    str
        64 hex digits over the shape of F, F as little-endian float64, the shape of G,
        then G.
    """
    h = hashlib.sha256()
    for M in (F, G):
        a = np.ascontiguousarray(M, dtype="<f8")
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


class GainsError(ValueError):
    """A gains file is malformed or does not match the model.

    Attributes
    ----------
    field : str
        The offending field of the gains file (``"K"``, ``"filters[0].channel"``, ...).
    reason : str
        What is wrong with it.
    """

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"gains {field}: {reason}")


@dataclass(frozen=True)
class FilterSpec:
    """One second-order filter ``z1'' + 2 zeta w z1' + w^2 z1 = g a_channel``.

    Attributes
    ----------
    channel : str
        Acceleration channel, e.g. ``"q_dot"``.
    harmonic : float
        Multiple of Omega the filter is tuned to.
    omega_rad_s : float
        Tuning ``w = harmonic * Omega`` [rad/s].
    input_gain : float
        ``g`` [1, 1/s or 1/s^2 by the design's scaling].
    damping : float
        ``zeta``.
    """

    channel: str          # acceleration channel, e.g. "q_dot"
    harmonic: float       # multiple of Omega the filter is tuned to
    omega_rad_s: float    # tuning w = harmonic * Omega [rad/s]
    input_gain: float     # g [1, 1/s or 1/s^2 by the design's scaling]
    damping: float = 0.0  # zeta


@dataclass(frozen=True)
class Gains:
    """Constant feedback gains over model and filter states, ``u = -K x_aug``.

    Attributes
    ----------
    K : ndarray, shape (m, n + 2 nf)
    state_names : tuple of str
        Model states (the paper's order) then filter states ``z1w, z2w, ...``.
    filters : tuple of FilterSpec
        One per filter pair, in state order.
    """

    K: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    omega_rad_s: float
    n_blades: int
    filters: tuple[FilterSpec, ...]
    sample_rate_hz: float | None = None
    model_name: str = ""
    convention: str = "u = -K x"
    #: servo-augmented design: per control (natural frequency [rad/s], damping), else None
    servo: tuple[tuple[float, float], ...] | None = None
    plant_sha256: str | None = None

    @property
    def n_model_states(self) -> int:
        """Number of model states (servo states included): all states but the 2 nf filter states."""
        return len(self.state_names) - 2 * len(self.filters)

    @classmethod
    def from_design(cls, result, sample_rate_hz: float | None = None) -> "Gains":
        """Gains from a design result, for control at ``sample_rate_hz``.

        For a servo-augmented model (states ``srv_*``) the servo natural frequency and damping
        are read off its F, and the plant hash is taken over the plant behind the servos.

        Parameters
        ----------
        result : vibration_controller.design.DesignResult
            The design (gains ``K``, augmented model and filter channels).
        sample_rate_hz : float, optional
            Control rate the gains are meant for [Hz]; None: any rate.

        Returns
        -------
        Gains
        """
        spec = result.aug.spec
        filters = tuple(FilterSpec(ch, float(h), float(w), float(g), float(spec.filter_damping))
                        for ch, h, w, g in result.aug.filter_channels)
        model = result.aug.model
        servo = None
        F_plant, G_plant = model.F, model.G
        if any(s.startswith("srv_") for s in model.state_names):
            m = model.n_controls
            n = model.n_states - 2 * m
            servo = tuple((float(np.sqrt(-model.F[n + m + i, n + i])),
                           float(-model.F[n + m + i, n + m + i] / (2 * np.sqrt(-model.F[n + m + i, n + i]))))
                          for i in range(m))
            # the plant behind the servos: x' = F x + G s (s the servo positions)
            F_plant, G_plant = model.F[:n, :n], model.F[:n, n:n + m]
        return cls(K=np.array(result.K, dtype=float), state_names=tuple(result.state_names),
                   control_names=tuple(model.control_names), omega_rad_s=float(model.omega),
                   n_blades=int(model.n_blades), filters=filters, model_name=model.name,
                   convention=result.convention, servo=servo,
                   plant_sha256=plant_hash(F_plant, G_plant),
                   sample_rate_hz=None if sample_rate_hz is None else float(sample_rate_hz))

    @property
    def n_servo_states(self) -> int:
        """Number of servo states (2 per control for a servo-augmented design, else 0)."""
        return 0 if self.servo is None else 2 * len(self.servo)

    def to_dict(self) -> dict:
        """The JSON object of the gains file (schema in the module docstring).

        Returns
        -------
        dict
            Plain Python types only (lists, floats, strings, None).
        """
        return {
            "format": FORMAT,
            "convention": self.convention,
            "model": self.model_name,
            "state_names": list(self.state_names),
            "control_names": list(self.control_names),
            "K": self.K.tolist(),
            "omega_rad_s": self.omega_rad_s,
            "n_blades": self.n_blades,
            "filters": [{"channel": f.channel, "harmonic": f.harmonic,
                         "omega_rad_s": f.omega_rad_s, "input_gain": f.input_gain,
                         "damping": f.damping} for f in self.filters],
            "sample_rate_hz": self.sample_rate_hz,
            "servo": None if self.servo is None else [
                {"natural_frequency_rad_s": w, "damping": z} for w, z in self.servo],
            "plant_sha256": self.plant_sha256,
        }

    def save(self, path: str | Path) -> None:
        """Write the gains file (JSON of :meth:`to_dict`), overwriting ``path``.

        Parameters
        ----------
        path : str or Path

        Raises
        ------
        OSError
            If the file cannot be written.
        """
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> "Gains":
        """Read and structurally validate a gains file (shape, names, numbers).

        Parameters
        ----------
        path : str or Path
            A JSON gains file.

        Returns
        -------
        Gains

        Raises
        ------
        GainsError
            With field ``"file"`` if the file cannot be read or is not JSON; else as
            :meth:`from_dict`.
        """
        try:
            d = json.loads(Path(path).read_text())
        except OSError as exc:
            raise GainsError("file", f"cannot read {path}: {exc.strerror or exc}") from None
        except json.JSONDecodeError as exc:
            raise GainsError("file", f"{path} is not valid JSON: {exc}") from None
        return cls.from_dict(d)

    @classmethod
    def from_dict(cls, d: dict) -> "Gains":
        """Structurally validate a parsed gains file.

        Parameters
        ----------
        d : dict
            The JSON object of a gains file.

        Returns
        -------
        Gains

        Raises
        ------
        GainsError
            Naming the field, if ``d`` is not a dict; ``format`` is not :data:`FORMAT`;
            ``convention`` is not ``"u = -K x"``; ``state_names``/``control_names`` are not
            lists of strings; ``K`` is not a finite numeric matrix of shape
            (controls, states); a filter entry is malformed or names an unknown channel;
            there is no filter, or no more states than 2 per filter; ``omega_rad_s`` is not
            a positive number; ``sample_rate_hz`` is neither null nor positive; a ``servo``
            entry is malformed or their count is not the control count; ``plant_sha256`` is
            neither null nor a 64-character string.
        TypeError, ValueError
            If ``n_blades`` is given and is not convertible to an int.
        """
        if not isinstance(d, dict):
            raise GainsError("file", "expected a JSON object")
        if d.get("format") != FORMAT:
            raise GainsError("format", f"expected {FORMAT!r}, got {d.get('format')!r}")
        if d.get("convention") != "u = -K x":
            raise GainsError("convention", f"expected 'u = -K x', got {d.get('convention')!r}")
        names = d.get("state_names")
        controls = d.get("control_names")
        if not isinstance(names, list) or not all(isinstance(s, str) for s in names):
            raise GainsError("state_names", "expected a list of names")
        if not isinstance(controls, list) or not all(isinstance(s, str) for s in controls):
            raise GainsError("control_names", "expected a list of names")
        try:
            K = np.array(d.get("K"), dtype=float)
        except (TypeError, ValueError):
            raise GainsError("K", "expected a numeric matrix") from None
        if K.shape != (len(controls), len(names)):
            raise GainsError("K", f"shape {K.shape} does not match {len(controls)} controls x "
                                  f"{len(names)} states")
        if not np.all(np.isfinite(K)):
            raise GainsError("K", "contains non-finite entries")
        filters = []
        for i, f in enumerate(d.get("filters") or []):
            try:
                spec = FilterSpec(str(f["channel"]), float(f["harmonic"]), float(f["omega_rad_s"]),
                                  float(f["input_gain"]), float(f.get("damping", 0.0)))
            except (KeyError, TypeError, ValueError) as exc:
                raise GainsError(f"filters[{i}]", f"malformed filter entry: {exc}") from None
            if spec.channel not in ACCEL_CHANNELS:
                raise GainsError(f"filters[{i}].channel", f"unknown channel {spec.channel!r}")
            filters.append(spec)
        if not filters:
            raise GainsError("filters", "no filters: a vibration controller needs at least one")
        if len(names) <= 2 * len(filters):
            raise GainsError("state_names", "fewer states than the filters need")
        omega = d.get("omega_rad_s")
        if not isinstance(omega, (int, float)) or not omega > 0:
            raise GainsError("omega_rad_s", f"expected a positive number, got {omega!r}")
        rate = d.get("sample_rate_hz")
        if rate is not None and (not isinstance(rate, (int, float)) or not rate > 0):
            raise GainsError("sample_rate_hz", f"expected null or a positive number, got {rate!r}")
        servo = None
        if d.get("servo") is not None:
            try:
                servo = tuple((float(e["natural_frequency_rad_s"]), float(e["damping"]))
                              for e in d["servo"])
            except (KeyError, TypeError, ValueError) as exc:
                raise GainsError("servo", f"malformed servo entry: {exc}") from None
            if len(servo) != len(controls):
                raise GainsError("servo", f"{len(servo)} entries for {len(controls)} controls")
        digest = d.get("plant_sha256")
        if digest is not None and not (isinstance(digest, str) and len(digest) == 64):
            raise GainsError("plant_sha256", f"expected null or a 64-digit hex digest, got "
                                             f"{digest!r}")
        return cls(K=K, state_names=tuple(names), control_names=tuple(controls),
                   omega_rad_s=float(omega), n_blades=int(d.get("n_blades", 0)),
                   filters=tuple(filters), sample_rate_hz=rate, model_name=str(d.get("model", "")),
                   servo=servo, plant_sha256=digest)

    def check_against(self, model: RotorcraftModel, sample_rate_hz: float | None = None,
                      omega_rtol: float = 1e-9) -> None:
        """Refuse gains designed for another model, rotor speed or sample rate.

        Parameters
        ----------
        model : RotorcraftModel
            The model the controller runs with.
        sample_rate_hz : float, optional
            The controller's rate [Hz]; None (or gains with no rate) skips that check.
        omega_rtol : float
            Relative tolerance of the rotor-speed and filter-tuning comparisons.

        Raises
        ------
        GainsError
            Naming the field, if: the servo states are not ``srv_<c>`` then ``srv_dot_<c>``
            for the model's controls; the model states or control names differ from the
            model's; ``omega_rad_s`` differs from ``model.omega``; ``n_blades`` (when
            nonzero) differs; ``plant_sha256`` (when given) is not the hash of the model's F
            and G; ``sample_rate_hz`` differs from the given rate; or a filter's tuning is
            not its harmonic times Omega.
        """
        n = self.n_model_states - self.n_servo_states
        if self.servo is not None:
            expect = tuple(f"srv_{c}" for c in model.control_names) + \
                tuple(f"srv_dot_{c}" for c in model.control_names)
            if tuple(self.state_names[n:self.n_model_states]) != expect:
                raise GainsError("state_names", f"servo states {list(self.state_names[n:self.n_model_states])}"
                                                f" are not {list(expect)}")
        if tuple(self.state_names[:n]) != tuple(model.state_names):
            raise GainsError("state_names", f"model states {list(self.state_names[:n])} do not "
                                            f"match the model's {list(model.state_names)}")
        if tuple(self.control_names) != tuple(model.control_names):
            raise GainsError("control_names", f"{list(self.control_names)} do not match the "
                                              f"model's {list(model.control_names)}")
        if not math.isclose(self.omega_rad_s, model.omega, rel_tol=omega_rtol):
            raise GainsError("omega_rad_s", f"designed for Omega = {self.omega_rad_s:g} rad/s, "
                                            f"the model has {model.omega:g} rad/s")
        if self.n_blades and self.n_blades != model.n_blades:
            raise GainsError("n_blades", f"designed for N = {self.n_blades}, model has {model.n_blades}")
        if self.plant_sha256 is not None and self.plant_sha256 != plant_hash(model.F, model.G):
            raise GainsError("plant_sha256", "designed for another plant: the model's F and G "
                                             "differ from the design's (rerun rsra design)")
        if sample_rate_hz is not None and self.sample_rate_hz is not None and \
                not math.isclose(self.sample_rate_hz, sample_rate_hz, rel_tol=1e-9):
            raise GainsError("sample_rate_hz", f"designed at {self.sample_rate_hz:g} Hz, the "
                                               f"controller runs at {sample_rate_hz:g} Hz")
        for i, f in enumerate(self.filters):
            if not math.isclose(f.omega_rad_s, f.harmonic * model.omega, rel_tol=omega_rtol):
                raise GainsError(f"filters[{i}].omega_rad_s",
                                 f"{f.omega_rad_s:g} rad/s is not {f.harmonic:g} x Omega")
