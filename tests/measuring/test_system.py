"""The datasheet measuring chain against answers nobody tuned:
white accelerometer noise through the whole chain against the integral of
its density over the chain's transfer function, the accelerometer at rest
against its Allan deviation, a laser spot on a sinusoidal texture against
the sinc attenuation, and drop-outs and spikes that the robust chain removes.
"""

import numpy as np
import pytest
from scipy.signal import sosfreqz

import rpms
from rpms import _core
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.sensors.models import G, Accelerometer, DistanceEncoder, LaserSensor, Sensors
from rpms.study import RoadSpec, Study, run_study

UG = 1e-6 * G  #: one micro-g, m/s^2


# ------------------------------------------- white noise through the chain
def _noise_study(density: float, draws: int) -> Study:
    acc = Accelerometer(noise_density=density, sample_rate_hz=1000.0, full_scale=8 * G)
    return Study(draws=draws, speeds_kmh=(60.0,), length=1000.0, seed=5, roads=(RoadSpec("B"),),
                 sensors=Sensors(accelerometer=acc, laser=LaserSensor(), encoder=DistanceEncoder()))


def _predicted_rms(density: float, speed: float, algorithm: MeasuringAlgorithm, fs: float) -> float:
    """RMS profile error (m) that white acceleration noise of one-sided density
    ``density`` (m/s^2/sqrt(Hz), up to fs/2) leaves after the chain: the
    double integration 1/(2 pi f)^2, the interval mean sinc(f dx / v) and the
    zero-phase high-pass |H(f / v)|^2 (filtered forwards and backwards), as
    power: integral of n^2 |H_total(f)|^2 df."""
    f = np.geomspace(1e-3, fs / 2, 400_000)
    wavenumber = f / speed  # cycles/m on the distance grid
    _, h = sosfreqz(algorithm.highpass_sos, worN=wavenumber, fs=1.0 / algorithm.dx)
    power = density**2 * np.abs(h) ** 4 * np.sinc(f * algorithm.dx / speed) ** 2 / (2 * np.pi * f) ** 4
    return float(np.sqrt(np.trapezoid(power, f)))


def test_white_noise_density_through_the_chain_matches_its_transfer_function():
    density = 100 * UG  # 100 ug/sqrt(Hz): a mid-range MEMS part
    noisy = run_study(_noise_study(density, 500)).runs
    clean = run_study(_noise_study(0.0, 1)).runs
    assert not np.any(np.isnan(noisy["rms_error_mm"]))
    # The noise adds in power to the chain's own (deterministic) error; the
    # cross term averages out over the draws.
    measured = np.sqrt(np.mean(noisy["rms_error_mm"] ** 2) - clean["rms_error_mm"].iloc[0] ** 2) * 1e-3
    predicted = _predicted_rms(density, 60.0 / 3.6, MeasuringAlgorithm(), 1000.0)
    assert measured == pytest.approx(predicted, rel=0.05), (measured, predicted)


# ------------------------------------------------- the accelerometer at rest
def _at_rest(acc: Accelerometer, duration_s: float, run: int) -> np.ndarray:
    """The accelerometer's raw readings (m/s^2) over ``duration_s`` at rest:
    a truth of exactly g, read at the sensor's own rate."""
    step = 0.01 if duration_s <= 1000 else 0.1  # the truth is constant: its grid only spans the record
    n = int(duration_s / step) + 1
    t = np.arange(n) * step
    truth = (np.full(n, G), np.full(n, 0.3), t, t.copy())  # 1 m/s past a flat road: the body never moves
    sensors = Sensors(accelerometer=acc)
    # Output intervals no shorter than a sample's travel, so every one holds a sample.
    raw, _ = _core.read_sensors(truth, sensors._spec(), 17, run, max(0.01, 1.0 / acc.sample_rate_hz))
    return raw["acceleration"]


def _mean_allan(acc: Accelerometer, duration_s: float, runs: int, taus: np.ndarray) -> np.ndarray:
    fs = acc.sample_rate_hz
    var = [rpms.allan_deviation(_at_rest(acc, duration_s, r), fs, taus)[1] ** 2 for r in range(runs)]
    return np.sqrt(np.mean(var, axis=0))


def test_accelerometer_at_rest_shows_its_noise_density_in_the_allan_deviation():
    n, fs = 50 * UG, 100.0
    taus = np.array([0.05, 0.2, 1.0, 5.0])
    adev = _mean_allan(Accelerometer(noise_density=n, sample_rate_hz=fs, full_scale=4 * G), 200.0, 4, taus)
    # IEEE Std 952: sigma = N / sqrt(tau) for a two-sided PSD N^2 = n^2 / 2.
    np.testing.assert_allclose(adev, n / np.sqrt(2 * taus), rtol=0.10)


def test_accelerometer_at_rest_shows_its_bias_instability_floor():
    b, fs = 20 * UG, 10.0
    taus = np.array([1.0, 10.0, 30.0, 100.0, 300.0])
    adev = _mean_allan(Accelerometer(bias_instability=b, sample_rate_hz=fs, full_scale=4 * G), 20000.0, 16, taus)
    np.testing.assert_allclose(adev, b, rtol=0.10)


def test_accelerometer_at_rest_shows_its_rate_random_walk():
    k, fs = 1 * UG, 10.0  # 1 ug/sqrt(s)
    taus = np.array([1.0, 10.0, 100.0, 300.0])
    adev = _mean_allan(Accelerometer(rate_random_walk=k, sample_rate_hz=fs, full_scale=4 * G), 20000.0, 16, taus)
    np.testing.assert_allclose(adev, k * np.sqrt(taus / 3), rtol=0.10)


# ------------------------------------------------ laser spot on a texture
@pytest.mark.parametrize("ratio", [0.2, 0.5, 0.8, 1.3])
def test_laser_spot_attenuates_a_sinusoidal_texture_by_the_sinc(ratio):
    wavelength, amplitude = 0.004, 0.001  # 4 mm texture, 1 mm amplitude
    texture = rpms.roads.texture.Texture(dx=wavelength / 80, heights=amplitude * np.sin(2 * np.pi * np.arange(80 * 25) / 80))
    n = 2001
    t = np.arange(n) * 0.01  # 1 m/s, truth every 1 cm
    truth = (np.full(n, G), np.full(n, 0.3), t, t.copy(), np.zeros(n), np.zeros(n), texture.dx, texture.heights)
    laser = LaserSensor(spot_m=ratio * wavelength, sample_rate_hz=None)
    sensors = Sensors(accelerometer=Accelerometer(sample_rate_hz=3_333.0), laser=laser)
    raw, _ = _core.read_sensors(truth, sensors._spec(), 0, 0)
    x = raw["laser_time"] * 1.0  # true position at 1 m/s, m
    # Least-squares amplitude of the texture's sine in the laser's readings.
    basis = np.column_stack([np.sin(2 * np.pi * x / wavelength), np.cos(2 * np.pi * x / wavelength), np.ones_like(x)])
    coef, *_ = np.linalg.lstsq(basis, raw["laser"], rcond=None)
    seen = np.hypot(coef[0], coef[1])
    assert seen == pytest.approx(amplitude * abs(np.sinc(ratio)), abs=2e-3 * amplitude)


# ------------------------------------------------ drop-outs and spikes
def _datasheet_like(**laser) -> Sensors:
    acc = Accelerometer(noise_density=60 * UG, sample_rate_hz=4000.0, antialias_hz=1000.0, antialias_order=4,
                        full_scale=4 * G)
    return Sensors(accelerometer=acc, laser=LaserSensor(noise_sd=5e-5, **laser), encoder=DistanceEncoder())


#: A difficult surface: 5 % of the laser's samples lost in bursts of up to
#: 5 cm (uniform, mean 2.5 cm), and 20 mm spikes (cracks, joints) 1 cm wide,
#: one per 10 m.
DIRTY = dict(dropout_probability=0.05, dropout_length_m=0.025, spike_rate_per_m=0.1, spike_depth_m=0.02,
             spike_width_m=0.01)


def _clean_and_dirty(road_class: str, run: int, **dirty):
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608(road_class, length=300.0 + car.wheelbase + 0.05, seed=2)
    return [rpms.simulate_measurement(car, road, 60.0, sensors=_datasheet_like(**d), seed=3, run=run,
                                      distance=300.0) for d in ({}, dirty)]


def test_dropouts_and_spikes_on_a_smooth_road_cost_at_most_5_hundredths_of_a_millimetre():
    growth = []
    for run in range(6):
        clean, bad = _clean_and_dirty("A", run, **DIRTY)
        assert np.all(np.isfinite(bad.measured.elevation))
        assert 0.85 < bad.measured.valid.mean() < 0.985  # drop-outs and spike intervals were found and filled
        assert bad.compare().valid_pct == pytest.approx(100 * bad.measured.valid.mean())
        growth.append(bad.compare().rms_error_mm - clean.compare().rms_error_mm)
    assert max(growth) <= 0.05, growth


def _bridge_mse(valid: np.ndarray, dx: float, rate: float) -> float:
    """Mean square error (m^2) per sample of the best guess of a Brownian
    road (increment variance ``rate`` m^2 per m) across the invalid runs of
    ``valid``, given the valid ends: the linear interpolation, whose error
    at t inside a span S has variance rate t (S - t) / S (Brownian bridge)."""
    total, k, n = 0.0, 0, valid.size
    while k < n:
        if valid[k]:
            k += 1
            continue
        j = k
        while j < n and not valid[j]:
            j += 1
        if 0 < k and j < n:  # gaps at the ends are held, not interpolated
            span = (j - k + 1) * dx
            t = (np.arange(k, j) - (k - 1)) * dx
            total += float(np.sum(rate * t * (span - t) / span))
        k = j
    return total / n


def test_dropouts_on_a_rough_road_cost_what_the_missing_road_holds():
    """On an ISO 8608 road (displacement PSD Gd (n/n0)^-2) the elevation is
    a Brownian motion in distance with increment variance 2 pi^2 Gd n0^2 per
    metre, and no filling can know the road under a drop-out better than
    its linear interpolation (the conditional mean of a Brownian bridge).
    The robust chain's filling error stays below that bound: rpms's roads
    are band limited (to 10 cycles/m), smoother than Brownian over a few
    centimetres, so the cubic through two valid intervals each side does
    better than the chord (about 0.36 of the bound here). It cannot be
    near 0: the road under a drop-out is lost."""
    gd = rpms.roads.road.ISO_8608_GD_N0["C"]
    rate = 2 * np.pi**2 * gd * 0.1**2
    ratios = []
    for run in range(3):
        clean, bad = _clean_and_dirty("C", run, dropout_probability=0.05, dropout_length_m=0.05)
        n = bad.measured.elevation.size
        fill = (np.mean((bad.measured.elevation - bad.reference.elevation[:n]) ** 2)
                - np.mean((clean.measured.elevation[:n] - clean.reference.elevation[:n]) ** 2))
        ratios.append(np.sqrt(fill / _bridge_mse(bad.measured.valid, 0.01, rate)))
    assert all(0.2 < r < 1.0 for r in ratios), ratios


def test_measurement_readings_are_at_the_sensors_own_rates():
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608("C", length=30.0 + car.wheelbase + 0.05, seed=1)
    sensors = Sensors(accelerometer=rpms.Accelerometer(noise_density=25 * UG, sample_rate_hz=2000.0),
                      laser=rpms.LaserSensor(sample_rate_hz=5000.0, dropout_probability=0.02, dropout_length_m=0.01))
    m = rpms.simulate_measurement(car, road, 36.0, sensors=sensors, seed=1, run=0, distance=30.0)
    r = m.readings
    np.testing.assert_allclose(np.diff(r.time), 1 / 2000.0, rtol=1e-9)
    np.testing.assert_allclose(np.diff(r.laser_time), 1 / 5000.0, rtol=1e-9)
    assert r.acceleration.size == r.time.size and r.laser.size == r.laser_time.size == r.laser_valid.size
    assert np.mean(r.acceleration) == pytest.approx(G, rel=1e-3)  # specific force, gravity included
    assert 0.005 < 1 - r.laser_valid.mean() < 0.04 and r.laser_dropped == np.count_nonzero(~r.laser_valid)
    # 10 m/s: 30 m in 3 s; the chain measured from 1 cm interval means.
    assert r.time[-1] == pytest.approx(3.0, abs=0.01)
    np.testing.assert_allclose(np.diff(r.intervals.distance), 0.01)
    assert m.measured.elevation.size == r.intervals.distance.size
