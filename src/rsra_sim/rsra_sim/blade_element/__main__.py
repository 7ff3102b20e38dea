"""``python -m rsra_sim.blade_element trim [--speed-kt V ...] [--file F]``: print the trim
table (controls, attitudes, power, residual per equation) of the blade-element plant.

``python -m rsra_sim.blade_element frf``: the N/rev response (SAS on, vibration source off)
of w_dot, q_dot, p_dot and of beta_1c, beta_1s to each swashplate input, for the linear
design model and the blade-element plant side by side (amplitude per rad, phase)."""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def main(argv=None) -> int:
    """The ``trim``, ``frf`` and ``cost`` commands (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        Command line without the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0; 1 if a trim failed (the other speeds still run); 2 if the parameters are refused
        (``trim``).

    Raises
    ------
    SystemExit
        From argparse, on a bad command line or ``--help``.
    """
    from rsra_common.config import ConfigError
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from .params import load_blade_element_params
    from .trim import TrimError, trim
    ap = argparse.ArgumentParser(prog="python -m rsra_sim.blade_element")
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("trim", help="trim level flight and print the table")
    t.add_argument("--speed-kt", type=float, nargs="+", default=[0.0])
    t.add_argument("--file", default="", help="blade-element YAML (default: the shipped one)")
    t.add_argument("--overrides", default="", help="YAML mapping merged into that file")
    f = sub.add_parser("frf", help="N/rev swashplate responses, linear model vs blade element")
    f.add_argument("--overrides", default="", help="YAML mapping merged into blade_element.yaml")
    c = sub.add_parser("cost", help="CPU per simulated second of the plant and per derivative")
    c.add_argument("--overrides", default="", help="YAML mapping merged into blade_element.yaml "
                   "(e.g. '{elastic: {flap_modes: 2, lag_modes: 1, damping_ratio: 0.01}}')")
    c.add_argument("--steps", type=int, default=500, help="plant steps per repetition")
    a = ap.parse_args(argv)
    if a.cmd == "frf":
        return _frf(a)
    if a.cmd == "cost":
        return _cost(a)
    try:
        model, _ = load_model(config_path("rsra_hover_model.yaml"))
        import yaml
        over = yaml.safe_load(a.overrides) if getattr(a, "overrides", "").strip() else None
        p = load_blade_element_params(a.file or None, model_omega=model.omega, overrides=over)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"rotor: N {p.n_blades}, R {p.radius:g} ft, Omega {p.omega:g} rad/s, e/R "
          f"{p.hinge_offset:.4f} (nu_beta {p.nu_beta:g}), I_beta {p.I_beta:.0f} slug ft^2, blade "
          f"{p.m_blade * p.g:.0f} lb, solidity {p.solidity:.4f}, W {p.weight:g} lb")
    code = 0
    prev = None
    for v in a.speed_kt:
        t0 = time.perf_counter()
        try:
            tr = trim(p, v, initial=prev)   # each speed starts from the previous trim
        except TrimError as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = 1
            continue
        prev = tr
        print(tr.table() + f"\n  ({time.perf_counter() - t0:.1f} s)")
    return code


#: (name, source, index): truth step-mean acceleration index, or plant model-state index
FRF_OUTPUTS = (("w_dot", "accel", 2), ("q_dot", "accel", 4), ("p_dot", "accel", 3),
               ("beta_1c", "state", 9), ("beta_1s", "state", 10))
FRF_INPUTS = (("B1s", 0), ("theta_C", 1), ("A1s", 2))


def frf_response(model, s, amp: float = 0.002, outs=FRF_OUTPUTS, ins=FRF_INPUTS):
    """Complex N/rev response (len(outs), len(ins)) [unit per rad]: ``amp cos(N Omega t)`` per
    input, SAS on, fitted after 0.5 s with rsra_common.harmonic_fit's one time convention
    (truth step means at t_k + dt/2, states after the step at t_k + dt).

    Parameters
    ----------
    model : RotorcraftModel
        Sets N Omega and builds each :class:`SimulatorCore`.
    s : SimulatorSettings
        The run's settings (1.5 s simulated per input).
    amp : float
        Input amplitude [rad].
    outs : sequence of (name, "accel" or "state", index)
        Outputs: truth step-mean acceleration index or plant model-state index.
    ins : sequence of (name, control index)
        Inputs, one run each.

    Returns
    -------
    ndarray (len(outs), len(ins)), complex
        Response per rad of input.

    Raises
    ------
    Diverged
        If a run leaves the guard bounds.
    """
    import numpy as np
    from rsra_common.harmonic_fit import response, sample_times
    from rsra_sim.sas import Sas
    from rsra_sim.simulation import SimulatorCore, run_in_process
    W = model.n_blades * model.omega
    H = np.zeros((len(outs), len(ins)), complex)
    for j, (_, ch) in enumerate(ins):
        core = SimulatorCore(model, s)
        rec_t, rec = [], []

        def ctrl(fr, ch=ch):
            u = np.zeros(4)
            u[ch] = amp * np.cos(W * fr.t)
            return u

        def record(fr, u):
            rec_t.append(fr.t)
            rec.append(np.concatenate([core.truth_mean, core.plant.state]))
        run_in_process(core, int(round(1.5 / core.dt)), sas=Sas(s.sas, core.dt),
                       controller=ctrl, record=record)
        t, X = np.array(rec_t), np.array(rec)
        sel = t > 0.5
        for i, (_, kind, idx) in enumerate(outs):
            tt = sample_times(t[sel], core.dt, "step_mean" if kind == "accel" else "after_step")
            H[i, j] = response(tt, X[sel, idx if kind == "accel" else 6 + idx], W, amp)
    return H


def _frf(a) -> int:
    import numpy as np
    import yaml
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from rsra_sim.settings import load_simulator_settings
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    W = model.n_blades * model.omega
    extra = yaml.safe_load(a.overrides) if a.overrides.strip() else {}
    outs = FRF_OUTPUTS
    ins = FRF_INPUTS
    print(f"{model.n_blades}/rev response ({W / 2 / np.pi:.2f} Hz), SAS on, vibration source "
          f"off; amplitude per rad of input [ft/s^2, rad/s^2, rad] and phase [deg]")
    for plant in ("linear", "blade_element"):
        over: dict[str, object] = {"plant": plant}
        if plant == "linear":
            over["airloads"] = {"flap": [], "hub_shear": []}
        else:
            over["blade_element"] = {"overrides": {"inflow": {"harmonic_scale": 0.0}, **extra}}
        s = load_simulator_settings(config_path("simulator.yaml"), overrides=over)
        H = frf_response(model, s)
        print(f"\n{plant}:")
        print("  " + " " * 9 + "".join(f"{n:>22}" for n, _ in ins))
        for i, (n, _, _) in enumerate(outs):
            print(f"  {n:9}" + "".join(f"{abs(H[i, j]):12.4g} {np.degrees(np.angle(H[i, j])):+7.1f}°"
                                       for j in range(len(ins))))
    return 0


def _cost(a) -> int:
    """Trim, then time (process CPU, min of 3 repetitions) ``--steps`` plant steps from the
    trim with zero increments and 5000 derivative calls on the trim state."""
    import yaml

    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from . import kernel as K
    from .params import load_blade_element_params
    from .plant import BladeElementPlant
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    over = yaml.safe_load(a.overrides) if a.overrides.strip() else None
    p = load_blade_element_params(model_omega=model.omega, overrides=over)
    pl = BladeElementPlant(p, model)
    u = np.zeros(4)
    for _ in range(50):
        pl.step(u)
    def steps():
        for _ in range(a.steps):
            pl.step(u)
    step = min(_cpu(steps) for _ in range(3))
    y = pl.full_state.copy()
    dy, aux, W = np.zeros(y.size), np.zeros(K.NAUX), np.zeros(K.scratch_size_of(p))
    uc, bdd, f = pl.u_trim.copy(), np.zeros(1), pl._kern.derivative

    def calls():
        for _ in range(5000):
            f(0.0, y, uc, pl.P, pl.seg, pl.harm, bdd, dy, aux, W)
    der = min(_cpu(calls) for _ in range(3)) / 5000
    print(f"elastic modes {pl.n_elastic} (flap {p.elastic_flap_modes}, lag "
          f"{p.elastic_lag_modes}), state {y.size}: {step / (a.steps * pl.dt):.4f} s CPU per "
          f"simulated second, derivative {der * 1e6:.1f} us per call")
    return 0


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


if __name__ == "__main__":
    sys.exit(main())
