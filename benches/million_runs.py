"""A 10^6-run study of the paper's case: 10 speeds x 100,000 sensor-error
draws, 25 m at 1 cm each, written as Parquet chunks. Prints runs/s and the
peak resident memory.

Run: ``python benches/million_runs.py out/million [threads]``
"""

import resource
import sys
import time

from rpms.study import Study, run_study

if __name__ == "__main__":
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    study = Study(draws=100_000, speeds_kmh=tuple(float(v) for v in range(10, 101, 10)))
    t0 = time.perf_counter()
    res = run_study(study, sys.argv[1], threads=threads, progress=True, new=True)
    dt = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{len(res.runs)} runs in {dt:.1f} s = {len(res.runs) / dt:.0f} runs/s on {threads} threads; "
          f"peak RSS {peak:.0f} MiB")
