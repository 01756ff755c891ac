"""The measuring chain: filters against scipy, integration, the perfect-
sensor and speed-independence checks, the profiler checks."""

import numpy as np
import pytest
from scipy import signal

import rpms
from rpms import _core
from rpms.measuring.system import measure_draws, sensor_truth, simulate_measurement
from rpms.measuring.algorithm import MeasuringAlgorithm, Profile, measure
from rpms.sensors.models import Accelerometer, LaserSensor, Sensors

CAR = rpms.HalfCar.paper()
ALG = MeasuringAlgorithm()  # 20 m cut-off


def patch(seed=0, length=25.0):
    return rpms.Road.iso8608("C", length=length + CAR.wheelbase + 0.05, seed=seed)


def rms_mm(a, b):
    n = min(a.size, b.size)
    return 1e3 * np.sqrt(np.mean((a[:n] - b[:n]) ** 2))


# ----------------------------------------------------------- filters
@pytest.mark.parametrize("btype,order,wn", [("highpass", 4, 0.05), ("lowpass", 6, 2.0), ("bandpass", 3, [0.1, 1.0])])
def test_core_filters_equal_scipy(btype, order, wn):
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(size=3000)) * 1e-3 + rng.normal(size=3000) * 1e-4
    sos = signal.butter(order, wn, btype=btype, fs=100.0, output="sos")
    y = _core._testing.sos_filter(sos, x)
    want = signal.sosfilt(sos, x)
    assert np.abs(y - want).max() <= 1e-10 * np.abs(want).max()
    for padlen in (None, 0, 57, 2000):
        want = signal.sosfiltfilt(sos, x) if padlen is None else signal.sosfiltfilt(sos, x, padlen=padlen)
        pad = 3 * (2 * sos.shape[0] + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())) if padlen is None else padlen
        y = _core._testing.sos_filter(sos, x, pad)
        assert np.abs(y - want).max() <= 1e-10 * np.abs(want).max(), padlen


def test_filter_arguments_are_checked():
    sos = signal.butter(2, 0.1, btype="highpass", fs=1.0, output="sos")
    with pytest.raises(ValueError, match="^padlen:"):
        _core._testing.sos_filter(sos, np.zeros(10), 10)
    with pytest.raises(ValueError, match="^sos:"):
        _core._testing.sos_filter(np.zeros((2, 5)), np.zeros(10))
    bad = sos.copy()
    bad[0, 3] = 0.0
    with pytest.raises(ValueError, match="^sos: section 0 has a0 = 0"):
        _core._testing.sos_filter(bad, np.zeros(10))


def test_double_integration_is_exact_on_a_linear_acceleration():
    t = np.cumsum(np.random.default_rng(2).uniform(0.5e-3, 2e-3, size=2000))
    t -= t[0]
    a0, a1 = 0.7, -0.3  # m/s^2 and m/s^3
    z = _core._testing.double_integrate(a0 + a1 * t, t)
    want = a0 * t**2 / 2 + a1 * t**3 / 6
    assert np.abs(z - want).max() < 1e-12 * np.abs(want).max()


def test_double_integration_is_second_order_on_a_sine():
    errs = []
    for n in (500, 1000, 2000):
        t = np.linspace(0, 2.0, n + 1)
        w = 2 * np.pi * 1.5
        z = _core._testing.double_integrate(-np.sin(w * t) * w**2, t)
        errs.append(np.abs(z - (np.sin(w * t) - w * t)).max())
    assert np.allclose(np.log2(np.array(errs[:-1]) / np.array(errs[1:])), 2.0, atol=0.1)


def test_detrend_equals_polyfit_residual():
    t = np.linspace(3.0, 9.0, 777)
    x = np.sin(t) + 0.3 * t**2 - t
    for deg in (0, 1, 2, 3):
        want = x - np.polyval(np.polyfit(t, x, deg), t)
        np.testing.assert_allclose(_core._testing.detrend(x, t, deg), want, atol=1e-10)


# ---------------------------------------------- perfect sensors, speeds
PERFECT_ROADS = (
    patch(seed=4),
    patch(seed=9),
    rpms.Road.half_sine_bump(0.05, 0.5, position=8.0, length=25 + CAR.wheelbase + 0.05),
)


# From 30 km/h the 5 cm bump makes the linear tyres pull (warned); the
# algorithm must still recover the road the model's body rode over.
@pytest.mark.filterwarnings("ignore::rpms.PhysicsWarning")
@pytest.mark.parametrize("cutoff", [10.0, 20.0])
@pytest.mark.parametrize("speed_kmh", [10, 30, 60, 100, 130])
def test_perfect_sensors_measure_the_filtered_true_profile(speed_kmh, cutoff):
    alg = MeasuringAlgorithm(cutoff_wavelength=cutoff)
    for road in PERFECT_ROADS:
        m = simulate_measurement(CAR, road, speed_kmh, sensors=Sensors.perfect(), algorithm=alg)
        c = m.compare()
        assert c.reference_rms_mm > 1.0  # the reference is not trivially small
        if speed_kmh == 10 and cutoff == 20.0:
            # A perfect accelerometer on a pitching body reads (z'' + g) cos(theta);
            # removing g leaves g (1 - cos theta), which at 10 km/h is a slow
            # drift a 20 m cut-off keeps (0.03 to 0.09 mm). Check that this
            # physical term is the whole residual.
            sim = m.simulation
            a = sim.accelerations[:, 2] + CAR.a * sim.accelerations[:, 3]
            g = 9.80665
            drift = _core._testing.double_integrate((a + g) * np.cos(sim.state("theta")) - g - a, sim.t)
            term = alg.reference(drift, sim.t, sim.distance).elevation
            err = m.measured.elevation - m.reference.elevation
            assert np.sqrt(np.mean((err - term) ** 2)) < 0.01 * np.sqrt(np.mean(err**2)) + 1e-6
            continue
        assert c.rms_error_mm < 0.05, (road.name, c)
        assert c.correlation_pct > 99.99


def test_measured_profile_does_not_depend_on_speed():
    road = patch(seed=6)
    slow = simulate_measurement(CAR, road, 30, sensors=Sensors.perfect(), algorithm=ALG).measured
    fast = simulate_measurement(CAR, road, 100, sensors=Sensors.perfect(), algorithm=ALG).measured
    np.testing.assert_allclose(slow.distance, fast.distance)
    assert rms_mm(slow.elevation, fast.elevation) < 0.05


def test_quarter_car_and_sensor_position():
    road = patch(seed=2)
    q = simulate_measurement(rpms.QuarterCar.paper_front(), road, 50, sensors=Sensors.perfect(), algorithm=ALG)
    assert q.compare().rms_error_mm < 0.05
    # Sensors at the CG see the road half-way... still measure their own track.
    mid = simulate_measurement(CAR, road, 50, sensors=Sensors(position=0.0), algorithm=ALG)
    assert mid.compare().rms_error_mm < 0.05
    with pytest.raises(ValueError, match="^position:"):
        simulate_measurement(CAR, road, 50, sensors=Sensors(position=3.0), algorithm=ALG)


# -------------------------------------------- each error term's effect
def _single(sensors, speed=60, seed=3):
    return simulate_measurement(CAR, patch(seed=seed), speed, sensors=sensors, algorithm=ALG)


def test_laser_scale_error_gives_minus_e_times_the_dynamic_reading():
    e = 0.03
    perfect = _single(Sensors.perfect())
    m = _single(Sensors(laser=LaserSensor(scale_error=e)))
    truth = sensor_truth(m.simulation, m.sensors)
    dyn = ALG.reference(truth.laser_distance - m.sensors.laser.standoff, truth.time, truth.distance)
    err = m.measured.elevation - perfect.measured.elevation
    # The chain is linear: exact up to round-off.
    np.testing.assert_allclose(err, -e * dyn.elevation, atol=1e-12)
    assert 0.02 < 1e3 * np.sqrt(np.mean(err**2)) < 1.0


def test_accelerometer_scale_error_gives_e_times_the_body_motion():
    e = 0.02
    perfect = _single(Sensors.perfect())
    m = _single(Sensors(accelerometer=Accelerometer(scale_error=e)))
    truth = sensor_truth(m.simulation, m.sensors)
    body = ALG.reference(truth.laser_distance - m.sensors.laser.standoff + truth.road_under_sensor,
                         truth.time, truth.distance)
    err = m.measured.elevation - perfect.measured.elevation
    predicted = e * body.elevation
    assert np.sqrt(np.mean((err - predicted) ** 2)) < 0.01 * np.sqrt(np.mean(predicted**2))


def test_constant_bias_is_removed_exactly():
    perfect = _single(Sensors.perfect())
    m = _single(Sensors(accelerometer=Accelerometer(bias=0.785)))
    assert rms_mm(m.measured.elevation, perfect.measured.elevation) < 1e-6


def test_noise_error_falls_as_the_square_of_speed():
    noisy = Sensors(accelerometer=Accelerometer(noise_sd=0.0196))
    rms = {}
    for v in (20, 40):
        sim = rpms.simulate(CAR, patch(seed=1), v, distance=25.0)
        ds = measure_draws(sim, noisy, ALG, seed=9, runs=range(60))
        rms[v] = np.sqrt(np.mean([c.rms_error_mm**2 for c in ds.comparisons()]))
    assert 3.0 < rms[20] / rms[40] < 5.3  # 4 expected from 2 sigma^2 dx / ((2 pi n)^4 v^4)


# ---------------------------------------------- draws and their statistics
def _draw_many(sensors, runs=4000, n=4):
    truth = (np.full(n, 9.80665), np.full(n, 0.3), np.arange(n) * 1e-3, np.arange(n) * 0.01)
    spec = sensors._spec()
    return np.array([_core.read_sensors(truth, spec, 11, r)[1] for r in range(runs)])


def test_drawn_terms_have_the_statistics_they_were_given():
    s = Sensors(
        accelerometer=Accelerometer(scale_error=rpms.sensors.models.Uniform(-0.02, 0.02),
                                    bias=rpms.sensors.models.Normal(0.1, 0.2, low=-0.3, high=0.5)),
        laser=LaserSensor(scale_error=rpms.sensors.models.Normal(0.0, 0.01, low=-0.1, high=0.1)),
        encoder=rpms.sensors.models.DistanceEncoder(scale_error=0.001),
    )
    d = _draw_many(s)
    names = Sensors.drawn_terms()
    u = d[:, names.index("acc_scale_error")]
    assert u.min() >= -0.02 and u.max() <= 0.02
    assert abs(u.mean()) < 3 * 0.04 / np.sqrt(12 * len(u))
    assert u.std() == pytest.approx(0.04 / np.sqrt(12), rel=0.05)
    b = d[:, names.index("acc_bias")]
    assert b.min() >= -0.3 and b.max() <= 0.5
    # Truncated normal: mean and sd from scipy's truncnorm.
    from scipy.stats import truncnorm

    tn = truncnorm((-0.3 - 0.1) / 0.2, (0.5 - 0.1) / 0.2, loc=0.1, scale=0.2)
    assert b.mean() == pytest.approx(tn.mean(), abs=4 * tn.std() / np.sqrt(len(b)))
    assert b.std() == pytest.approx(tn.std(), rel=0.05)
    ln = d[:, names.index("laser_scale_error")]
    assert ln.std() == pytest.approx(0.01, rel=0.05)
    assert np.all(d[:, names.index("encoder_scale_error")] == 0.001)


def test_reading_errors_have_the_given_size():
    n = 20000
    truth_f = np.full(n, 9.80665) + np.sin(np.arange(n) * 0.01)
    truth_h = 0.3 + 0.01 * np.cos(np.arange(n) * 0.003)
    t = np.arange(n) * 1e-3
    s = Sensors(accelerometer=Accelerometer(scale_error=0.01, bias=0.2, noise_sd=0.05),
                laser=LaserSensor(scale_error=-0.02, noise_sd=1e-4),
                encoder=rpms.sensors.models.DistanceEncoder(scale_error=0.002))
    raw, _ = _core.read_sensors((truth_f, truth_h, t, t * 10), s._spec(), 0, 0)
    acc_noise = raw["acceleration"] - (1.01 * truth_f + 0.2)
    assert acc_noise.std() == pytest.approx(0.05, rel=0.03) and abs(acc_noise.mean()) < 0.002
    las_noise = raw["laser"] - 0.98 * truth_h
    assert las_noise.std() == pytest.approx(1e-4, rel=0.03)
    np.testing.assert_allclose(raw["distance"], t * 10 * 1.002)


def test_sensor_noise_is_white_and_gaussian():
    # The core draws noise with its own bulk ziggurat; scipy judges it.
    from scipy import stats
    n = 200_000
    t = np.arange(n) * 1e-3
    s = Sensors(accelerometer=Accelerometer(noise_sd=0.05), laser=LaserSensor(noise_sd=1e-4))
    raw, _ = _core.read_sensors((np.full(n, 9.80665), np.full(n, 0.3), t, t * 10), s._spec(), 4, 2)
    for noise, sd in ((raw["acceleration"] - 9.80665, 0.05), (raw["laser"] - 0.3, 1e-4)):
        assert stats.kstest(noise / sd, "norm").pvalue > 1e-3
        w = noise - noise.mean()
        lag1 = np.dot(w[1:], w[:-1]) / np.dot(w, w)
        assert abs(lag1) < 4 / np.sqrt(n)
    both = np.corrcoef(raw["acceleration"], raw["laser"])[0, 1]
    assert abs(both) < 4 / np.sqrt(n)


def test_saturation_resolution_and_range():
    n = 1000
    f = np.linspace(-30.0, 30.0, n)
    h = np.linspace(0.05, 0.6, n)
    t = np.arange(n) * 1e-3
    s = Sensors(accelerometer=Accelerometer(full_scale=19.6133, resolution=0.01),
                laser=LaserSensor(resolution=1e-4, range=(0.1, 0.5)))
    raw, _ = _core.read_sensors((f, h, t, t), s._spec(), 0, 0)
    a = raw["acceleration"]
    assert a.max() == pytest.approx(19.61) and a.min() == pytest.approx(-19.61)
    assert raw["acc_saturated"] == np.count_nonzero(np.abs(f) > 19.6133)
    np.testing.assert_allclose(a / 0.01, np.round(a / 0.01), atol=1e-9)
    assert raw["laser"].min() == pytest.approx(0.1) and raw["laser"].max() == pytest.approx(0.5)
    assert raw["laser_out_of_range"] == np.count_nonzero((h < 0.1) | (h > 0.5))


def test_bandwidth_lags_the_reading():
    n = 4000
    t = np.arange(n) * 1e-3
    f = 9.80665 + np.sin(2 * np.pi * 20 * t)
    s = Sensors(accelerometer=Accelerometer(bandwidth_hz=20.0))
    raw, _ = _core.read_sensors((f, np.full(n, 0.3), t, t), s._spec(), 0, 0)
    tail = slice(1000, None)
    amp = np.std(raw["acceleration"][tail]) * np.sqrt(2)
    assert amp == pytest.approx(1 / np.sqrt(2), rel=0.03)  # first order at its corner: -3 dB


def test_runs_are_reproducible_and_independent_of_order():
    sim = rpms.simulate(CAR, patch(seed=5), 40, distance=25.0)
    a = measure_draws(sim, Sensors.paper(), ALG, seed=7, runs=[0, 1, 2, 3])
    b = measure_draws(sim, Sensors.paper(), ALG, seed=7, runs=[3, 1])
    np.testing.assert_array_equal(a.draws[3], b.draws[0])
    np.testing.assert_array_equal(a.measured[1].elevation, b.measured[1].elevation)
    one = simulate_measurement(CAR, patch(seed=5), 40, sensors=Sensors.paper(), algorithm=ALG, seed=7, run=3,
                               distance=25.0)
    np.testing.assert_array_equal(one.measured.elevation, a.measured[3].elevation)
    assert list(one.draws.values()) == list(a.draws[3])
    c = measure_draws(sim, Sensors.paper(), ALG, seed=8, runs=[3])
    assert not np.array_equal(c.draws[0], a.draws[3])


# ------------------------------------------------------ measure() on logs
def test_measure_accepts_any_two_of_distance_time_speed():
    m = simulate_measurement(CAR, patch(seed=8), 45, sensors=Sensors.paper(), algorithm=ALG, run=2)
    r = m.readings
    v = 45 / 3.6
    by_st = measure(r.acceleration, r.laser, distance=r.distance, time=r.time, algorithm=ALG)
    by_tv = measure(r.acceleration, r.laser, time=r.time, speed_mps=v, algorithm=ALG)
    by_sv = measure(r.acceleration, r.laser, distance=r.distance, speed_mps=v, algorithm=ALG)
    np.testing.assert_allclose(by_st.elevation, m.measured.elevation, atol=1e-15)
    for other in (by_tv, by_sv):
        assert rms_mm(other.elevation, by_st.elevation) < 1e-6
    with pytest.raises(ValueError, match="^distance: give two of"):
        measure(r.acceleration, r.laser, time=r.time)
    with pytest.raises(ValueError, match="^laser_height: has"):
        measure(r.acceleration, r.laser[:-1], time=r.time, speed_mps=v)
    with pytest.raises(ValueError, match="^speed_mps:"):
        measure(r.acceleration, r.laser, time=r.time, speed_mps=-1.0)
    bad = r.acceleration.copy()
    bad[10] = np.nan
    with pytest.raises(ValueError, match="^acceleration:"):
        measure(bad, r.laser, time=r.time, speed_mps=v)
    with pytest.raises(ValueError, match="^time: must be strictly increasing"):
        measure(r.acceleration, r.laser, time=r.time[::-1], distance=r.distance)


def test_algorithm_settings_are_checked():
    with pytest.raises(ValueError, match="^cutoff_wavelength: .*Nyquist"):
        MeasuringAlgorithm(cutoff_wavelength=0.015)
    with pytest.raises(ValueError, match="^lowpass_wavelength:"):
        MeasuringAlgorithm(cutoff_wavelength=10.0, lowpass_wavelength=20.0)
    with pytest.raises(ValueError, match="^order:"):
        MeasuringAlgorithm(order=0)
    with pytest.raises(ValueError, match="^cutoff_wavelength:"):
        MeasuringAlgorithm(cutoff_wavelength=-5)
    lp = MeasuringAlgorithm(cutoff_wavelength=20.0, lowpass_wavelength=0.25)
    m = simulate_measurement(CAR, patch(seed=3), 60, sensors=Sensors.perfect(), algorithm=lp)
    assert m.compare().rms_error_mm < 0.05


def test_sensor_settings_are_checked():
    with pytest.raises(ValueError, match="^high:"):
        rpms.sensors.models.Uniform(0.1, -0.1)
    with pytest.raises(ValueError, match="^sd:"):
        rpms.sensors.models.Normal(0.0, -1.0)
    with pytest.raises(ValueError, match="^accelerometer.scale_error:"):
        Sensors(accelerometer=Accelerometer(scale_error=-1.5))
    with pytest.raises(ValueError, match="^accelerometer.noise_sd:"):
        Sensors(accelerometer=Accelerometer(noise_sd=-0.1))
    with pytest.raises(ValueError, match="^laser.standoff:"):
        Sensors(laser=LaserSensor(standoff=0.8))
    with pytest.raises(ValueError, match="^accelerometer.full_scale:"):
        Sensors(accelerometer=Accelerometer(full_scale=0.0))
    with pytest.raises(TypeError, match="^accelerometer.bias:"):
        Sensors(accelerometer=Accelerometer(bias="big"))


# ---------------------------------------------------------------- metrics
def test_metrics_match_their_definitions():
    s = np.arange(2000) * 0.01
    r = 0.004 * np.sin(2 * np.pi * s / 3.0) + 0.002 * np.sin(2 * np.pi * s / 0.7)
    m = r + 0.0002 * np.cos(2 * np.pi * s / 1.3)
    c = rpms.metrics.comparison.compare(Profile(s, m), Profile(s, r))
    assert c.rms_error_mm == pytest.approx(1e3 * np.sqrt(np.mean((m - r) ** 2)))
    assert c.max_error_mm == pytest.approx(1e3 * np.abs(m - r).max())
    assert c.correlation_pct == pytest.approx(100 * np.corrcoef(m, r)[0, 1])
    assert c.spectral_error_mm <= c.rms_error_mm + 1e-12
    same = rpms.metrics.comparison.compare(Profile(s, r), Profile(s, r))
    assert same.rms_error_mm == 0.0 and same.correlation_pct == pytest.approx(100.0)
    # A shifted copy is found by the waveband cross-correlation's lag search.
    shifted = np.roll(r, 20)
    assert rpms.metrics.comparison.waveband_correlation(shifted, r, 0.01, (1.0, 10.0), 0.5) > 99.0
    assert rpms.metrics.comparison.waveband_correlation(shifted, r, 0.01, (1.0, 10.0), 0.0) < 99.0
    tf = rpms.metrics.comparison.transfer_function(Profile(s, 1.1 * r), Profile(s, r))
    band = tf.reference_psd > 1e-3 * tf.reference_psd.max()
    np.testing.assert_allclose(tf.gain[band], 1.1, rtol=1e-6)
    np.testing.assert_allclose(tf.coherence[band], 1.0, atol=1e-6)


# ------------------------------------------------- physics leaves the model
#: A truck-like half car: 3 t body, stiff 2 MN/m tyres, 150 kg axles.
TRUCK = rpms.HalfCar(m1=150.0, m2=150.0, m3=3000.0, i_pitch=6000.0, kf1=2e6, kr1=2e6, kf2=75_000.0,
                     kr2=75_000.0, cf2=4500.0, cr2=4500.0)
CLASS_C = rpms.Road.iso8608("C", length=60.0, seed=2)


def test_lift_off_lists_where_a_linear_tyre_would_pull():
    sim = rpms.simulate(TRUCK, CLASS_C, 60.0)
    spans = sim.lift_off
    assert not spans.empty and set(spans.wheel) <= {"front", "rear"}
    for row in spans.itertuples():
        i = sim.wheel_names.index(row.wheel)
        inside = (sim.distance >= row.start_m) & (sim.distance <= row.end_m)
        assert np.all(sim.tyre_forces[inside, i] < 0.0)
        assert row.samples == np.count_nonzero(inside)
        assert row.min_force_n == sim.tyre_forces[inside, i].min()
    assert sum(spans.samples) == np.count_nonzero(sim.tyre_forces < 0.0)
    assert rpms.simulate(rpms.HalfCar.paper(), CLASS_C, 60.0).lift_off.empty


def test_simulate_measurement_warns_of_a_linear_lift_off_with_where_and_how_much():
    with pytest.warns(rpms.PhysicsWarning, match=r"tyre force below zero on wheel\(s\) .* between .* m of the run, "
                                                 r"down to -\d+\.\d+ kN") as record:
        rpms.simulate_measurement(TRUCK, CLASS_C, 60.0)
    assert issubclass(rpms.PhysicsWarning, RuntimeWarning)
    assert record[0].filename == __file__  # points at the caller


def test_no_physics_warning_for_the_paper_car_on_class_c(recwarn):
    rpms.simulate_measurement(rpms.HalfCar.paper(), CLASS_C, 60.0)
    rpms.simulate_measurement(rpms.FullCar(lift_off=True), rpms.TwoTrackRoad.iso8608("C", length=60.0), 60.0)
    assert not [w for w in recwarn if issubclass(w.category, rpms.PhysicsWarning)]


def test_a_saturating_accelerometer_and_a_short_laser_range_are_warned_with_counts():
    sensors = Sensors.perfect().replace(accelerometer=rpms.Accelerometer(full_scale=10.3),
                                        laser=rpms.LaserSensor(range=(0.295, 0.305)))
    with pytest.warns(rpms.PhysicsWarning) as record:
        m = rpms.simulate_measurement(rpms.HalfCar.paper(), CLASS_C, 60.0, sensors=sensors)
    text = str(record[0].message)
    assert m.readings.acc_saturated > 0 and m.readings.laser_out_of_range > 0
    assert f"accelerometer saturated on {m.readings.acc_saturated} of {m.readings.distance.size} samples" in text
    assert "against a full scale of +/-10.3 m/s^2" in text
    assert f"laser left its range (0.295 to 0.305 m) on {m.readings.laser_out_of_range} of" in text


def test_a_full_car_warning_names_the_track():
    sensors = Sensors.perfect().replace(accelerometer=rpms.Accelerometer(full_scale=10.3))
    with pytest.warns(rpms.PhysicsWarning) as record:
        rpms.simulate_measurement(rpms.FullCar.paper(), rpms.TwoTrackRoad.iso8608("C", length=60.0), 60.0,
                                  sensors=sensors)
    texts = [str(w.message) for w in record]
    assert any("accelerometer over the left track saturated" in t for t in texts)
    assert any("accelerometer over the right track saturated" in t for t in texts)


def test_simulate_measurement_passes_its_memory_limit_on():
    with pytest.raises(ValueError, match="^distance: needs about"):
        simulate_measurement(rpms.HalfCar.paper(), CLASS_C, 60.0, memory_limit="10kB")
