"""The smoother (rpms.measuring.smoother): a Kalman filter with a
Rauch-Tung-Striebel pass over the vehicle, its roads and the sensors' slow
errors, held to the Wiener bound computed independently in the frequency
domain (rpms.accuracy_bound), to the chain on the seed paper's system, and
to refusals of what it cannot do."""

import dataclasses

import numpy as np
import pytest

import rpms
from rpms.measuring.bound import dynamics_draws
from rpms.measuring.smoother import for_algorithm, smoother
from rpms.study.description import RoadSpec, Study

SMOOTHER = rpms.MeasuringAlgorithm(method="smoother")


def _noisy_laser_sensors():
    """The paper's accelerometer noise, a laser with 0.2 mm of white noise,
    and no scale errors or bias, so the bound is a noise bound alone."""
    s = rpms.Sensors.paper()
    return dataclasses.replace(
        s,
        accelerometer=dataclasses.replace(s.accelerometer, scale_error=0.0, bias=0.0),
        laser=dataclasses.replace(s.laser, scale_error=0.0, noise_sd=2e-4),
    )


def _median_rms(vehicle, kmh, sensors, algorithm, length, runs, truth=None):
    road = RoadSpec().build(length + 20)
    errors = []
    for run in range(runs):
        m = rpms.simulate_measurement(truth or vehicle, road, kmh, sensors=sensors, algorithm=algorithm,
                                      distance=length, run=run)
        errors.append(m.compare().rms_error_mm)
    return float(np.median(errors))


@pytest.mark.parametrize("vehicle", [rpms.QuarterCar(), rpms.HalfCar()], ids=["quarter", "half"])
@pytest.mark.parametrize("kmh", [10, 30, 130])
def test_the_smoother_reaches_the_wiener_bound(vehicle, kmh):
    # Two independent computations of one figure: the smoother in the time
    # domain on simulated runs, the bound as a frequency-domain integral.
    sensors = _noisy_laser_sensors()
    achieved = _median_rms(vehicle, kmh, sensors, SMOOTHER, length=100.0, runs=6)
    bound = rpms.accuracy_bound(vehicle, kmh, sensors=sensors).bound_mm[0]
    assert achieved == pytest.approx(bound, rel=0.10)
    chain = _median_rms(vehicle, kmh, sensors, rpms.MeasuringAlgorithm(), length=100.0, runs=6)
    assert achieved < chain


def test_paper_system_at_10_kmh_meets_a_quarter_millimetre():
    paper = rpms.Sensors.paper()
    achieved = _median_rms(rpms.HalfCar(), 10, paper, SMOOTHER, length=25.0, runs=10)
    chain = _median_rms(rpms.HalfCar(), 10, paper, rpms.MeasuringAlgorithm(), length=25.0, runs=10)
    assert achieved <= 0.25
    assert achieved < 0.5 * chain


@pytest.mark.parametrize("kmh", [30, 60, 100, 130])
def test_paper_system_is_never_worse_than_the_chain(kmh):
    # Above 30 km/h both are at the floor the laser's and accelerometer's
    # scale errors set; a hundredth of a millimetre is the runs' noise.
    paper = rpms.Sensors.paper()
    achieved = _median_rms(rpms.HalfCar(), kmh, paper, SMOOTHER, length=25.0, runs=10)
    chain = _median_rms(rpms.HalfCar(), kmh, paper, rpms.MeasuringAlgorithm(), length=25.0, runs=10)
    assert achieved <= chain + 0.005


def _robust_medians(vehicle, kmh, tolerance, draws=8):
    paper = rpms.Sensors.paper()
    road = RoadSpec().build(45.0)
    alg = rpms.MeasuringAlgorithm(method="smoother", vehicle_tolerance=tolerance)
    chain, smooth = [], []
    for run, truth in enumerate(dynamics_draws(vehicle, 0.2, draws, seed=1)):
        # The smoother assumes ``vehicle``; the run drives ``truth``.
        m = rpms.simulate_measurement(truth, road, kmh, sensors=paper, distance=25.0, run=run)
        r = m.readings
        sm = for_algorithm(alg, vehicle, paper, kmh / 3.6)
        d, z, _ = rpms._core.chain_measure(alg._chain, r.acceleration, r.laser, r.time, r.distance, smoother=sm)
        n = min(z.size, m.reference.elevation.size)
        smooth.append(np.sqrt(np.mean((z[:n] - m.reference.elevation[:n]) ** 2)) * 1e3)
        chain.append(m.compare().rms_error_mm)
    return float(np.median(smooth)), float(np.median(chain))


#: Two cars besides the seed's, to vary the dynamics (illustrative parameter
#: sets, not particular vehicles): a van-like heavy one (2.6 t body, bounce
#: and pitch at 1.1 and 1.7 Hz) and a small light one (750 kg, 0.9 and 1.1 Hz).
HEAVY = rpms.HalfCar(m1=110.0, m2=130.0, m3=2600.0, i_pitch=5200.0, kf1=300e3, cf1=1000.0, kr1=600e3, cr1=2000.0,
                     kf2=70e3, cf2=6000.0, kr2=110e3, cr2=8000.0, a=1.6, b=1.9)
LIGHT = rpms.HalfCar(m1=32.0, m2=30.0, m3=750.0, i_pitch=1000.0, kf1=160e3, cf1=300.0, kr1=160e3, cr1=300.0,
                     kf2=17e3, cf2=1400.0, kr2=15e3, cr2=1200.0, a=0.9, b=1.45)
CARS = {"paper": rpms.HalfCar(), "heavy": HEAVY, "light": LIGHT}


@pytest.mark.parametrize("car", list(CARS))
@pytest.mark.parametrize("kmh", [10, 60])
def test_a_tolerant_smoother_survives_a_vehicle_off_by_20_percent(car, kmh):
    smooth, chain = _robust_medians(CARS[car], kmh, tolerance=0.2)
    assert smooth <= 1.02 * chain


def test_a_tolerant_smoother_survives_a_wrong_vehicle_at_130_kmh():
    smooth, chain = _robust_medians(rpms.HalfCar(), 130, tolerance=0.2)
    assert smooth <= 1.02 * chain


@pytest.mark.parametrize("car", ["heavy", "light"])
def test_other_cars_known_to_the_smoother_gain_as_the_paper_car_does(car):
    paper = rpms.Sensors.paper()
    achieved = _median_rms(CARS[car], 10, paper, SMOOTHER, length=25.0, runs=8)
    chain = _median_rms(CARS[car], 10, paper, rpms.MeasuringAlgorithm(), length=25.0, runs=8)
    assert achieved < 0.5 * chain


def test_a_smoother_sure_of_a_wrong_vehicle_is_worse_than_the_chain():
    # The reason for the tolerance: the exact-vehicle smoother trusts a
    # noiseless laser through the model, and a wrong model shows.
    smooth, chain = _robust_medians(rpms.HalfCar(), 30, tolerance=0.0)
    assert smooth > 2.0 * chain


def test_settings_are_checked_and_the_chain_has_one_spelling():
    assert rpms.MeasuringAlgorithm(method="chain") == rpms.MeasuringAlgorithm()
    with pytest.raises(ValueError, match="method"):
        rpms.MeasuringAlgorithm(method="kalman")
    with pytest.raises(ValueError, match="vehicle_tolerance"):
        rpms.MeasuringAlgorithm(vehicle_tolerance=0.1)
    with pytest.raises(ValueError, match="vehicle_tolerance"):
        rpms.MeasuringAlgorithm(method="smoother", vehicle_tolerance=1.5)
    with pytest.raises(ValueError, match="road"):
        rpms.MeasuringAlgorithm(method="smoother", smoother_road="Z")
    with pytest.raises(TypeError, match="vehicle"):
        smoother(rpms.FullCar(), rpms.Sensors.paper(), 10.0)
    with pytest.raises(ValueError, match="speed_mps"):
        smoother(rpms.HalfCar(), rpms.Sensors.paper(), 0.0)


@pytest.mark.parametrize("kmh, gain", [(10, 0.8), (30, 1.0)])
def test_a_pitch_gyro_fused_by_the_smoother_pins_down_the_rear_road(kmh, gain):
    # The rear road acts on the body through its pitch: a gyro of 1e-3 rad/s
    # per sample measures it, where without one the smoother leans on the
    # chain's raw profile at the rear wheel (measured 0.074 against 0.118 mm
    # at 10 km/h, 0.078 against 0.084 mm at 30 km/h). The chain gains
    # nothing from a gyro at constant speed.
    paper = rpms.Sensors.paper()
    gyro = dataclasses.replace(paper, gyro=rpms.Gyro(noise_sd=1e-3))
    fused = _median_rms(rpms.HalfCar(), kmh, gyro, SMOOTHER, length=25.0, runs=6)
    alone = _median_rms(rpms.HalfCar(), kmh, paper, SMOOTHER, length=25.0, runs=6)
    chain = _median_rms(rpms.HalfCar(), kmh, gyro, rpms.MeasuringAlgorithm(), length=25.0, runs=6)
    assert fused < gain * alone
    assert fused < chain


def test_with_a_gyro_a_noisy_accelerometer_no_longer_sets_the_error():
    # Twenty times the seed's accelerometer noise: the smoother alone is
    # millimetres off at 10 km/h; with the gyro the body's pitch and the
    # laser pin the road down to the scale errors' floor.
    paper = rpms.Sensors.paper()
    noisy = dataclasses.replace(paper, accelerometer=dataclasses.replace(
        paper.accelerometer, noise_sd=20 * paper.accelerometer.noise_sd))
    alone = _median_rms(rpms.HalfCar(), 10, noisy, SMOOTHER, length=25.0, runs=4)
    fused = _median_rms(rpms.HalfCar(), 10, dataclasses.replace(noisy, gyro=rpms.Gyro(noise_sd=1e-3)), SMOOTHER,
                        length=25.0, runs=4)
    assert alone > 0.5
    assert fused < 0.25 * alone


def test_a_gyro_is_refused_where_the_smoother_cannot_read_it():
    road = RoadSpec().build(45.0)
    gyro = rpms.Sensors.paper().replace(gyro=rpms.Gyro())
    with pytest.raises(ValueError, match="^gyro: a QuarterCar does not pitch"):
        rpms.simulate_measurement(rpms.QuarterCar(), road, 30, sensors=gyro,
                                  algorithm=SMOOTHER, distance=25.0)
    from rpms.sensors.datasheets import preset
    with pytest.raises(ValueError, match="^gyro: a gyro is read on encoder-triggered sensors"):
        rpms.simulate_measurement(rpms.HalfCar(), road, 30, sensors=preset("mems_point").replace(gyro=rpms.Gyro()),
                                  algorithm=SMOOTHER, distance=25.0)
    fused = smoother(rpms.HalfCar(), gyro, 10.0)
    plain = smoother(rpms.HalfCar(), rpms.Sensors.paper(), 10.0)
    t = np.arange(3000) * 1e-3
    s, acc, h = t * 10.0, np.full(t.size, 9.81), np.full(t.size, 0.3)
    chain = SMOOTHER._chain
    with pytest.raises(ValueError, match="^pitch_rate: the smoother's model measures a gyro"):
        rpms._core.chain_measure(chain, acc, h, t, s, smoother=fused)
    with pytest.raises(ValueError, match="^pitch_rate: the smoother's model has no gyro row"):
        rpms._core.chain_measure(chain, acc, h, t, s, smoother=plain, pitch_rate=np.zeros(t.size))
    with pytest.raises(ValueError, match="^pitch_rate"):
        rpms._core.chain_measure(chain, acc, h, t, s, smoother=fused, pitch_rate=np.zeros(t.size - 1))
    with pytest.raises(ValueError, match="^pitch_rate: only the smoother"):
        rpms._core.chain_measure(chain, acc, h, t, s, pitch_rate=np.zeros(t.size))


def test_where_the_smoother_does_not_run_yet_it_is_refused_by_name():
    with pytest.raises(ValueError, match="vehicles.full"):
        Study(algorithm=SMOOTHER, vehicles=(("full", rpms.FullCar()),))


def test_bad_readings_are_refused_not_panicked():
    sm = smoother(rpms.HalfCar(), rpms.Sensors.paper(), 10.0)
    t = np.arange(3000) * 1e-3
    s = t * 10.0
    acc = np.full(t.size, 9.81)
    h = np.full(t.size, 0.3)
    chain = SMOOTHER._chain
    with pytest.raises(ValueError, match="distance"):
        rpms._core.chain_measure(chain, acc, h, t, s[::-1].copy(), smoother=sm)
    with pytest.raises(ValueError, match="time"):
        rpms._core.chain_measure(chain, acc, h, np.zeros(t.size), s, smoother=sm)
    with pytest.raises(ValueError, match="acceleration"):
        rpms._core.chain_measure(chain, acc[:-1], h, t, s, smoother=sm)
    with pytest.raises(ValueError, match="distance"):
        rpms._core.chain_measure(chain, acc, h, t, np.zeros(t.size), smoother=sm)


def test_a_study_measures_with_the_smoother_as_a_single_run_does():
    from rpms.study.engine import build_batch

    study = Study(algorithm=SMOOTHER, speeds_kmh=(10.0, 60.0), draws=3)
    batch = build_batch(study)
    out = batch.run_range(0, batch.n_runs, 2)
    car = study.vehicles[0][1]
    road = study.roads[0].build(study.length + float(car.wheel_lags.max()) + 0.05, study.length)
    for run in range(batch.n_runs):
        kmh = study.speeds_kmh[run // study.draws]
        m = rpms.simulate_measurement(car, road, kmh, algorithm=SMOOTHER, distance=study.length, run=run,
                                      seed=study.seed)
        c = m.compare()
        assert out["rms_error_mm"][run] == pytest.approx(c.rms_error_mm, rel=1e-9)
        assert out["certification_pct"][run] == pytest.approx(c.certification_pct, rel=1e-9)


def test_a_study_of_datasheet_sensors_runs_the_smoother_on_their_intervals():
    from rpms.sensors.datasheets import PRESETS
    from rpms.study.engine import build_batch

    batch = build_batch(Study(algorithm=SMOOTHER, sensors=PRESETS["mems_point"](), speeds_kmh=(30.0,), draws=4))
    out = batch.run_range(0, batch.n_runs, 1)
    assert np.all(np.isfinite(out["rms_error_mm"])) and np.all(out["rms_error_mm"] < 0.5)


def test_logged_readings_are_smoothed_given_the_vehicle_and_sensors():
    road = RoadSpec().build(45.0)
    m = rpms.simulate_measurement(rpms.HalfCar(), road, 10, distance=25.0)
    r = m.readings
    args = dict(distance=r.distance, time=r.time)
    smoothed = rpms.measure(r.acceleration, r.laser, algorithm=SMOOTHER, vehicle=rpms.HalfCar(),
                            sensors=rpms.Sensors.paper(), **args)
    chain = rpms.measure(r.acceleration, r.laser, **args)
    ref = m.reference.elevation
    n = min(ref.size, smoothed.elevation.size, chain.elevation.size)
    rms = [np.sqrt(np.mean((p.elevation[:n] - ref[:n]) ** 2)) for p in (smoothed, chain)]
    assert rms[0] < 0.5 * rms[1]
    with pytest.raises(ValueError, match="vehicle"):
        rpms.measure(r.acceleration, r.laser, algorithm=SMOOTHER, **args)
    with pytest.raises(ValueError, match="vehicle"):
        rpms.measure(r.acceleration, r.laser, vehicle=rpms.HalfCar(), **args)
    with pytest.raises(ValueError, match="vehicle"):
        rpms.measuring.algorithm.measure_valid(r.acceleration, r.laser, algorithm=SMOOTHER, **args)
    # The robust chain's spike detector keeps the smoother's profile where
    # the readings hold none: a clean record gives it bit for bit.
    valid, used = rpms.measuring.algorithm.measure_valid(r.acceleration, r.laser, algorithm=SMOOTHER,
                                                         vehicle=rpms.HalfCar(), sensors=rpms.Sensors.paper(), **args)
    assert used.all()
    np.testing.assert_array_equal(valid.elevation, smoothed.elevation)


def test_logged_gyro_readings_are_fused_as_a_simulated_run_fuses_them():
    # rpms.measure on a run's own readings and gyro gives that run's
    # profile bit for bit; the gyro's noise comes from the sensors given.
    from rpms.measuring.system import gyro_reading

    sensors = rpms.Sensors.paper().replace(gyro=rpms.Gyro(noise_sd=1e-3))
    road = RoadSpec().build(45.0)
    m = rpms.simulate_measurement(rpms.HalfCar(), road, 10, sensors=sensors, algorithm=SMOOTHER, distance=25.0,
                                  run=3)
    r = m.readings
    rate = gyro_reading(m.simulation, sensors.gyro, 0, 3)
    args = dict(distance=r.distance, time=r.time, algorithm=SMOOTHER, vehicle=rpms.HalfCar())
    logged = rpms.measure(r.acceleration, r.laser, pitch_rate=rate, sensors=sensors, **args)
    np.testing.assert_array_equal(logged.elevation, m.measured.elevation)
    valid, used = rpms.measuring.algorithm.measure_valid(r.acceleration, r.laser, pitch_rate=rate, sensors=sensors,
                                                         **args)
    np.testing.assert_array_equal(valid.elevation, m.measured.elevation)
    with pytest.raises(ValueError, match="^sensors.gyro: the smoother fuses pitch_rate"):
        rpms.measure(r.acceleration, r.laser, pitch_rate=rate, sensors=rpms.Sensors.paper(), **args)
    with pytest.raises(ValueError, match="^pitch_rate: sensors has a gyro"):
        rpms.measure(r.acceleration, r.laser, sensors=sensors, **args)
    with pytest.raises(ValueError, match="^pitch_rate: needs one value per sample"):
        rpms.measure(r.acceleration, r.laser, pitch_rate=rate[:-1], sensors=sensors, **args)


def test_a_noiseless_accelerometer_is_smoothed_with_a_warning_not_refused():
    # Sensors.perfect() leaves the filter only its floors: it still runs,
    # and says that its covariances are then ill-conditioned.
    road = RoadSpec().build(45.0)
    with pytest.warns(rpms.PlausibilityWarning, match="^accelerometer: has no noise"):
        m = rpms.simulate_measurement(rpms.HalfCar(), road, 30, sensors=rpms.Sensors.perfect(), algorithm=SMOOTHER,
                                      distance=25.0)
    assert m.compare().rms_error_mm < 0.05
