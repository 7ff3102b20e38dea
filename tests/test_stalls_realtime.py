"""A real stall in a real-time run: the simulator frozen (SIGSTOP) for 40 ms mid-run catches
up with the loop closed (slow: a real-time graph run of 5 s plus its start-up).

The fast counterpart is tests/test_stalls.py (the command gap replayed in process). Before
the catch-up took in commands, a 30-ms simulator stall left 2-3 stale command events and
~30 commands two or more steps late (the burst ran with no command, and its answers were
timed against the wall-clock schedule, so taken for 15-step-late ones).
"""
import re
import sys

import numpy as np
import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "tests" / "helpers"))

pytestmark = pytest.mark.slow


def test_a_simulator_stall_is_caught_up_with_the_loop_closed(tmp_path):
    from stall_run import run_with_stall
    out = tmp_path / "run"
    info = run_with_stall("simulator", 0.040, 3.0, 5.0, out, ("--no-analyze",))
    assert info["returncode"] == 0
    assert info["measured_stall_ms"] >= 40.0
    line = [ln for ln in (out / "logs" / "simulator.log").read_text().splitlines()
            if "simulator finished" in ln or "real-time factor" in ln][-1]
    ticks, timeouts = map(int, re.search(r"catch-up (\d+) late ticks .*?\((\d+) timed out\)",
                                         line).groups())
    stale = int(re.search(r"stale_commands=(\d+)", line).group(1))
    print(line)
    assert ticks >= 15            # the 20 ticks of the stall were caught up, one by one
    assert timeouts <= 5          # each with the answers it applies
    assert stale == 0             # the controller's command never went stale
    # commands 2+ steps late from 0.5 s before to 1.5 s after the stall (the start-up's not
    # counted): before the fix ~30 from one stall
    from rsra_tools.bag.read import read_run
    st = read_run(out / "bag").topics["/rsra/sim/status"]
    c = st.fields["command_age_2plus"]
    i0, i1 = np.searchsorted(st.t, 2.5), np.searchsorted(st.t, 4.5)
    assert int(c[i1] - c[i0]) <= 10, (int(c[i1] - c[i0]), line)
