"""Classical discrete higher-harmonic control (HHC) with a T matrix (pure numpy, no rclpy).

The industry baseline the paper argues against (Gupta & Du Val 1981, introduction):
harmonic analysis of the fuselage vibration over whole revolutions, a quasi-static
transfer matrix, and an update of the N/rev swashplate harmonics every few revolutions.

Signals
-------
Swashplate, per output channel j (B1s, theta_C, A1s) [rad]::

    delta_j(psi) = u_cj cos(N psi) + u_sj sin(N psi),    u = [u_c1..u_cm, u_s1..u_sm]

synthesised at every control step from the measured blade-1 azimuth ``psi_k``
(RotorState.azimuth) and held over the step. Measured vibration, per accelerometer
channel i (w_dot, p_dot, q_dot) over one analysis window of whole revolutions::

    a_i(psi) ~ c_i + d_i s + z_ci cos(N psi) + z_si sin(N psi) + (2N/rev terms),
    z = [z_c1..z_cn, z_s1..z_sn]

fitted by least squares to the samples of the window (:class:`Demodulator`): on a
window of whole revolutions with an integer number of samples per revolution this is
the classical 2/n sum of a cos, a sin; with the non-integer sample count of a real
rotor the mean, slope and 2N/rev columns keep the N/rev estimate free of leakage.

Model and update
----------------
Quasi-static: ``z = z0 + T u`` with ``T`` (2n x 2m). Minimising
``J = z' W_z z + u' W_u u`` and taking ``z0 = z - T u`` from the last measurement gives
the relaxed Newton update (alpha in (0, 2))::

    u+ = u - alpha D^-1 (T' W_z z + W_u u),       D = T' W_z T + W_u
       = (I - K T_p - alpha D^-1 W_u) u - K z0_p,    K = alpha D^-1 T' W_z

on a plant whose true matrix is ``T_p``. It converges (to ``u* = -(T'W_zT + W_u)^-1
T'W_z z0`` when ``T = T_p``) iff the spectral radius of
``A = I - K T_p - alpha D^-1 W_u`` is < 1; with ``W_u = 0`` this is the textbook
condition ``rho(I - K T) < 1``. With ``T = T_p`` it is ``|1 - alpha|``, so the error
shrinks by ``|1 - alpha|`` per update: ``n = ln(10^(-dB/20)) / ln|1 - alpha|`` updates
for an attenuation of dB (:func:`predicted_updates`). :class:`HhcLaw` checks the
radius of its configured T at start (:func:`convergence_radius`) and refuses to
run if it is >= 1.

T is obtained offline (:func:`identify_t`: N/rev cosine and sine steps per control on
the simulator core, written as a T file) or online (:class:`RlsIdentifier`, recursive
least squares with exponential forgetting on ``z = z0 + T u`` per update, optional
dither to keep it excited).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import numpy as np
import yaml

from rsra_common.config import (ConfigError, check_keys, deep_merge, get_bool, get_choice,
                                get_int, get_name_list, get_number, load_yaml)
from rsra_common.interfaces import ACCEL_FIELDS

from .controller import faded, parse_output_limits

__all__ = ["HhcSettings", "parse_hhc_settings", "load_hhc_settings", "hhc_settings_to_dict",
           "TMatrix", "TMatrixError", "Demodulator", "update_matrices", "convergence_radius",
           "predicted_updates", "RlsIdentifier", "HhcLaw", "HhcController", "HhcStepResult",
           "build_hhc_controller", "demodulate", "weights", "T_FORMAT"]

T_FORMAT = "rsra-tmatrix/1"
_TWO_PI = 2.0 * math.pi


# ------------------------------------------------------------------------------------------
# settings

@dataclass(frozen=True)
class HhcSettings:
    """Validated HHC settings (``config/hhc.yaml``, section ``hhc``). Units: rad, rad/s, s."""

    enabled: bool = True
    switch_on_time_s: float = 1.0
    fade_time_s: float = 0.02
    outputs: tuple = ("B1s", "theta_C", "A1s")
    authority_rad: tuple = (0.035, 0.035, 0.035, 0.035)
    rate_limit_rad_s: tuple = (2.0, 2.0, 2.0, 2.0)
    stale_after_periods: int = 5
    harmonic: int = 0                      # 0: the blade count N
    channels: tuple = ("w_dot", "p_dot", "q_dot")
    z_scale: tuple = (0.3, 0.026, 0.002)   # typical N/rev level per channel: W_z = 1/scale^2
    u_scale_rad: float = 0.0035            # W_u = control_weight / u_scale^2
    control_weight: float = 0.0
    alpha: float = 0.5
    update_every_revs: int = 1             # M
    settle_revs: int = 0                   # revolutions skipped after an update
    t_file: str = ""                       # empty: `rsra run` identifies T before the run
    identification: str = "offline"        # offline | online
    forgetting: float = 0.95               # online RLS forgetting factor per update
    dither_rad: float = 0.0                # online: random +- dither on every harmonic [rad]
    dither_updates: int = 20               # online: dither on the first updates only (0: always)
    prior_u_rad: float = 0.001             # online: P0 = I / prior_u^2 on the T columns [1/rad^2]
    seed: int = 0                          # dither stream

    @property
    def mode(self) -> str:
        return "hhc"


_KEYS = {"enabled", "switch_on_time_s", "fade_time_s", "outputs", "authority_rad",
         "rate_limit_rad_s", "stale_after_periods", "harmonic", "channels", "z_scale",
         "u_scale_rad", "control_weight", "alpha", "update_every_revs", "settle_revs", "t_file",
         "identification", "online"}
_ONLINE_KEYS = {"forgetting", "dither_rad", "dither_updates", "prior_u_rad", "seed"}


def parse_hhc_settings(d: Mapping, control_names, prefix: str = "hhc",
                       base: HhcSettings | None = None) -> HhcSettings:
    """Validate a mapping of HHC settings; unknown keys and bad values raise ConfigError."""
    base = base or HhcSettings()
    check_keys(d, _KEYS, prefix)
    outputs, authority, rate = parse_output_limits(d, control_names, prefix, base)
    channels = tuple(get_name_list(d, "channels", prefix, list(base.channels)))
    for i, c in enumerate(channels):
        if c not in ACCEL_FIELDS:
            raise ConfigError(f"{prefix}.channels[{i}]",
                              f"unknown channel {c!r} (channels: {', '.join(ACCEL_FIELDS)})")
    zs = d.get("z_scale", None)
    if zs is None:
        z_scale = base.z_scale if channels == base.channels else (1.0,) * len(channels)
    else:
        if not isinstance(zs, Mapping):
            raise ConfigError(f"{prefix}.z_scale", "expected a mapping channel -> level")
        check_keys(zs, channels, f"{prefix}.z_scale")
        z_scale = tuple(get_number(zs, c, f"{prefix}.z_scale", minimum=0.0,
                                   exclusive_minimum=True) for c in channels)
    t_file = d.get("t_file", base.t_file)
    if not isinstance(t_file, str):
        raise ConfigError(f"{prefix}.t_file", f"expected a path string, got {t_file!r}")
    on = d.get("online") or {}
    check_keys(on, _ONLINE_KEYS, f"{prefix}.online")
    po = f"{prefix}.online"
    return HhcSettings(
        enabled=get_bool(d, "enabled", prefix, base.enabled),
        switch_on_time_s=get_number(d, "switch_on_time_s", prefix, base.switch_on_time_s,
                                    minimum=0.0),
        fade_time_s=get_number(d, "fade_time_s", prefix, base.fade_time_s, minimum=0.0,
                               maximum=10.0),
        outputs=outputs, authority_rad=tuple(authority), rate_limit_rad_s=tuple(rate),
        stale_after_periods=get_int(d, "stale_after_periods", prefix, base.stale_after_periods,
                                    minimum=1, maximum=100000),
        harmonic=get_int(d, "harmonic", prefix, base.harmonic, minimum=0, maximum=50),
        channels=channels, z_scale=tuple(z_scale),
        u_scale_rad=get_number(d, "u_scale_rad", prefix, base.u_scale_rad, minimum=0.0,
                               exclusive_minimum=True),
        control_weight=get_number(d, "control_weight", prefix, base.control_weight, minimum=0.0),
        alpha=get_number(d, "alpha", prefix, base.alpha, minimum=0.0, exclusive_minimum=True,
                         maximum=2.0),
        update_every_revs=get_int(d, "update_every_revs", prefix, base.update_every_revs,
                                  minimum=1, maximum=1000),
        settle_revs=get_int(d, "settle_revs", prefix, base.settle_revs, minimum=0, maximum=1000),
        t_file=t_file,
        identification=get_choice(d, "identification", ("offline", "online"), prefix,
                                  base.identification),
        forgetting=get_number(on, "forgetting", po, base.forgetting, minimum=0.5, maximum=1.0),
        dither_rad=get_number(on, "dither_rad", po, base.dither_rad, minimum=0.0, maximum=0.05),
        dither_updates=get_int(on, "dither_updates", po, base.dither_updates, minimum=0,
                               maximum=10**9),
        prior_u_rad=get_number(on, "prior_u_rad", po, base.prior_u_rad, minimum=0.0,
                               exclusive_minimum=True),
        seed=get_int(on, "seed", po, base.seed, minimum=0, maximum=2**63 - 1),
    )


def load_hhc_settings(path, control_names, overrides: Mapping | None = None,
                      base: HhcSettings | None = None) -> HhcSettings:
    """Read the ``hhc`` section of a YAML file, with ``overrides`` merged on top.

    ``base`` supplies the values the file leaves out (the scenario loader passes the
    FS-LQR controller's switch-on, fade, limits and watchdog, so both controllers fly
    under the same supervision unless hhc.yaml says otherwise)."""
    d = load_yaml(path)
    check_keys(d, {"hhc"})
    section = d.get("hhc") or {}
    if overrides:
        section = deep_merge(section, overrides)
    return parse_hhc_settings(section, control_names, base=base)


def hhc_settings_to_dict(s: HhcSettings) -> dict:
    """Plain-data form (the ``hhc`` section of a run record / node parameters)."""
    return {"enabled": s.enabled, "switch_on_time_s": s.switch_on_time_s,
            "fade_time_s": s.fade_time_s, "outputs": list(s.outputs),
            "authority_rad": list(s.authority_rad), "rate_limit_rad_s": list(s.rate_limit_rad_s),
            "stale_after_periods": s.stale_after_periods, "harmonic": s.harmonic,
            "channels": list(s.channels), "z_scale": dict(zip(s.channels, s.z_scale)),
            "u_scale_rad": s.u_scale_rad, "control_weight": s.control_weight, "alpha": s.alpha,
            "update_every_revs": s.update_every_revs, "settle_revs": s.settle_revs,
            "t_file": s.t_file, "identification": s.identification,
            "online": {"forgetting": s.forgetting, "dither_rad": s.dither_rad,
                       "dither_updates": s.dither_updates,
                       "prior_u_rad": s.prior_u_rad, "seed": s.seed}}


# ------------------------------------------------------------------------------------------
# T matrix file

class TMatrixError(ValueError):
    """A T file is malformed or does not match the controller; names the field."""

    def __init__(self, field: str, reason: str):
        self.field, self.reason = field, reason
        super().__init__(f"T file {field}: {reason}")


def _name_list(d: Mapping, key: str) -> list[str]:
    """``d[key]``: a non-empty list of names, or TMatrixError naming ``key``."""
    v = d.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(s, str) for s in v):
        raise TMatrixError(key, "expected a non-empty list of names")
    return v


@dataclass
class TMatrix:
    """Quasi-static N/rev transfer matrix ``z = z0 + T u``.

    Attributes
    ----------
    T : ndarray, shape (2n, 2m)
        Rows ``[z_c(channels), z_s(channels)]``, columns ``[u_c(controls), u_s(controls)]``;
        units [channel unit / rad].
    z0 : ndarray, shape (2n,)
        Uncontrolled harmonics measured during identification (channel units).
    omega_rad_s : float      rotor speed the T was identified at [rad/s]
    harmonic : int           N of "N/rev"
    step_rate_hz : float     control step rate of the identification [Hz]
    channels, controls : tuple of str
    """

    T: np.ndarray
    z0: np.ndarray
    omega_rad_s: float
    harmonic: int
    step_rate_hz: float
    channels: tuple
    controls: tuple
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"format": T_FORMAT, "omega_rad_s": float(self.omega_rad_s),
                "harmonic": int(self.harmonic), "step_rate_hz": float(self.step_rate_hz),
                "channels": list(self.channels), "controls": list(self.controls),
                "rows": [f"{c}_{p}" for p in ("cos", "sin") for c in self.channels],
                "columns": [f"{c}_{p}" for p in ("cos", "sin") for c in self.controls],
                "T": [[float(v) for v in row] for row in self.T],
                "z0": [float(v) for v in self.z0], "meta": dict(self.meta)}

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text("# rsra HHC T matrix: z = z0 + T u (see vibration_controller/hhc.py)\n"
                        + yaml.safe_dump(self.to_dict(), sort_keys=False))
        return path

    @classmethod
    def load(cls, path) -> "TMatrix":
        try:
            d = load_yaml(path)
        except ConfigError as exc:
            raise TMatrixError("file", exc.reason) from None
        return cls.from_dict(d)

    @classmethod
    def from_dict(cls, d: Mapping) -> "TMatrix":
        if d.get("format") != T_FORMAT:
            raise TMatrixError("format", f"expected {T_FORMAT!r}, got {d.get('format')!r}")
        ch, co = _name_list(d, "channels"), _name_list(d, "controls")
        try:
            T = np.array(d.get("T"), dtype=float)
            z0 = np.array(d.get("z0", [0.0] * 2 * len(ch)), dtype=float)
        except (TypeError, ValueError):
            raise TMatrixError("T", "expected a numeric matrix") from None
        if T.shape != (2 * len(ch), 2 * len(co)):
            raise TMatrixError("T", f"shape {T.shape} does not match 2 x {len(ch)} channels by "
                                    f"2 x {len(co)} controls")
        if z0.shape != (2 * len(ch),):
            raise TMatrixError("z0", f"expected {2 * len(ch)} entries, got shape {z0.shape}")
        if not (np.isfinite(T).all() and np.isfinite(z0).all()):
            raise TMatrixError("T", "contains non-finite entries")
        for key in ("omega_rad_s", "step_rate_hz"):
            v = d.get(key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise TMatrixError(key, f"expected a positive number, got {v!r}")
        h = d.get("harmonic")
        if isinstance(h, bool) or not isinstance(h, int) or h < 1:
            raise TMatrixError("harmonic", f"expected a positive integer, got {h!r}")
        return cls(T=T, z0=z0, omega_rad_s=float(d["omega_rad_s"]), harmonic=h,
                   step_rate_hz=float(d["step_rate_hz"]), channels=tuple(ch), controls=tuple(co),
                   meta=dict(d.get("meta") or {}))

    def check_against(self, settings: HhcSettings, harmonic: int, omega_rad_s: float,
                      step_rate_hz: float, omega_rtol: float = 1e-6) -> None:
        """Refuse a T identified for other channels, controls, harmonic, speed or rate."""
        if tuple(self.channels) != tuple(settings.channels):
            raise TMatrixError("channels", f"{list(self.channels)} do not match the "
                                           f"controller's {list(settings.channels)}")
        if tuple(self.controls) != tuple(settings.outputs):
            raise TMatrixError("controls", f"{list(self.controls)} do not match the "
                                           f"controller's outputs {list(settings.outputs)}")
        if self.harmonic != harmonic:
            raise TMatrixError("harmonic", f"identified at {self.harmonic}/rev, the controller "
                                           f"runs at {harmonic}/rev")
        if not math.isclose(self.omega_rad_s, omega_rad_s, rel_tol=omega_rtol):
            raise TMatrixError("omega_rad_s", f"identified at Omega = {self.omega_rad_s:g} "
                                              f"rad/s, the controller's design Omega is "
                                              f"{omega_rad_s:g} rad/s")
        if not math.isclose(self.step_rate_hz, step_rate_hz, rel_tol=1e-9):
            raise TMatrixError("step_rate_hz", f"identified at {self.step_rate_hz:g} Hz, the "
                                               f"controller runs at {step_rate_hz:g} Hz")


# ------------------------------------------------------------------------------------------
# harmonic analysis over whole revolutions

class Demodulator:
    """Least-squares N/rev cos/sin of several channels over whole revolutions.

    Samples are added one per step with their azimuth; :meth:`add` returns True when
    the sample completed a revolution (the azimuth wrapped). Per window the fit is
    ``a = c + d s + z_c cos(N psi) + z_s sin(N psi) + y_c cos(2N psi) + y_s sin(2N psi)``
    (``s`` the sample index): normal equations accumulated per sample (no buffers).

    Parameters
    ----------
    n_channels : int
    harmonic : int
        N.
    """

    def __init__(self, n_channels: int, harmonic: int):
        self.nc = int(n_channels)
        self.N = int(harmonic)
        self._G = np.zeros((6, 6))
        self._B = np.zeros((6, self.nc))
        self._phi = np.zeros(6)
        self._outer = np.zeros((6, 6))
        self._outer_b = np.zeros((6, self.nc))
        self.n = 0
        self._psi_prev: float | None = None
        self.z = np.zeros(2 * self.nc)   # last result [z_c..., z_s...]

    def reset(self) -> None:
        """Forget the window and the azimuth: the next wrap starts a fresh window."""
        self.clear()
        self._psi_prev = None

    def clear(self) -> None:
        self._G[:] = 0.0
        self._B[:] = 0.0
        self.n = 0

    def wrapped(self, psi: float) -> bool:
        """True if ``psi`` (wrapped to [0, 2 pi)) starts a new revolution."""
        prev = self._psi_prev
        self._psi_prev = psi
        return prev is not None and psi < prev

    def accumulate(self, a: np.ndarray, psi: float) -> None:
        p = self._phi
        x = self.N * psi
        p[0] = 1.0
        p[1] = self.n
        p[2] = math.cos(x)
        p[3] = math.sin(x)
        p[4] = math.cos(2.0 * x)
        p[5] = math.sin(2.0 * x)
        np.multiply(p[:, None], p[None, :], out=self._outer)
        self._G += self._outer
        np.multiply(p[:, None], a[None, :], out=self._outer_b)
        self._B += self._outer_b
        self.n += 1

    def solve(self) -> np.ndarray:
        """The N/rev coefficients of the window so far, shape (2 nc,): [z_c..., z_s...]."""
        if self.n < 8:
            raise ValueError(f"{self.n} samples in the window: too few for a harmonic fit")
        beta = np.linalg.solve(self._G, self._B)
        self.z[:self.nc] = beta[2]
        self.z[self.nc:] = beta[3]
        return self.z


def demodulate(a: np.ndarray, psi: np.ndarray, harmonic: int) -> np.ndarray:
    """N/rev ``[z_c..., z_s...]`` of samples ``a`` (n, nc) at azimuths ``psi`` (n,) [rad]."""
    a = np.atleast_2d(np.asarray(a, float).T).T
    d = Demodulator(a.shape[1], harmonic)
    for ak, pk in zip(a, psi):
        d.accumulate(ak, float(pk))
    return d.solve().copy()


# ------------------------------------------------------------------------------------------
# the update and its convergence

def weights(settings: HhcSettings, m_out: int) -> tuple[np.ndarray, np.ndarray]:
    """``(W_z (2n, 2n), W_u (2m, 2m))`` from the settings' scales and control weight."""
    wz = 1.0 / np.square(np.asarray(settings.z_scale, float))
    Wz = np.diag(np.concatenate([wz, wz]))
    Wu = np.eye(2 * m_out) * settings.control_weight / settings.u_scale_rad ** 2
    return Wz, Wu


def update_matrices(T: np.ndarray, Wz: np.ndarray, Wu: np.ndarray, alpha: float):
    """``(K, L)`` of the update ``u+ = u - K z - L u``: K = alpha D^-1 T'W_z, L = alpha D^-1 W_u.

    Raises
    ------
    np.linalg.LinAlgError
        If ``D = T'W_z T + W_u`` is singular (T rank deficient and no control weight).
    """
    D = T.T @ Wz @ T + Wu
    if np.linalg.cond(D) > 1e14:
        raise np.linalg.LinAlgError(f"T'W_z T + W_u is singular (condition number "
                                    f"{np.linalg.cond(D):.3g}): T is rank deficient; add a "
                                    f"control_weight")
    K = alpha * np.linalg.solve(D, T.T @ Wz)
    L = alpha * np.linalg.solve(D, Wu)
    return K, L


def convergence_radius(T_model: np.ndarray, T_plant: np.ndarray, Wz, Wu, alpha: float) -> float:
    """Spectral radius of ``I - K T_plant - L`` (< 1: the HHC iteration converges)."""
    K, L = update_matrices(T_model, Wz, Wu, alpha)
    A = np.eye(T_model.shape[1]) - K @ T_plant - L
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def predicted_updates(radius: float, attenuation_db: float) -> int:
    """Updates until the error falls by ``attenuation_db`` at contraction ``radius`` per update."""
    if radius <= 0.0:
        return 1
    if radius >= 1.0:
        raise ValueError(f"no convergence at spectral radius {radius:g}")
    return int(math.ceil(math.log(10.0 ** (-attenuation_db / 20.0)) / math.log(radius) - 1e-12))


class RlsIdentifier:
    """Recursive least squares with forgetting for ``z = z0 + T u`` (one sample per update).

    The regressor is ``phi = [u; 1]`` (``2m + 1``), the parameter ``Theta = [T, z0]``
    (``2n x (2m + 1)``); all output rows share one covariance ``P``::

        g = P phi / (lambda + phi' P phi);  Theta += (z - Theta phi) g';
        P = (P - g phi' P) / lambda

    Parameters
    ----------
    T0 : ndarray (2n, 2m)    initial T
    z0 : ndarray (2n,)       initial z0
    forgetting : float       lambda in (0.5, 1]; memory ~ 1/(1 - lambda) updates. The
                             covariance trace is bounded by its initial value (no wind-up
                             when the harmonics stop moving).
    prior_u : float          [rad] harmonic amplitude at which one measurement weighs as
                             much as the prior T: ``P0 = diag(I / prior_u^2, 1)``
    """

    def __init__(self, T0, z0, forgetting: float, prior_u: float):
        self.Theta = np.hstack([np.asarray(T0, float), np.asarray(z0, float)[:, None]])
        nu = self.Theta.shape[1]
        self.P = np.diag([1.0 / prior_u ** 2] * (nu - 1) + [1.0])
        self._trace0 = float(np.trace(self.P))
        self.lam = float(forgetting)
        self._phi = np.zeros(nu)
        self.updates = 0

    @property
    def T(self) -> np.ndarray:
        return self.Theta[:, :-1]

    def update(self, u: np.ndarray, z: np.ndarray) -> None:
        phi = self._phi
        phi[:-1] = u
        phi[-1] = 1.0
        Pp = self.P @ phi
        g = Pp / (self.lam + phi @ Pp)
        self.Theta += np.outer(z - self.Theta @ phi, g)
        self.P = (self.P - np.outer(g, Pp)) / self.lam
        self.P = 0.5 * (self.P + self.P.T)
        # Bounded covariance: without excitation, forgetting would grow P by 1/lambda per
        # update (wind-up) and the next noisy sample would throw the estimate away.
        tr = float(np.trace(self.P))
        if tr > self._trace0:
            self.P *= self._trace0 / tr
        self.updates += 1


# ------------------------------------------------------------------------------------------
# the control law

class HhcLaw:
    """Demodulation, T-matrix update and N/rev synthesis; one :meth:`step` per control period.

    Parameters
    ----------
    settings : HhcSettings
    tm : TMatrix
        The model T (offline), or the initial T (online).
    control_names : tuple of str
        Full control vector order (the swashplate command).
    harmonic : int
        N.
    Raises
    ------
    ValueError
        If the configured T gives no convergent iteration (the reason names the radius).
    """

    def __init__(self, settings: HhcSettings, tm: TMatrix, control_names, harmonic: int):
        self.settings = settings
        self.N = int(harmonic)
        self.control_names = tuple(control_names)
        self._out_idx = np.array([self.control_names.index(c) for c in settings.outputs])
        self._ch_idx = np.array([ACCEL_FIELDS.index(c) for c in settings.channels])
        self.m = len(settings.outputs)
        self.nz = 2 * len(settings.channels)
        self.Wz, self.Wu = weights(settings, self.m)
        self.T0 = np.array(tm.T, float)
        self.z0_init = np.array(tm.z0, float)
        try:
            self.K, self.L = update_matrices(self.T0, self.Wz, self.Wu, settings.alpha)
        except np.linalg.LinAlgError as exc:
            raise ValueError(f"hhc: {exc}") from None
        self.radius = convergence_radius(self.T0, self.T0, self.Wz, self.Wu, settings.alpha)
        if not self.radius < 1.0:
            raise ValueError(f"hhc: the update does not converge with the configured T: "
                             f"rho(I - K T - alpha D^-1 W_u) = {self.radius:.4g} >= 1 "
                             f"(alpha = {settings.alpha:g})")
        self.demod = Demodulator(len(settings.channels), self.N)
        self.u = np.zeros(2 * self.m)          # harmonic amplitudes [u_c..., u_s...] [rad]
        self.z = np.zeros(self.nz)             # last measured harmonics
        self._a = np.zeros(len(settings.channels))
        self._out = np.zeros(len(self.control_names))
        self._rng = np.random.Generator(np.random.PCG64(settings.seed))
        self.rls: RlsIdentifier | None = None
        self._new_rls()
        self.reset()

    def _new_rls(self) -> None:
        s = self.settings
        if s.identification == "online":
            self.rls = RlsIdentifier(self.T0, self.z0_init, s.forgetting, s.prior_u_rad)

    @property
    def T(self) -> np.ndarray:
        """The T in use (the online estimate, or the fixed one)."""
        return self.rls.T if self.rls is not None else self.T0

    def reset(self) -> None:
        """Zero the harmonics and forget the current window (switch-on / resume)."""
        self.u[:] = 0.0
        self.demod.reset()
        self._in_window = False  # the first wrap after a reset opens the first window
        self._stale_sample = False
        self._revs = 0           # whole revolutions in the current window
        self._skip = 0           # revolutions still to skip (settling after an update)
        self._u_meas = np.zeros(2 * self.m)   # harmonics applied during the window
        self._dither = np.zeros(2 * self.m)
        self.updates = 0

    def _update(self, z: np.ndarray) -> None:
        s = self.settings
        self.z[:] = z
        um = self._u_meas
        if self.rls is not None:
            self.rls.update(um, z)
            try:
                self.K, self.L = update_matrices(self.rls.T, self.Wz, self.Wu, s.alpha)
            except np.linalg.LinAlgError:
                pass  # keep the last good gains until the estimate is well conditioned again
        # Newton step from the point measured: u+ = u_m - alpha D^-1 (T'W_z z + W_u u_m)
        self.u[:] = um - self.K @ z - self.L @ um
        self.updates += 1
        if s.dither_rad > 0.0 and self.rls is not None and (
                s.dither_updates == 0 or self.updates < s.dither_updates):
            self._dither = s.dither_rad * self._rng.choice((-1.0, 1.0), size=2 * self.m)
        else:
            self._dither[:] = 0.0

    def step(self, accel: np.ndarray, azimuth: float) -> np.ndarray:
        """One step: ``accel`` (6,) in ACCEL_FIELDS order, blade-1 ``azimuth`` [rad].

        Returns the swashplate increments in the full control order (an array reused
        on the next call) [rad].
        """
        s = self.settings
        psi = azimuth % _TWO_PI
        d = self.demod
        if d.wrapped(psi):
            if not self._in_window:
                self._in_window = True
                d.clear()
            elif self._skip > 0:
                self._skip -= 1
                d.clear()
            else:
                self._revs += 1
                if self._revs >= s.update_every_revs:
                    np.add(self.u, self._dither, out=self._u_meas)
                    self._update(d.solve())
                    self._revs = 0
                    self._skip = s.settle_revs
                    d.clear()
                    # This step's sample still reflects the harmonics before the update
                    # (the accelerations of step k answer the command of step k - 1).
                    self._stale_sample = True
        if self._in_window and self._skip == 0 and not self._stale_sample:
            np.take(accel, self._ch_idx, out=self._a)
            d.accumulate(self._a, psi)
        self._stale_sample = False
        x = self.N * psi
        c, sn = math.cos(x), math.sin(x)
        ua = self.u + self._dither
        out = self._out
        out[self._out_idx] = ua[:self.m] * c + ua[self.m:] * sn
        return out

    @property
    def states(self) -> np.ndarray:
        """Harmonics in use and the last measured ones: ``[u (2m), z (2n)]``."""
        return np.concatenate([self.u, self.z])

    def state_names(self) -> tuple:
        s = self.settings
        return tuple([f"u_{c}_{p}" for p in ("cos", "sin") for c in s.outputs]
                     + [f"z_{c}_{p}" for p in ("cos", "sin") for c in s.channels])


# ------------------------------------------------------------------------------------------
# supervision (the FS-LQR controller's semantics, see controller.py)

@dataclass
class HhcStepResult:
    """One HHC step; the fields of :class:`~.controller.StepResult`. Arrays are reused."""

    u: np.ndarray
    fade: float
    switched_on: bool
    active: bool
    saturated: bool
    rate_limited: bool
    stale: bool
    nonfinite_input: bool
    compute_time_us: float
    filter_states: np.ndarray


class HhcController:
    """:class:`HhcLaw` under the FS-LQR controller's supervision.

    Same semantics as :class:`~.controller.VibrationController`: on when ``enabled``
    and ``t >= switch_on_time_s``; every change of target is a linear fade over
    ``fade_time_s``; the law is reset (harmonics zero, fresh window) on switch-on and
    on resuming after stale inputs; per-channel rate then authority limits; a stamp
    based watchdog (accelerations and rotor state older than ``stale_after_periods``
    periods: fade out, ``stale``); a non-finite input is never used (the output
    holds, the event is counted).

    Parameters
    ----------
    law : HhcLaw
    period_s : float
        Control period [s].
    """

    needs_fuselage = False

    def __init__(self, law: HhcLaw, period_s: float):
        self.law = law
        self.settings = law.settings
        self.period_s = float(period_s)
        m = len(law.control_names)
        s = self.settings
        self.control_names = law.control_names
        self._authority = np.array(s.authority_rad, float)
        self._rate_step = np.array(s.rate_limit_rad_s, float) * self.period_s
        self._u_raw = np.zeros(m)
        self._u = np.zeros(m)
        self._du = np.zeros(m)
        self.fade = 0.0
        self._was_active = False
        self._last_valid = {"accel": -math.inf, "rotor": -math.inf}
        self._stale = True
        self.stale_events = 0
        self.nonfinite_events = 0
        self.filter_names = law.state_names()
        self._states = np.zeros(len(self.filter_names))
        self._result = HhcStepResult(self._u, 0.0, False, False, False, False, False, False,
                                     0.0, self._states)

    def set_enabled(self, enabled: bool) -> None:
        self.settings = replace(self.settings, enabled=bool(enabled))

    def update_settings(self, settings: HhcSettings) -> None:
        """Run-time changes: switching, fade, limits, watchdog (not the law's structure)."""
        self.settings = settings
        self._authority[:] = settings.authority_rad
        self._rate_step[:] = np.asarray(settings.rate_limit_rad_s) * self.period_s

    def step(self, t: float, accel: np.ndarray, accel_stamp: float, azimuth: float,
             rotor_stamp: float) -> HhcStepResult:
        """One control period at sim time ``t`` [s] (accel (6,), blade-1 azimuth [rad])."""
        t0 = time.perf_counter()
        s = self.settings
        limit = s.stale_after_periods * self.period_s + 1e-9 * self.period_s
        finite = bool(np.isfinite(accel).all() and math.isfinite(azimuth))
        if finite:
            self._last_valid["accel"] = accel_stamp
            self._last_valid["rotor"] = rotor_stamp
        else:
            self.nonfinite_events += 1
        stale = max(t - self._last_valid["accel"], t - self._last_valid["rotor"]) > limit
        if stale and not self._stale:
            self.stale_events += 1
        self._stale = stale
        switched_on = s.enabled and t >= s.switch_on_time_s - 1e-9 * self.period_s
        active = switched_on and not stale
        if active and not self._was_active:
            self.law.reset()
        if finite and active:
            self._u_raw[:] = self.law.step(accel, azimuth)
        self._was_active = active
        self.fade = faded(self.fade, 1.0 if active else 0.0, self.period_s, s.fade_time_s)
        if self.fade == 0.0:
            self._u_raw[:] = 0.0
        np.multiply(self._u_raw, self.fade, out=self._du)
        self._du -= self._u
        rate_limited = bool((np.abs(self._du) > self._rate_step).any())
        np.clip(self._du, -self._rate_step, self._rate_step, out=self._du)
        self._u += self._du
        saturated = bool((np.abs(self._u) > self._authority).any())
        np.clip(self._u, -self._authority, self._authority, out=self._u)
        self._states[:] = self.law.states
        r = self._result
        r.fade, r.switched_on, r.active = self.fade, switched_on, active
        r.saturated, r.rate_limited, r.stale, r.nonfinite_input = (saturated, rate_limited,
                                                                   stale, not finite)
        r.compute_time_us = (time.perf_counter() - t0) * 1e6
        return r


def build_hhc_controller(model_file: str, settings: HhcSettings, period_s: float,
                         t_file: str | None = None):
    """``(HhcController, model)``: T from ``t_file`` (default ``settings.t_file``), checked.

    Raises
    ------
    TMatrixError
        No T file, or one that does not match the settings, model or rate.
    ValueError
        The configured T gives no convergent update.
    """
    from rsra_common.model import load_model
    model, _ = load_model(model_file)
    path = t_file or settings.t_file
    if not path:
        raise TMatrixError("file", "no T matrix: set hhc.t_file (see `rsra identify-t`)")
    tm = TMatrix.load(path)
    N = settings.harmonic or model.n_blades
    tm.check_against(settings, N, model.omega, 1.0 / period_s, omega_rtol=1e-6)
    law = HhcLaw(settings, tm, model.control_names, N)
    return HhcController(law, period_s), model
