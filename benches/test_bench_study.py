"""Benchmarks of the Monte Carlo engine against a numpy twin of its pipeline.

The case: the paper's study for one speed,
``rpms.study.Study(draws=N, speeds_kmh=(60.0,))`` -- the paper's half car
driven 25 m at 60 km/h over an ISO 8608 class C road (seed 0), 1 cm samples
(2501 of them), the paper's sensors (accelerometer scale U(-2 %, 2 %), bias
U(-0.7845, 0.7845) m/s^2, white noise 0.0196133 m/s^2 per sample; laser scale
U(-3 %, 3 %)), and the default measuring algorithm (20 m Butterworth
high-pass of order 4, padlen 2000, quadratic detrend).

Timed are the Rust engine (``_core.Batch.run_range``: sensor draw, readings,
chain and metrics for every run) on 1 and 2 threads, and a plain numpy /
scipy version of the same measuring pipeline vectorised across runs as
(runs, samples) arrays. Each records ``runs_per_second`` in ``extra_info``;
``test_rust_engine_speedup_vs_numpy`` times the engine (2 threads) and numpy
side by side in one session and records their ratio, ``speedup_vs_numpy``
(a report: no bound on it is asserted).

The numpy pipeline takes the engine's drawn error terms, so both see the
same sensors. numpy cannot reproduce the engine's ChaCha noise stream, so
the agreement test switches the accelerometer noise off for both, and the
numpy timing draws its own normal noise of the same sd.

Run from the repository root (``benches/`` is not in the default
``testpaths``, so name it)::

    pytest benches/test_bench_study.py --benchmark-only      # timing table
    pytest benches/test_bench_study.py --benchmark-disable   # each once, as a correctness check
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.signal import sosfiltfilt

import rpms
import rpms.measuring.system
import rpms.study

SPEED_KMH = 60.0
ENGINE_RUNS = 4096  # runs per timed engine call
NUMPY_RUNS = 512  # runs per timed numpy call
AGREE_RUNS = 64  # runs of the noiseless agreement check
RTOL = 1e-6  # rms and max error, relative
CORR_ATOL = 1e-9  # correlation, percentage points
BLAS_SETTLE_S = 0.5  # pause after the numpy pipeline before timing the engine, s

bench = pytest.mark.benchmark(group="study-paper-25m-60kmh")


def paper_study(draws: int, *, noise: bool = True) -> rpms.study.Study:
    study = rpms.study.Study(draws=draws, speeds_kmh=(SPEED_KMH,))
    if not noise:
        acc = dataclasses.replace(study.sensors.accelerometer, noise_sd=0.0)
        study = study.replace(sensors=study.sensors.replace(accelerometer=acc))
    return study


# --- the numpy pipeline ----------------------------------------------------


@dataclass(frozen=True)
class Case:
    """The one case's truth, shared by every run."""

    specific_force: np.ndarray  # (n,) m/s^2
    laser_distance: np.ndarray  # (n,) m
    time: np.ndarray  # (n,) s
    reference: np.ndarray  # (n,) m, true road through detrend + filter
    sensors: rpms.Sensors
    algorithm: rpms.MeasuringAlgorithm


def case_of(study: rpms.study.Study) -> Case:
    """Simulates the study's single case once, as ``build_batch`` does."""
    vehicle = study.vehicles[0][1]
    road = study.roads[0].build(study.length + vehicle.wheelbase + 0.05)
    sim = rpms.simulate(vehicle, road, study.speeds_kmh[0], method=study.method, distance=study.length)
    truth = rpms.measuring.system.sensor_truth(sim, study.sensors)
    # The encoder has no error and the samples sit exactly on the 1 cm grid
    # (distance == k * 0.01 bitwise), so the chain's resampling is the
    # identity and the numpy pipeline leaves it out.
    assert study.sensors.encoder.scale_error == 0.0
    np.testing.assert_array_equal(truth.distance, np.arange(truth.distance.size) * study.algorithm.dx)
    ref = study.algorithm.reference(truth.road_under_sensor, truth.time, truth.distance)
    assert ref.elevation.shape == truth.time.shape
    return Case(truth.specific_force, truth.laser_distance, truth.time, ref.elevation, study.sensors,
                study.algorithm)


def numpy_pipeline(case: Case, drawn: np.ndarray, noise: np.ndarray | None) -> dict[str, np.ndarray]:
    """Per-run metrics of ``R`` runs with the drawn terms ``drawn`` (R, 6;
    columns ``rpms.Sensors.drawn_terms()``) and standard-normal ``noise``
    (R, n; None: noiseless), in the engine's units (mm, %)."""
    alg, sens = case.algorithm, case.sensors
    e_a, bias, sd_a, e_l = (drawn[:, i, None] for i in range(4))
    # Readings (sensors.rs `read`; no bandwidth, no quantisation here).
    acc = (1.0 + e_a) * case.specific_force + bias
    if noise is not None:
        acc = acc + sd_a * noise
    fs = sens.accelerometer.full_scale
    acc = np.clip(acc, -fs, fs)
    laser = np.clip((1.0 + e_l) * case.laser_distance, *sens.laser.range)
    # Gravity removal and double integration with the first-order hold
    # (filter.rs `double_integrate_lanes`, the same operations in the same
    # order: cumsum accumulates sequentially like the Rust loop).
    a = acc - alg.gravity
    h = np.diff(case.time)
    h_2, h2_6 = 0.5 * h, h * h / 6.0
    vel = np.zeros_like(a)
    np.cumsum(h_2 * (a[:, :-1] + a[:, 1:]), axis=1, out=vel[:, 1:])
    pos = np.zeros_like(a)
    np.cumsum(h * vel[:, :-1] + h2_6 * (2.0 * a[:, :-1] + a[:, 1:]), axis=1, out=pos[:, 1:])
    raw = pos - laser
    # Least-squares quadratic in time on the Legendre basis over [-1, 1].
    t = case.time
    tau = (t - 0.5 * (t[0] + t[-1])) / (0.5 * (t[-1] - t[0]))
    basis = np.polynomial.legendre.legvander(tau, alg.detrend_degree)  # (n, 3)
    coef, *_ = np.linalg.lstsq(basis, raw.T, rcond=None)
    flat = raw - (basis @ coef).T
    # Uniform 1 cm grid already: zero-phase high-pass with odd extension.
    pad = int(round(alg.cutoff_wavelength / alg.dx)) if alg.padlen is None else alg.padlen
    z = sosfiltfilt(alg.highpass_sos, flat, axis=1, padtype="odd", padlen=pad)
    # Metrics (batch.rs `compare_lanes`).
    ref = case.reference
    err = z - ref
    dm = z - z.mean(axis=1, keepdims=True)
    dr = ref - ref.mean()
    return {
        "rms_error_mm": 1e3 * np.sqrt(np.mean(err * err, axis=1)),
        "max_error_mm": 1e3 * np.abs(err).max(axis=1),
        "correlation_pct": 100.0 * (dm @ dr) / np.sqrt(np.sum(dm * dm, axis=1) * (dr @ dr)),
        "reference_rms_mm": np.full(len(z), 1e3 * np.sqrt(np.mean(ref * ref))),
    }


def timed(fn, times: list[float]):
    """``fn`` that appends its wall time to ``times`` (works with the
    benchmark enabled or disabled)."""

    def run(*args):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
        return out

    return run


# --- fixtures --------------------------------------------------------------


@pytest.fixture(scope="module")
def batch():
    # The four metrics the numpy twin computes: a like-for-like comparison.
    return rpms.study.build_batch(paper_study(ENGINE_RUNS), standard_metrics=False)


@pytest.fixture(scope="module")
def batch_standard():
    """As a study runs it: with the standard metrics (IRI filter and the
    certification correlation's lag search) on every run."""
    return rpms.study.build_batch(paper_study(ENGINE_RUNS))


@pytest.fixture(scope="module")
def case() -> Case:
    return case_of(paper_study(ENGINE_RUNS))


@pytest.fixture(scope="module")
def engine_numpy_runs(batch) -> dict[str, np.ndarray]:
    """The engine's output for the runs the numpy benchmark measures."""
    return batch.run_range(0, NUMPY_RUNS, 0)


# --- benchmarks ------------------------------------------------------------


def _bench_engine(benchmark, batch, threads: int) -> None:
    times: list[float] = []
    out = benchmark.pedantic(timed(batch.run_range, times), args=(0, batch.n_runs, threads), rounds=3,
                             iterations=1)
    assert batch.n_runs == ENGINE_RUNS
    np.testing.assert_array_equal(out["run"], np.arange(ENGINE_RUNS))
    assert np.all(np.isfinite(out["rms_error_mm"])) and np.all(out["rms_error_mm"] > 0)
    benchmark.extra_info["runs"] = ENGINE_RUNS
    benchmark.extra_info["threads"] = threads
    benchmark.extra_info["runs_per_second"] = ENGINE_RUNS / min(times)


@bench
def test_rust_engine_runs_per_second_1_thread(benchmark, batch):
    _bench_engine(benchmark, batch, 1)


@bench
def test_rust_engine_runs_per_second_2_threads(benchmark, batch):
    _bench_engine(benchmark, batch, 2)


@bench
def test_rust_engine_with_standard_metrics_runs_per_second_2_threads(benchmark, batch_standard):
    _bench_engine(benchmark, batch_standard, 2)


@bench
def test_standard_metrics_cost_side_by_side(benchmark):
    """The default study of the paper case (standard metrics on) and the
    same study with ``standard_metrics=False``, each built as a study
    builds it and timed round after round on 1 and 2 threads in one
    session (so both see the same machine load). Records, per thread count,
    both rates and the metrics' cost as a share of the basic chain's time
    (``metrics_share``). A report, not a check: no bound is asserted."""
    with_metrics = rpms.study.build_batch(paper_study(4 * ENGINE_RUNS))
    without = rpms.study.build_batch(paper_study(4 * ENGINE_RUNS).replace(standard_metrics=False))
    assert "certification_pct" in with_metrics.run_range(0, 16, 1)
    assert "certification_pct" not in without.run_range(0, 16, 1)
    times: dict[tuple[str, int], list[float]] = {}

    def side_by_side():
        for threads in (1, 2):
            for name, batch in (("with", with_metrics), ("without", without)):
                timed(batch.run_range, times.setdefault((name, threads), []))(0, batch.n_runs, threads)

    benchmark.pedantic(side_by_side, rounds=5, iterations=1)
    for threads in (1, 2):
        rate = {name: 4 * ENGINE_RUNS / min(times[(name, threads)]) for name in ("with", "without")}
        share = rate["without"] / rate["with"] - 1.0
        benchmark.extra_info[f"with_metrics_{threads}_threads"] = rate["with"]
        benchmark.extra_info[f"without_metrics_{threads}_threads"] = rate["without"]
        benchmark.extra_info[f"metrics_share_{threads}_threads"] = share
        print(f"\n{threads} thread(s): {rate['with']:,.0f} runs/s with the standard metrics, "
              f"{rate['without']:,.0f} without; the metrics cost {100 * share:.0f} % of the basic chain's time")


@bench
def test_numpy_pipeline_runs_per_second(benchmark, case, engine_numpy_runs):
    drawn = engine_numpy_runs["drawn"]
    n = case.time.size

    def pipeline():
        # The noise is drawn inside the timed call, as the engine draws its own.
        noise = np.random.default_rng(0).standard_normal((NUMPY_RUNS, n))
        return numpy_pipeline(case, drawn, noise)

    times: list[float] = []
    out = benchmark.pedantic(timed(pipeline, times), rounds=3, iterations=1)
    benchmark.extra_info["runs"] = NUMPY_RUNS
    benchmark.extra_info["runs_per_second"] = NUMPY_RUNS / min(times)
    # Different noise samples, same sensors: equal per-run metrics are not
    # expected, but the reference is the same and the noise-driven error
    # statistics must be alike.
    np.testing.assert_allclose(out["reference_rms_mm"], engine_numpy_runs["reference_rms_mm"], rtol=1e-12)
    for name in ("rms_error_mm", "max_error_mm"):
        ratio = np.median(out[name]) / np.median(engine_numpy_runs[name])
        assert 0.8 < ratio < 1.25, f"{name}: numpy/engine median ratio {ratio}"


@bench
def test_rust_engine_speedup_vs_numpy(benchmark, batch, case, engine_numpy_runs):
    """The engine on 2 threads and the numpy pipeline timed side by side in
    one session, round after round (so both see the same machine load), and
    their ratio of runs per second recorded as ``speedup_vs_numpy``. A
    report, not a check: no bound on the ratio is asserted."""
    drawn = engine_numpy_runs["drawn"]
    n = case.time.size
    engine_times: list[float] = []
    numpy_times: list[float] = []
    run_engine = timed(batch.run_range, engine_times)
    run_numpy = timed(lambda: numpy_pipeline(case, drawn, np.random.default_rng(0).standard_normal((NUMPY_RUNS, n))),
                      numpy_times)

    def side_by_side():
        run_numpy()
        # numpy's BLAS worker threads spin for a while after a call and would
        # take the engine's cores (measured: the engine ~35 % slower right
        # after the pipeline): let them settle first.
        time.sleep(BLAS_SETTLE_S)
        run_engine(0, batch.n_runs, 2)

    benchmark.pedantic(side_by_side, rounds=3, iterations=1)
    engine_rate, numpy_rate = ENGINE_RUNS / min(engine_times), NUMPY_RUNS / min(numpy_times)
    benchmark.extra_info["engine_threads"] = 2
    benchmark.extra_info["engine_runs_per_second"] = engine_rate
    benchmark.extra_info["numpy_runs_per_second"] = numpy_rate
    benchmark.extra_info["speedup_vs_numpy"] = engine_rate / numpy_rate
    print(f"\nengine (2 threads) {engine_rate:,.0f} runs/s, numpy {numpy_rate:,.0f} runs/s: "
          f"{engine_rate / numpy_rate:.1f}x")


def test_numpy_pipeline_agrees_with_engine():
    # Measured (64 runs): rms and max error agree to <= 1e-9 relative,
    # correlation to ~3e-12 percentage points. The integration is bitwise
    # the engine's; the detrend (lstsq here, Cholesky of the Legendre Gram
    # matrix in Rust) differs by ~1e-15 m and scipy's sosfiltfilt by
    # ~1e-14 m (its sosfilt_zi and summation order differ from the Rust
    # closed form), against rms errors down to ~8e-6 m: ~1e-9 relative.
    study = paper_study(AGREE_RUNS, noise=False)
    engine = rpms.study.build_batch(study, standard_metrics=False).run_range(0, AGREE_RUNS, 0)
    drawn = engine["drawn"]
    assert np.all(drawn[:, 2] == 0.0)  # acc_noise_sd: off
    assert np.all(engine["acc_saturated"] == 0) and np.all(engine["laser_out_of_range"] == 0)
    ours = numpy_pipeline(case_of(study), drawn, None)
    for name in ("rms_error_mm", "max_error_mm", "reference_rms_mm"):
        np.testing.assert_allclose(ours[name], engine[name], rtol=RTOL, atol=0, err_msg=name)
    np.testing.assert_allclose(ours["correlation_pct"], engine["correlation_pct"], rtol=0, atol=CORR_ATOL,
                               err_msg="correlation_pct")


@pytest.mark.benchmark(group="study-size-check")
def test_size_check_refuses_a_huge_study(benchmark):
    """How long ``check_size`` takes to refuse ``draws = 10^12`` (it looks at
    the study's sizes only; nothing is built or allocated)."""
    huge = rpms.study.Study(draws=10**12, speeds_kmh=tuple(float(v) for v in range(10, 101, 10)))

    def refuse():
        with pytest.raises(ValueError, match="^draws: needs about"):
            rpms.study.check_size(huge, "4GiB")

    benchmark.pedantic(refuse, rounds=5, iterations=1)
