"""The supervisor's outage watchdog (a step-triggered controller whose triggers stopped)."""
import numpy as np
import pytest

from rsra_common.paths import config_path
from vibration_controller.settings import load_controller_settings
from vibration_controller.supervisor import Supervisor

NAMES = ("B1s", "theta_C", "A1s", "theta_TR")


def _sup():
    s = load_controller_settings(config_path("controller.yaml"), NAMES,
                                 overrides={"switch_on_time_s": 0.0, "fade_time_s": 0.02})
    return Supervisor(NAMES, s, period_s=0.002), s


def _step(sup, t, raw=0.01):
    sup.watch(t, True, {"accel": t, "rotor": t})
    active = sup.switched_on(t)
    sup.u_raw[:] = raw
    sup.finish(active)
    return sup.fade, sup.u.copy()


def test_an_outage_fades_the_output_out_on_that_step_and_back_in_over_the_fade_time():
    sup, s = _sup()
    t = 0.0
    for _ in range(50):                    # on and settled
        fade, _ = _step(sup, t)
        t += 0.002
    assert fade == 1.0 and sup.stale_events == 0
    u_on = sup.u.copy()
    sup.outage()
    fade, u = _step(sup, t)                # the first step after the gap: still faded out
    # the target is 0; the output moves there at its rate limit, as on any switch-off
    on = sup.out_mask > 0
    assert fade == 0.0 and np.all(np.abs(u[on]) < np.abs(u_on[on]))
    assert sup.stale_events == 1
    fades = []
    for _ in range(12):
        t += 0.002
        fades.append(_step(sup, t)[0])
    n = round(s.fade_time_s / 0.002)       # 10 steps of 0.1
    assert fades[:n] == pytest.approx([0.1 * (i + 1) for i in range(n)])
    assert fades[n:] == [1.0, 1.0]         # re-locked: the law was not reset, its output back
    sup.outage()
    sup.outage()                           # one episode, counted once
    assert sup.stale_events == 2
