"""The real-time defaults of a scenario (pipeline + advance_nrev, the design compensating the
pipeline's step) and the command path's delay in the discrete closed loop."""
import pytest
import yaml

from rsra_tools.stability.closed_loop import closed_loop
from rsra_tools.runs.scenario import load_scenario


def test_realtime_gets_the_pipeline_and_its_compensation():
    rt = load_scenario("hover", clock_mode="realtime")
    ls = load_scenario("hover")
    a = rt.simulator_settings.actuation
    assert (a.pipeline_steps, a.missed_command) == (1, "advance_nrev")
    assert a.advance_nrev_max_steps == 25       # a stall of tens of ms rides through
    assert rt.controller_settings.loop_delay_steps == ls.controller_settings.loop_delay_steps + 1
    b = ls.simulator_settings.actuation                        # lockstep: as configured
    assert (b.pipeline_steps, b.missed_command, b.advance_nrev_max_steps) == (0, "hold", 0)
    # on top of a scenario's own compensation (accelerometer delay 2: 3.0 in the file)
    sd = load_scenario("hover_sensor_delay", clock_mode="realtime")
    assert sd.controller_settings.loop_delay_steps == \
        load_scenario("hover_sensor_delay").controller_settings.loop_delay_steps + 1


def test_a_scenario_that_sets_the_pipeline_keeps_it(tmp_path):
    p = tmp_path / "rt.yaml"
    p.write_text(yaml.safe_dump({"clock_mode": "realtime", "simulator": {"actuation": {
        "pipeline_steps": 0, "missed_command": "hold"}}}))
    sc = load_scenario(str(p))
    assert sc.simulator_settings.actuation.pipeline_steps == 0
    assert sc.simulator_settings.actuation.missed_command == "hold"
    assert sc.controller_settings.loop_delay_steps == 1.0


@pytest.mark.parametrize("latency_s, pipeline, steps", [(0.0, 0, 0), (0.0041, 0, 2),
                                                         (0.0, 1, 1), (0.001, 1, 1)])
def test_closed_loop_carries_the_command_delay(tmp_path, latency_s, pipeline, steps):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump({"simulator": {"actuation": {
        "pipeline_steps": pipeline, "link": {"latency_s": latency_s}}}}))
    cl = closed_loop(load_scenario(str(p)))
    base = closed_loop(load_scenario("hover"))
    assert cl.command_delay_steps == steps
    assert cl.eigenvalues.size == base.eigenvalues.size + 4 * steps   # u (4) held per step


def test_command_delay_is_the_same_loop_as_a_sensor_delay(tmp_path):
    """With the SAS off and filter-only feedback, the loop is accelerometer -> filters -> u:
    one step of delay on the command path and one on the accelerometer give the same loop,
    so the same non-zero closed-loop eigenvalues (the sensor delay line existed before)."""
    import numpy as np

    def loop(sim):
        p = tmp_path / f"s{len(list(tmp_path.iterdir()))}.yaml"
        p.write_text(yaml.safe_dump({"sas": False, "controller": {"mode": "filter_only"},
                                     "simulator": sim}))
        ev = closed_loop(load_scenario(str(p))).eigenvalues
        ev = ev[np.abs(ev) > 1e-9]
        return ev[np.lexsort((ev.imag, ev.real))]
    cmd = loop({"actuation": {"pipeline_steps": 1}})
    sen = loop({"sensors": {"accelerometer": {"delay_steps": 1}}})
    assert cmd.size == sen.size
    assert np.allclose(cmd, sen, atol=1e-8)


def test_node_process_gets_its_realtime_priority(tmp_path, monkeypatch):
    import os
    import sys
    from rsra_tools.runs import orchestrate
    monkeypatch.setattr(orchestrate, "find_executable", lambda pkg, exe: sys.executable)
    n = orchestrate.NodeProcess("sleeper", "none", "none",
                                ["-c", "import time; time.sleep(5)"], tmp_path, rt_priority=3)
    n.start(dict(os.environ))
    try:
        if not n.rt_note.startswith("SCHED_FIFO"):
            pytest.skip(f"no real-time priority here: {n.rt_note}")
        assert os.sched_getscheduler(n.popen.pid) == os.SCHED_FIFO
        assert os.sched_getparam(n.popen.pid).sched_priority == 3
    finally:
        n.popen.kill()
        n.popen.wait()
