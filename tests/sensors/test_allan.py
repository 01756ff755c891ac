"""Allan deviation: the textbook laws for white noise of a one-sided density,
a random walk and a ramp; default averaging times; inputs named."""

import numpy as np
import pytest
from scipy import signal

import rpms
from rpms.sensors.allan import allan_deviation

FS = 1000.0
N = 1_000_000


@pytest.fixture(scope="module")
def white():
    """White noise of one-sided density DENSITY (m/s^2/sqrt(Hz)) at FS."""
    density = 25e-6 * 9.80665  # 25 ug/sqrt(Hz)
    x = np.random.default_rng(1).standard_normal(N) * density * np.sqrt(FS / 2.0)
    return density, x


def test_white_noise_of_one_sided_density_gives_n_over_sqrt_2_tau(white):
    density, x = white
    # The convention itself: Welch's one-sided PSD of the samples is n^2.
    _, psd = signal.welch(x, fs=FS, nperseg=4096)
    assert np.median(psd) == pytest.approx(density**2, rel=0.03)
    # Up to tau = N / (1000 fs): at least 1000 windows, ~2 % scatter.
    tau, adev = allan_deviation(x, FS, taus=np.logspace(-3, 0, 13))
    np.testing.assert_allclose(adev, density / np.sqrt(2.0 * tau), rtol=0.05)


def test_random_walk_gives_k_sqrt_tau_over_3():
    k = 3e-5  # m/s^2/sqrt(s)
    rng = np.random.default_rng(2)
    # A walk's Allan deviation scatters more: pool four records.
    taus = np.logspace(-2, 1, 7)  # from 10 samples (sampling bias 1 / (4 m^2))
    avar = np.zeros(taus.size)
    for _ in range(4):
        walk = np.cumsum(rng.standard_normal(N) * k / np.sqrt(FS))
        tau, adev = allan_deviation(walk, FS, taus=taus)
        avar += adev**2 / 4
    np.testing.assert_allclose(np.sqrt(avar), k * np.sqrt(tau / 3.0), rtol=0.1)


def test_ramp_gives_r_tau_over_sqrt_2():
    r = 2e-4  # m/s^3
    x = r * np.arange(100_000) / FS + 0.3  # the offset changes nothing
    tau, adev = allan_deviation(x, FS)
    np.testing.assert_allclose(adev, r * tau / np.sqrt(2.0), rtol=1e-6)


def test_overlapping_estimator_matches_the_definition_term_by_term():
    x = np.random.default_rng(3).standard_normal(101)
    tau, adev = allan_deviation(x, 10.0, taus=[0.1, 0.3, 0.5])
    for t, a in zip(tau, adev):
        m = round(t * 10.0)
        means = np.array([x[k:k + m].mean() for k in range(x.size - m + 1)])
        d = means[m:] - means[:-m]
        assert a == pytest.approx(np.sqrt(np.mean(d**2) / 2.0), rel=1e-10)


def test_default_taus_are_whole_samples_about_ten_per_decade(white):
    _, x = white
    tau, adev = allan_deviation(x[:30_000], FS)
    m = tau * FS
    np.testing.assert_array_equal(m, np.round(m))
    assert m[0] == 1 and m[-1] == 10_000  # N / 3
    assert np.all(np.diff(m) > 0)
    assert 38 <= m.size <= 41  # 4 decades
    assert np.all(np.isfinite(adev)) and np.all(adev > 0)
    # Three samples: one-sample windows, differences 1 and 2: (1 + 4) / (2 * 2).
    tau, adev = allan_deviation([1.0, 2.0, 4.0], 2.0)
    assert tau.tolist() == [0.5] and adev[0] == pytest.approx(np.sqrt(1.25))


def test_given_taus_round_to_whole_samples_in_their_order():
    tau, _ = allan_deviation(np.arange(100.0), 10.0, taus=[0.52, 0.1, 5.0])
    np.testing.assert_allclose(tau, [0.5, 0.1, 5.0])


def test_exported_from_the_package():
    assert rpms.allan_deviation is allan_deviation
    assert "allan_deviation" in rpms.__all__


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "start"),
    [
        (([[1.0, 2.0, 3.0]], 1.0), {}, ValueError, "x: expected a 1-D"),
        (([1.0, np.nan, 3.0], 1.0), {}, ValueError, "x: value at index 1"),
        (([1.0, 2.0], 1.0), {}, ValueError, "x: needs at least 3"),
        ((["a", "b", "c"], 1.0), {}, TypeError, "x: expected an array"),
        (([1.0, 2.0, 3.0], 0.0), {}, ValueError, "fs: must be positive"),
        (([1.0, 2.0, 3.0], float("inf")), {}, ValueError, "fs: must be finite"),
        (([1.0, 2.0, 3.0], True), {}, TypeError, "fs: expected a real"),
        ((np.arange(10.0), 1.0), {"taus": [-1.0]}, ValueError, "taus: must be positive"),
        ((np.arange(10.0), 1.0), {"taus": [0.2]}, ValueError, "taus: 0.2 s is shorter than one sample"),
        ((np.arange(10.0), 1.0), {"taus": [6.0]}, ValueError, "taus: 6.0 s is longer than half"),
        ((np.arange(10.0), 1.0), {"taus": [1e300]}, ValueError, "taus: 1e+300 s is longer than half"),
        ((np.arange(10.0), 1.0), {"taus": []}, ValueError, "taus: needs at least 1"),
        ((np.arange(10.0), 1.0), {"taus": [[1.0]]}, ValueError, "taus: expected a 1-D"),
    ],
)
def test_bad_input_is_named(args, kwargs, exc, start):
    with pytest.raises(exc) as info:
        allan_deviation(*args, **kwargs)
    assert str(info.value).startswith(start), str(info.value)
