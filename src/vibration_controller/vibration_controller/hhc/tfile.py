"""The T-matrix file (``rsra-tmatrix/1``): the quasi-static N/rev transfer matrix an HHC flies.

YAML keys: ``format``, ``omega_rad_s``, ``harmonic``, ``step_rate_hz``, ``channels``,
``controls``, ``rows``/``columns`` (labels), ``T`` (2n x 2m), ``z0`` (2n), optional ``T_se``
(2n x 2m, the standard error of each entry: the stated uncertainty the convergence check
perturbs T by), ``meta``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from rsra_common.config import ConfigError, load_yaml

from .settings import HhcSettings

__all__ = ["TMatrix", "TMatrixError", "T_FORMAT"]

T_FORMAT = "rsra-tmatrix/1"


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
    T_se : ndarray, shape (2n, 2m), optional
        Standard error of each entry of T (its stated uncertainty), None if not stated.
    """

    T: np.ndarray
    z0: np.ndarray
    omega_rad_s: float
    harmonic: int
    step_rate_hz: float
    channels: tuple[str, ...]
    controls: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    T_se: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The file's YAML mapping (``format`` first; ``T_se`` only when stated)."""
        d = {"format": T_FORMAT, "omega_rad_s": float(self.omega_rad_s),
                "harmonic": int(self.harmonic), "step_rate_hz": float(self.step_rate_hz),
                "channels": list(self.channels), "controls": list(self.controls),
                "rows": [f"{c}_{p}" for p in ("cos", "sin") for c in self.channels],
                "columns": [f"{c}_{p}" for p in ("cos", "sin") for c in self.controls],
                "T": [[float(v) for v in row] for row in self.T],
                "z0": [float(v) for v in self.z0], "meta": dict(self.meta)}
        if self.T_se is not None:
            d["T_se"] = [[float(v) for v in row] for row in self.T_se]
        return d

    def save(self, path) -> Path:
        """Write the T file.

        Parameters
        ----------
        path : str or Path
            The file to write (overwritten if it exists).

        Returns
        -------
        Path
            ``path``.
        """
        path = Path(path)
        path.write_text("# rsra HHC T matrix: z = z0 + T u (see vibration_controller/hhc/)\n"
                        + yaml.safe_dump(self.to_dict(), sort_keys=False))
        return path

    @classmethod
    def load(cls, path) -> "TMatrix":
        """Read and validate a T file.

        Parameters
        ----------
        path : str or Path
            The YAML file.

        Returns
        -------
        TMatrix

        Raises
        ------
        TMatrixError
            ``file`` if it cannot be read or parsed; otherwise as :meth:`from_dict`.
        """
        try:
            d = load_yaml(path)
        except ConfigError as exc:
            raise TMatrixError("file", exc.reason) from None
        return cls.from_dict(d)

    @classmethod
    def from_dict(cls, d: Mapping) -> "TMatrix":
        """Validate a T file's mapping.

        Parameters
        ----------
        d : Mapping
            The keys of the module docstring.

        Returns
        -------
        TMatrix

        Raises
        ------
        TMatrixError
            Naming the field: ``format`` not ``rsra-tmatrix/1``; ``channels`` or ``controls``
            not a non-empty list of names; ``T`` not numeric, not (2n, 2m) or not finite;
            ``z0`` not 2n entries; ``omega_rad_s`` or ``step_rate_hz`` not a positive
            number; ``T_se`` not numeric, of another shape, not finite or negative;
            ``harmonic`` not a positive integer.
        """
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
        T_se = None
        if d.get("T_se") is not None:
            try:
                T_se = np.array(d["T_se"], dtype=float)
            except (TypeError, ValueError):
                raise TMatrixError("T_se", "expected a numeric matrix") from None
            if T_se.shape != T.shape or not np.isfinite(T_se).all() or (T_se < 0).any():
                raise TMatrixError("T_se", f"expected {T.shape} finite entries >= 0, got "
                                           f"shape {T_se.shape}")
        h = d.get("harmonic")
        if isinstance(h, bool) or not isinstance(h, int) or h < 1:
            raise TMatrixError("harmonic", f"expected a positive integer, got {h!r}")
        return cls(T=T, z0=z0, omega_rad_s=float(d["omega_rad_s"]), harmonic=h,
                   step_rate_hz=float(d["step_rate_hz"]), channels=tuple(ch), controls=tuple(co),
                   meta=dict(d.get("meta") or {}), T_se=T_se)

    def check_against(self, settings: HhcSettings, harmonic: int, omega_rad_s: float,
                      step_rate_hz: float, omega_rtol: float = 1e-6) -> None:
        """Refuse a T identified for other channels, controls, harmonic, speed or rate.

        Parameters
        ----------
        settings : HhcSettings
            The controller's channels and outputs.
        harmonic : int
            The harmonic the controller runs at.
        omega_rad_s : float
            The controller's design rotor speed [rad/s].
        step_rate_hz : float
            The controller's step rate [Hz].
        omega_rtol : float
            Relative tolerance on the rotor speed.

        Raises
        ------
        TMatrixError
            Naming the first of ``channels``, ``controls``, ``harmonic``, ``omega_rad_s``,
            ``step_rate_hz`` that does not match.
        """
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

