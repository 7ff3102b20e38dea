"""Simulator core shared by the ROS simulator node and in-process runners (no ROS here).

Lockstep semantics
------------------
Step k covers ``[t_k, t_k+1)`` with ``t_k = k dt``.

1. :meth:`SimulatorCore.sensors` (k) returns everything published for step k: the state at
   t_k and the accelerometer's output for the step that ended at t_k (by default the mean
   acceleration over ``[t_{k-1}, t_k)``, see :mod:`rsra_sim.accelerometer`), i.e. of the motion
   under the command applied during the *previous* step. The step-k commands are computed from
   these measurements, so using u_k would be an algebraic loop.
2. :meth:`SimulatorCore.apply` (k, commands) mixes the commands answering step k (trim + SAS +
   vibration controller, limits, staleness), holds the result u_k over ``[t_k, t_k+1)``,
   advances the plant exactly and checks the divergence guard. It then holds the truth of
   step k (:meth:`SimulatorCore.truth`: the exact accelerations at M points of the step, their
   mean and the velocity at t_k, at the accelerometer's point) and senses the step for k + 1.

Everything is deterministic: one ``Generator(PCG64(seed))`` draws all noise, in a fixed order,
so the same seed gives bit-identical sensor streams.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS, FUSELAGE_FIELDS, ROTOR_MODEL_FIELDS
from rsra_common.mbc import mbc_names
from rsra_common.model import RotorcraftModel

from .accelerometer import Accelerometer
from .actuation import Actuation
from .excitation import check_excitation
from .link import CommandPath
from .plant import BODY_VELOCITY_NAMES, LinearPlant, OmegaRamp, Plant, RotorPerturbation
from .plant_kernels import scaled_abs_max_below_one
from .sas import Sas
from .sensors import SensorModel, encoder_azimuth
from .station_sensors import build_stations
from .settings import SimulatorSettings

__all__ = ["SensorFrame", "TruthFrame", "Diverged", "SimulatorCore", "make_plant", "run_in_process"]

_TWO_PI = 2.0 * math.pi


class Diverged(RuntimeError):
    """A state left its divergence-guard bound.

    Attributes: ``state`` (name), ``value``, ``bound``, ``t`` [s], ``k`` (step).
    """

    def __init__(self, state: str, value: float, bound: float, t: float, k: int):
        self.state, self.value, self.bound, self.t, self.k = state, value, bound, t, k
        key = "beta" if state.startswith("beta") else state
        super().__init__(f"diverged at t = {t:.3f} s (step {k}): |{state}| = {abs(value):.4g} "
                         f"exceeds the bound {bound:g} (divergence_guard.{key})")


@dataclass
class SensorFrame:
    """Everything the simulator publishes at step k (arrays are this frame's own copies).

    Attributes
    ----------
    k : int ; t : float  (t = k dt [s])
    accel : ndarray (6,)        u_dot, v_dot, w_dot [ft/s^2], p_dot, q_dot, r_dot [rad/s^2]
    fuselage : ndarray (9,)     u, v, w [ft/s], p, q, r [rad/s], phi, theta, psi [rad]
    azimuth : float             blade-1 azimuth wrapped to [0, 2 pi) [rad]
    omega : float               rotor speed [rad/s]
    n_blades : int
    blade_flap, blade_flap_rate : ndarray (N,)   measured blade angles [rad], rates [rad/s]
    mbc, mbc_rate : ndarray (N,)                 MBC recomputed from the measured blades
    stations : ndarray (3 s,) or None            station accelerometers [ft/s^2] (x, y, z
                                                 per station; None: elastic fuselage off)
    """

    k: int
    t: float
    accel: np.ndarray
    fuselage: np.ndarray
    azimuth: float
    omega: float
    n_blades: int
    blade_flap: np.ndarray
    blade_flap_rate: np.ndarray
    mbc: np.ndarray
    mbc_rate: np.ndarray
    stations: np.ndarray | None = None

    def get(self, name: str) -> float:
        """A channel by name: an ACCEL_FIELDS or FUSELAGE_FIELDS entry.

        Parameters
        ----------
        name : str
            An ``ACCEL_FIELDS`` or ``FUSELAGE_FIELDS`` name.

        Returns
        -------
        float
            That channel's value (units of the field).

        Raises
        ------
        ValueError
            If ``name`` is in neither list.
        """
        if name in ACCEL_FIELDS:
            return float(self.accel[ACCEL_FIELDS.index(name)])
        return float(self.fuselage[FUSELAGE_FIELDS.index(name)])


@dataclass
class TruthFrame:
    """The truth of step k: what the physics did over ``[t_k, t_k + dt)`` (for judging only).

    Attributes
    ----------
    k : int ; t : float  (t = k dt [s])
    samples : ndarray (M, 6)   exact accelerations at the midpoints ``t + (j + 1/2) dt / M``
    mean : ndarray (6,)        their exact mean over the step
    velocity : ndarray (6,)    u, v, w [ft/s], p, q, r [rad/s] at t_k
    All at the accelerometer's point (``frame_id``).
    """

    k: int
    t: float
    samples: np.ndarray
    mean: np.ndarray
    velocity: np.ndarray


def make_plant(model: RotorcraftModel, settings: SimulatorSettings,
               trim_result=None) -> Plant:
    """The plant described by ``settings``: :class:`LinearPlant` or, with
    ``plant: blade_element``, the nonlinear
    :class:`rsra_sim.blade_element.plant.BladeElementPlant` (trimmed at construction, or on
    ``trim_result``, e.g. a trim continued from a lower airspeed).

    Parameters
    ----------
    model : RotorcraftModel
        The linear model (its ``omega`` [rad/s] is scaled by ``settings.omega_scale``).
    settings : SimulatorSettings
        ``plant``, ``dt`` [s], rotor perturbation, ``omega_ramp`` (start [s], duration [s],
        final scale), initial state/offset and the blade-element file and overrides.
    trim_result : optional
        A blade-element trim to start from (blade-element plant only; default: trim at
        construction).

    Returns
    -------
    Plant
        A :class:`LinearPlant` or a ``BladeElementPlant``.
    """
    if settings.plant == "blade_element":
        from .blade_element.params import load_blade_element_params
        from .blade_element.plant import BladeElementPlant
        over = dict(settings.blade_element_overrides or {})
        params = load_blade_element_params(settings.blade_element_file or None,
                                           model_omega=model.omega * settings.omega_scale,
                                           overrides=over)
        return BladeElementPlant(params, model, dt=settings.dt, trim_result=trim_result,
                                 initial_offset=settings.initial_offset,
                                 azimuth0_rad=settings.azimuth0_rad)
    pert = RotorPerturbation(F_scale=settings.rotor_F_scale, G_scale=settings.rotor_G_scale,
                             omega_rad_s=model.omega * settings.omega_scale,
                             kinematic_terms=settings.kinematic_terms)
    ramp = None
    if settings.omega_ramp is not None:
        start, duration, final_scale = settings.omega_ramp
        ramp = OmegaRamp(start, duration, model.omega * final_scale)
    return LinearPlant(model, settings.airloads, dt=settings.dt, perturbation=pert,
                       initial_state=settings.initial_state, initial_offset=settings.initial_offset,
                       truth_points=settings.sensors.truth_points, omega_ramp=ramp)


class SimulatorCore:
    """Plant + sensors + actuation + divergence guard, advanced in lockstep.

    Parameters
    ----------
    model : RotorcraftModel
    settings : SimulatorSettings
    seed : int
        Seed of the single ``Generator(PCG64(seed))``.
    plant : Plant, optional
        Defaults to :func:`make_plant`.
    """

    def __init__(self, model: RotorcraftModel, settings: SimulatorSettings, seed: int = 0,
                 plant: Plant | None = None):
        self.model = model
        self.settings = settings
        self.plant = plant if plant is not None else make_plant(model, settings)
        self.dt = self.plant.dt
        self.n_blades = self.plant.n_blades
        self.omega = self.plant.omega
        self.sensor_model = SensorModel(model, settings.sensors, self.n_blades)
        self.accelerometer = Accelerometer(settings.sensors.accelerometer, self.dt,
                                           self.plant.truth_points)
        self.frame_id = settings.sensors.accelerometer.frame_id
        self._vel_idx = np.array([model.state_index(s) for s in BODY_VELOCITY_NAMES])
        self._aa = settings.sensors.accelerometer.sampling == "anti_alias"
        M = self.plant.truth_points
        self.truth_samples = np.zeros((M, 6))
        self.truth_mean = np.zeros(6)
        self.truth_velocity = np.zeros(6)
        self._v_start = np.zeros(6)
        self._a_end = np.zeros(6)
        # advance_nrev: a missed command advanced along N/rev (N blades x the rotor speed)
        self.actuation = Actuation(settings.actuation, self.dt,
                                   omega_nrev_rad_s=self.n_blades * self.omega)
        a = settings.actuation
        # between the intake and the mixer: the link model, the pipeline and the command age
        # (rsra_sim.link); the same for in-process runs and the node's loops
        self.command_path = CommandPath(a.link, self.dt, pipeline_steps=a.pipeline_steps)
        exc = getattr(settings, "excitation", None)
        self.excitation = None
        if exc is not None and exc.enabled:
            a = settings.actuation
            self.excitation = check_excitation(exc, self.dt, self.omega, a.authority_rad,
                                               a.rate_limit_rad_s)
        self.mbc_names = mbc_names(self.n_blades)
        b = settings.guard_bounds
        names = list(model.state_names)
        guard = [(names.index(s), s, b[s]) for s in FUSELAGE_FIELDS[:8]]   # all but psi
        guard += [(names.index(s), s, b["beta"]) for s in ROTOR_MODEL_FIELDS]
        self._g_idx = np.array([g[0] for g in guard])
        self._g_names = [g[1] for g in guard] + self.mbc_names[3:]
        self._g_bound = np.array([g[2] for g in guard] + [b["beta"]] * (self.n_blades - 3))
        self._g_vals = np.zeros(self._g_bound.size)
        # fast path (LinearPlant): one scaled-abs-max over the joint state, 1/bound per entry
        # (0 = unguarded; 0 * inf = NaN still trips the guard)
        pl = self.plant
        self._g_fast = isinstance(pl, LinearPlant)
        if isinstance(pl, LinearPlant):
            inv = np.zeros(pl.i_w)
            inv[self._g_idx] = 1.0 / self._g_bound[:self._g_idx.size]
            inv[pl.i_qh:pl.i_qh + self.n_blades - 3] = 1.0 / b["beta"]
            self._g_inv = inv
        self._xdot = np.zeros(model.n_states)
        self._mbc = np.zeros(self.n_blades)
        self._mbc_rate = np.zeros(self.n_blades)
        #: the elastic fuselage's station accelerometers (None: off, today's core)
        self.stations = build_stations(settings.elastic_fuselage, self.plant,
                                       settings.sensors.accelerometer, self.dt)
        self.reset(seed)

    def reset(self, seed: int = 0) -> None:
        """Back to step 0 at trim: reseed the generator, reset plant, actuation and sensors.

        Parameters
        ----------
        seed : int
            Seed of the new ``Generator(PCG64(seed))`` (also passed to the plant and stations).
        """
        self.seed = seed
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.plant.reset(seed)
        self.actuation.reset()
        self.command_path.reset()
        self.u_prev = self.actuation.u.copy()   # u_{-1} = trim
        self.k = 0
        self.plant.state_derivative(self.u_prev, out=self._xdot)
        self._xdot.take(self._vel_idx, out=self._a_end)
        self.accelerometer.reset(self._a_end, self.rng)
        if self.stations is not None:
            self.stations.reset(seed, self.u_prev, self._a_end)
        self.truth_samples[:] = np.nan          # no step taken yet
        self.truth_mean[:] = np.nan
        self.truth_velocity[:] = np.nan

    @property
    def counters(self) -> dict:
        """The actuation's counters (see :meth:`Actuation.counters`)."""
        return self.actuation.counters()

    def sensors(self, k: int, copy: bool = True) -> SensorFrame:
        """Measurements for step k (must be the current step). See the module docstring.

        Parameters
        ----------
        k : int
            The step asked for; must equal the core's current step.
        copy : bool
            If False, the arrays are the sensor model's buffers, valid until the next call.

        Returns
        -------
        SensorFrame
            Accelerometer, fuselage, encoder azimuth [rad, in [0, 2 pi)], blade and MBC
            measurements (NaN blade/MBC values without blade sensors), station outputs.

        Raises
        ------
        ValueError
            If ``k`` is not the current step.
        """
        if k != self.k:
            raise ValueError(f"sensors({k}) requested but the simulator is at step {self.k}")
        p = self.plant
        p.rotor_mbc(self._mbc, self._mbc_rate)
        # the rotor azimuth encoder: what the flight computer reads (MBC transform, azimuth
        # filters, HHC); the plant keeps the exact azimuth
        psi1 = encoder_azimuth(p.azimuth, self.settings.sensors.azimuth_counts_per_rev)
        sm = self.sensor_model
        self.omega = p.omega   # a rotor-speed ramp changes it
        sm.measure(p.state, p.yaw, self._mbc, self._mbc_rate, psi1, self.omega, self.rng)
        if not self.settings.blade_sensors:
            # No blade sensors: RotorState carries NaN blade and MBC values (after the
            # measurement, so the noise stream is the same as with sensors).
            for a in (sm.blade_flap, sm.blade_flap_rate, sm.mbc, sm.mbc_rate):
                a[:] = math.nan
        c = (lambda a: a.copy()) if copy else (lambda a: a)
        return SensorFrame(k=k, t=k * self.dt, accel=c(self.accelerometer.output),
                           fuselage=c(sm.fuselage),
                           azimuth=psi1 % _TWO_PI, omega=self.omega, n_blades=self.n_blades,
                           blade_flap=c(sm.blade_flap), blade_flap_rate=c(sm.blade_flap_rate),
                           mbc=c(sm.mbc), mbc_rate=c(sm.mbc_rate),
                           stations=None if self.stations is None else c(self.stations.output))

    def apply(self, k: int,
              commands_by_source: Mapping[str, np.ndarray | Sequence[float] | None],
              sent: Mapping[str, int] | None = None,
              offsets_s: Mapping[str, float] | None = None) -> np.ndarray:
        """Mix the commands answering step k, hold them over [t_k, t_k+1), advance one step.

        Parameters
        ----------
        k : int
            The step the commands answer.
        commands_by_source : mapping source -> array (m,) of increments [rad], or None
            A missing source or None means no command arrived for this step. They pass the
            command path first (:mod:`rsra_sim.link`: link model, missed-command policy,
            command age).
        sent : mapping source -> int, optional
            The step each command answers (default k: lockstep).
        offsets_s : mapping source -> float, optional
            When each arrived after its step's tick [s] (default 0; the link model only).

        Returns
        -------
        u : ndarray (m,)   the applied swashplate input [rad] (a copy)

        Raises
        ------
        ValueError
            If ``k`` is not the current step.
        Diverged
            If a guarded state leaves its bound after the step.
        """
        if k != self.k:
            raise ValueError(f"apply({k}) but the simulator is at step {self.k}")
        commands_by_source = self.command_path.deliver(k, commands_by_source, sent, offsets_s)
        if self.excitation is not None:   # prescribed identification input: one more source
            commands_by_source = dict(commands_by_source, excitation=self.excitation.value(k))
        u = self.actuation.mix(k, commands_by_source, self.command_path.meant)
        p = self.plant
        self._v_start[:] = p.body_velocity
        st = self.stations
        if st is not None:
            st.before_step(u)
        p.step(u, evaluate_accelerations=False)
        self.u_prev[:] = u
        self.k += 1
        self._check_guard()
        acc = self.accelerometer
        acc.to_point(p.truth_accel, out=self.truth_samples)
        acc.to_point(p.mean_accel, out=self.truth_mean)
        acc.to_point(self._v_start, out=self.truth_velocity)
        if self._aa:
            p.state_derivative(u, out=self._xdot)
            self._xdot.take(self._vel_idx, out=self._a_end)
        acc.update(p.truth_accel, p.mean_accel, self._a_end, self.rng)
        if st is not None:
            st.after_step(u, p.truth_accel, p.mean_accel, self._a_end if self._aa else None)
        return u.copy()

    def truth(self, copy: bool = True) -> TruthFrame:
        """The truth of the step last applied (k - 1), at the accelerometer's point.

        Parameters
        ----------
        copy : bool
            If False, the arrays are the core's buffers, valid until the next step.

        Returns
        -------
        TruthFrame
            Step k - 1's exact samples, mean and start velocity (NaN before any step).
        """
        c = (lambda a: a.copy()) if copy else (lambda a: a)
        k = self.k - 1
        return TruthFrame(k=k, t=k * self.dt, samples=c(self.truth_samples),
                          mean=c(self.truth_mean), velocity=c(self.truth_velocity))

    def _check_guard(self) -> None:
        if self._g_fast:
            if scaled_abs_max_below_one(self.plant.full_state, self._g_inv):
                return
        x = self.plant.state
        v = self._g_vals
        ni = self._g_idx.size
        x.take(self._g_idx, out=v[:ni])
        if ni < v.size:
            self.plant.rotor_mbc(self._mbc, self._mbc_rate)
            v[ni:] = self._mbc[3:]
        bad = ~(np.abs(v) < self._g_bound)   # NaN counts as diverged
        if bad.any():
            j = int(np.argmax(bad))
            raise Diverged(self._g_names[j], float(v[j]), float(self._g_bound[j]),
                           self.k * self.dt, self.k)


def run_in_process(core: SimulatorCore, n_steps: int, sas: Sas | None = None,
                   controller: Callable[[SensorFrame], np.ndarray] | None = None,
                   record: Callable[[SensorFrame, np.ndarray], None] | None = None) -> None:
    """Lockstep loop without ROS: sensors(k) -> SAS/controller commands -> apply(k).

    Parameters
    ----------
    core : SimulatorCore
        Advanced from its current step.
    n_steps : int
        Steps to run.
    sas : Sas, optional
        Its command from the fuselage channels goes in as source ``"sas"``.
    controller : callable SensorFrame -> ndarray (m,), optional
        Its increments [rad] go in as source ``"vibration_controller"``.
    record : callable (SensorFrame, ndarray (m,)) -> None, optional
        Called after apply(k) with the frame and the applied input [rad];
        ``core.truth()`` then holds step k's truth. Frames are copies when given.

    Raises
    ------
    Diverged
        From :meth:`SimulatorCore.apply`, if a guarded state leaves its bound.
    """
    for _ in range(n_steps):
        k = core.k
        fr = core.sensors(k, copy=record is not None)
        cmds = {}
        if sas is not None:
            f = fr.fuselage
            cmds["sas"] = sas.command(f[3], f[4], f[5], f[6], f[7], f[2])
        if controller is not None:
            cmds["vibration_controller"] = controller(fr)
        u = core.apply(k, cmds)
        if record is not None:
            record(fr, u)
