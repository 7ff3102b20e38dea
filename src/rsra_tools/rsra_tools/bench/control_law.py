"""One supervised FS-LQR controller step [us] (median and p99 over n steps)."""
from __future__ import annotations

import time

import numpy as np


def bench_control_law(n: int = 20000, **settings) -> dict:
    """Time ``n`` supervised FS-LQR controller steps on random inputs at 500 Hz.

    The controller is designed from ``config/rsra_hover_model.yaml`` and switched on at 0 s.

    Parameters
    ----------
    n : int
        Steps timed.
    **settings
        ``ControllerSettings`` fields (e.g. ``mode``), besides ``switch_on_time_s``.

    Returns
    -------
    dict
        ``median_us`` and ``p99_us`` of one step [us].
    """
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from vibration_controller.controller import ControllerSettings, VibrationController
    from vibration_controller.design import design_from_file
    from vibration_controller.gains import Gains
    mf = config_path("rsra_hover_model.yaml")
    model, _ = load_model(mf)
    c = VibrationController(Gains.from_design(design_from_file(mf)), model,
                            ControllerSettings(switch_on_time_s=0.0, **settings), 0.002)
    rng = np.random.default_rng(0)
    acc, rot = rng.normal(size=6) * 1e-2, rng.normal(size=6) * 1e-3
    fus, u_prev = rng.normal(size=8) * 1e-3, np.zeros(4)
    dpsi = model.omega * 0.002
    times = np.empty(n)
    pc = time.perf_counter
    for k in range(n):
        t = k * 0.002
        psi = (k * dpsi) % (2 * np.pi)
        t0 = pc()
        c.step(t, acc, t, rot, t, fus, t, psi, u_prev)
        times[k] = pc() - t0
    return {"median_us": float(np.median(times) * 1e6), "p99_us": float(np.percentile(times, 99) * 1e6)}
