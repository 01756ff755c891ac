"""The standards' comparison metrics (rpms.metrics.correlation): the IRI filter against
the golden car's analytic response and an independent scipy simulation, the
certification cross-correlation against an independent numpy/scipy
implementation and its defining properties, and the batch engine's columns
against rpms.metrics.comparison.compare."""

import numpy as np
import pytest
from scipy import signal

import rpms
from rpms.metrics.roughness import iri_filter
from rpms.metrics.correlation import (DEFAULT_MAX_LAG_M, MIN_LENGTH_M, certification_correlation, iri_error_pct,
                                     standard_metrics)
from rpms.study import Study, run_study, summarize

DX = 0.05
#: The golden car (ASTM E1926), per unit sprung mass, and its speed (m/s).
K1, K2, C, MU, SPEED = 653.0, 63.3, 6.0, 0.15, 80.0 / 3.6


def road(seed: int, length: float = 200.0, cls: str = "C", dx: float = DX) -> np.ndarray:
    return rpms.Road.iso8608(cls, length=length, dx=dx, seed=seed).elevation


# ----------------------------------------------------- independent answers
def golden_car():
    """The golden car (ASTM E1926) as x' = A x + B s, y = C x: states
    (sprung slope, rate, unsprung slope, rate), input the profile slope,
    output the suspension's rate over the speed."""
    k1, k2, c, mu = K1, K2, C, MU
    a = np.array([[0, 1, 0, 0], [-k2, -c, k2, c], [0, 0, 0, 1], [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]], float)
    b = np.array([[0.0], [0.0], [0.0], [k1 / mu]])
    return a, b, np.array([[1.0, 0.0, -1.0, 0.0]]), np.zeros((1, 1))


def scipy_iri_filter(z: np.ndarray, dx: float) -> np.ndarray:
    """The IRI filter by scipy: zero-order-hold discretisation, dlsim from
    the mean slope of the first 11 m, 250 mm moving-average slope."""
    a, b, c, d = golden_car()
    base = max(int(round(0.25 / dx)), 1)
    init = int(round(11.0 / dx))
    slope = (z[base:] - z[:-base]) / (base * dx)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dx / SPEED, method="zoh")
    s0 = (z[init] - z[0]) / (init * dx)
    # dlsim's output at step k uses the state before that step's input; the
    # filter reports the state after it: shift by one.
    _, _, x = signal.dlsim((ad, bd, cd, dd, dx / SPEED), np.append(slope, 0.0), x0=[s0, 0.0, s0, 0.0])
    return x[1:, 0] - x[1:, 2]


def numpy_certification(m: np.ndarray, r: np.ndarray, dx: float, max_lag_m: float) -> float:
    """The penalised cross-correlation (rpms.metrics.correlation' definition) by
    scipy.signal.correlate and cumulative sums, in %."""
    a, b = scipy_iri_filter(m, dx), scipy_iri_filter(r, dx)
    n, lag = a.size, int(round(max_lag_m / dx))
    full = signal.correlate(a, b, mode="full", method="direct")  # full[n - 1 + k] = sum_i a[i + k] b[i]
    best = -np.inf
    for k in range(-lag, lag + 1):
        x = a[max(k, 0): n + min(k, 0)]
        y = b[max(-k, 0): n - max(k, 0) if k > 0 else n]
        mm = x.size
        sab = full[n - 1 + k] - x.sum() * y.sum() / mm
        saa, sbb = np.sum((x - x.mean()) ** 2), np.sum((y - y.mean()) ** 2)
        best = max(best, sab / max(saa, sbb))
    return 100.0 * best


# ----------------------------------------------------------- correlation
def test_identical_profiles_score_100_and_the_score_is_symmetric():
    r = road(5)
    assert certification_correlation(r, r, DX) == 100.0
    m = 1.03 * r + np.random.default_rng(0).normal(0.0, 0.4e-3, r.size)
    assert certification_correlation(m, r, DX) == certification_correlation(r, m, DX)
    assert 50.0 < certification_correlation(m, r, DX) < 99.0


def test_matches_an_independent_numpy_scipy_implementation():
    r = road(6)
    rng = np.random.default_rng(1)
    for scale, noise, shift in ((1.0, 0.3e-3, 0), (0.9, 0.1e-3, 3), (1.1, 1e-3, 7)):
        m = scale * np.roll(r, shift) + rng.normal(0.0, noise, r.size)
        for lag in (DEFAULT_MAX_LAG_M, 0.2, 0.0):
            ours = rpms.certification_correlation(m, r, DX, max_lag_m=lag)
            assert ours == pytest.approx(numpy_certification(m, r, DX, lag), abs=1e-9)


def test_a_lag_of_a_few_centimetres_within_the_search_changes_it_by_under_half_a_percent():
    long = road(7, length=201.0)
    r = long[:4001]
    for shift in (1, 2, 4):  # 5 to 20 cm
        m = long[shift: shift + 4001]
        assert 100.0 - certification_correlation(m, r, DX) < 0.5


def test_a_profile_read_0_7_times_too_small_scores_at_most_80_percent():
    r = road(8)
    assert rpms.metrics.comparison._pearson(0.7 * r, r) == pytest.approx(1.0)
    assert certification_correlation(0.7 * r, r, DX) == pytest.approx(70.0, abs=1e-9)
    # With a noisy measurement: 0.7 times its own score (the penalty is the
    # standard deviations' ratio, the smaller over the larger).
    m = r + np.random.default_rng(2).normal(0.0, 0.2e-3, r.size)
    fm, fr = iri_filter(m, DX), iri_filter(r, DX)
    rho = np.corrcoef(fm, fr)[0, 1]
    ratio = min(np.std(0.7 * fm), np.std(fr)) / max(np.std(0.7 * fm), np.std(fr))
    c = certification_correlation(0.7 * m, r, DX, max_lag_m=0.0)
    assert c == pytest.approx(100.0 * rho * ratio, abs=1e-9)
    assert c <= 80.0


def test_a_flat_measurement_scores_zero_as_pearson_does():
    r = road(12)
    assert certification_correlation(np.full(r.size, 0.1), r, DX) == 0.0 == certification_correlation(r, 0 * r, DX)


def test_white_noise_against_a_road_scores_near_zero():
    r = road(9)
    rng = np.random.default_rng(3)
    for _ in range(5):
        assert abs(certification_correlation(rng.normal(0.0, 2e-3, r.size), r, DX)) < 5.0


@pytest.mark.parametrize("call, name", [
    (lambda r: certification_correlation(np.where(np.arange(r.size) == 9, np.nan, r), r, DX), "measured"),
    (lambda r: certification_correlation(r, np.where(np.arange(r.size) == 9, np.inf, r), DX), "reference"),
    (lambda r: certification_correlation(r[:100], r[:100], DX), "measured"),
    (lambda r: certification_correlation(r, r[:-1], DX), "reference"),
    (lambda r: certification_correlation(r, r, 0.0), "dx"),
    (lambda r: certification_correlation(r, r, -0.05), "dx"),
    (lambda r: certification_correlation(r, r, DX, max_lag_m=-0.1), "max_lag_m"),
    (lambda r: certification_correlation(r, r, DX, max_lag_m=150.0), "max_lag_m"),
    (lambda r: certification_correlation(np.full(r.size, 0.1), np.full(r.size, 0.2), DX), "measured"),
    (lambda r: iri_filter(r[:50], DX), "elevation"),
    (lambda r: iri_filter(r, 0.0), "dx"),
])
def test_bad_input_is_refused_by_name(call, name):
    with pytest.raises(ValueError) as exc:
        call(road(10))
    assert str(exc.value).startswith(f"{name}:"), str(exc.value)


# --------------------------------------------------------- compare, studies
LONG = Study(draws=8, speeds_kmh=(30.0, 90.0), length=40.0)


@pytest.mark.parametrize("seed", range(4))
def test_one_pass_of_the_golden_car_gives_the_separate_metrics_bits(seed):
    rng = np.random.default_rng(seed)
    r = road(seed, length=60.0, dx=0.01)
    m = (1 + 0.05 * rng.standard_normal()) * np.roll(r, seed) + 1e-4 * rng.standard_normal(r.size)
    for lag in (0.0, 0.1, DEFAULT_MAX_LAG_M):
        cert, iri_err = standard_metrics(m, r, 0.01, max_lag_m=lag)
        assert cert == certification_correlation(m, r, 0.01, max_lag_m=lag)
        assert iri_err == iri_error_pct(m, r, 0.01)


def test_one_pass_refuses_what_the_separate_metrics_refuse():
    r = road(0, length=30.0, dx=0.01)
    with pytest.raises(ValueError, match="^max_lag_m"):
        standard_metrics(r, r, 0.01, max_lag_m=-1.0)
    with pytest.raises(ValueError, match="^reference"):
        standard_metrics(r, np.zeros_like(r), 0.01)
    with pytest.raises(ValueError, match="^reference"):
        standard_metrics(r, r[:-1], 0.01)


def test_the_batch_columns_equal_analysis_compare_on_the_runs_profile():
    runs = run_study(LONG, progress=False).runs
    assert {"certification_pct", "iri_error_pct"} <= set(runs.columns)
    road_ = rpms.study.RoadSpec().build(LONG.length + rpms.HalfCar().wheelbase + 0.05)
    for run in (3, 13):
        row = runs[runs.run == run].iloc[0]
        m = rpms.simulate_measurement(rpms.HalfCar(), road_, row.speed_kmh, sensors=LONG.sensors,
                                      algorithm=LONG.algorithm, seed=LONG.seed, run=run, distance=LONG.length)
        c = m.compare()
        assert row.certification_pct == pytest.approx(c.certification_pct, abs=1e-9)
        assert row.iri_error_pct == pytest.approx(c.iri_error_pct, abs=1e-9)
        # And compare's standard metrics are the public functions'.
        n = min(m.measured.elevation.size, m.reference.elevation.size)
        mz, rz = m.measured.elevation[:n], m.reference.elevation[:n]
        assert c.certification_pct == certification_correlation(mz, rz, m.reference.dx)
        assert c.iri_error_pct == iri_error_pct(mz, rz, m.reference.dx)
    # The paper's sensors: scale errors of a few % cost the certification
    # score what Pearson does not see.
    assert runs.certification_pct.min() < runs.correlation_pct.min()


def test_summaries_give_the_standard_metrics_and_short_studies_leave_them_out():
    runs = run_study(LONG, progress=False).runs
    s = summarize(runs)
    for m in ("certification_pct", "iri_error_pct"):
        for p in (5, 50, 95):
            assert f"{m}_p{p}" in s.columns
    for _, row in s.iterrows():
        g = runs[runs.speed_kmh == row.speed_kmh]
        assert row.certification_pct_p50 == pytest.approx(np.median(g.certification_pct))
        assert row.share_iri_error_within_1pct == pytest.approx(np.mean(np.abs(g.iri_error_pct) <= 1.0))
    short = Study(draws=3, speeds_kmh=(60.0,), length=MIN_LENGTH_M - 1.0,
                  algorithm=rpms.MeasuringAlgorithm(cutoff_wavelength=10.0))
    runs = run_study(short, progress=False).runs
    assert not {"certification_pct", "iri_error_pct"} & set(runs.columns)
    assert not any(c.startswith(("certification", "iri_error", "share_iri")) for c in summarize(runs).columns)


def test_compare_has_no_standard_metrics_on_a_record_too_short_for_the_iri():
    r = rpms.measuring.algorithm.Profile(np.arange(0.0, 10.0, DX), road(11, length=10.0)[:200])
    c = rpms.metrics.comparison.compare(r, r)
    assert c.certification_pct is None and c.iri_error_pct is None and c.correlation_pct == pytest.approx(100.0)


def test_the_paper_report_shows_certification_and_iri_error_beside_pearson(tmp_path):
    from rpms.study.paper import PaperStudy, report_markdown, run_paper_study

    result = run_paper_study(PaperStudy(speeds_kmh=(60.0,), draws=6, cutoff_sweep=()), progress=False, threads=1)
    row, runs = result.summary.iloc[0], result.runs
    assert row.certification_pct == np.median(runs.certification_pct)
    assert row.iri_error_pct_p95 == np.percentile(runs.iri_error_pct, 95)
    report = report_markdown(result)
    assert "| rpms correlation % | rpms certification % | rpms IRI error % |" in report
    line = next(x for x in report.splitlines() if x.startswith("| 60 |"))
    assert f"| {row.certification_pct:.3f} [{row.certification_pct_p5:.3f}, {row.certification_pct_p95:.3f}] |" in line
    # A patch too short for the IRI: the columns stay empty, nothing fails.
    short = PaperStudy(length=10.0, speeds_kmh=(60.0,), draws=3, cutoff_sweep=(),
                       algorithm=rpms.MeasuringAlgorithm(cutoff_wavelength=10.0))
    result = run_paper_study(short, progress=False, threads=1)
    assert "certification_pct" not in result.summary.columns
    line = next(x for x in report_markdown(result).splitlines() if x.startswith("| 60 |"))
    assert "|  |  |" in line
