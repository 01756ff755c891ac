"""Benchmark of the smoother in the study engine: the paper's study for one
speed, ``Study(draws=N, speeds_kmh=(60.0,), algorithm=MeasuringAlgorithm(
method="smoother"))`` -- the half car over 25 m of the class C road at
60 km/h, the seed's sensors, a two-pass Kalman smoother of 12 states per run
(2501 samples), with and without the standard metrics. Each records
``runs_per_second`` in ``extra_info`` (a report: no bound is asserted).

Run from the repository root::

    pytest benches/test_bench_smoother.py --benchmark-only
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import rpms
import rpms.study
from rpms.study.engine import build_batch

RUNS = 2048

bench = pytest.mark.benchmark(group="smoother-paper-25m-60kmh")


@pytest.fixture(scope="module", params=[True, False], ids=["standard-metrics", "four-metrics"])
def batch(request):
    study = rpms.study.Study(draws=RUNS, speeds_kmh=(60.0,), algorithm=rpms.MeasuringAlgorithm(method="smoother"))
    return build_batch(study, standard_metrics=request.param)


@bench
@pytest.mark.parametrize("threads", [1, 2])
def test_smoother_runs_per_second(benchmark, batch, threads):
    times: list[float] = []

    def run():
        t0 = time.perf_counter()
        out = batch.run_range(0, batch.n_runs, threads)
        times.append(time.perf_counter() - t0)
        return out

    out = benchmark.pedantic(run, rounds=3, iterations=1)
    assert np.all(np.isfinite(out["rms_error_mm"])) and np.all(out["rms_error_mm"] > 0)
    benchmark.extra_info["runs"] = RUNS
    benchmark.extra_info["threads"] = threads
    benchmark.extra_info["runs_per_second"] = RUNS / min(times)
