"""Accelerometers at the fuselage stations: the elastic fuselage coupled to a plant, sensed.

:class:`FuselageStations` owns the elastic fuselage of one run
(:class:`rsra_sim.elastic_fuselage.ElasticFuselage`), the load source of its plant
(:mod:`rsra_sim.fuselage_loads`) and one three-axis accelerometer per station. Each station's
accelerometer is the existing model (:class:`rsra_sim.accelerometer.Accelerometer`) with the
c.g. package's settings (sampling, noise density, bias, quantisation, delay) on its x, y, z
channels, fed with the station's own acceleration (rigid lever arm plus elastic motion), so
no lever arm is applied twice. Its noise comes from a generator of its own,
``Generator(PCG64(SeedSequence([seed, STATION_STREAM])))``, so switching the stations on
leaves the c.g. sensor stream of a seed unchanged.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .accelerometer import Accelerometer, AccelerometerSpec
from .elastic_fuselage import ElasticFuselage, ElasticFuselageSpec, load_modes_for
from .fuselage_loads import loads_for

__all__ = ["FuselageStations", "STATION_STREAM", "station_spec", "build_stations"]

#: Second word of the stations' noise seed sequence.
STATION_STREAM = 30


def station_spec(cg: AccelerometerSpec) -> AccelerometerSpec:
    """The c.g. accelerometer's settings for a station package: its x, y, z channels (the
    rotational ones carry nothing and are off), at the station itself (no lever arm).

    Parameters
    ----------
    cg : AccelerometerSpec
        The c.g. accelerometer's settings (left unchanged).

    Returns
    -------
    AccelerometerSpec
        A copy: rotational noise, bias, quantisation 0; location (0, 0, 0); frame ``stations``.
    """
    def lin(v):
        return tuple(float(a) for a in v[:3]) + (0.0, 0.0, 0.0)
    return replace(cg, noise_density=lin(cg.noise_density), bias=lin(cg.bias),
                   quantisation=lin(cg.quantisation), location_ft=(0.0, 0.0, 0.0),
                   frame_id="stations")


class FuselageStations:
    """Elastic fuselage + station accelerometers of one run.

    Parameters
    ----------
    spec : ElasticFuselageSpec
    plant : Plant
        The run's plant (linear or blade-element).
    accel_spec : AccelerometerSpec
        The c.g. accelerometer's settings (:func:`station_spec`).
    dt : float
        Step [s].
    """

    def __init__(self, spec: ElasticFuselageSpec, plant, accel_spec: AccelerometerSpec,
                 dt: float):
        self.spec = spec
        self.modes = load_modes_for(spec)
        self.names = tuple(self.modes.stations)
        self.fuselage = ElasticFuselage(self.modes, dt, plant.truth_points)
        self.loads = loads_for(plant, self.modes.hub_location)
        sp = station_spec(accel_spec)
        self.sensors = [Accelerometer(sp, dt, plant.truth_points) for _ in self.names]
        self._aa = sp.sampling == "anti_alias"
        s = len(self.names)
        self.output = np.zeros(3 * s)
        self._f0 = np.zeros(9)
        self._f1 = np.zeros(9)
        self._in_t = np.zeros((plant.truth_points, 6))
        self._in_m = np.zeros(6)
        self._in_e = np.zeros(6)
        self.rng = np.random.Generator(np.random.PCG64(0))

    @property
    def samples(self) -> np.ndarray:
        """(M, 3 s) truth of the step last taken (station-major x, y, z)."""
        return self.fuselage.samples

    @property
    def mean(self) -> np.ndarray:
        """(3 s,) exact mean over that step."""
        return self.fuselage.mean

    def reset(self, seed: int, u: np.ndarray, accel_cg_now: np.ndarray) -> None:
        """Start at rest under the loads of the command ``u`` (the trim), sensing
        ``accel_cg_now`` (6,) moved to each station.

        Parameters
        ----------
        seed : int
            With :data:`STATION_STREAM`, the seed of the stations' noise generator.
        u : ndarray (m,)
            The command [rad] at reset.
        accel_cg_now : ndarray (6,)
            The c.g. acceleration now [ft/s^2, rad/s^2].
        """
        self.rng = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence([int(seed), STATION_STREAM])))
        self.loads.initial(u, self._f0)
        self.fuselage.reset(self._f0)
        now = self.fuselage._lever @ accel_cg_now
        for i, acc in enumerate(self.sensors):
            self._in_m[:3] = now[3 * i:3 * i + 3]
            acc.reset(self._in_m, self.rng)
        self._gather()

    def before_step(self, u: np.ndarray) -> None:
        """Called just before the plant steps with ``u``.

        Parameters
        ----------
        u : ndarray (m,)
            The command [rad] about to be held over the step.
        """
        self.loads.before_step(u)

    def after_step(self, u: np.ndarray, truth_cg: np.ndarray, mean_cg: np.ndarray,
                   end_cg: np.ndarray | None) -> None:
        """Advance the modes over the step just taken and sense it into :attr:`output`.

        Parameters
        ----------
        u : ndarray (m,)
            The command [rad] held over the step.
        truth_cg : ndarray (M, 6)
            The plant's c.g. accelerations at its truth points.
        mean_cg : ndarray (6,)
            Their exact step mean.
        end_cg : ndarray (6,) or None
            The c.g. acceleration at the step's end, needed by anti-alias sampling only.
        """
        self.loads.start(self._f0)
        self.loads.end(u, self._f1)
        fus = self.fuselage
        fus.step(self._f0, self._f1, truth_cg, mean_cg, end_cg if self._aa else None)
        for i, acc in enumerate(self.sensors):
            sl = slice(3 * i, 3 * i + 3)
            self._in_t[:, :3] = fus.samples[:, sl]
            self._in_m[:3] = fus.mean[sl]
            if self._aa:
                self._in_e[:3] = fus.end[sl]
            acc.update(self._in_t, self._in_m, self._in_e, self.rng)
        self._gather()

    def _gather(self) -> None:
        for i, acc in enumerate(self.sensors):
            self.output[3 * i:3 * i + 3] = acc.output[:3]


def build_stations(spec: ElasticFuselageSpec | None, plant, accel_spec: AccelerometerSpec,
                   dt: float) -> FuselageStations | None:
    """The stations of a run, or None when the elastic fuselage is off.

    Parameters
    ----------
    spec : ElasticFuselageSpec or None
        None or not enabled: no stations.
    plant : Plant
        The run's plant (linear or blade-element).
    accel_spec : AccelerometerSpec
        The c.g. accelerometer's settings.
    dt : float
        Step [s].

    Returns
    -------
    FuselageStations or None

    Raises
    ------
    ConfigError
        If the modes file or a retuned mode name is refused (:func:`load_modes_for`).
    TypeError
        If the plant has no load source (:func:`loads_for`).
    """
    if spec is None or not spec.enabled:
        return None
    return FuselageStations(spec, plant, accel_spec, dt)
