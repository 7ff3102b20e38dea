"""The FS-LQR designed for chosen fuselage stations (issue 30), in process.

The design model is :func:`.station_model.station_design_model` (the plant's linearisation
with the fuselage modes, driven by the equivalent hub load) with up to six station channels
(or combinations of them) appended as pseudo-velocity states ``s_j' = a_j - eps s_j`` (``eps`` = 0.5 1/s: 0.5 % of the filter input at 5/rev; so the
state stays detectable), named ``u, v, w, p, q, r``: the filters the existing design puts on
``u_dot .. r_dot`` then sit on those station accelerations (the model's own fuselage states
are renamed ``*_f``; nothing but the rotor and the filters is fed back, ``rotor_and_filter``).
The existing controller (``vibration_controller.controller.build_controller``: the same
discrete filters, loop-delay compensation and supervision as every FS-LQR run) is flown with
the sensed station accelerations in those six slots. ``python -m
rsra_tools.studies.station_fslqr SCENARIO`` prints the station tables.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS

__all__ = ["SLOTS", "DESIGNS", "station_fslqr_model", "fly_station_fslqr", "combos_for"]

#: The six filter slots (the design's channel names) the station channels occupy.
SLOTS = tuple(ACCEL_FIELDS)
_EPS = 0.5


def station_fslqr_model(model, modes, m_f, J, combos, weights, base_design: dict):
    """``(RotorcraftModel, design dict)`` of the station design (module docstring).

    Parameters
    ----------
    model : RotorcraftModel
        The rigid design model (F, G).
    modes : FuselageModes
        The elastic fuselage (shapes at the stations).
    m_f : float
        Fuselage mass [slug].
    J : ndarray, shape (3, 3)
        Fuselage inertia about the c.g. [slug ft^2].
    combos : ndarray, shape (c, 3 S)
        Each filter channel as a combination of the station outputs
        (``fuselage_modes.output_names`` order), at most six, in slot order. With undamped
        filters at one harmonic there can be at most as many channels as controls (three):
        more are not stabilisable (the repeated N/rev filter modes).
    weights : list of float
        Filter weight per chosen channel.
    base_design : dict
        A model file's ``design`` section (harmonic, damping, control weights).

    Returns
    -------
    model : RotorcraftModel
        States: the model's (fuselage ones renamed ``*_f``), the modal ``eta_i``,
        ``eta_i_dot``, and the six slots ``u .. r``.
    design : dict
        ``base_design`` with ``channels`` (slot -> weight) of the chosen channels.

    Raises
    ------
    ValueError
        Fewer than 1 or more than six channels in ``combos``.
    """
    from rsra_common.model import RotorcraftModel
    from .station_model import station_design_model
    A, B, C, D = station_design_model(model, modes, m_f, J)
    combos = np.atleast_2d(np.asarray(combos, float))
    n0, ns = A.shape[0], combos.shape[0]
    if not 1 <= ns <= len(SLOTS):
        raise ValueError(f"1 to {len(SLOTS)} station channels, got {ns}")
    F = np.zeros((n0 + 6, n0 + 6))
    G = np.zeros((n0 + 6, B.shape[1]))
    F[:n0, :n0] = A
    G[:n0] = B
    for j in range(6):
        F[n0 + j, n0 + j] = -_EPS
        if j < ns:
            F[n0 + j, :n0] = combos[j] @ C
            G[n0 + j] = combos[j] @ D
    k = (n0 - model.n_states) // 2
    fus = {"u", "v", "w", "p", "q", "r", "phi", "theta"}
    names = [f"{s}_f" if s in fus else s for s in model.state_names]
    names += [f"eta_{i}" for i in range(k)] + [f"eta_{i}_dot" for i in range(k)]
    names += [s.removesuffix("_dot") for s in SLOTS]
    units = list(model.state_units) + ["ft"] * k + ["ft/s"] * k + ["ft/s"] * 6
    if "phi" not in names:
        names[names.index("phi_f")] = "phi"
    if "theta" not in names:
        names[names.index("theta_f")] = "theta"
    m = RotorcraftModel(name="station_fslqr", F=F, G=G, state_names=tuple(names),
                        control_names=model.control_names, state_units=tuple(units),
                        control_units=model.control_units, n_blades=model.n_blades,
                        omega=model.omega, description="station FS-LQR design model")
    design = dict(base_design)
    design["channels"] = {SLOTS[j]: float(weights[j]) for j in range(ns)}
    return m, design


def fly_station_fslqr(scenario, combos, weights, model_path: Path, duration_s=6.0):
    """Design on :func:`station_fslqr_model` and fly it in process.

    The design model is that of ``blade_element_hover_linearised.yaml`` with the shipped
    fuselage modes and blade-element parameters.

    Parameters
    ----------
    scenario : Scenario
        The scenario flown (its controller settings; its own vibration controller is
        replaced).
    combos : array_like, shape (c, 3 S)
        The station channels (:func:`combos_for`).
    weights : list of float
        Filter weight per channel.
    model_path : Path
        Where the design model file is written.
    duration_s : float
        Run length [s].

    Returns
    -------
    rows : dict
        ``truth`` (K, 3 S) station accelerations, ``t`` (K,) [s], ``u`` (K, 4) [rad].
    core : SimulatorCore
        The core flown (for :func:`.station_hhc.judged_stations`).

    Raises
    ------
    ValueError
        As :func:`station_fslqr_model`.
    """
    from rsra_common.model import load_model
    from rsra_common.model_write import template_design, write_model
    from rsra_common.paths import config_path
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.fuselage_modes import load_fuselage_modes
    from rsra_sim.simulation import run_in_process
    from rsra_tools.runs.inproc import FUSELAGE_TO_MODEL, build_cores, scenario_sensors
    from vibration_controller.controller import build_controller
    base = config_path("blade_element_hover_linearised.yaml")
    model, _ = load_model(base)
    pr = load_blade_element_params()
    ixx, iyy, izz, ixz = pr.inertia
    J = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
    m, design = station_fslqr_model(model, load_fuselage_modes(), pr.mass_fuselage, J,
                                    combos, weights, template_design(base))
    write_model(model_path, m, design, header="station FS-LQR design model (issue 30)")
    core, sas, _ = build_cores(replace(scenario, vibration_controller=False))
    ctrl, _ = build_controller(str(model_path), scenario.controller_settings, core.dt,
                               sensors=scenario_sensors(scenario))
    acc6, rotor6, fus8 = np.zeros(6), np.zeros(6), np.zeros(8)
    cmb = np.atleast_2d(np.asarray(combos, float))
    nc = cmb.shape[0]
    rows: dict = {"truth": [], "t": [], "u": []}

    def step(fr):
        acc6[:nc] = cmb @ fr.stations
        rotor6[:3], rotor6[3:] = fr.mbc[:3], fr.mbc_rate[:3]
        fr.fuselage.take(FUSELAGE_TO_MODEL, out=fus8)
        r = ctrl.step(fr.t, acc6, fr.t, rotor6, fr.t, fus8, fr.t, fr.azimuth, core.u_prev)
        return r.u

    def rec(fr, u):
        rows["truth"].append(core.stations.samples.copy())
        rows["t"].append(fr.t)
        rows["u"].append(u.copy())
    run_in_process(core, int(round(duration_s / core.dt)), sas=sas, controller=step, record=rec)
    return {k: np.array(v) for k, v in rows.items()}, core


def combos_for(names: list, channels: list) -> np.ndarray:
    """Combination rows of the station outputs, one per channel.

    Parameters
    ----------
    names : list of str
        The station outputs (``'<station>.<axis>'``, ``fuselage_modes.output_names``).
    channels : list of dict
        Each a ``{'<station>.<axis>': coefficient}`` mapping.

    Returns
    -------
    ndarray, shape (len(channels), len(names))

    Raises
    ------
    ValueError
        A key not in ``names``.
    """
    out = np.zeros((len(channels), len(names)))
    for j, ch in enumerate(channels):
        for key, c in ch.items():
            out[j, names.index(key)] = float(c)
    return out


#: The designs compared (issue 30): the pilot seat's three axes, and three station sums.
DESIGNS = {
    "pilot-seat FS-LQR": [{"pilot_seat.x": 1.0}, {"pilot_seat.y": 1.0}, {"pilot_seat.z": 1.0}],
    "multi-station FS-LQR": [
        {f"{s}.{a}": 0.2 for s in ("pilot_seat", "copilot_seat", "cabin_floor_forward",
                                   "cabin_floor_aft", "tail_gearbox")} for a in "zxy"],
}


def main(argv=None) -> int:
    """``python -m rsra_tools.studies.station_fslqr SCENARIO [--weight W] [--json OUT]``:
    design and fly :data:`DESIGNS` in process (6 s, on at 1 s); print the station tables."""
    import argparse
    import json
    from rsra_sim.fuselage_modes import load_fuselage_modes, output_names
    from rsra_tools.analysis.stations import station_table
    from rsra_tools.runs.scenario import load_scenario
    from .station_hhc import judged_stations
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.studies.station_fslqr")
    ap.add_argument("scenario")
    ap.add_argument("--weight", type=float, default=1.4e-4)
    ap.add_argument("--json")
    ap.add_argument("--model-dir", default="/tmp")
    a = ap.parse_args(argv)
    names = output_names(load_fuselage_modes())
    sc = load_scenario(a.scenario)
    tables = {}
    for label, chans in DESIGNS.items():
        cmb = combos_for(names, chans)
        path = Path(a.model_dir) / f"station_fslqr_{label.split()[0]}.yaml"
        rows, core = fly_station_fslqr(sc, cmb, [a.weight] * len(chans), path)
        tables[label] = judged_stations(rows, core, 1.0, before_s=1.0, settle_s=3.5)
        umax = np.degrees(np.abs(rows["u"]).max(axis=0))
        print(f"\n{label} (filter weight {a.weight:g}; max |u| {np.round(umax, 3).tolist()} deg)\n")
        print("\n".join(station_table(tables[label])))
    if a.json:
        Path(a.json).write_text(json.dumps(tables, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
