"""Issue 27: the HHC's flown T (identified on the scenario's own plant) against the model's own
T (``hhc.check.reference: model``, the run's design-time check): relative difference and the
update's spectral radius on it.

    python docs/notes/margins/check_reference.py hover_blade_element hover_blade_element_robust
"""
import sys

import numpy as np

from rsra_common.interfaces import period_ns
from rsra_tools.runs.scenario import load_scenario
from rsra_tools.stability.hhc import update_radius
from rsra_tools.studies.t_matrix import nominal_t_file, run_t_file
from vibration_controller.hhc import TMatrix, model_t

for name in sys.argv[1:]:
    sc = load_scenario(name, controller_type="hhc")
    s = sc.hhc_settings
    T = TMatrix.load(nominal_t_file(sc)).T
    Tm = model_t(sc.model, s.channels, s.outputs, s.harmonic or sc.model.n_blades,
                 period_ns(sc.step_rate_hz) * 1e-9, s.check_sampling)
    print(f"{name}: run's own T as reference: {run_t_file(sc)}; ||T_model - T|| / ||T|| "
          f"{np.linalg.norm(Tm - T) / np.linalg.norm(T):.3f}; radius on the model T "
          f"{update_radius(s, T, Tm):.3f}")
