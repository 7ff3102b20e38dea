"""Vibration at every accelerometer station: levels, attenuation and the stations that got
worse.

The paper's closing caution: "vibration control at the pilot station [must] not increase
vibration at other helicopter locations". Each station is a three-axis accelerometer (x, y, z
body axes, ft/s^2; the elastic fuselage of :mod:`rsra_sim.fuselage_modes` gives them). Its
entry in ``analysis.json`` is ``stations: {name: {axes: {x|y|z: <the fields of
levels.axis_entry>}}}``, the same N/rev and 2N/rev fits over the same fixed windows as the
c.g. axes, so an attenuation and its 95 % bound read the same everywhere.

A station axis *got worse* when its N/rev rose with 95 % confidence: the upper end of the
attenuation's 95 % interval is below zero. A rise inside the interval is reported as
*not significant*, never as worse or as fine. Pure functions of sample series (no bag, no ROS).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .levels import axis_entry, window_levels

__all__ = ["STATION_AXES", "StationSeries", "station_levels", "worse_stations",
           "station_table", "station_series", "run_stations"]

STATION_AXES = ("x", "y", "z")
UNIT = "ft/s^2"


@dataclass(frozen=True)
class StationSeries:
    """Samples of one station: ``t`` (n,) [s] and ``y`` {axis: (n,)} [ft/s^2]."""

    t: np.ndarray
    y: Mapping[str, np.ndarray]


def station_series(run, warnings: list) -> dict[str, StationSeries] | None:
    """Every station's truth (``/rsra/truth/stations``) as series at the M part midpoints of each step.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    warnings : list of str
        Appended when the topic is there but unusable (no station names, or samples not
        ``(n, M S)``).

    Returns
    -------
    dict of str to StationSeries, or None
        Per station name, time-sorted samples; None without (usable) station truth.
    """
    from rsra_common.interfaces import STATION_TRUTH
    tr = run.topics.get(STATION_TRUTH)
    if tr is None or len(tr.t) == 0:
        return None
    f = tr.fields
    msg = tr.first if tr.first is not None else tr.last
    names = [str(v) for v in getattr(msg, "stations", [])]      # constant over a run
    x = np.asarray(f["x"], float)
    n = x.shape[0]
    m = int(np.asarray(f["points"]).ravel()[0])
    S = len(names)
    if S == 0 or x.ndim != 2 or x.shape[1] != m * S:
        warnings.append(f"{STATION_TRUTH}: {x.shape} samples for {S} stations and {m} points "
                        "per step; stations not judged")
        return None
    order = np.argsort(tr.t, kind="stable")
    tk = np.asarray(tr.t, float)[order]
    sp = np.asarray(f["sample_period_s"], float)[order]
    t = (tk[:, None] + sp[:, None] * (np.arange(m)[None, :] + 0.5)).ravel()
    cols = {a: np.asarray(f[a], float)[order].reshape(n, m, S) for a in STATION_AXES}
    return {name: StationSeries(t, {a: cols[a][:, :, i].ravel() for a in STATION_AXES})
            for i, name in enumerate(names)}


def run_stations(run, windows, w: float, phase0: float, warnings: list) -> dict | None:
    """``analysis.json`` ``stations`` of a run: :func:`station_levels` on its station truth.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    windows : rsra_tools.analysis.windows.Windows
    w : float
        N/rev [rad/s].
    phase0 : float
        N times the reference azimuth [rad].
    warnings : list of str
        Appended by :func:`station_series`.

    Returns
    -------
    dict or None
        None when the run has no usable station truth.
    """
    series = station_series(run, warnings)
    return None if series is None else station_levels(series, windows, w, phase0)


def _column(levels: dict | None, i: int) -> dict | None:
    return None if levels is None else {k: v[i] for k, v in levels.items()}


def station_levels(stations: Mapping[str, StationSeries], windows, w: float,
                   phase0: float) -> dict:
    """``{station: {'axes': {axis: axis_entry}}}`` over the run's fixed windows.

    Parameters
    ----------
    stations : mapping name -> StationSeries
    windows : rsra_tools.analysis.windows.Windows
        The run's windows (``before``, ``after``: (t0, t1) or None).
    w : float
        N/rev [rad/s].
    phase0 : float
        N times the reference azimuth [rad] (the phase reference of the c.g. axes).

    Returns
    -------
    dict
        Per station and axis, the fields of :func:`.levels.axis_entry` [ft/s^2].
    """
    out = {}
    for name, s in stations.items():
        Y = np.column_stack([np.asarray(s.y[ax], float) for ax in STATION_AXES])
        lb = window_levels(s.t, Y, windows.before, w, phase0)
        la = window_levels(s.t, Y, windows.after, w, phase0)
        out[name] = {"axes": {ax: axis_entry(_column(lb, i), _column(la, i), UNIT)
                              for i, ax in enumerate(STATION_AXES)}}
    return out


def _verdict(entry: dict) -> str:
    """'worse' | 'not significant' | 'better' | 'unknown' for one station axis."""
    ci = entry.get("attenuation_ci95_db")
    att = entry.get("attenuation_db")
    if att is None or ci is None:
        return "unknown"
    if ci[1] is not None and ci[1] < 0.0:
        return "worse"
    if att < 0.0 or ci[0] < 0.0:
        return "not significant"
    return "better"


def worse_stations(stations: Mapping[str, dict]) -> list[tuple[str, str, float]]:
    """Every station axis whose N/rev rose at 95 % confidence.

    Parameters
    ----------
    stations : mapping name -> dict
        :func:`station_levels` output (``analysis.json`` ``stations``).

    Returns
    -------
    list of (str, str, float)
        ``(station, axis, change_db)`` with ``change_db = -attenuation_db`` (> 0).
    """
    return [(name, ax, -float(e["attenuation_db"]))
            for name, st in stations.items() for ax, e in st["axes"].items()
            if _verdict(e) == "worse"]


def _level(v, se) -> str:
    if v is None:
        return "–"
    return f"{v:.4g} ± {se:.2g}" if se is not None and math.isfinite(se) else f"{v:.4g}"


def station_table(stations: Mapping[str, dict]) -> list[str]:
    """Markdown table of the stations, then the line of the stations that got worse.

    Parameters
    ----------
    stations : mapping name -> dict
        :func:`station_levels` output; every station needs its x, y, z entries.

    Returns
    -------
    list of str
        One row per station axis: N/rev before and after [ft/s²] with standard errors,
        attenuation [dB] with its 95 % interval or bound, verdict (worse, not significant,
        better, unknown).
    """
    from .report import attenuation_text     # (report imports the package; stations does not)
    lines = ["| station | axis | N/rev before [ft/s²] | N/rev after [ft/s²] | "
             "attenuation [dB] | verdict |", "|---|---|---|---|---|---|"]
    for name, st in stations.items():
        for ax in STATION_AXES:
            e = st["axes"][ax]
            lines.append(f"| {name} | {ax} | {_level(e['n_rev_before'], e['n_rev_before_se'])} | "
                         f"{_level(e['n_rev_after'], e['n_rev_after_se'])} | {attenuation_text(e)} | "
                         f"{_verdict(e)} |")
    worse = worse_stations(stations)
    lines.append("")
    lines.append("Stations that got worse (N/rev up at 95 % confidence): "
                 + (", ".join(f"{n} {a} (+{d:.1f} dB)" for n, a, d in worse) if worse
                    else "none"))
    return lines
