"""The station accelerometers of an in-process run (elastic fuselage on): rows and bag topics.

:func:`station_arrays` gives the per-step buffers a run records
(:class:`StationArrays`), and :func:`station_messages` the StationAccel and StationTruth
messages its bag carries, as the simulator node publishes them
(``rsra_common.interfaces.fill_station_accel``/``fill_station_truth``: x, y, z per station;
the truth sample-major). With the elastic fuselage off there are none, and the run and its
bag are today's.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StationArrays", "station_arrays", "station_topics", "station_messages",
           "station_waits", "station_recorder"]


@dataclass
class StationArrays:
    """Station rows of one run: ``accel`` (n, 3 S) sensed, ``truth`` (n, M, 3 S) and
    ``mean`` (n, 3 S) [ft/s^2], x, y, z of station s at 3 s .. 3 s + 2."""

    names: tuple
    accel: np.ndarray
    truth: np.ndarray
    mean: np.ndarray

    def sense(self, k: int, frame) -> None:
        """Step k's sensed stations (before the core applies step k).

        Parameters
        ----------
        k : int
            Step (row) index.
        frame : SensorFrame
            The sensors' frame of step k (its ``stations``, (3 S,) [ft/s^2]).
        """
        self.accel[k] = frame.stations

    def record_truth(self, k: int, core) -> None:
        """Step k's station truth (after the core applied step k).

        Parameters
        ----------
        k : int
            Step (row) index.
        core : rsra_sim.simulation.SimulatorCore
            Its ``stations.samples`` (M, 3 S) and ``stations.mean`` (3 S,) [ft/s^2].
        """
        self.truth[k] = core.stations.samples
        self.mean[k] = core.stations.mean


def station_arrays(core, rows: int) -> StationArrays | None:
    """Zeroed buffers for ``rows`` steps of ``core``'s stations.

    Parameters
    ----------
    core : rsra_sim.simulation.SimulatorCore
        Its ``stations`` (None: elastic fuselage off).
    rows : int
        Steps to hold.

    Returns
    -------
    StationArrays or None
        ``accel`` (rows, 3 S), ``truth`` (rows, M, 3 S), ``mean`` (rows, 3 S); None when off.
    """
    st = core.stations
    if st is None:
        return None
    n3 = 3 * len(st.names)
    return StationArrays(names=tuple(st.names), accel=np.zeros((rows, n3)),
                         truth=np.zeros((rows, st.samples.shape[0], n3)),
                         mean=np.zeros((rows, n3)))


def station_topics(stations: StationArrays | None) -> dict:
    """The station topics and their types of a run.

    Parameters
    ----------
    stations : StationArrays or None

    Returns
    -------
    dict of str to str
        ``interfaces.STATION_TOPICS``; empty when ``stations`` is None.
    """
    from rsra_common import interfaces
    return {} if stations is None else dict(interfaces.STATION_TOPICS)


def _xyz(v: np.ndarray) -> dict:
    """x, y, z columns of (..., 3 S) values: (..., S) each, flattened per row."""
    n = v.shape[0]
    s = v.reshape(n, -1, 3)
    return {a: np.ascontiguousarray(s[:, :, i]) for i, a in enumerate("xyz")}


def station_messages(stations: StationArrays | None, period_ns: int, T, hdr) -> tuple:
    """The StationAccel and StationTruth message rows of a run's bag (as the simulator node).

    Parameters
    ----------
    stations : StationArrays or None
        The run's station rows (None: off).
    period_ns : int
        Step period [ns] (the truth's ``sample_period_s = period / M``).
    T : mapping
        The typestore's types (``store.types``).
    hdr : callable
        ``hdr(frame_id)`` -> a Header template.

    Returns
    -------
    tuple
        ``(accel, truth)``, each ``(topic, template message, columns(sl, head))`` (columns
        of the rows ``sl``, merged with the header columns ``head``); ``(None, None)`` when
        off. StationAccel is written after the sensors, StationTruth after the c.g. truth.
    """
    if stations is None:
        return None, None
    from rsra_common import interfaces
    S = len(stations.names)
    M = stations.truth.shape[1]
    names = list(stations.names)
    acc = (interfaces.STATION_ACCEL, T["rsra_msgs/msg/StationAccel"](
        header=hdr("stations"), step=0, stations=names, x=np.zeros(S), y=np.zeros(S),
        z=np.zeros(S)), lambda sl, h: {**h, **_xyz(stations.accel[sl])})

    def truth_cols(sl, h):
        tr = stations.truth[sl]                    # (n, M, 3 S) -> x[j * S + s] per row
        v = tr.reshape(tr.shape[0], M, S, 3)
        cols = {a: np.ascontiguousarray(v[..., i]).reshape(tr.shape[0], M * S)
                for i, a in enumerate("xyz")}
        return {**h, "sample_period_s": period_ns * 1e-9 / M, "points": M, **cols,
                "mean": stations.mean[sl]}
    tru = (interfaces.STATION_TRUTH, T["rsra_msgs/msg/StationTruth"](
        header=hdr("stations"), step=0, sample_period_s=0.0, points=M, stations=names,
        x=np.zeros(M * S), y=np.zeros(M * S), z=np.zeros(M * S), mean=np.zeros(3 * S)),
        truth_cols)
    return acc, tru



def station_waits(scenario) -> list:
    """The simulator's extra ``wait_for_subscribers`` entries of a node-graph run.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of str
        ``TOPIC:1`` per station topic (the recorder) with the elastic fuselage on; else empty.
    """
    from rsra_common import interfaces
    if not scenario.simulator_settings.elastic_fuselage.enabled:
        return []
    return [f"{t}:1" for t in interfaces.STATION_TOPICS]


def station_recorder(scenario) -> dict:
    """The recorder's extra parameters for the station topics.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    dict
        ``{"topics": run topics + station topics}`` with the elastic fuselage on; else
        empty (the default list, the bag without stations).
    """
    from rsra_common import interfaces
    if not scenario.simulator_settings.elastic_fuselage.enabled:
        return {}
    return {"topics": list(interfaces.TOPICS) + list(interfaces.STATION_TOPICS)}
