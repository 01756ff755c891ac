"""A 10^6-run study of the paper's case: 10 speeds x 100,000 sensor-error
draws, 25 m at 1 cm each, written as Parquet chunks. Prints the engine's
time and runs/s, the peak resident memory, the time of the streamed
summary, and the time of the sensitivity analysis ``rpms study --sensitivity`` adds (SALib's given-data estimators on
``--sensitivity-samples`` runs per case, STUDY_SENSITIVITY_SAMPLES by
default) beside it.

Run: ``python benches/million_runs.py out/million [threads] [samples]``
"""

import resource
import sys
import time

from rpms.study import Study, run_study, sensitivity
from rpms.study.defaults import STUDY_SENSITIVITY_SAMPLES

if __name__ == "__main__":
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    samples = int(sys.argv[3]) if len(sys.argv) > 3 else STUDY_SENSITIVITY_SAMPLES
    study = Study(draws=100_000, speeds_kmh=tuple(float(v) for v in range(10, 101, 10)))
    t0 = time.perf_counter()
    res = run_study(study, sys.argv[1], threads=threads, progress=True, new=True)
    engine = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"engine       {res.done} runs in {engine:.1f} s = {res.done / engine:.0f} runs/s on {threads} threads; "
          f"peak RSS {peak:.0f} MiB")
    t0 = time.perf_counter()
    res.summary()
    summary = time.perf_counter() - t0
    t0 = time.perf_counter()
    sensitivity(res, "rms_error_mm", max_samples=samples, progress=True)
    sens = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"summary      {summary:.1f} s, streamed over the chunks case by case")
    print(f"sensitivity  {sens:.1f} s on {samples} runs per case (only those read) = {100 * sens / engine:.0f} % of the "
          f"engine time; peak RSS {peak:.0f} MiB")
