"""The station HHC (vibration_controller.station_hhc) and its minimax bound
(rsra_tools.studies.station_hhc.minimax_attenuation) against closed forms.

- On a quasi-static plant ``y(t) = Re((z0 + T u) e^{i N psi})`` the law converges to the
  weighted least-squares optimum ``u* = -(T^H W T + R)^-1 T^H W z0`` (independent here:
  ``numpy.linalg.lstsq`` on the weighted real-stacked problem).
- The minimax bound of one control on two channels has a closed form: the attenuation at
  which the two channels' disks ``|z0_i + t_i u| <= r |z0_i|`` first touch.
"""
import math

import numpy as np

from vibration_controller.station_hhc import StationHhc, StationHhcSpec, optimal_residual

N, OM, DT = 5, 22.0, 1.0 / 500.0


def _plant(seed=0, nz=6, nu=3):
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(nz, nu)) + 1j * rng.normal(size=(nz, nu))
    z0 = rng.normal(size=nz) + 1j * rng.normal(size=nz)
    return T, z0


def test_law_converges_to_weighted_least_squares():
    """After the updates the command is the weighted LS optimum (to 1e-6 relative) and the
    residual N/rev the optimum's.

    Mutations: the update with ``+ gain`` fails (diverges); W dropped from the gain
    (``TH @ T``) fails the weighted optimum."""
    T, z0 = _plant()
    w = np.array([1.0, 4.0, 0.5, 2.0, 1.0, 3.0])
    law = StationHhc(StationHhcSpec(harmonic=N, weights=tuple(w), control_weight=0.0,
                                    gain=0.7, update_revs=1, switch_on_time_s=0.0), T, DT)
    u = np.zeros(3)
    for k in range(int(40 * 2 * math.pi / OM / DT)):
        psi = (OM * k * DT) % (2 * math.pi)
        uc = law.u.copy()
        y = np.real((z0 + T @ uc) * np.exp(1j * N * psi))
        u = law.step(k * DT, psi, y)
    sw = np.sqrt(w)
    A = np.block([[(sw[:, None] * T).real, -(sw[:, None] * T).imag],
                  [(sw[:, None] * T).imag, (sw[:, None] * T).real]])
    b = -np.concatenate([(sw * z0).real, (sw * z0).imag])
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    ref = x[:3] + 1j * x[3:]
    assert np.max(np.abs(law.u - ref)) < 1e-6 * np.max(np.abs(ref))
    u_opt, _ = optimal_residual(T, z0, w, 0.0)
    assert np.allclose(u_opt, ref, rtol=1e-9, atol=1e-12)
    assert u.shape == (3,)


def test_minimax_one_control_two_channels_closed_form():
    """z_i = z0_i + t_i u, one complex u: normalised, the channels are |1 + c_i u|
    (c_i = t_i / z0_i); the best common attenuation is where the disks |u + 1/c_i| <=
    r / |c_i| first intersect: r* = |1/c_1 - 1/c_2| / (1/|c_1| + 1/|c_2|).

    Mutation: the constraint without the channel normalisation (``scale = 1``) fails."""
    from rsra_tools.studies.station_hhc import StationT, minimax_attenuation
    z0 = np.array([1.0 + 0.5j, -0.3 + 0.2j])
    t = np.array([[0.8 - 0.1j], [0.5 + 0.9j]])
    st = StationT(names=["a.x", "b.x"], controls=["B1s"], T=t, z0=z0, mismatch=0.0)
    db, _ = minimax_attenuation(st)
    c = t[:, 0] / z0
    r = abs(1 / c[0] - 1 / c[1]) / (1 / abs(c[0]) + 1 / abs(c[1]))
    assert abs(db - (-20 * math.log10(r))) < 1e-3, (db, -20 * math.log10(r))
