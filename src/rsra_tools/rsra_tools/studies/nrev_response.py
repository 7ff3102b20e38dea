"""N/rev swashplate-to-response transfer of any plant the simulator builds (pure: no rclpy).

A small ``amp`` cos(N Omega t) on one swashplate input (SAS on, as in every experiment), the
rest held at trim; after ``settle_s`` the exact step-mean accelerations (truth channel) and the
plant's model states are fitted with cos, sin, a constant and a ramp (the slow SAS/fuselage
drift). ``H = (a_cos - j a_sin) / amp`` per output and input: amplitude per rad of input and
phase relative to the input. The same function on the linear plant of a model file and on the
blade-element plant compares a linearisation or an identified model with the nonlinear plant
at N/rev (issue 12 acceptance).
"""
from __future__ import annotations

import numpy as np

from rsra_common.harmonic_fit import response, sample_times

__all__ = ["OUTPUTS", "INPUTS", "nrev_response", "step_response", "linear_settings",
           "blade_settings"]

#: (name, source, index): truth_mean index (u_dot..r_dot) or model-state index
OUTPUTS = (("w_dot", "accel", 2), ("q_dot", "accel", 4), ("p_dot", "accel", 3),
           ("beta_0", "state", 8), ("beta_1c", "state", 9), ("beta_1s", "state", 10))
INPUTS = (("B1s", 0), ("theta_C", 1), ("A1s", 2))


def linear_settings(overrides: dict | None = None):
    """Simulator settings of the linear plant with its airloads (vibration source) off.

    Parameters
    ----------
    overrides : dict, optional
        Simulator overrides merged on top.

    Returns
    -------
    SimulatorSettings

    Raises
    ------
    rsra_common.config.ConfigError
        An override the simulator settings refuse.
    """
    from rsra_common.config import deep_merge
    from rsra_common.paths import config_path
    from rsra_sim.settings import load_simulator_settings
    over = deep_merge({"plant": "linear", "airloads": {"flap": [], "hub_shear": []}},
                      overrides or {})
    return load_simulator_settings(config_path("simulator.yaml"), overrides=over)


def blade_settings(overrides: dict | None = None, speed_kt: float = 0.0):
    """Simulator settings of the blade-element plant, vibration source off, at ``speed_kt``.

    Parameters
    ----------
    overrides : dict, optional
        Blade-element parameter overrides, merged over the harmonic inflow off and the trim
        speed.
    speed_kt : float
        Trim airspeed [kt].

    Returns
    -------
    SimulatorSettings

    Raises
    ------
    rsra_common.config.ConfigError
        An override the simulator settings refuse.
    """
    from rsra_common.config import deep_merge
    from rsra_common.paths import config_path
    from rsra_sim.settings import load_simulator_settings
    be = deep_merge({"inflow": {"harmonic_scale": 0.0}, "trim": {"speed_kt": float(speed_kt)}},
                    overrides or {})
    return load_simulator_settings(config_path("simulator.yaml"),
                                   overrides={"plant": "blade_element",
                                              "blade_element": {"overrides": be}})


def nrev_response(model, settings, amp: float = 0.002, duration_s: float = 1.5,
                  settle_s: float = 0.5, harmonic: int | None = None, plant_factory=None,
                  inputs=INPUTS, outputs=OUTPUTS) -> np.ndarray:
    """Complex N/rev response of a plant, shape (len(outputs), len(inputs)) [unit per rad].

    Parameters
    ----------
    model : rsra_common.model.Model
        The model the simulator core is built on (the linear plant's, or the SAS's).
    settings : SimulatorSettings
        Of the plant flown (:func:`linear_settings`, :func:`blade_settings`).
    amp : float
        Input amplitude [rad].
    duration_s, settle_s : float
        Run length per input, and the start of the fitted window [s].
    harmonic : int, optional
        The harmonic N (default the number of blades).
    plant_factory : callable, optional
        ``plant_factory()``: a fresh plant per input (e.g. a blade-element plant on a trim
        computed once); default the core's own ``make_plant(model, settings)``.
    inputs : sequence of (str, int)
        ``(name, control index)`` pairs, as :data:`INPUTS`.
    outputs : sequence of (str, str, int)
        ``(name, "accel" or "state", index)``, as :data:`OUTPUTS`.

    Returns
    -------
    ndarray, complex
        ``H[i, j] = (a_cos - j a_sin) / amp``.
    """
    from rsra_sim.sas import Sas
    from rsra_sim.simulation import SimulatorCore, run_in_process
    H = np.zeros((len(outputs), len(inputs)), complex)
    for j, (_, ch) in enumerate(inputs):
        plant = plant_factory() if plant_factory is not None else None
        core = SimulatorCore(model, settings, plant=plant)
        W = (harmonic or core.n_blades) * core.omega
        ts, ys = [], []

        def ctrl(fr, ch=ch):
            u = np.zeros(4)
            u[ch] = amp * np.cos(W * fr.t)
            return u

        def record(fr, u):
            ts.append(fr.t)
            ys.append(np.concatenate([core.truth_mean, core.plant.state]))
        run_in_process(core, int(round(duration_s / core.dt)), sas=Sas(settings.sas, core.dt),
                       controller=ctrl, record=record)
        # truth_mean is the mean over [t_k, t_k + dt); the model states recorded after
        # apply(k) are at t_{k+1} (rsra_common.harmonic_fit's one time convention)
        tk = np.array(ts)
        Y = np.array(ys)
        sel = tk > settle_s
        for i, (_, src, idx) in enumerate(outputs):
            tt = sample_times(tk[sel], core.dt, "step_mean" if src == "accel" else "after_step")
            H[i, j] = response(tt, Y[sel, idx if src == "accel" else 6 + idx], W, amp)
    return H


STEP_OUTPUTS = (("w", 1), ("q", 3), ("p", 6), ("beta_0", 8), ("beta_1c", 9), ("beta_1s", 10))


def step_response(model, settings, channel: int, amp: float = 0.002, t_step: float = 0.1,
                  duration_s: float = 0.5) -> np.ndarray:
    """Model states after each step of a step on one control, SAS on.

    Parameters
    ----------
    model : rsra_common.model.Model
    settings : SimulatorSettings
    channel : int
        The control index (0..3) stepped.
    amp : float
        Step size [rad].
    t_step : float
        Step time [s].
    duration_s : float
        Run length [s].

    Returns
    -------
    ndarray, shape (K, n_states)
        The plant state after each step.
    """
    from rsra_sim.sas import Sas
    from rsra_sim.simulation import SimulatorCore, run_in_process
    core = SimulatorCore(model, settings)
    out = []

    def ctrl(fr):
        u = np.zeros(4)
        u[channel] = amp if fr.t >= t_step else 0.0
        return u
    run_in_process(core, int(round(duration_s / core.dt)), sas=Sas(settings.sas, core.dt),
                   controller=ctrl, record=lambda fr, u: out.append(core.plant.state.copy()))
    return np.array(out)


def _step_table(models, speed_kt) -> None:
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    ref, _ = load_model(config_path("rsra_hover_model.yaml"))
    bs, ls = blade_settings(speed_kt=speed_kt), linear_settings()
    print("0.002 rad step at 0.1 s, SAS on, vibration source off, 0.5 s: largest |model - "
          "plant| over [0.12, 0.5] s / largest |plant| (python -m rsra_tools.studies.nrev_response --step)")
    print("| input | state | plant peak | " + " | ".join(models) + " |")
    print("|---|---|---|" + "---|" * len(models))
    for inp, ch in INPUTS:
        yb = step_response(ref, bs, ch)
        ys = [step_response(load_model(m)[0], ls, ch) for m in models]
        for name, i in STEP_OUTPUTS:
            sl = slice(60, None)
            pk = np.abs(yb[sl, i]).max()
            errs = [np.abs(y[sl, i] - yb[sl, i]).max() / pk for y in ys]
            print(f"| {inp} | {name} | {pk:.3g} | " + " | ".join(f"{100 * e:.1f} %" for e in errs)
                  + " |")


def main(argv=None) -> int:
    """``python -m rsra_tools.studies.nrev_response [MODEL.yaml ...] [--speed-kt V]``: the N/rev
    response table of the linear plant of each model file and of the blade-element plant."""
    import argparse
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.studies.nrev_response")
    ap.add_argument("models", nargs="*", default=[str(config_path("rsra_hover_model.yaml"))])
    ap.add_argument("--speed-kt", type=float, default=0.0)
    ap.add_argument("--step", action="store_true",
                    help="compare 0.002-rad step responses of the model states instead")
    a = ap.parse_args(argv)
    if a.step:
        _step_table(a.models, a.speed_kt)
        return 0
    ref, _ = load_model(config_path("rsra_hover_model.yaml"))
    cols = [(m, nrev_response(load_model(m)[0], linear_settings())) for m in a.models]
    cols.append((f"blade-element plant ({a.speed_kt:g} kt)",
                 nrev_response(ref, blade_settings(speed_kt=a.speed_kt))))
    print("N/rev response, SAS on, vibration source off: amplitude per rad [ft/s^2, rad/s^2, "
          "rad] and phase [deg] (truth step means; python -m rsra_tools.studies.nrev_response)")
    print("| output | input | " + " | ".join(n for n, _ in cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    for i, (o, _, _) in enumerate(OUTPUTS):
        for j, (inp, _) in enumerate(INPUTS):
            print(f"| {o} | {inp} | " + " | ".join(
                f"{abs(H[i, j]):.4g} ∠{np.degrees(np.angle(H[i, j])):+.0f}°" for _, H in cols) + " |")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
