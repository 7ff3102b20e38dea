"""Compile the numba kernels into their on-disk cache once, at install (``scripts/setup.sh``).

``python -m rsra_tools.runs.warm``: a few steps of the linear-plant hover (sensors, plant,
FS-LQR kernels) and a trim and a few steps of the blade-element plant, in process, through
both loops (the compiled one of :mod:`.inproc_kernel`, with and without rows, and the Python
one the nodes' cores run). The
kernels are ``cache=True``: each process that later finds its kernel's cache loads it
(about 0.1 s) instead of compiling it (about 2 s for the linear plant's and the
controller's, 12 s for the blade-element rotor's, measured on this machine), so neither the
first run after an install nor every node of the first graph pays for the compilation.
Prints one line with the time it took.
"""
from __future__ import annotations

import sys
import time

__all__ = ["warm"]

#: (scenario, simulated seconds): every cached kernel runs in one of these.
RUNS = (("hover", 0.05), ("hover_blade_element", 0.02))


def warm() -> float:
    """Run :data:`RUNS` through both loops (compiled with and without rows, Python) in process.

    Returns
    -------
    float
        The wall time it took [s].
    """
    from .inproc import run_inproc
    from .scenario import load_scenario
    t0 = time.monotonic()
    for name, duration in RUNS:
        sc = load_scenario(name, duration_s=duration)
        for loop, record in (("auto", False), ("auto", True), ("python", False)):
            run_inproc(sc, record=record, loop=loop)
    return time.monotonic() - t0


def main() -> int:
    print(f"numba kernels compiled into their cache in {warm():.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
