"""Benchmark of the certification engine ("a certification of 1000
devices x 5 runs x 3 speeds on a 161 m section in under a minute on 2
cores").

The case: ``rpms.Certification(sensors=rpms.Sensors.paper())`` -- the
paper's half car over a 161 m (528 ft) ISO 8608 class C section (seed 0) at
30, 60 and 90 km/h, 1 cm samples, the paper's sensors (Table 2, drawn per
device), 5 repeat runs per device, uncalibrated, judged against the true
road. Timed is the core alone (``_core.Certification.run_devices`` over all
1000 devices on 2 threads: 15 000 runs, each read, measured, IRI-filtered and
IRI'd, plus 15 000 correlations with their lag search); the sections are
simulated once before the clock starts. ``extra_info`` records
``devices_per_second`` and ``runs_per_second``. A report: no bound is
asserted (timed unit tests do not hold on a busy machine).

Run from the repository root::

    pytest benches/test_bench_certify.py --benchmark-only -s
"""

from __future__ import annotations

import time

import pytest

import rpms

DEVICES = 1000
THREADS = 2


@pytest.fixture(scope="module")
def core():
    engine, _ = rpms.Certification(sensors=rpms.Sensors.paper(), devices=DEVICES).engine()
    engine.run_devices(0, 4, THREADS)  # warm the pool and its buffers
    return engine


@pytest.mark.benchmark(group="certify-161m-3speeds")
def test_certify_1000_devices_on_2_threads(benchmark, core):
    # With the benchmarks disabled (the test command's correctness pass) a
    # few devices check the engine end to end; timed, all 1000.
    devices = 20 if benchmark.disabled else DEVICES
    t0 = time.perf_counter()
    out = benchmark.pedantic(core.run_devices, args=(0, devices, THREADS), rounds=1, iterations=1)
    seconds = time.perf_counter() - t0
    assert len(out["device"]) == 3 * devices
    benchmark.extra_info["devices_per_second"] = devices / seconds
    benchmark.extra_info["runs_per_second"] = 15 * devices / seconds
    print(f"\n{devices} devices x 5 runs x 3 speeds on 161 m, {THREADS} threads: {seconds:.1f} s")
