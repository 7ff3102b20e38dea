"""Offline T-matrix identification for the HHC controller, in process on the simulator core.

Procedure (``rsra identify-t``): with the SAS on and the plant as the scenario sets it up,

1. ``settle_revs`` revolutions with no harmonic input, then ``measure_revs`` revolutions
   measured: the baseline (the uncontrolled harmonics ``z0``);
2. for each swashplate output j and each of cos/sin: the harmonic at ``+amplitude`` and at
   ``-amplitude`` (settle, measure); the column is the central difference
   ``(z+ - z-) / (2 amplitude)``, so a slow drift of the baseline cancels. Its standard
   error (``T_se``, from the fits' residuals, white-noise formula) is the T's stated
   uncertainty, which the controller's convergence check perturbs T by.

The excitation is synthesised exactly as the controller synthesises it (blade-1 azimuth of
the RotorState, held over the step, under the same rate and authority limits) and the
harmonics are demodulated with the controller's own :class:`Demodulator` from the sensed
FuselageAccel, so T is the quasi-static map the controller actually sees (ZOH, the
accelerometer's averaging and delay included).
"""
from __future__ import annotations

import math
import time

import numpy as np

from rsra_common.interfaces import period_ns

__all__ = ["identify_t", "nominal_t_file", "run_t_file", "with_t_file", "cached_t_file",
           "with_check_reference", "nominal_scenario", "nominal_overrides",
           "NOMINAL_KEYS"]


class _Rig:
    """The simulator core, the SAS and the controller's demodulator of one identification,
    with the harmonic excitation synthesised as the controller synthesises it.

    State carried from one :meth:`measure` to the next: the plant, the SAS and the rate- and
    authority-limited swashplate command ``u_cmd`` (so a step from one excitation to the next
    is rate limited as in flight).
    """

    def __init__(self, scenario, hhc_settings) -> None:
        from rsra_sim.sas import Sas
        from rsra_sim.simulation import SimulatorCore
        from vibration_controller.hhc import Demodulator
        s = hhc_settings
        model = scenario.model
        self.dt = period_ns(scenario.step_rate_hz) * 1e-9
        self.core = SimulatorCore(model, scenario.simulator_settings, seed=scenario.seed)
        self.sas = Sas(scenario.simulator_settings.sas, self.dt) if scenario.sas else None
        self.N = s.harmonic or model.n_blades
        self.names = tuple(model.control_names)
        self.out_idx = [self.names.index(c) for c in s.outputs]
        self.ch_idx = [model_accel_index(c) for c in s.channels]
        self.m, self.nc = len(s.outputs), len(s.channels)
        self.demod = Demodulator(self.nc, self.N)
        self.rate = np.array(s.rate_limit_rad_s) * self.dt
        self.auth = np.array(s.authority_rad)
        self.u_cmd = np.zeros(len(self.names))
        self.cmds: dict = {}

    def _step(self, u_harm: np.ndarray, psi: float, fr) -> None:
        if self.sas is not None:
            f = fr.fuselage
            self.cmds["sas"] = self.sas.command(f[3], f[4], f[5], f[6], f[7], f[2])
        x = self.N * psi
        target = np.zeros(len(self.names))
        target[self.out_idx] = u_harm[:self.m] * math.cos(x) + u_harm[self.m:] * math.sin(x)
        du = np.clip(target - self.u_cmd, -self.rate, self.rate)
        self.u_cmd[:] = np.clip(self.u_cmd + du, -self.auth, self.auth)
        self.cmds["vibration_controller"] = self.u_cmd
        self.core.apply(self.core.k, self.cmds)

    def measure(self, u_harm: np.ndarray, revs_settle: int, revs_measure: int):
        """``(z, se)``: the harmonics of the channels (and their standard errors) over
        ``revs_measure`` revolutions after ``revs_settle`` at the excitation ``u_harm``
        ([cos of each output, sin of each output], rad)."""
        demod, core = self.demod, self.core
        demod.reset()
        wraps = 0
        while True:
            fr = core.sensors(core.k, copy=False)
            psi = fr.azimuth
            if demod.wrapped(psi):
                wraps += 1
                if wraps == revs_settle + 1:
                    demod.clear()
                elif wraps == revs_settle + revs_measure + 1:
                    return demod.solve().copy(), demod.std_errors()
            if wraps > revs_settle:
                demod.accumulate(fr.accel[self.ch_idx], psi)
            self._step(u_harm, psi, fr)


def _central_differences(rig: _Rig, amplitude_rad: float, settle_revs: int,
                         measure_revs: int, progress=None):
    """``(T, T_se)``: each column the central difference of the harmonics at +amplitude and
    -amplitude of one output's cos or sin, and its standard error."""
    m, nc = rig.m, rig.nc
    T = np.zeros((2 * nc, 2 * m))
    T_se = np.zeros((2 * nc, 2 * m))
    for j in range(2 * m):
        e = np.zeros(2 * m)
        e[j] = amplitude_rad
        zp, sp = rig.measure(e, settle_revs, measure_revs)
        zm, sm = rig.measure(-e, settle_revs, measure_revs)
        T[:, j] = (zp - zm) / (2.0 * amplitude_rad)
        T_se[:, j] = np.hypot(sp, sm) / (2.0 * amplitude_rad)
        if progress:
            progress(j + 1, 2 * m)
    return T, T_se


def identify_t(scenario, hhc_settings, *, amplitude_rad: float = 0.002, settle_revs: int = 2,
               measure_revs: int = 2, progress=None):
    """Identify T on ``scenario``'s simulator core (the procedure of the module docstring).

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
    hhc_settings : HhcSettings
        Channels, outputs and harmonic of the controller.
    amplitude_rad : float
        Harmonic amplitude of each step [rad].
    settle_revs, measure_revs : int
        Revolutions left to settle after each change, and measured.
    progress : callable, optional
        ``progress(done, total)`` after each column.

    Returns
    -------
    TMatrix
        T, its standard error, the mean of the baselines before and after as ``z0``, and the
        identification's meta (method, sizes, plant Omega, baseline drift).

    Raises
    ------
    ValueError
        ``amplitude_rad`` outside (0, 0.03] rad.
    """
    from vibration_controller.hhc import TMatrix
    if not 0 < amplitude_rad <= 0.03:
        raise ValueError(f"amplitude_rad must be in (0, 0.03] rad, got {amplitude_rad:g}")
    t0 = time.perf_counter()
    rig = _Rig(scenario, hhc_settings)
    zero = np.zeros(2 * rig.m)
    z0, _ = rig.measure(zero, settle_revs, measure_revs)
    T, T_se = _central_differences(rig, amplitude_rad, settle_revs, measure_revs, progress)
    z_end, _ = rig.measure(zero, settle_revs, measure_revs)
    meta = {"method": "offline: +-amplitude N/rev cos/sin steps per control, central difference",
            "amplitude_rad": amplitude_rad, "settle_revs": settle_revs,
            "measure_revs": measure_revs, "scenario": scenario.name, "seed": scenario.seed,
            "plant_omega_rad_s": float(rig.core.omega),
            "z0_drift": float(np.linalg.norm(z_end - z0)) / max(float(np.linalg.norm(z0)), 1e-300),
            "simulated_s": rig.core.k * rig.dt, "wall_s": time.perf_counter() - t0}
    return TMatrix(T=T, z0=0.5 * (z0 + z_end), omega_rad_s=float(scenario.model.omega),
                   harmonic=rig.N, step_rate_hz=float(scenario.step_rate_hz),
                   channels=tuple(hhc_settings.channels), controls=tuple(hhc_settings.outputs),
                   meta=meta, T_se=T_se)


def model_accel_index(channel: str) -> int:
    from rsra_common.interfaces import ACCEL_FIELDS
    return ACCEL_FIELDS.index(channel)


#: Simulator keys of a scenario that are its instrument and its design condition, kept in
#: :func:`nominal_scenario`: the step rate, the sensors and the plant (its type).
NOMINAL_KEYS = ("step_rate_hz", "sensors", "plant")


def nominal_overrides(overrides: dict | None) -> dict:
    """The part of a scenario's simulator overrides that a T is identified with.

    Parameters
    ----------
    overrides : dict or None
        ``scenario.simulator_overrides``.

    Returns
    -------
    dict
        ``NOMINAL_KEYS`` as given, and of ``blade_element`` its ``file`` (the calibration)
        and its ``overrides.trim`` (the flight condition, e.g. ``speed_kt``). Every other
        key (``rotor`` perturbations, changed blade-element parameters, delays, servo,
        excitation) is left out.
    """
    over = overrides or {}
    keep: dict = {k: v for k, v in over.items() if k in NOMINAL_KEYS}
    be = over.get("blade_element") or {}
    be_keep: dict = {}
    if be.get("file"):
        be_keep["file"] = be["file"]
    trim = (be.get("overrides") or {}).get("trim")
    if trim:
        be_keep["overrides"] = {"trim": trim}
    if be_keep:
        keep["blade_element"] = be_keep
    return keep


def nominal_scenario(scenario):
    """The scenario's nominal plant, on which a T is identified for it.

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario

    Returns
    -------
    Scenario
        ``config/simulator.yaml`` with the scenario's :func:`nominal_overrides`: the same
        plant (linear or blade-element, the same calibration file, trimmed at the same flight
        condition) with the scenario's step rate and sensors (the instrument), and no rotor
        perturbation or other plant change, so a robustness case flies the T a user would
        have identified on the design condition of the plant it flies.
    """
    import dataclasses
    from rsra_sim.settings import load_simulator_settings
    keep = nominal_overrides(scenario.simulator_overrides)
    settings = load_simulator_settings(scenario.simulator_file, keep)
    return dataclasses.replace(scenario, name=f"{scenario.name}-nominal",
                               simulator_overrides=keep, simulator_settings=settings)


def _cache_dir():
    import os
    from pathlib import Path
    d = os.environ.get("RSRA_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache",
                                                          "rsra")
    return Path(d) / "tmatrix"


def nominal_t_file(scenario, **ident_kw) -> str:
    """Path of a T identified on :func:`nominal_scenario` (cached by a content hash).

    The cache key covers the model, simulator and blade-element files' contents, the kept
    overrides, the controller's channels/outputs/harmonic, the seed and the identification
    parameters, so a changed input is identified afresh. Written atomically: parallel sweep
    workers may race without harm.

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
        An HHC scenario (its ``hhc_settings``).
    **ident_kw
        Keyword arguments of :func:`identify_t`.

    Returns
    -------
    str
        The T file's path (:func:`cached_t_file`).

    Raises
    ------
    ValueError
        As :func:`identify_t` (``amplitude_rad`` outside (0, 0.03] rad).
    rsra_common.config.ConfigError
        Nominal overrides the simulator settings refuse.
    """
    return cached_t_file(nominal_scenario(scenario), scenario.hhc_settings, ident_kw)


def run_t_file(scenario, **ident_kw) -> str | None:
    """Path of a T identified on the run's OWN configuration (cached); None on the nominal plant.

    The independent reference the HHC's convergence is checked against
    (``hhc.check.reference``); on the nominal plant the model's own T is the reference.

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
        An HHC scenario.
    **ident_kw
        Keyword arguments of :func:`identify_t`.

    Returns
    -------
    str or None

    Raises
    ------
    ValueError
        As :func:`identify_t`.
    """
    nom = nominal_scenario(scenario)
    if nom.simulator_overrides == (scenario.simulator_overrides or {}):
        return None
    return cached_t_file(scenario, scenario.hhc_settings, ident_kw)


def _blade_element_text(sc) -> str:
    """The contents of the blade-element file the scenario's plant would load ('' for the
    linear plant), so a recalibrated plant is identified afresh."""
    from pathlib import Path
    from rsra_common.paths import config_path
    settings = sc.simulator_settings
    if getattr(settings, "plant", "linear") != "blade_element":
        return ""
    path = Path(settings.blade_element_file or config_path("blade_element.yaml"))
    try:
        return path.read_text()
    except OSError as exc:
        return f"<unreadable {path}: {exc}>"


def t_cache_key(sc, s, ident_kw) -> str:
    """The content hash a T identified for scenario ``sc`` and HHC settings ``s`` is cached
    under: the model, simulator and blade-element files' contents, the kept overrides, the
    controller's channels/outputs/harmonic, the seed, the SAS and the identification."""
    import hashlib
    import json
    from pathlib import Path
    key = json.dumps({"model": Path(sc.model_file).read_text(),
                      "sim": Path(sc.simulator_file).read_text(),
                      "blade_element": _blade_element_text(sc),
                      "over": sc.simulator_overrides, "channels": list(s.channels),
                      "outputs": list(s.outputs), "harmonic": s.harmonic, "seed": sc.seed,
                      "sas": sc.sas, "ident": ident_kw, "v": 2}, sort_keys=True,
                     default=str)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def cached_t_file(sc, s, ident_kw) -> str:
    """The path of the T identified for scenario ``sc`` with HHC settings ``s``, identified now
    if the cache (``$RSRA_CACHE_DIR`` or ``~/.cache/rsra``) does not hold it.

    Parameters
    ----------
    sc : Scenario
        The run's scenario, identified as it is (no perturbation dropped).
    s : HhcSettings
        The channels, outputs and harmonic of the T.
    ident_kw : dict
        Keyword arguments of :func:`identify_t`.

    Returns
    -------
    str
        The T file's path, under the key :func:`t_cache_key`; written atomically.

    Raises
    ------
    ValueError
        As :func:`identify_t` (``amplitude_rad`` outside (0, 0.03] rad), when not cached.
    """
    import os
    h = t_cache_key(sc, s, ident_kw)
    d = _cache_dir()
    path = d / f"T-{h}.yaml"
    if not path.exists():
        d.mkdir(parents=True, exist_ok=True)
        tm = identify_t(sc, s, **ident_kw)
        tmp = d / f".T-{h}.{os.getpid()}.yaml"
        tm.save(tmp)
        os.replace(tmp, path)
    return str(path)


def with_t_file(scenario, t_file: str):
    """``scenario`` with its HHC settings pointing at ``t_file``.

    Parameters
    ----------
    scenario : Scenario
    t_file : str
        Path of the T file flown.

    Returns
    -------
    Scenario
        A copy; ``scenario`` is unchanged.
    """
    import dataclasses
    return dataclasses.replace(scenario, hhc_settings=dataclasses.replace(
        scenario.hhc_settings, t_file=str(t_file)))


def with_check_reference(scenario, t_file: str):
    """``scenario`` with its HHC convergence checked against the T in ``t_file``.

    Parameters
    ----------
    scenario : Scenario
    t_file : str
        Path of the reference T file.

    Returns
    -------
    Scenario
        A copy; ``scenario`` is unchanged.
    """
    import dataclasses
    return dataclasses.replace(scenario, hhc_settings=dataclasses.replace(
        scenario.hhc_settings, check_reference=str(t_file)))
