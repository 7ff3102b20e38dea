"""Why a real-time tick was late: a bounded trace of the longest stalls (no rclpy).

Each tick reads the loop thread's scheduler statistics (``/proc/thread-self/schedstat``:
nanoseconds on a CPU, nanoseconds runnable but waiting for one) — about 1 µs. A tick later
than ``threshold_s`` is a stall; the deltas since the previous tick tell its cause:

* ``preempted``: the thread was runnable but waited for a CPU (another process or thread
  held it: on 2 cores, the peers, the recorder's writer, DDS threads) for most of the stall;
* ``own work``: the thread itself was on a CPU for most of the interval (Python, numerics,
  publishing, or ``gc`` when a collection ran in that tick);
* ``blocked``: neither (the thread slept past its deadline: a wait that returned late, a
  lock held by a DDS thread, a page fault served from disk).

Only the ``keep`` longest stalls are kept, so memory is bounded over any run length.
"""
from __future__ import annotations

import heapq
import os
from dataclasses import dataclass

__all__ = ["Stall", "StallTrace"]

_SCHEDSTAT = "/proc/thread-self/schedstat"


@dataclass(frozen=True, order=True)
class Stall:
    """One late tick. Times in seconds; ``interval_s`` is the wall time since the last tick."""

    late_s: float
    step: int
    interval_s: float
    on_cpu_s: float
    runqueue_s: float
    gc: bool

    @property
    def cause(self) -> str:
        if self.runqueue_s >= 0.5 * self.late_s:
            return "preempted"
        if self.on_cpu_s >= 0.5 * self.interval_s:
            return "gc" if self.gc else "own work"
        return "blocked"

    def describe(self) -> str:
        return (f"step {self.step}: {1e3 * self.late_s:.1f} ms late, {self.cause} "
                f"(on CPU {1e3 * self.on_cpu_s:.1f} ms, waiting for a CPU "
                f"{1e3 * self.runqueue_s:.1f} ms of {1e3 * self.interval_s:.1f} ms"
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
        self._prev = (0, 0)
        self._t_prev = 0.0

    def start(self, now_s: float) -> None:
        try:
            self._fd = os.open(_SCHEDSTAT, os.O_RDONLY)
        except OSError:
            self._fd = None
        self._prev = self._read()
        self._t_prev = now_s

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def _read(self) -> tuple[int, int]:
        if self._fd is None:
            return 0, 0
        f = os.pread(self._fd, 64, 0).split()
        return int(f[0]), int(f[1])

    def tick(self, now_s: float, late_s: float, step: int, gc_ran: bool) -> None:
        """The tick at ``now_s`` [s, perf_counter] was ``late_s`` [s] after its deadline."""
        cur = self._read()
        if late_s > self.threshold_s:
            st = Stall(late_s, step, now_s - self._t_prev, 1e-9 * (cur[0] - self._prev[0]),
                       1e-9 * (cur[1] - self._prev[1]), gc_ran)
            self.count += 1
            self.by_cause[st.cause] = self.by_cause.get(st.cause, 0) + 1
            if len(self._heap) < self.keep:
                heapq.heappush(self._heap, st)
            else:
                heapq.heappushpop(self._heap, st)
        self._prev = cur
        self._t_prev = now_s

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
