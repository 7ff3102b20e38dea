"""A stall of the real-time loop replayed in process: the command gap it leaves (pure numpy).

In real time a stall of a node for ``n`` periods reaches the plant as a gap in the commands
(docs/notes/stalls.md):

- **the controller stalls** (the simulator on time): no vibration command for the steps of
  the stall; when it resumes it works through its backlog of sensor messages in order (its
  filters see every step), faster than real time, so the simulator first receives answers to
  old steps, then catches up;
- **the simulator stalls**: the plant is frozen with it (sim time stops), then the simulator
  catches up, running the late ticks back to back; unless it takes in commands between them,
  the steps of that burst get no new command from either source.

:class:`CommandGap` is that schedule, an ``intake`` for :func:`rsra_tools.runs.inproc.run_inproc`:
deterministic, so a gap's cost and a policy's effect are measured without waiting for a
random stall. :func:`gap_run` runs it and judges the whole-run windows.

    python -m rsra_tools.studies.stalls [--steps 5 15 50] [--at 9.3] [--duration 12]

prints, per gap length, the truth attenuation (w_dot / p_dot / q_dot, the windows' headline
figures) of the whole-run window holding the gap, for a stalled controller (its backlog
answered 4 steps a period) and a simulator burst (both sources, caught up at once), on the
hover with the real-time defaults.
"""
from __future__ import annotations

import numpy as np

__all__ = ["CommandGap", "gap_run", "window_containing", "main"]

AXES3 = ("w_dot", "p_dot", "q_dot")
#: the two stalls: stalled sources and the backlog's drain rate [steps per period]
KINDS = {"controller": (("vibration_controller",), 4),
         "simulator burst": (("vibration_controller", "sas"), None)}


class CommandGap:
    """The commands the simulator receives around a stall (an ``intake`` for run_inproc).

    Parameters
    ----------
    start : int
        First step without a new command.
    steps : int
        Steps without one (the stall's length in periods).
    sources : tuple of str
        The stalled sources (the controller: ``("vibration_controller",)``; a simulator
        catch-up burst that takes in nothing: both).
    drain_per_step : int or None
        After the gap, how many backlog steps the stalled node answers per period (None:
        it is caught up at once, the newest answer arrives first).
    """

    def __init__(self, start: int, steps: int, sources=("vibration_controller",),
                 drain_per_step: int | None = None):
        self.start, self.steps = int(start), int(steps)
        self.sources = tuple(sources)
        self.drain = drain_per_step
        self._backlog: dict = {}    # (source, k) -> command answering step k

    def newest(self, k: int) -> int:
        """The newest step the stalled node has answered by the time step k is applied.

        Parameters
        ----------
        k : int
            The step.

        Returns
        -------
        int
            ``k`` outside the gap and its drain; -1 during the gap (no command); while draining,
            the backlog step answered by then.
        """
        s, n = self.start, self.steps
        if k < s or k >= s + n + (0 if self.drain is None else n):
            return k
        if k < s + n:
            return -1
        if self.drain is None:
            return k
        return min(k, s - 1 + (k - s - n + 1) * self.drain)

    def __call__(self, k: int, cmds: dict):
        s, n = self.start, self.steps
        out, sent = {}, {}
        for src, u in cmds.items():
            if src not in self.sources or not s <= k < s + 2 * n + 2:
                out[src], sent[src] = u, k
                continue
            self._backlog[(src, k)] = np.array(u, dtype=float)
            j = self.newest(k)
            if j >= 0:
                out[src], sent[src] = self._backlog[(src, j)], j
        return out, sent


def window_containing(rw: dict, t: float) -> dict:
    """The whole-run window holding time t (of ``analyze(...)['run_windows']``).

    Parameters
    ----------
    rw : dict
        The run windows (``windows``: each with ``t0``, ``t1`` [s]).
    t : float
        Run time [s].

    Returns
    -------
    dict
        The window with ``t0 <= t < t1``.

    Raises
    ------
    ValueError
        No window holds ``t``.
    """
    for w in rw["windows"]:
        if w["t0"] <= t < w["t1"]:
            return w
    raise ValueError(f"no run window holds t = {t:g} s")


def gap_run(scenario, gap: CommandGap | None, window_s: float = 5.0) -> dict:
    """Run ``scenario`` in process with ``gap`` and analyse it with whole-run windows.

    Parameters
    ----------
    scenario : Scenario
    gap : CommandGap or None
        The command schedule (``None``: no gap).
    window_s : float
        Length of the whole-run windows [s].

    Returns
    -------
    dict
        :func:`rsra_tools.analysis.core.analyze`'s result (``run_windows`` included).

    Raises
    ------
    RuntimeError
        The run diverged.
    """
    from rsra_tools.analysis.core import analyze
    from rsra_tools.bag.memory import run_data
    from rsra_tools.runs.inproc import run_inproc
    r = run_inproc(scenario, intake=gap)
    if r.diverged:
        raise RuntimeError(r.diverged)
    return analyze(run_data(r), run_window_s=window_s)


def main(argv=None) -> int:
    """Command line: per gap length, the truth attenuation of the window holding the gap.

    Parameters
    ----------
    argv : list of str, optional
        ``--steps N ...``, ``--at T``, ``--duration S``, ``--scenario NAME`` (default
        ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status, 0.
    """
    import argparse
    from rsra_common.interfaces import period_ns
    from rsra_tools.runs.scenario import load_scenario
    ap = argparse.ArgumentParser(description="a stall's command gap replayed in process")
    ap.add_argument("--steps", type=int, nargs="+", default=[5, 10, 15, 25, 35, 50, 75, 100])
    ap.add_argument("--at", type=float, default=9.3, help="run time of the gap [s]")
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--scenario", default="hover")
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario, clock_mode="realtime", duration_s=a.duration)
    dt = period_ns(sc.step_rate_hz) * 1e-9
    at = int(round(a.at / dt))
    base = gap_run(sc, None)["run_windows"]
    w = window_containing(base, at * dt)
    print(f"window {w['t0']:.2f}-{w['t1']:.2f} s without a gap: "
          + " / ".join(f"{w['headline_db'][ax]:.1f}" for ax in AXES3) + " dB")
    print("gap [steps, ms]   " + "   ".join(f"{k:>22s}" for k in KINDS))
    for n in a.steps:
        row = []
        for sources, drain in KINDS.values():
            w = window_containing(gap_run(sc, CommandGap(at, n, sources, drain))["run_windows"],
                                  at * dt)
            row.append(" / ".join(f"{w['headline_db'][ax]:5.1f}" for ax in AXES3))
        print(f"{n:4d} {1e3 * n * dt:6.0f} ms      " + "   ".join(f"{r:>22s}" for r in row),
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
