"""The elastic fuselage coupled to the plant step (rsra_sim.elastic_fuselage, fuselage_loads,
station_sensors) against independent results.

- the step propagator for a load linear over the step against an adaptive ODE integration;
- the stepped modal model's steady 5/rev station response against the direct
  frequency-domain solve of the same model (``harmonic_response``), with the first-order
  hold's own, analytic, effect on a sampled sinusoid (``sinc^2(w dt / 2)``) taken out;
- the rigid part of a station against ``omega_dot x r`` computed here with ``np.cross``;
- the blade-element plant's hub loads at trim against the aircraft's own equilibrium
  (vertical force = fuselage weight, moments about the c.g. balance with the tail rotor);
- the station accelerometers' noise against their noise density, and the c.g. sensor stream
  unchanged by switching the stations on.
"""
import math

import numpy as np
import pytest
import scipy.integrate

from rsra_sim.accelerometer import AccelerometerSpec
from rsra_sim.elastic_fuselage import ElasticFuselage, ElasticFuselageSpec, foh_propagator
from rsra_sim.fuselage_modes import harmonic_response, load_fuselage_modes, state_space

DT = 1.0 / 500.0
M = 8
W5 = 5 * 22.0


def test_foh_propagator_against_ode():
    """x(tau) of x' = A x + B f, f linear from f0 to f1 over dt, against solve_ivp (1e-10).

    Mutation: the ramp block without its ``tau / dt`` (``ramp = Gr``) fails (rel. 3e-2)."""
    modes = load_fuselage_modes()
    A, B, _, _ = state_space(modes)
    Bf = B[:, 6:]
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=A.shape[0]) * 1e-3
    f0, f1 = rng.normal(size=9) * 500, rng.normal(size=9) * 500
    for tau in (0.25 * DT, DT):
        Phi, G0, G1 = foh_propagator(A, Bf, tau, DT)
        got = Phi @ x0 + G0 @ f0 + G1 @ f1
        sol = scipy.integrate.solve_ivp(
            lambda t, x: A @ x + Bf @ (f0 + (f1 - f0) * t / DT), (0.0, tau), x0,
            method="DOP853", rtol=1e-12, atol=1e-15)
        ref = sol.y[:, -1]
        assert np.max(np.abs(got - ref)) < 1e-10 * max(1.0, np.max(np.abs(ref))) + 1e-13


def _steady_station_amplitude(fus, u, w, n_steps):
    """Drive ``fus`` with the load Re(u e^{i w t}) sampled at the step ends; the complex
    5/rev amplitude of every station over the last whole periods (least squares)."""
    zero_t = np.zeros((M, 6))
    zero_m = np.zeros(6)
    fus.reset(np.zeros(9))
    rows, times = [], []
    for k in range(n_steps):
        t0, t1 = k * DT, (k + 1) * DT
        f0 = np.real(u * np.exp(1j * w * t0))
        f1 = np.real(u * np.exp(1j * w * t1))
        fus.step(f0, f1, zero_t, zero_m)
        rows.append(fus.samples.copy())
        times.append(t0 + (np.arange(M) + 0.5) * DT / M)
    Y = np.concatenate(rows)[-M * 500:]
    t = np.concatenate(times)[-M * 500:]
    X = np.column_stack([np.cos(w * t), -np.sin(w * t)])
    c, *_ = np.linalg.lstsq(X, Y, rcond=None)
    return c[0] + 1j * c[1]


def test_stepped_modes_against_frequency_domain_solve():
    """Steady 5/rev station accelerations of the stepped model = harmonic_response x the
    first-order hold's gain on a sampled sinusoid, sinc^2(w dt / 2) (to 2e-3 of the largest).

    The elastic part is the exact mean of q'' over each 1/M part, so the reference is the
    direct solve's part-mean too (a factor sinc(w h / 2) with h = dt / M).
    Mutations: the part mean's sign (``qd[:-1] - qd[1:]``) fails (error 2); a hub shape
    of the modes transposed in the output map (``reshape(k, -1).T``) fails; forcing held at
    f0 over the step (``f1 = f0``) fails (error 0.11, the half-step delay)."""
    modes = load_fuselage_modes()
    fus = ElasticFuselage(modes, DT, M)
    u = np.zeros(15, complex)
    u[6:15] = np.array([300, -200, 1000, 2000, -5000, 800, 0, 150, 0]) * np.exp(
        1j * np.linspace(0.0, 2.0, 9))
    got = _steady_station_amplitude(fus, u[6:], W5, 1500)
    ref = harmonic_response(modes, W5, u)
    gain = (math.sin(W5 * DT / 2) / (W5 * DT / 2)) ** 2
    h = DT / M
    gain *= math.sin(W5 * h / 2) / (W5 * h / 2)
    err = np.max(np.abs(got - gain * ref)) / np.max(np.abs(ref))
    assert err < 2e-3, err


def test_rigid_part_is_the_lever_arm():
    """With no loads a station reads a_cg + omega_dot x r (np.cross here) and no elastic part.

    Mutation: the lever arm to ``-r`` (``lever_arm_matrix(-r)``) fails."""
    modes = load_fuselage_modes()
    fus = ElasticFuselage(modes, DT, M)
    fus.reset(np.zeros(9))
    rng = np.random.default_rng(3)
    tr = rng.normal(size=(M, 6))
    fus.step(np.zeros(9), np.zeros(9), tr, tr.mean(axis=0))
    for i, r in enumerate(modes.station_location):
        ref = tr[:, :3] + np.cross(tr[:, 3:], r)
        assert np.allclose(fus.samples[:, 3 * i:3 * i + 3], ref, atol=1e-12)


def test_static_start_does_not_ring():
    """Started at rest under constant loads, the modes stay put: zero elastic acceleration.

    Mutation: starting at q = 0 (``reset`` without the static state) fails."""
    modes = load_fuselage_modes()
    fus = ElasticFuselage(modes, DT, M)
    f = np.array([100.0, -50.0, -20000.0, 300.0, 2000.0, -100.0, 0.0, 900.0, 0.0])
    fus.reset(f)
    for _ in range(50):
        fus.step(f, f, np.zeros((M, 6)), np.zeros(6))
        assert np.max(np.abs(fus.samples)) < 1e-9


@pytest.fixture(scope="module")
def blade_plant():
    from rsra_common.paths import config_path
    from rsra_common.model import load_model
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.blade_element.plant import BladeElementPlant
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    params = load_blade_element_params(model_omega=model.omega)
    return BladeElementPlant(params, model, dt=DT)


def test_blade_element_hub_loads_balance_the_trimmed_aircraft(blade_plant):
    """At trim the rotor's hub force holds the fuselage up (F_z = -m_f g cos(theta) to 3 %
    with the small drag terms) and the moments about the c.g. of the hub loads and the tail
    rotor sum to zero (to 1 % of the hub moment arm's r_hub x F).

    Mutations: the moment moved to the hub with ``+ r_hub x F`` fails; the tail-rotor
    thrust on body z instead of y fails."""
    from rsra_sim.fuselage_loads import BladeElementLoads
    p = blade_plant
    src = BladeElementLoads(p)
    f = src.initial(np.zeros(4), np.zeros(9))
    pr = p.params
    th = p.trim_result.theta
    assert abs(f[2] + pr.mass_fuselage * pr.g * math.cos(th)) < 0.03 * pr.mass_fuselage * pr.g
    r_hub = np.asarray(pr.hub)
    r_tr = np.asarray(pr.tr_position)
    m_cg = f[3:6] + np.cross(r_hub, f[0:3]) + np.cross(r_tr, f[6:9])
    scale = np.linalg.norm(np.cross(r_hub, f[0:3])) + np.linalg.norm(np.cross(r_tr, f[6:9]))
    assert np.max(np.abs(m_cg[[0, 2]])) < 0.01 * scale, (m_cg, scale)


def test_station_noise_and_own_stream():
    """Station accelerometer noise has the c.g. package's density (per-sample std
    D sqrt(rate / 2), within 5 %), and switching the stations on leaves the c.g. sensed
    stream of a seed unchanged (the stations draw from their own generator).

    Mutation: the stations drawing from the core's generator (``self.rng = core.rng``
    semantics: ``acc.update(..., core_rng)``) fails the unchanged-stream check."""
    from dataclasses import replace
    from rsra_common.paths import config_path
    from rsra_common.model import load_model
    from rsra_sim.settings import load_simulator_settings
    from rsra_sim.simulation import SimulatorCore, run_in_process
    model, _ = load_model(config_path("rsra_hover_model.yaml"))
    base = load_simulator_settings(config_path("simulator.yaml"))
    on = replace(base, elastic_fuselage=ElasticFuselageSpec(enabled=True))
    runs = {}
    for name, st in (("off", base), ("on", on)):
        core = SimulatorCore(model, st, seed=7)
        acc, stn, tru = [], [], []

        def rec(fr, u, core=core, acc=acc, stn=stn, tru=tru):
            acc.append(fr.accel.copy())
            if fr.stations is not None:
                stn.append(fr.stations.copy())
                tru.append(core.stations.mean.copy())
        run_in_process(core, 1500, record=rec)
        runs[name] = (np.array(acc), np.array(stn), np.array(tru))
    assert np.array_equal(runs["off"][0], runs["on"][0])
    _, stn, tru = runs["on"]
    spec: AccelerometerSpec = base.sensors.accelerometer
    assert spec.sampling == "mean_over_step" and spec.delay_steps == 0
    err = stn[1:] - tru[:-1]          # sensed at k + 1 = the mean over step k + noise
    want = np.asarray(spec.noise_density[:3]) * math.sqrt(0.5 * 500.0)
    got = err.reshape(len(err), -1, 3).std(axis=(0, 1))
    lsb = np.asarray(spec.quantisation[:3])
    want = np.sqrt(want ** 2 + lsb ** 2 / 12.0)
    assert np.allclose(got, want, rtol=0.05), (got, want)
