"""The HHC law under the supervision the FS-LQR controller flies under (pure numpy)."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..kernels import all_finite, warm_up
from ..supervisor import AzimuthCheck, StepResult, SupervisedCounters, Supervisor
from .law import HhcLaw
from .settings import HhcSettings
from .tfile import TMatrix, TMatrixError
from .update import model_t

__all__ = ["HhcController", "HhcStepResult", "build_hhc_controller", "reference_t"]

#: One step result type for every controller.
HhcStepResult = StepResult


class HhcController(SupervisedCounters):
    """:class:`HhcLaw` under :class:`~vibration_controller.supervisor.Supervisor`.

    Same semantics as :class:`~vibration_controller.controller.VibrationController`: on when
    ``enabled`` and ``t >= switch_on_time_s``; every change of target is a linear fade over
    ``fade_time_s``; the law is reset (harmonics zero, fresh window) on switch-on and on
    resuming after stale inputs or an azimuth fault; per-channel rate then authority limits;
    a stamp based watchdog (accelerations and rotor state older than ``stale_after_periods``
    periods: fade out, ``stale``); a non-finite input is never used (the output holds, the
    event is counted). The azimuth is the HHC's clock: a missing, backward or jumping
    increment (outside 0.5..1.5 x ``Omega T``) is a fault, counted by kind, exactly as the
    FS-LQR's ``filter_domain: azimuth``. The law is told what was applied after the limits.

    Parameters
    ----------
    law : HhcLaw
    period_s : float
        Control period [s].
    omega_rad_s : float
        Design rotor speed [rad/s] (the nominal azimuth increment is ``omega_rad_s period_s``).
    """

    needs_fuselage = False

    def __init__(self, law: HhcLaw, period_s: float, omega_rad_s: float):
        warm_up()
        self.law = law
        self.settings = law.settings
        self.period_s = float(period_s)
        self.control_names = law.control_names
        self.supervisor = Supervisor(law.control_names, self.settings, self.period_s)
        self._azimuth = AzimuthCheck(float(omega_rad_s) * self.period_s)
        self.filter_names = law.state_names()
        self._states = np.zeros(len(self.filter_names))
        self._result = StepResult(self.supervisor.u, 0.0, False, False, False, False, False,
                                  False, 0.0, self._states)

    def update_settings(self, settings: HhcSettings) -> None:
        """Apply run-time changes: switching, fade, limits, watchdog (not the law's structure).

        Parameters
        ----------
        settings : HhcSettings
            The new settings; its channels, harmonic, weights and T are not re-read.
        """
        self.settings = settings
        self.supervisor.configure(settings)

    def step(self, t: float, accel: np.ndarray, accel_stamp: float, azimuth: float,
             rotor_stamp: float) -> StepResult:
        """One control period.

        Parameters
        ----------
        t : float
            Simulation time [s].
        accel : ndarray, shape (6,)
            Sensed accelerations in ``ACCEL_FIELDS`` order.
        accel_stamp : float
            Stamp of the accelerations [s] (the watchdog's input age).
        azimuth : float
            Measured blade-1 azimuth [rad].
        rotor_stamp : float
            Stamp of the rotor state [s].

        Returns
        -------
        StepResult
            The command and the step's flags; the same object is reused by the next call.
        """
        t0 = time.perf_counter()
        sup = self.supervisor
        finite = bool(all_finite(accel) and math.isfinite(azimuth))
        stale = sup.watch(t, finite, {"accel": accel_stamp, "rotor": rotor_stamp})
        az_fault = self._azimuth.step(float(azimuth)) is None
        switched_on = sup.switched_on(t)
        active = switched_on and not stale and not az_fault
        if sup.rising(active):
            self.law.reset()
        stepped = finite and active
        if stepped:
            sup.u_raw[:] = self.law.step(accel, azimuth)
        rate_limited, saturated = sup.finish(active)
        if stepped:
            self.law.applied(sup.u)
        self._states[:] = self.law.states
        r = self._result
        r.fade, r.switched_on, r.active = sup.fade, switched_on, active
        r.saturated, r.rate_limited, r.stale, r.nonfinite_input = (saturated, rate_limited,
                                                                   stale, not finite)
        r.azimuth_fault = az_fault
        r.compute_time_us = (time.perf_counter() - t0) * 1e6
        return r


def reference_t(settings: HhcSettings, model, harmonic: int, period_s: float, tm: TMatrix):
    """The independent T the convergence is checked against (``settings.check_reference``).

    Parameters
    ----------
    settings : HhcSettings
        ``check_reference``: ``model`` (the linear model's own T, :func:`~.update.model_t`),
        ``none``, or the path of a T file (e.g. ``rsra identify-t`` on the run's
        configuration), checked against the controller like the flown one.
    model : RotorcraftModel
        The design model (F, G, Omega).
    harmonic : int
        The harmonic N.
    period_s : float
        Control period [s].
    tm : TMatrix
        The T the controller flies.

    Returns
    -------
    T_ref : ndarray or None
        The reference T, None for ``none``.
    name : str
        What it is, for the report.

    Raises
    ------
    TMatrixError
        ``check.reference <field>``: the reference file cannot be read or does not match.
    """
    ref = settings.check_reference
    if ref == "none":
        return None, "none"
    if ref == "model":
        return model_t(model, settings.channels, settings.outputs, harmonic, period_s,
                       settings.check_sampling), "model"
    try:
        rt = TMatrix.load(ref)
        rt.check_against(settings, harmonic, model.omega, 1.0 / period_s, omega_rtol=1e-6)
    except TMatrixError as exc:
        raise TMatrixError(f"check.reference {exc.field}", exc.reason) from None
    return rt.T, f"reference file {Path(ref).name}"


def build_hhc_controller(model_file: str, settings: HhcSettings, period_s: float,
                         t_file: str | None = None):
    """Build the HHC: T from a file, checked against the settings, and its convergence.

    Parameters
    ----------
    model_file : str
        The linear model file (``config/rsra_hover_model.yaml``).
    settings : HhcSettings
    period_s : float
        Control period [s].
    t_file : str, optional
        The T file; default ``settings.t_file``.

    Returns
    -------
    controller : HhcController
    model : RotorcraftModel

    Raises
    ------
    TMatrixError
        No T file, or one that does not match the settings, model or rate.
    ValueError
        The configured T gives no convergent update (on itself, or on the reference).
    """
    from rsra_common.model import load_model
    model, _ = load_model(model_file)
    path = t_file or settings.t_file
    if not path:
        raise TMatrixError("file", "no T matrix: set hhc.t_file (see `rsra identify-t`)")
    tm = TMatrix.load(path)
    N = settings.harmonic or model.n_blades
    tm.check_against(settings, N, model.omega, 1.0 / period_s, omega_rtol=1e-6)
    T_ref, name = reference_t(settings, model, N, period_s, tm)
    law = HhcLaw(settings, tm, model.control_names, N, T_ref=T_ref, reference=name)
    return HhcController(law, period_s, model.omega), model
