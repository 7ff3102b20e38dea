"""Discrete closed loop of what actually runs: plant + SAS + vibration controller at the step rate.

The loop as the lockstep simulator executes it, noise-free and with limits inactive (pure
numpy, no ROS). State at step k, before the sensors are read:

    s_k = [X_k (plant, without the airload exosystem and the heading integrator; the
           blade-element plant: its full MBC linearisation about its trim, lag and inflow kept);
           v_{k-1} (6, the velocities at the previous step: the accelerometer's mean);
           m_{k-1} .. m_{k-d} (6 d, the accelerometer's transport-delay line);
           a_{k-1} (nf, the filters' previous input: trapezoid); z_{k-1} (2 nf); p_f (SAS)]

Step: m_k = L (v_k - v_{k-1}) / dt (mean over the last step at the sensor point, L the lever
arm), the controller sees y_k = m_{k-d}; z_k = Phi z_{k-1} + Gamma (a_{k-1} + a_k); the SAS
reads the fuselage state at t_k; u_k = u_sas + u_vib is held over the step; X_{k+1} = Ad X_k +
Bd u_k. The one-step structure (sensors of step k answer with u_k) is the lockstep contract.

:func:`closed_loop` builds the map ``s_{k+1} = A_cl s_k`` column by column from that step
function, so the matrix is the loop as coded here and not an algebraic rewrite of it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ClosedLoop", "NotModelled", "closed_loop", "format_closed_loop",
           "airframe_only_instability", "AIRFRAME_ROOT_TOLERANCE", "least_damping_text",
           "MarginVerdict", "margin_verdict", "margin_check"]


class NotModelled(ValueError):
    """The scenario has a part the discrete loop model does not include (nothing is checked)."""


@dataclass
class ClosedLoop:
    """Discrete closed-loop eigenvalues of a scenario.

    Attributes
    ----------
    eigenvalues : ndarray, complex      of A_cl, sorted by decreasing magnitude
    spectral_radius : float             max |lambda| (< 1: stable)
    s_plane : ndarray, complex          log(lambda) / dt [1/s], same order
    rate_hz, delay_steps, loop_delay_steps : float
    mode : str                          controller feedback mode ('' = SAS only)
    notes : list of str                 what the matrix does not model
    command_delay_steps : int           the command path's fixed delay (pipeline, link latency)
    matrix : ndarray                    A_cl (ns, ns), ``s_{k+1} = A_cl s_k``
    input_matrix : ndarray              B_w (ns, m): w added to the plant input (the
                                        swashplate as applied, after the command path)
    output_matrix : ndarray             C_u (m, ns): the command the plant is given (SAS +
                                        vibration controller, after the command path)
    state_names : list of str           of s (plant states, then the loop's own)
    """

    eigenvalues: np.ndarray
    spectral_radius: float
    s_plane: np.ndarray
    rate_hz: float
    delay_steps: int
    loop_delay_steps: float
    mode: str
    notes: list
    command_delay_steps: int = 0
    matrix: np.ndarray | None = None
    input_matrix: np.ndarray | None = None
    output_matrix: np.ndarray | None = None
    state_names: list | None = None

    @property
    def stable(self) -> bool:
        return bool(self.spectral_radius < 1.0)

    def least_damped(self, n: int = 4) -> np.ndarray:
        """The n eigenvalues of largest magnitude (one of each conjugate pair)."""
        ev = self.eigenvalues[self.eigenvalues.imag >= 0]
        return ev[:n]


def closed_loop(scenario, loop_model=None) -> ClosedLoop:
    """The discrete closed loop of a scenario, at its step rate.

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
        The run: its plant, sensors, SAS, controller and command path.
    loop_model : tuple, optional
        ``(Ad, Bd, omega)`` or ``(Ad, Bd, omega, state_names)`` of a blade-element plant
        already linearised and discretised at the scenario's step
        (:func:`rsra_sim.discrete_model.discrete_loop_model`, model states first), used instead
        of trimming and linearising the scenario's plant (calibration loops, perturbations).

    Returns
    -------
    ClosedLoop
        Its eigenvalues, the loop's matrices (``A_cl``, the break at the plant input ``B_w``,
        the command ``C_u``) and what the model leaves out (``notes``).

    Raises
    ------
    NotModelled
        If the scenario has a part the model leaves out (the estimator, servos, the HHC), or
        a plant other than the linear and the blade-element plant.
    """
    from rsra_common.interfaces import period_ns
    dt = period_ns(scenario.step_rate_hz) * 1e-9
    notes: list[str] = []
    pl = _plant_part(scenario, dt, loop_model, notes)
    loop = _LoopStep(pl=pl, dt=dt, sensor=_sensor_part(scenario, dt, notes),
                     sas=_sas_part(scenario, pl),
                     ctrl=_controller_part(scenario, dt, pl))
    ns, m = loop.ns, scenario.model.n_controls
    cols = [loop.step(e) for e in np.eye(ns)]
    A_cl = np.column_stack([c[0] for c in cols])
    C_u = np.column_stack([c[1] for c in cols])
    B_w = np.column_stack([loop.step(np.zeros(ns), e)[0] for e in np.eye(m)])
    ev = np.linalg.eigvals(A_cl)
    ev = ev[np.argsort(-np.abs(ev))]
    with np.errstate(divide="ignore", invalid="ignore"):
        s_plane = np.log(ev.astype(complex)) / dt
    ctrl_on = loop.ctrl is not None
    return ClosedLoop(eigenvalues=ev, spectral_radius=float(np.abs(ev).max()), s_plane=s_plane,
                      rate_hz=1.0 / dt, delay_steps=loop.sensor.d,
                      command_delay_steps=loop.sensor.pu,
                      loop_delay_steps=(scenario.controller_settings.loop_delay_steps
                                        if ctrl_on else 0.0),
                      mode=scenario.controller_settings.mode if ctrl_on else "",
                      notes=notes, matrix=A_cl, input_matrix=B_w, output_matrix=C_u,
                      state_names=loop.state_names())


@dataclass
class _PlantPart:
    """The plant in the loop: ``X_{k+1} = Ad X_k + Bd u_k``, where each model state sits."""
    Ad: np.ndarray
    Bd: np.ndarray
    omega: float
    pos: dict[int, int]          # model state index -> row of X
    names: list[str]             # of X
    model: Any


def _plant_part(scenario, dt: float, loop_model, notes: list[str]) -> _PlantPart:
    """The plant's discrete model: given, the linear plant's own, or the blade-element plant's
    linearisation about its trim (full MBC state, lag and inflow kept)."""
    from rsra_sim.plant import LinearPlant
    from rsra_sim.simulation import make_plant
    st, model = scenario.simulator_settings, scenario.model
    plant = make_plant(model, st) if loop_model is None else None
    names: list[str] | None = None
    if loop_model is not None:
        omega = float(loop_model[2])
        Ad, Bd = np.asarray(loop_model[0]), np.asarray(loop_model[1])
        pos = {i: i for i in range(model.n_states)}
        notes.append(f"given plant linearisation ({Ad.shape[0]} states)")
        if len(loop_model) > 3:
            names = list(loop_model[3])
    elif isinstance(plant, LinearPlant):
        omega = plant.omega
        keep = [i for i in range(plant.i_w) if i != plant.i_psi]     # no exosystem, no heading
        Ad = plant.Ad[np.ix_(keep, keep)]
        Bd = plant.Bd[keep]
        pos = {i: j for j, i in enumerate(keep)}
    elif st.plant == "blade_element" and plant is not None:
        # its first 14 states are the model states in model order
        from rsra_sim.discrete_model import blade_element_loop_model
        omega = plant.omega
        Ad, Bd, names, spread = blade_element_loop_model(plant, dt)
        pos = {i: i for i in range(model.n_states)}
        notes.append(f"blade-element plant linearised about its trim ({Ad.shape[0]} states, "
                     f"periodic spread {spread:.3f})")
    else:
        raise NotModelled("the discrete closed loop is built for the linear and the "
                          "blade-element plant")
    npl = Ad.shape[0]
    if names is None:
        order = sorted(pos, key=lambda i: pos[i])[:npl]
        names = [model.state_names[i] if i < model.n_states else f"plant.{i}" for i in order]
        names += [f"plant.{i}" for i in range(len(names), npl)]
    return _PlantPart(Ad=Ad, Bd=Bd, omega=omega, pos=pos, names=names, model=model)


@dataclass
class _SensorPart:
    """The accelerometer (lever arm L, d steps of delay) and the command path's delay pu."""
    L: np.ndarray
    d: int
    pu: int


def _sensor_part(scenario, dt: float, notes: list[str]) -> _SensorPart:
    """The accelerometer's lever arm and delay line, and the command path's fixed delay (the
    pipeline and the link's latency: a command is due floor(latency / dt) steps later;
    jitter and loss are not in a linear model)."""
    from rsra_sim.accelerometer import lever_arm_matrix
    st = scenario.simulator_settings
    acc_spec = st.sensors.accelerometer
    if acc_spec.sampling != "mean_over_step":
        notes.append(f"accelerometer sampling {acc_spec.sampling!r} modelled as mean_over_step")
    if st.actuation.lag_enabled:
        notes.append("actuator lag not modelled")
    link = getattr(st.actuation, "link", None)
    pu = max(int(getattr(st.actuation, "pipeline_steps", 0)),
             int(np.floor(link.latency_s / dt + 1e-9)) if link is not None else 0)
    if link is not None and (link.jitter_s > 0 or link.loss > 0):
        notes.append("link jitter and loss not modelled (latency only)")
    return _SensorPart(L=lever_arm_matrix(acc_spec.location_ft), d=int(acc_spec.delay_steps),
                       pu=pu)


@dataclass
class _SasPart:
    """``u_sas = Kx X + kf p_f``, the roll-rate low-pass ``p_f += alpha (p - p_f)``."""
    Kx: np.ndarray
    kf: np.ndarray
    alpha: float
    ip: int


def _sas_part(scenario, pl: _PlantPart) -> _SasPart:
    """The SAS's gains on the plant's state (zero when it is off)."""
    from rsra_common.interfaces import period_ns
    from rsra_sim.sas import gain_matrices
    st, model = scenario.simulator_settings, pl.model
    dt = period_ns(scenario.step_rate_hz) * 1e-9
    Kx, kf = gain_matrices(model, st.sas)
    sas_on = bool(scenario.sas and st.sas.enabled)
    Kx = Kx[:, :] if sas_on else 0.0 * Kx
    kf = kf if sas_on else 0.0 * kf
    Kx_pl = np.zeros((model.n_controls, pl.Ad.shape[0]))
    for i in range(model.n_states):
        Kx_pl[:, pl.pos[i]] = Kx[:, i]
    alpha = 1.0 - np.exp(-dt * 2.0 * np.pi * st.sas.roll_rate_lowpass_hz)
    return _SasPart(Kx=Kx_pl, kf=kf, alpha=alpha, ip=pl.pos[model.state_index("p")])


@dataclass
class _ControllerPart:
    """The FS-LQR: its filters ``z_k = Phi z_{k-1} + Gamma (a_{k-1} + a_k)`` on the sensed
    channels ``src`` and ``u = Kv [x_model; z]``."""
    law: Any
    src: np.ndarray
    Phi: np.ndarray
    Gam: np.ndarray
    nf: int
    Kv: np.ndarray
    rot: np.ndarray
    fus: np.ndarray


def _controller_part(scenario, dt: float, pl: _PlantPart) -> _ControllerPart | None:
    """The vibration controller as designed (None without one)."""
    from vibration_controller.controller import build_controller
    st, cs = scenario.simulator_settings, scenario.controller_settings
    if not scenario.vibration_controller:
        return None
    if getattr(scenario, "controller_type", "fs_lqr") == "hhc":
        raise NotModelled("the HHC updates once per revolution; its convergence is checked "
                          "on its T matrix instead")
    if cs.mode == "estimated_rotor":
        raise NotModelled("the estimator (mode estimated_rotor) is not in the discrete loop model")
    if getattr(st.actuation, "servo", None) is not None:
        raise NotModelled("servo dynamics are not in the discrete loop model")
    ctrl, _ = build_controller(scenario.model_file, cs, dt)
    law = ctrl.law
    fb = law.filters
    if getattr(law, "filter_domain", "time") == "azimuth":
        # poles follow the plant's rotor: the step's azimuth increment is omega dt
        mats = fb.matrices(pl.omega * dt)
        nf = len(mats)
        Phi, Gam = np.zeros((2 * nf, 2 * nf)), np.zeros((2 * nf, nf))
        for i, (p11, p12, p21, p22, g1, g2) in enumerate(mats):
            Phi[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[p11, p12], [p21, p22]]
            Gam[2 * i:2 * i + 2, i] = [g1, g2]
    else:
        Phi, Gam = fb.Phi, fb.Gamma
        nf = Gam.shape[1]
    return _ControllerPart(law=law, src=np.asarray(fb._src), Phi=Phi, Gam=Gam, nf=nf,
                           Kv=law.K * ctrl._out_mask[:, None],   # sign folded
                           rot=np.array([pl.pos[i] for i in law.rotor_idx]),
                           fus=np.array([pl.pos[i] for i in law.fuselage_idx]))


@dataclass
class _LoopStep:
    """One step of the loop as the lockstep simulator executes it (the module docstring)."""
    pl: _PlantPart
    dt: float
    sensor: _SensorPart
    sas: _SasPart
    ctrl: _ControllerPart | None

    def __post_init__(self) -> None:
        from rsra_sim.plant import BODY_VELOCITY_NAMES
        model = self.pl.model
        self.npl = self.pl.Ad.shape[0]
        self.vel = np.array([self.pl.pos[model.state_index(s)] for s in BODY_VELOCITY_NAMES])
        self.nf = self.ctrl.nf if self.ctrl is not None else 0
        self.m = model.n_controls
        self.o_v = self.npl
        self.o_m = self.o_v + 6
        self.o_a = self.o_m + 6 * self.sensor.d
        self.o_z = self.o_a + self.nf
        self.o_p = self.o_z + 2 * self.nf
        self.o_u = self.o_p + 1
        self.ns = self.o_u + self.m * self.sensor.pu

    def step(self, s: np.ndarray, w: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(s_{k+1}, u_k)``: the next state, and the command given to the plant; ``w`` is
        added to that command at the plant input (the loop broken there)."""
        d, pu, dt = self.sensor.d, self.sensor.pu, self.dt
        X = s[:self.npl]
        v = X[self.vel]
        meas = self.sensor.L @ (v - s[self.o_v:self.o_v + 6]) / dt
        new_line = None
        if d:
            line = s[self.o_m:self.o_a].reshape(d, 6)     # line[0] = m_{k-1}, line[-1] = m_{k-d}
            y = line[-1]
            new_line = np.vstack([meas[None, :], line[:-1]])
        else:
            y = meas
        u = self.sas.Kx @ X + self.sas.kf * s[self.o_p]
        out = np.zeros(self.ns)
        if self.ctrl is not None:
            u = u + self._vibration(s, X, y, out)
        if pu:                                            # u_{k-pu} is applied at step k
            uline = s[self.o_u:].reshape(pu, self.m)
            out[self.o_u:] = np.vstack([u[None, :], uline[:-1]]).ravel()
            u = uline[-1]
        out[:self.npl] = self.pl.Ad @ X + self.pl.Bd @ (u if w is None else u + w)
        out[self.o_v:self.o_v + 6] = v
        if new_line is not None:
            out[self.o_m:self.o_a] = new_line.ravel()
        out[self.o_p] = s[self.o_p] + self.sas.alpha * (X[self.sas.ip] - s[self.o_p])
        return out, u

    def _vibration(self, s: np.ndarray, X: np.ndarray, y: np.ndarray,
                   out: np.ndarray) -> np.ndarray:
        """The FS-LQR's command from the sensed y; its filter states into ``out``."""
        c = self.ctrl
        assert c is not None
        law = c.law
        a = y[c.src]
        z = c.Phi @ s[self.o_z:self.o_p] + c.Gam @ (s[self.o_a:self.o_z] + a)
        xa = np.zeros(c.Kv.shape[1])
        xa[law.rotor_idx] = X[c.rot]
        if law.needs_fuselage:
            xa[law.fuselage_idx] = X[c.fus]
        xa[law.n_model:] = z
        out[self.o_a:self.o_z] = a
        out[self.o_z:self.o_p] = z
        return c.Kv @ xa

    def state_names(self) -> list[str]:
        """Names of s: the plant's states, then the loop's own."""
        d, pu, nf, m = self.sensor.d, self.sensor.pu, self.nf, self.m
        return (list(self.pl.names) + [f"v_prev.{i}" for i in range(6)]
                + [f"accel_line.{j}.{i}" for j in range(d) for i in range(6)]
                + [f"filter_in.{i}" for i in range(nf)]
                + [f"filter.{i}" for i in range(2 * nf)] + ["sas_p_filter"]
                + [f"command_line.{j}.{i}" for j in range(pu) for i in range(m)])


def format_closed_loop(cl: ClosedLoop, n: int = 4) -> str:
    """One line: rate, sensor delay, compensation, spectral radius and the slowest roots."""
    roots = ", ".join(f"{abs(z):.4f}@{np.degrees(np.angle(z)):.1f}deg (s = {s.real:.2f}"
                      f"{s.imag:+.2f}j)" for z, s in zip(cl.least_damped(n), cl.s_plane[
                          cl.eigenvalues.imag >= 0][:n]))
    what = f"SAS + {cl.mode}" if cl.mode else "SAS only"
    txt = (f"discrete closed loop ({what}, {cl.rate_hz:g} Hz, accelerometer delay "
           f"{cl.delay_steps} steps, command path {cl.command_delay_steps} steps, compensated "
           f"{cl.loop_delay_steps:g}): spectral radius "
           f"{cl.spectral_radius:.5f} ({'stable' if cl.stable else 'UNSTABLE'}); "
           f"least damping {least_damping_text(cl)}; slowest: {roots}")
    if cl.notes:
        txt += "; " + "; ".join(cl.notes)
    return txt


def least_damping_text(cl: ClosedLoop) -> str:
    """``zeta 0.0018 (0.18 %) at s = -0.049 +26.61j (4.235 Hz)``: the least damped mode with
    |Im s| > 1 rad/s (:func:`rsra_tools.stability.margins.least_damped_mode`)."""
    from rsra_tools.stability.margins import least_damped_mode
    m = least_damped_mode(cl) if cl.matrix is not None else None
    if m is None:
        return "n/a (no oscillatory mode)"
    return (f"zeta {m.zeta:.4f} ({100 * m.zeta:.2f} %) at s = {m.s.real:+.3f} "
            f"{m.s.imag:+.2f}j ({m.freq_hz:.3f} Hz)")


@dataclass
class MarginVerdict:
    """The loop check's damping verdict: ``level`` "ok", "warn" (below the warning level)
    or "low" (below ``loop_check.min_damping``: refused unless allowed); ``zeta`` the least
    damping ratio (|Im s| > 1 rad/s), ``text`` naming the mode, its zeta and the threshold."""

    level: str
    zeta: float
    text: str
    mode: dict | None = None


def margin_verdict(cl: ClosedLoop, min_damping: float, warn_damping: float,
                   name: str = "") -> MarginVerdict:
    """Judge the least damping of ``cl`` against ``min_damping`` and ``warn_damping``."""
    from rsra_tools.stability.margins import least_damped_mode
    m = least_damped_mode(cl) if cl.matrix is not None else None
    if m is None:
        return MarginVerdict("ok", float("inf"), "no oscillatory mode")
    dom = ", ".join(n for n, _ in m.dominant[:3])
    mode = (f"{name + ': ' if name else ''}least damped mode s = {m.s.real:+.4f} "
            f"{m.s.imag:+.3f}j 1/s ({m.freq_hz:.3f} Hz; {dom}), zeta {m.zeta:.4f} "
            f"({100 * m.zeta:.2f} %)")
    if m.zeta < min_damping:
        return MarginVerdict("low", m.zeta, f"{mode} is below loop_check.min_damping "
                                            f"{min_damping:g}", m.to_dict())
    if m.zeta < warn_damping:
        return MarginVerdict("warn", m.zeta, f"{mode} is below the warning level "
                                             f"loop_check.warn_damping {warn_damping:g}",
                             m.to_dict())
    return MarginVerdict("ok", m.zeta, mode, m.to_dict())


def margin_check(sc, cl: ClosedLoop, allow_low_margin: bool = False) -> dict:
    """The loop check's damping record for a run of ``sc`` (its ``loop_check`` settings):
    ``zeta``, ``mode``, ``level``, the thresholds, ``allowed_low_margin``, ``banner`` (the
    report's first line when a low-margin loop is flown) and ``messages`` (warnings).

    Raises
    ------
    rsra_common.config.ConfigError
        The least damping is below ``loop_check.min_damping`` and neither
        ``allow_low_margin`` nor ``loop_check.allow_low_margin`` is set.
    """
    from rsra_common.config import ConfigError
    lc = sc.loop_check
    v = margin_verdict(cl, lc.min_damping, lc.warn_damping, sc.name)
    rec = {"zeta": v.zeta if v.zeta != float("inf") else None, "mode": v.mode,
           "level": v.level, "min_damping": lc.min_damping, "warn_damping": lc.warn_damping,
           "allowed_low_margin": False, "messages": []}
    if v.level == "low":
        if not (allow_low_margin or lc.allow_low_margin):
            raise ConfigError("loop_check.min_damping",
                              f"{v.text}: refused (rsra margins --scenario {sc.name} gives "
                              f"its margins; --allow-low-margin flies it anyway)")
        rec["allowed_low_margin"] = True
        rec["banner"] = f"LOW MARGIN: flown with --allow-low-margin. {v.text}"
        rec["messages"].append("warning: " + rec["banner"])
    elif v.level == "warn":
        rec["messages"].append("warning: " + v.text)
    return rec


#: An unstable root of the loop counts as the airframe's own (not the vibration controller's)
#: when the loop without the controller has it too: no more unstable roots, none faster than
#: the SAS-only loop's fastest by more than this [1/s], and all below 1 Hz.
AIRFRAME_ROOT_TOLERANCE = 0.02


def airframe_only_instability(sc, loop: ClosedLoop, base: ClosedLoop | None = None):
    """A warning when every unstable root of ``loop`` is a slow airframe mode that the plant +
    SAS loop has without the vibration controller (e.g. a phugoid at 120 kt), else None.

    ``base``: that SAS-only loop when already built (e.g. on the same plant linearisation,
    ``closed_loop(..., loop_model=...)``); by default it is built from ``sc``."""
    import dataclasses
    import math
    if not sc.vibration_controller:
        return None
    if base is None:
        base = closed_loop(dataclasses.replace(sc, vibration_controller=False))
    full_u = [z for z in loop.s_plane if z.real > 0]
    base_u = [z for z in base.s_plane if z.real > 0]
    if not base_u or len(full_u) > len(base_u):
        return None
    if max(z.real for z in full_u) > max(z.real for z in base_u) + AIRFRAME_ROOT_TOLERANCE:
        return None
    if any(abs(z) > 2.0 * math.pi for z in full_u):
        return None
    own = max(base_u, key=lambda z: z.real)
    worst = max(full_u, key=lambda z: z.real)
    return (f"{sc.name}: the airframe with the SAS alone has a slow unstable mode "
            f"(s = {own.real:+.3f} {'+-' if own.imag else ''} {abs(own.imag):.3f}j, "
            f"doubling time {math.log(2.0) / own.real:.1f} s); with the vibration controller "
            f"the loop's least stable root is s = {worst.real:+.3f} "
            f"{'+-' if worst.imag else ''} {abs(worst.imag):.3f}j: the controller adds no "
            f"unstable root, so the run goes ahead")
