"""The HHC for the fuselage stations (issue 30), in process: T identified from the swashplate
to the sensed station accelerometers, the converged HHC predicted on it, and the law flown.

:func:`identify_station_t` flies the scenario open loop (SAS on, no vibration controller) and
adds, segment after segment, a small N/rev swashplate input on one control (cosine, then
sine, for each control), fitting the N/rev of every sensed station axis over the last whole
revolutions of each segment: ``T[:, j] = (z_j - z_0) / u_j`` (complex; the cosine and the
sine segments give two estimates, their mismatch is reported). :func:`predicted_table` gives
the steady state of the HHC on that T for a choice of channel weights (the best any
swashplate N/rev command can do on the linear model). :func:`fly_station_hhc` flies
:class:`vibration_controller.station_hhc.StationHhc` on the plant and returns the run
(judged on truth by ``analysis.analyze`` like any run).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

__all__ = ["StationT", "identify_station_t", "predicted_table", "fly_station_hhc",
           "channel_names", "weights_for"]


@dataclass
class StationT:
    """T from the swashplate N/rev to the station axes' N/rev (complex), with z0."""

    names: list          # channel names "<station>.<axis>"
    controls: list       # control names
    T: np.ndarray        # (nz, nu)
    z0: np.ndarray       # (nz,)
    mismatch: float      # max |T_cos - T_sin| / max |T|


def channel_names(stations) -> list:
    """``<station>.<axis>`` for every station and axis (the station output order).

    Parameters
    ----------
    stations : iterable of str
        Station names.

    Returns
    -------
    list of str
        Three per station: ``.x``, ``.y``, ``.z``.
    """
    return [f"{s}.{a}" for s in stations for a in "xyz"]


def weights_for(names: list, chosen: dict) -> np.ndarray:
    """Channel weights: a station (all its axes) or a ``station.axis`` mapped to its weight.

    Parameters
    ----------
    names : list of str
        The channels (:func:`channel_names`).
    chosen : dict
        ``station`` or ``station.axis`` -> weight (``station.axis`` wins); the rest get 0.

    Returns
    -------
    ndarray, shape (len(names),)
    """
    w = np.zeros(len(names))
    for i, n in enumerate(names):
        st = n.split(".")[0]
        w[i] = chosen.get(n, chosen.get(st, 0.0))
    return w


def _open_loop(scenario):
    return replace(scenario, vibration_controller=False)


def _fit(Y, psi, N):
    p = N * psi
    X = np.column_stack([np.cos(p), -np.sin(p), np.ones_like(p)])
    c, *_ = np.linalg.lstsq(X, Y, rcond=None)
    return c[0] + 1j * c[1]


def identify_station_t(scenario, amp_rad: float = 0.002, settle_s: float = 0.6,
                       measure_revs: int = 3, controls=(0, 1, 2)) -> StationT:
    """Identify T in process on the scenario's plant (sensed stations only).

    Parameters
    ----------
    scenario : rsra_tools.runs.scenario.Scenario
        Must have the elastic fuselage on.
    amp_rad : float
        N/rev input amplitude [rad].
    settle_s : float
        Time after each input change before the fit [s].
    measure_revs : int
        Whole revolutions fitted per segment.
    controls : tuple of int
        Control indices identified (the rest held at trim).

    Returns
    -------
    StationT
        T (3 S, len(controls)) [ft/s^2 per rad], the mean of the cosine and sine estimates.

    Raises
    ------
    ValueError
        When the scenario has no station accelerometers.
    """
    from rsra_sim.simulation import run_in_process
    from rsra_tools.runs.inproc import build_cores
    core, sas, _ = build_cores(_open_loop(scenario))
    if core.stations is None:
        raise ValueError("the scenario has no elastic fuselage (simulator.elastic_fuselage)")
    N, dt = core.n_blades, core.dt
    rev = 2 * np.pi / core.omega
    n_set, n_meas = int(round(settle_s / dt)), int(round(measure_revs * rev / dt))
    seg = n_set + n_meas
    plan = [None] + [(j, ph) for j in controls for ph in (1.0, -1j)]
    u_now = np.zeros(4)
    state: dict = {"cmd": None}

    def ctrl(fr):
        c = state["cmd"]
        if c is not None:
            j, ph = c
            u_now[:] = 0.0
            u_now[j] = np.real(amp_rad * ph * np.exp(1j * N * fr.azimuth))
        return u_now
    Y, P = [], []

    def rec(fr, u):
        Y.append(fr.stations.copy())
        P.append(fr.azimuth)
    z = []
    for c in plan:
        state["cmd"] = c
        Y.clear()
        P.clear()
        run_in_process(core, seg, sas=sas, controller=ctrl, record=rec)
        z.append(_fit(np.array(Y[n_set:]), np.unwrap(np.array(P[n_set:])), N))
    z0 = z[0]
    cols_c = [(z[1 + 2 * i] - z0) / amp_rad for i in range(len(controls))]
    cols_s = [(z[2 + 2 * i] - z0) / (-1j * amp_rad) for i in range(len(controls))]
    Tc, Ts = np.column_stack(cols_c), np.column_stack(cols_s)
    T = 0.5 * (Tc + Ts)
    from rsra_common.interfaces import CONTROL_NAMES
    return StationT(names=channel_names(core.stations.names),
                    controls=[CONTROL_NAMES[j] for j in controls], T=T, z0=z0,
                    mismatch=float(np.max(np.abs(Tc - Ts)) / np.max(np.abs(T))))


def predicted_table(st: StationT, weights, control_weight: float = 0.0) -> dict:
    """The HHC's steady state on ``st`` (the linear model) for the channel ``weights``.

    Parameters
    ----------
    st : StationT
    weights : array_like, shape (len(st.names),)
        Channel weights (:func:`weights_for`).
    control_weight : float
        Weight on the control amplitude.

    Returns
    -------
    dict
        ``{channel: attenuation_db}``, and ``'_u_deg'``: the converged N/rev amplitudes
        [deg] per control.
    """
    from vibration_controller.station_hhc import optimal_residual
    u, zs = optimal_residual(st.T, st.z0, weights, control_weight)
    out: dict = {n: float(20 * np.log10(abs(a) / abs(b)))
                 for n, a, b in zip(st.names, st.z0, zs)}
    out["_u_deg"] = [float(np.degrees(abs(v))) for v in u]
    return out


def fly_station_hhc(scenario, st: StationT, weights, control_weight: float = 0.0,
                    gain: float = 0.5, update_revs: int = 2, switch_on_time_s: float = 1.0):
    """Fly the station HHC on T in process (it replaces the scenario's vibration controller).

    The run carries its command on the applied topic and no controller status: judge it with
    :func:`judged_stations` and the switch-on time given by the caller.

    Parameters
    ----------
    scenario : Scenario
        The scenario flown (its plant and ``duration_s``).
    st : StationT
        The T the law is designed on (its ``controls``).
    weights : array_like
        Channel weights.
    control_weight, gain : float
        Weight on the control amplitude; update gain.
    update_revs : int
        Revolutions per update.
    switch_on_time_s : float
        When the law switches on [s].

    Returns
    -------
    rows : dict
        ``truth`` (K, M, 3 S) station samples, ``cg`` the c.g. truth samples, ``t`` (K,)
        [s], ``u`` (K, 4) [rad].
    law : StationHhc
    core : SimulatorCore
    """
    from rsra_tools.runs.inproc import RunArrays, build_cores  # noqa: F401
    from vibration_controller.station_hhc import StationHhc, StationHhcSpec
    from rsra_sim.simulation import run_in_process
    core, sas, _ = build_cores(_open_loop(scenario))
    law = StationHhc(StationHhcSpec(harmonic=core.n_blades, weights=tuple(weights),
                                    control_weight=control_weight, gain=gain,
                                    update_revs=update_revs, switch_on_time_s=switch_on_time_s),
                     st.T, core.dt)
    idx = [["B1s", "theta_C", "A1s", "theta_TR"].index(c) for c in st.controls]
    u4 = np.zeros(4)
    rows: dict = {"truth": [], "cg": [], "t": [], "u": []}

    def ctrl(fr):
        u4[idx] = law.step(fr.t, fr.azimuth, fr.stations)
        return u4

    def rec(fr, u):
        rows["truth"].append(core.stations.samples.copy())
        rows["cg"].append(core.truth_samples.copy())
        rows["t"].append(fr.t)
        rows["u"].append(u.copy())
    run_in_process(core, int(round(scenario.duration_s / core.dt)), sas=sas, controller=ctrl,
                   record=rec)
    return {k: np.array(v) for k, v in rows.items()}, law, core


def minimax_attenuation(st: StationT, channels=None) -> tuple[float, np.ndarray]:
    """The largest attenuation [dB] that any N/rev swashplate command can give to *every*
    channel at once on the linear model ``z = z0 + T u``: ``max_u min_i 20 log10(|z0_i| /
    |z_i(u)|)`` (a convex problem: minimise ``s`` subject to ``|z_i(u)|^2 <= s |z0_i|^2``),
    and its command u (complex, per control). ``channels``: indices (default all).

    A bound for every controller whose steady output is the N/rev of these controls (the HHC,
    and the FS-LQR, whose steady command is an N/rev sinusoid too) on this T.
    """
    import scipy.optimize
    idx = np.arange(len(st.names)) if channels is None else np.asarray(channels)
    T, z0 = st.T[idx], st.z0[idx]
    nu = T.shape[1]
    scale = 1.0 / np.abs(z0)
    Tn, zn = T * scale[:, None], z0 * scale

    def res(v):
        u = v[:nu] + 1j * v[nu:2 * nu]
        return np.abs(zn + Tn @ u) ** 2
    u0 = -np.linalg.lstsq(Tn, zn, rcond=None)[0]
    v0 = np.concatenate([u0.real, u0.imag, [np.max(res(np.concatenate([u0.real, u0.imag])))]])
    cons = {"type": "ineq", "fun": lambda v: v[-1] - res(v)}
    sol = scipy.optimize.minimize(lambda v: v[-1], v0, constraints=[cons], method="SLSQP",
                                  options={"maxiter": 500, "ftol": 1e-12})
    v = sol.x
    worst = float(np.max(res(v)))
    return -10.0 * np.log10(worst), v[:nu] + 1j * v[nu:2 * nu]


def judged_stations(rows: dict, core, t_on: float, before_s: float = 1.0,
                    settle_s: float = 2.0, after_s: float = 1.0) -> dict:
    """``analysis.json``-style ``stations`` of a :func:`fly_station_hhc` run, judged on the
    station truth over the run's fixed windows (:func:`rsra_tools.analysis.windows.fixed_windows`)."""
    from rsra_tools.analysis.stations import StationSeries, station_levels
    from rsra_tools.analysis.windows import fixed_windows
    tr = rows["truth"]                                   # (n, M, 3 S)
    n, M, n3 = tr.shape
    dt = core.dt
    t = (np.asarray(rows["t"])[:, None] + dt / M * (np.arange(M)[None, :] + 0.5)).ravel()
    names = core.stations.names
    series = {s: StationSeries(t, {a: tr[:, :, 3 * i + j].ravel() for j, a in enumerate("xyz")})
              for i, s in enumerate(names)}
    win = fixed_windows(float(t[0]), float(t[-1]) + dt / M, t_on, core.omega,
                        before_s=before_s, settle_s=settle_s, after_s=after_s, warnings=[])
    # phase reference 0 (the levels and attenuations do not depend on it)
    return station_levels(series, win, core.n_blades * core.omega, 0.0)


def _figure(tables: dict, path) -> None:
    """Bars of the attenuation of every station axis, one group per controller."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    labels = list(tables)
    first = next(iter(tables.values()))
    chans = [f"{s}.{a}" for s in first for a in "xyz"]
    fig, ax = plt.subplots(figsize=(11, 4))
    width = 0.8 / len(labels)
    for i, lab in enumerate(labels):
        v = [tables[lab][c.split(".")[0]]["axes"][c.split(".")[1]]["attenuation_db"] or 0.0
             for c in chans]
        ax.bar(np.arange(len(chans)) + i * width, v, width, label=lab)
    ax.axhline(20.0, color="k", lw=0.8, ls="--")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(chans)) + 0.4 - width / 2)
    ax.set_xticklabels(chans, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("5/rev attenuation [dB] (truth)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    """``python -m rsra_tools.studies.station_hhc SCENARIO [--cg analysis.json] [--figure
    PNG] [--json OUT]``: identify T, print the minimax bound and the station tables of the
    pilot-seat and the multi-station HHC flown in process (6 s, on at 1 s)."""
    import argparse
    import json
    from rsra_tools.analysis.stations import station_table
    from rsra_tools.runs.scenario import load_scenario
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.studies.station_hhc")
    ap.add_argument("scenario")
    ap.add_argument("--cg", help="analysis.json of the c.g. controller's run, for the figure")
    ap.add_argument("--figure")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario)
    st = identify_station_t(sc, settle_s=1.0)
    mm, _ = minimax_attenuation(st)
    print(f"T identified ({len(st.names)} channels x {len(st.controls)} controls, cos/sin "
          f"mismatch {100 * st.mismatch:.1f} %); minimax bound on every station axis: "
          f"{mm:.1f} dB")
    tables = {}
    if a.cg:
        tables["c.g. FS-LQR"] = json.loads(open(a.cg).read())["stations"]
    weights = {"pilot-seat HHC": weights_for(st.names, {"pilot_seat": 1.0}),
               "multi-station HHC": weights_for(st.names, {
                   n: 1.0 / abs(z) ** 2 for n, z in zip(st.names, st.z0)})}
    for label, w in weights.items():
        rows, law, core = fly_station_hhc(replace(sc, duration_s=6.0), st, w, gain=0.6)
        tables[label] = judged_stations(rows, core, 1.0, before_s=1.0, settle_s=3.5)
        print(f"\n{label} ({law.updates} updates)\n")
        print("\n".join(station_table(tables[label])))
    if a.figure:
        _figure(tables, a.figure)
    if a.json:
        Path(a.json).write_text(json.dumps({"minimax_db": mm, "tables": tables}, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
