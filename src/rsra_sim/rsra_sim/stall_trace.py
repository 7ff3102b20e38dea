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
    """One late tick. Times in seconds since the previous tick's wake: ``work_s`` / ``work_cpu_s``
    the previous tick's work (wall / on a CPU), ``wait_s`` / ``wait_cpu_s`` the wait after it,
    ``runqueue_s`` the time runnable but not running, ``faults`` the minor + major page faults."""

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
        ms = 1e3
        return (f"step {self.step}: {ms * self.late_s:.1f} ms late (+{ms * self.added_s:.1f}), "
                f"{self.cause} (work {ms * self.work_s:.1f} ms wall / {ms * self.work_cpu_s:.1f} "
                f"on CPU, wait {ms * self.wait_s:.1f} / {ms * self.wait_cpu_s:.1f}, waiting for "
                f"a CPU {ms * self.runqueue_s:.1f} ms, {self.faults} page faults; work parts: "
                f"apply {ms * self.apply_s:.1f}, sensors {ms * self.sense_s:.1f}, publish "
                f"{ms * self.publish_s:.1f} ms"
                f"{', gc pass' if self.gc else ''})")


class StallTrace:
    """Trace of the ``keep`` longest ticks later than ``threshold_s`` [s].

    Call :meth:`start` from the loop's thread (the statistics are per thread), then
    :meth:`tick` once per tick. Without ``/proc`` (not Linux) it counts stalls only.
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
        try:
            self._fd = os.open(_SCHEDSTAT, os.O_RDONLY)
            self._fd_stat = os.open(_STAT, os.O_RDONLY)
        except OSError:
            self.close()
        self._prev = self._mid = self._read()
        self._t_prev = self._t_mid = now_s

    def close(self) -> None:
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
        """The tick's work ended at ``now_s`` [s, perf_counter]; ``parts_s`` its wall times
        (apply, sensors, publish) [s]."""
        self._mid = self._read()
        self._t_mid = now_s
        self._parts = parts_s

    def tick(self, now_s: float, late_s: float, step: int, gc_ran: bool) -> None:
        """The tick at ``now_s`` [s, perf_counter] was ``late_s`` [s] after its deadline."""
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
        """The kept stalls, longest first."""
        return sorted(self._heap, reverse=True)

    def summary(self, show: int = 5) -> str:
        if not self.count:
            return f"no stall over {1e3 * self.threshold_s:g} ms"
        causes = ", ".join(f"{c} {n}" for c, n in sorted(self.by_cause.items()))
        worst = "; ".join(s.describe() for s in self.longest()[:show])
        return (f"{self.count} stalls over {1e3 * self.threshold_s:g} ms ({causes}); "
                f"longest: {worst}")
