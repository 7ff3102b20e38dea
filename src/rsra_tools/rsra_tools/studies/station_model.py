"""A linear design model with the fuselage modes: the plant's linearisation (a model file's
F, G) with the modal states of :mod:`rsra_sim.fuselage_modes` appended, driven by the
equivalent hub load of :mod:`rsra_sim.fuselage_loads` (``F = m_f a_cg``, ``M = J_f omega_dot``
moved to the hub), with the station accelerations as outputs. The model an FS-LQR for
stations would be designed on (issue 30); here it gives the swashplate -> station T at N/rev,
checked against the T identified on the blade-element plant (:mod:`.station_hhc`).

``python -m rsra_tools.studies.station_model`` prints that comparison for hover.
"""
from __future__ import annotations

import numpy as np

__all__ = ["station_design_model", "model_station_t"]


def station_design_model(model, modes, m_f: float, J: np.ndarray):
    """The linear design model with the fuselage modes and the station outputs.

    States ``[x (n); q (k); q' (k)]``, inputs the model's controls, outputs every station's x,
    y, z acceleration [ft/s^2] (``fuselage_modes.output_names`` order).

    Parameters
    ----------
    model : RotorcraftModel
    modes : FuselageModes
    m_f : float
        Fuselage mass [slug].
    J : ndarray (3, 3)
        Fuselage inertia about the c.g. [slug ft^2].

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (n + 2k, n + 2k), (n + 2k, m), (3 S, n + 2k), (3 S, m).
    """
    from rsra_common.interfaces import ACCEL_FIELDS
    from rsra_sim.fuselage_modes import state_space
    Am, Bm, Cm, Dm = state_space(modes)            # inputs [a_cg (6), f (9)]
    n = model.n_states
    rows = [model.accel_row(c) for c in ACCEL_FIELDS]
    Fa, Ga = model.F[rows], model.G[rows]          # a_cg = Fa x + Ga u
    r = np.asarray(modes.hub_location, float)
    rx = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    L = np.zeros((9, 6))                            # f = L a_cg (equivalent hub load)
    L[0:3, 0:3] = m_f * np.eye(3)
    L[3:6, 3:6] = J
    L[3:6, 0:3] = -rx @ (m_f * np.eye(3))           # M_hub = J omega_dot - r_hub x F
    Bf = Bm[:, 6:] @ L                              # modal forcing per a_cg
    k2 = Am.shape[0]
    A = np.zeros((n + k2, n + k2))
    A[:n, :n] = model.F
    A[n:, :n] = Bf @ Fa
    A[n:, n:] = Am
    B = np.vstack([model.G, Bf @ Ga])
    Dl = Dm[:, :6] + Dm[:, 6:] @ L                  # station rows per a_cg
    C = np.hstack([Dl @ Fa, Cm])
    D = Dl @ Ga
    return A, B, C, D


def model_station_t(A, B, C, D, omega_h: float, controls) -> np.ndarray:
    """The station T at ``omega_h``: ``C (i w I - A)^-1 B + D`` on the chosen controls.

    Parameters
    ----------
    A, B, C, D : ndarray
        A model of :func:`station_design_model`.
    omega_h : float
        Frequency [rad/s].
    controls : sequence of int
        Control (column) indices.

    Returns
    -------
    ndarray, complex, shape (outputs, len(controls))

    Raises
    ------
    numpy.linalg.LinAlgError
        ``i omega_h I - A`` singular.
    """
    B = B[:, list(controls)]
    X = np.linalg.solve(1j * omega_h * np.eye(A.shape[0]) - A, B)
    return C @ X + D[:, list(controls)]


def main() -> int:
    """Hover: the design model's T against the T identified on the blade-element plant."""
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_sim.fuselage_modes import load_fuselage_modes
    from rsra_tools.runs.scenario import load_scenario
    from .station_hhc import identify_station_t
    sc = load_scenario("hover_flexible")
    model, _ = load_model(config_path("blade_element_hover_linearised.yaml"))
    pr = load_blade_element_params()
    ixx, iyy, izz, ixz = pr.inertia
    J = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
    A, B, C, D = station_design_model(model, load_fuselage_modes(), pr.mass_fuselage, J)
    w = model.n_blades * model.omega
    Tm = model_station_t(A, B, C, D, w, (0, 1, 2))
    st = identify_station_t(sc, settle_s=1.0)
    # the sampled loop between them: the held command (half a step) and the accelerometer's
    # mean over the step (half a step): one step of delay at N/rev
    dt = 1.0 / sc.step_rate_hz
    delay = np.exp(-1j * w * dt) * (np.sin(w * dt / 2) / (w * dt / 2)) ** 2
    print("| station.axis | |T| model (B1s, theta_C, A1s) | |T| identified | "
          "max |T_m - T_i| / max |T_i| | same, T_m with the step's delay |")
    print("|---|---|---|---:|---:|")
    for i, name in enumerate(st.names):
        tm, ti = Tm[i], st.T[i]
        err = np.max(np.abs(tm - ti)) / np.max(np.abs(ti))
        err_d = np.max(np.abs(tm * delay - ti)) / np.max(np.abs(ti))
        print(f"| {name} | {np.round(np.abs(tm), 1).tolist()} | "
              f"{np.round(np.abs(ti), 1).tolist()} | {err:.2f} | {err_d:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
