"""The station design model (rsra_tools.studies.station_model): its state-space assembly
against the composition of independent pieces at 5/rev: the model's own frequency response
``(i w I - F)^-1 G`` for the c.g. accelerations, the equivalent hub load built here by
hand (``F = m a``, ``M_hub = J omega_dot - r_hub x F``, ``np.cross``), and the modal
model's direct frequency-domain solve (``fuselage_modes.harmonic_response``).
"""
import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS
from rsra_common.model import load_model
from rsra_common.paths import config_path
from rsra_sim.fuselage_modes import harmonic_response, load_fuselage_modes


def test_design_model_equals_composed_frequency_response():
    """Station T of the assembled model = the composition, to 1e-9 relative.

    Mutation: the hub moment transfer with ``+ r_hub x F`` (``L[3:6, 0:3] = rx @ ...``)
    fails."""
    from rsra_tools.studies.station_model import model_station_t, station_design_model
    model, _ = load_model(config_path("blade_element_hover_linearised.yaml"))
    modes = load_fuselage_modes()
    m_f = 590.5
    J = np.array([[13940.0, 0.0, -1500.0], [0.0, 40000.0, 0.0], [-1500.0, 0.0, 35000.0]])
    A, B, C, D = station_design_model(model, modes, m_f, J)
    w = model.n_blades * model.omega
    T = model_station_t(A, B, C, D, w, (0, 1, 2))
    rows = [model.accel_row(c) for c in ACCEL_FIELDS]
    r = np.asarray(modes.hub_location)
    for j in range(3):
        x = np.linalg.solve(1j * w * np.eye(model.n_states) - model.F, model.G[:, j])
        a = model.F[rows] @ x + model.G[rows, j]
        F = m_f * a[:3]
        M = J @ a[3:] - np.cross(r, F)
        u = np.concatenate([a, F, M, np.zeros(3)])
        ref = harmonic_response(modes, w, u)
        assert np.max(np.abs(T[:, j] - ref)) < 1e-9 * np.max(np.abs(ref))
