"""Why a real-time tick was late: a bounded trace of the longest stalls (no rclpy).

The loop thread reads its own scheduler statistics (``/proc/thread-self/schedstat``:
nanoseconds on a CPU, nanoseconds runnable but waiting for one; about 1 µs) and page-fault
counts (``/proc/thread-self/stat``) twice a tick: when it wakes for the tick and when the
tick's work (apply, sensors, publish) is done. A tick later than ``threshold_s`` is a stall;
the interval since the previous wake splits into that tick's *work* and the *wait* (GC in
slack, the executor's callbacks, sleeping). The cause:

* ``backlog``: this tick added less than ``threshold_s`` itself (late because an earlier one
  was: the loop catches up without sleeping);
* ``preempted``: the thread was runnable but waited for a CPU (another process or thread held
  it) for most of the stall;
* ``gc``: a collection ran in the tick's slack and the thread was on a CPU;
* ``work`` / ``callbacks``: the thread itself was on a CPU for most of the interval, in the
  tick's work (numerics and publishing) or in the wait (the executor's callbacks);
* ``blocked``: neither (asleep past its deadline: a wait that returned late, a lock held by
  another thread, a page fault served from disk).

Only the ``keep`` longest stalls that started a delay are kept (backlog ticks are counted),
so memory is bounded over any run length.
"""
from __future__ import annotations

import heapq
import os
from dataclasses import dataclass

__all__ = ["Stall", "StallTrace"]

_SCHEDSTAT = "/proc/thread-self/schedstat"
_STAT = "/proc/thread-self/stat"


@dataclass(frozen=True, order=True)
class Stall:
    """One late tick.

    Ordered by ``late_s`` first (the trace keeps the longest).

    Attributes
    ----------
    late_s : float
        Lateness of the tick behind its deadline [s].
    step : int
        Step of the tick.
    added_s : float
        Lateness this tick added over the previous one's [s].
    work_s, work_cpu_s : float
        The previous tick's work since its wake, wall and on a CPU [s].
    wait_s, wait_cpu_s : float
        The wait after that work, wall and on a CPU [s].
    runqueue_s : float
        Time runnable but not running over the interval [s].
    faults : int
        Minor + major page faults over the interval.
    gc : bool
        A garbage collection ran in the tick's slack.
    apply_s, sense_s, publish_s : float
        The work's parts (wall) [s].
    threshold_hint : float
        The trace's threshold [s]: below it a tick only inherited lateness.
    """

    late_s: float
    step: int
    added_s: float
    work_s: float
    work_cpu_s: float
    wait_s: float
    wait_cpu_s: float
    runqueue_s: float
    faults: int
    gc: bool
    apply_s: float = 0.0            # the work's parts (wall): apply, sensors, publish
    sense_s: float = 0.0
    publish_s: float = 0.0
    threshold_hint: float = 0.010   # the trace's threshold: below it a tick only inherited

    @property
    def cause(self) -> str:
        """Cause (module docstring): backlog, preempted, gc, work, callbacks or blocked."""
        interval = self.work_s + self.wait_s
        if self.added_s < self.threshold_hint:
            return "backlog"
        if self.runqueue_s >= 0.5 * self.added_s:
            return "preempted"
        if self.work_cpu_s + self.wait_cpu_s >= 0.5 * interval:
            if self.gc:
                return "gc"
            return "work" if self.work_cpu_s >= self.wait_cpu_s else "callbacks"
        return "blocked"

    def describe(self) -> str:
        """One line for the log: lateness, cause, work and wait times, run queue, faults, parts.

        Returns
        -------
        str
        """
        ms = 1e3
        return (f"step {self.step}: {ms * self.late_s:.1f} ms late (+{ms * self.added_s:.1f}), "
                f"{self.cause} (work {ms * self.work_s:.1f} ms wall / {ms * self.work_cpu_s:.1f} "
                f"on CPU, wait {ms * self.wait_s:.1f} / {ms * self.wait_cpu_s:.1f}, waiting for "
                f"a CPU {ms * self.runqueue_s:.1f} ms, {self.faults} page faults; work parts: "
                f"apply {ms * self.apply_s:.1f}, sensors {ms * self.sense_s:.1f}, publish "
                f"{ms * self.publish_s:.1f} ms"
                f"{', gc pass' if self.gc else ''})")


class StallTrace:
    """Trace of the ``keep`` longest ticks later than ``threshold_s``.

    Call :meth:`start` from the loop's thread (the statistics are per thread), then
    :meth:`work_done` and :meth:`tick` once per tick. Without ``/proc`` (not Linux) the
    statistics read as zero: stalls are counted, their causes read as ``backlog`` or
    ``blocked``.

    Parameters
    ----------
    threshold_s : float
        A tick later than this is a stall [s], > 0.
    keep : int
        Stalls kept (the longest that started a delay).

    Raises
    ------
    ValueError
        If ``threshold_s`` is not > 0.

    Attributes
    ----------
    count : int
        Stalls seen (backlog ticks included).
    by_cause : dict of str to int
        Stalls per cause.
    """

    def __init__(self, threshold_s: float = 0.010, keep: int = 20):
        if not threshold_s > 0:
            raise ValueError(f"threshold_s must be > 0, got {threshold_s!r}")
        self.threshold_s = float(threshold_s)
        self.keep = int(keep)
        self.count = 0
        self.by_cause: dict[str, int] = {}
        self._heap: list[Stall] = []
        self._fd: int | None = None
        self._fd_stat: int | None = None
        self._prev = (0, 0, 0)          # at the previous wake: on CPU, runqueue [ns], faults
        self._mid = (0, 0, 0)           # when the previous tick's work was done
        self._t_prev = 0.0
        self._t_mid = 0.0
        self._late_prev = 0.0
        self._parts: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def start(self, now_s: float) -> None:
        """Open this thread's ``/proc`` statistics and take the first reading.

        Parameters
        ----------
        now_s : float
            The loop's clock now [s, perf_counter].
        """
        try:
            self._fd = os.open(_SCHEDSTAT, os.O_RDONLY)
            self._fd_stat = os.open(_STAT, os.O_RDONLY)
        except OSError:
            self.close()
        self._prev = self._mid = self._read()
        self._t_prev = self._t_mid = now_s

    def close(self) -> None:
        """Close the ``/proc`` files (idempotent)."""
        for fd in (self._fd, self._fd_stat):
            if fd is not None:
                os.close(fd)
        self._fd = self._fd_stat = None

    def _read(self) -> tuple[int, int, int]:
        if self._fd is None or self._fd_stat is None:
            return 0, 0, 0
        f = os.pread(self._fd, 64, 0).split()
        st = os.pread(self._fd_stat, 512, 0).rsplit(b")", 1)[1].split()
        return int(f[0]), int(f[1]), int(st[7]) + int(st[9])     # minflt + majflt

    def work_done(self, now_s: float,
                  parts_s: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Mark the end of the tick's work.

        Parameters
        ----------
        now_s : float
            When the work ended [s, perf_counter].
        parts_s : tuple of 3 float
            Its wall times: apply, sensors, publish [s].
        """
        self._mid = self._read()
        self._t_mid = now_s
        self._parts = parts_s

    def tick(self, now_s: float, late_s: float, step: int, gc_ran: bool) -> None:
        """Record the tick at ``now_s``; a stall if ``late_s > threshold_s``.

        Parameters
        ----------
        now_s : float
            The tick's wake [s, perf_counter].
        late_s : float
            Its lateness after its deadline [s].
        step : int
            Its step.
        gc_ran : bool
            A garbage collection ran since the previous tick.
        """
        cur = self._read()
        if late_s > self.threshold_s:
            p, m = self._prev, self._mid
            st = Stall(late_s, step, late_s - max(self._late_prev, 0.0),
                       self._t_mid - self._t_prev, 1e-9 * (m[0] - p[0]),
                       now_s - self._t_mid, 1e-9 * (cur[0] - m[0]), 1e-9 * (cur[1] - p[1]),
                       cur[2] - p[2], gc_ran, *self._parts, self.threshold_s)
            self.count += 1
            self.by_cause[st.cause] = self.by_cause.get(st.cause, 0) + 1
            if st.cause == "backlog":
                pass                # counted; the kept ones are the stalls that started a delay
            elif len(self._heap) < self.keep:
                heapq.heappush(self._heap, st)
            else:
                heapq.heappushpop(self._heap, st)
        self._prev = self._mid = cur
        self._t_prev = self._t_mid = now_s
        self._late_prev = late_s

    def longest(self) -> list[Stall]:
        """The kept stalls, longest first.

        Returns
        -------
        list of Stall
        """
        return sorted(self._heap, reverse=True)

    def summary(self, show: int = 5) -> str:
        """One line: the stall count by cause and the ``show`` longest.

        Parameters
        ----------
        show : int
            Stalls described.

        Returns
        -------
        str
        """
        if not self.count:
            return f"no stall over {1e3 * self.threshold_s:g} ms"
        causes = ", ".join(f"{c} {n}" for c, n in sorted(self.by_cause.items()))
        worst = "; ".join(s.describe() for s in self.longest()[:show])
        return (f"{self.count} stalls over {1e3 * self.threshold_s:g} ms ({causes}); "
                f"longest: {worst}")
