"""A stall of the real-time loop, replayed in process (rsra_tools.studies.stalls): the gap in
the commands that a 30-ms stall leaves must not cost 10 dB of 5/rev in its window.

Deterministic: the in-process hover with the real-time defaults (pipeline 1, advance_nrev)
and a scripted gap of 15 steps (30 ms at 500 Hz), as a stalled controller leaves it (its
backlog answered 4 steps a period after it resumes) and as a simulator catch-up burst that
takes in nothing leaves it (both sources, caught up at once). Measured (docs/notes/stalls.md):
before the fix the window holding the gap fell to 37-40 dB (11-15 dB lost; real time with a
30-ms SIGSTOP: 32-41 dB); the fade of the advanced command and the late command moved on in
phase keep it at 46-51 dB.
"""
import pytest

from rsra_tools.runs.scenario import load_scenario
from rsra_tools.studies.stalls import CommandGap, gap_run, window_containing

AT = 2200                  # step of the stall: 4.4 s, mid-window [2.00, 6.86) s
AXES = ("w_dot", "p_dot", "q_dot")


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("hover", clock_mode="realtime", duration_s=12.0)


@pytest.mark.parametrize("who, sources, drain", [
    ("controller", ("vibration_controller",), 4),
    ("simulator burst", ("vibration_controller", "sas"), None),
])
def test_a_30ms_gap_costs_little_of_the_window(scenario, who, sources, drain):
    res = gap_run(scenario, CommandGap(AT, 15, sources, drain))
    w = window_containing(res["run_windows"], AT * 0.002)
    got = {ax: w["headline_db"][ax] for ax in AXES}
    print(f"{who} stall of 30 ms: window {w['t0']:.2f}-{w['t1']:.2f} s, "
          + " / ".join(f"{got[ax]:.1f}" for ax in AXES) + " dB")
    # before the fix 37-40 dB; after 46-51 (the same run without a gap: 50-54)
    assert min(got.values()) >= 43.0, got


def test_the_gap_is_where_the_schedule_says():
    g = CommandGap(100, 10, drain_per_step=4)
    assert [g.newest(k) for k in (99, 100, 109, 110, 111, 112, 113, 120)] \
        == [99, -1, -1, 103, 107, 111, 113, 120]
    burst = CommandGap(100, 10, drain_per_step=None)
    assert [burst.newest(k) for k in (100, 109, 110)] == [-1, -1, 110]
