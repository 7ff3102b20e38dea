"""Benchmark: `rsra analyze` core on a synthetic 60 s run at 500 Hz (all run topics at 500 Hz).

    PYTHONPATH=src/rsra_common:src/rsra_tools python3 tests/bench_analyze.py [BAG_DIR]

Prints the time of a plain rosbags read (AnyReader + deserialize every
message), of read_run + analyze, and their ratio (issue 6 aim: <= 2).
The bag is written once into BAG_DIR (default /tmp/rsra_bench60) and reused.
"""
import sys
import time
from pathlib import Path

from rsra_tools.analysis import analyze
from rsra_tools.bagio import plain_read, read_run
from rsra_tools.synthetic_run import write_synthetic_run

bag = Path(sys.argv[1] if len(sys.argv) > 1 else '/tmp/rsra_bench60')
if not bag.exists():
    write_synthetic_run(bag, duration=60.0, rate_hz=500.0, t_on=30.0)
t0 = time.perf_counter()
n = plain_read(bag)
t_plain = time.perf_counter() - t0
t0 = time.perf_counter()
result = analyze(read_run(bag))
t_an = time.perf_counter() - t0
print(f'{n} messages: plain rosbags read {t_plain:.2f} s, analyze {t_an:.2f} s, '
      f'ratio {t_an / t_plain:.2f}')
