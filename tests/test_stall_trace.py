"""The stall trace classifies a late tick by the thread's own scheduler statistics."""
import multiprocessing as mp
import os
import time

import pytest

from rsra_sim.stall_trace import StallTrace

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/thread-self/schedstat"),
                                reason="needs Linux schedstat")


def _busy(s):
    t = time.perf_counter() + s
    while time.perf_counter() < t:
        pass


def _tick_after(trace, work):
    t0 = time.perf_counter()
    work()
    now = time.perf_counter()
    trace.tick(now, now - t0, 1, gc_ran=False)


def test_own_work_and_blocked_are_told_apart():
    tr = StallTrace(threshold_s=0.010, keep=3)
    tr.start(time.perf_counter())
    _tick_after(tr, lambda: _busy(0.03))           # on a CPU all the time
    _tick_after(tr, lambda: time.sleep(0.03))      # asleep all the time
    _tick_after(tr, lambda: _busy(0.001))          # not a stall
    tr.close()
    causes = sorted(s.cause for s in tr.longest())
    assert tr.count == 2
    assert causes == ["blocked", "own work"]
    busy = [s for s in tr.longest() if s.cause == "own work"][0]
    assert busy.on_cpu_s == pytest.approx(0.03, abs=0.01)


def _hog(seconds):
    os.sched_setaffinity(0, {0})
    _busy(seconds)


def test_a_hog_on_the_same_cpu_shows_as_preempted():
    old = os.sched_getaffinity(0)
    hogs = [mp.get_context("fork").Process(target=_hog, args=(1.0,)) for _ in range(2)]
    try:
        os.sched_setaffinity(0, {0})
        for h in hogs:
            h.start()
        time.sleep(0.1)
        tr = StallTrace(threshold_s=0.005, keep=50)
        tr.start(time.perf_counter())
        for _ in range(20):                      # short sleeps: the wake-up waits for the CPU
            t0 = time.perf_counter()
            time.sleep(0.001)
            _busy(0.002)
            now = time.perf_counter()
            tr.tick(now, now - t0 - 0.003, 1, gc_ran=False)
        tr.close()
    finally:
        os.sched_setaffinity(0, old)
        for h in hogs:
            h.join()
    assert tr.count > 0
    assert tr.by_cause.get("preempted", 0) >= 0.5 * tr.count, tr.summary()
