"""The accuracy limit: the frequency-domain Wiener bound against the
steady-state Kalman smoother of a sampled state model (two independent
computations), the model-free bound against the measuring chain's achieved
error in simulation, the degenerate noiseless laser, the bands and bad
input."""

import math

import numpy as np
import pytest

import rpms
from rpms.measuring.bound import accuracy_bound
from rpms.study import Study, run_study

PAPER = rpms.Sensors.paper()
#: The paper's accelerometer with a datasheet's white noise and rate random
#: walk, and a laser with 50 um of noise per sample.
NOISY = PAPER.replace(accelerometer=rpms.Accelerometer(noise_sd=0.0196133, noise_density=2e-4, rate_random_walk=1e-4,
                                                                 sample_rate_hz=4000.0),
                      laser=rpms.LaserSensor(noise_sd=5e-5, resolution=1e-5))


@pytest.mark.parametrize("vehicle", [rpms.QuarterCar(), rpms.HalfCar.paper()], ids=["quarter", "half"])
@pytest.mark.parametrize("speed", [10.0, 60.0, 130.0])
def test_the_wiener_integral_and_the_riccati_smoother_agree_within_2_percent(vehicle, speed):
    freq = accuracy_bound(vehicle, speed, sensors=NOISY)
    riccati = accuracy_bound(vehicle, speed, sensors=NOISY, method="riccati")
    assert freq.bound_mm[0] > 0.01
    assert riccati.bound_mm[0] == pytest.approx(freq.bound_mm[0], rel=0.02)


def test_the_smoother_model_sees_the_sensors_offset_from_the_front_axle():
    # The sensors 0.5 m behind the CG: a delay line the two ways must share.
    freq = accuracy_bound(rpms.HalfCar.paper(), 40.0, sensors=NOISY, position=-0.5)
    riccati = accuracy_bound(rpms.HalfCar.paper(), 40.0, sensors=NOISY, position=-0.5, method="riccati")
    assert riccati.bound_mm[0] == pytest.approx(freq.bound_mm[0], rel=0.02)


@pytest.mark.parametrize("speed", [10.0, 30.0])
def test_the_model_free_bound_is_what_the_chain_achieves_on_accelerometer_noise(speed):
    # The chain double-integrates the accelerometer and adds the laser: with
    # only the seed's white accelerometer noise it is the model-free
    # estimator, so over a long road its RMS error is the bound's (the
    # detrend of a finite record takes a little more out).
    sensors = rpms.Sensors(accelerometer=rpms.Accelerometer(noise_sd=0.0196133), laser=rpms.LaserSensor())
    runs = run_study(Study(draws=40, speeds_kmh=(speed,), length=400.0, sensors=sensors), progress=False).runs
    achieved = math.sqrt(float(np.mean(runs.rms_error_mm**2)))
    bound = accuracy_bound(rpms.HalfCar.paper(), speed, sensors=sensors).model_free_mm[0]
    assert 0.93 * bound <= achieved <= 1.1 * bound


def test_a_noiseless_laser_makes_the_known_vehicle_bound_zero_and_the_others_say_why():
    got = accuracy_bound(None, [10.0, 60.0, 100.0])  # the seed's sensors: its laser has only a scale error
    np.testing.assert_array_equal(got.bound_mm, 0.0)
    assert np.all(got.model_free_mm > 0) and np.all(got.scale_floor_mm > 0)
    # The model-free bound falls with speed as the accelerometer's noise
    # density per sample does (v^-2 in RMS, seed's per-sample noise).
    ratio = got.model_free_mm[0] / got.model_free_mm[1]
    assert ratio == pytest.approx(36.0, rel=0.1)


@pytest.mark.parametrize("sensors", [PAPER, NOISY], ids=["paper", "noisy"])
def test_a_vehicle_known_within_tolerances_lies_between_known_and_no_model(sensors):
    # The chain's estimator is linear and needs no vehicle, so the best
    # linear estimator for a vehicle drawn within 20 % is at most as bad;
    # knowing the vehicle exactly is at least as good.
    got = accuracy_bound(None, [10.0, 60.0], sensors=sensors, vehicle_tolerance=0.2)
    assert np.all(got.bound_mm <= got.tolerant_mm * (1 + 1e-9))
    assert np.all(got.tolerant_mm <= got.model_free_mm * (1 + 1e-9))
    if sensors is PAPER:
        # The seed's noiseless laser: at 10 km/h a model within 20 % still
        # helps, though by no means as much as the exact one (bound 0).
        assert got.tolerant_mm[0] < 0.95 * got.model_free_mm[0]
        assert got.tolerant_mm[0] > 0.5 * got.model_free_mm[0]


def test_a_vanishing_tolerance_is_the_known_vehicle():
    exact = accuracy_bound(None, [10.0, 60.0], sensors=NOISY, vehicle_tolerance=0.0)
    np.testing.assert_array_equal(exact.tolerant_mm, exact.bound_mm)
    tiny = accuracy_bound(None, [10.0, 60.0], sensors=NOISY, vehicle_tolerance=1e-5)
    np.testing.assert_allclose(tiny.tolerant_mm, exact.bound_mm, rtol=1e-3)
    assert "tolerant_mm" not in accuracy_bound(None, 60.0).to_pandas().columns


def test_the_bands_add_up_to_the_total():
    got = accuracy_bound(rpms.HalfCar.paper(), [20.0, 90.0], sensors=NOISY)
    for i, speed in enumerate(got.speed_kmh):
        bands = got.bands[got.bands.speed_kmh == speed]
        for col in ("bound_mm", "model_free_mm", "scale_floor_mm", "reference_mm"):
            assert math.sqrt(float(np.sum(bands[col] ** 2))) == pytest.approx(getattr(got, col)[i], rel=0.01)
    frame = got.to_pandas()
    assert list(frame.speed_kmh) == [20.0, 90.0]
    assert list(frame.columns[1:]) == ["bound_mm", "model_free_mm", "scale_floor_mm", "reference_mm"]


def test_flicker_noise_raises_the_model_free_bound_at_low_speed():
    base = accuracy_bound(None, 20.0, sensors=NOISY).model_free_mm[0]
    flicker = NOISY.replace(accelerometer=rpms.Accelerometer(noise_sd=0.0196133, noise_density=2e-4,
                                                             rate_random_walk=1e-4, bias_instability=5e-4,
                                                             sample_rate_hz=4000.0))
    assert accuracy_bound(None, 20.0, sensors=flicker).model_free_mm[0] > 1.05 * base


@pytest.mark.parametrize("kwargs, error, name", [
    ({"speed_kmh": -5.0}, ValueError, "speed_kmh"),
    ({"speed_kmh": float("nan")}, ValueError, "speed_kmh"),
    ({"road": "Z"}, ValueError, "road"),
    ({"road": -1.0}, ValueError, "road"),
    ({"vehicle": rpms.FullCar()}, TypeError, "vehicle"),
    ({"vehicle": "half"}, TypeError, "vehicle"),
    ({"sensors": "paper"}, TypeError, "sensors"),
    ({"method": "exact"}, ValueError, "method"),
    ({"vehicle_tolerance": -0.1}, ValueError, "vehicle_tolerance"),
    ({"vehicle_tolerance": 1.5}, ValueError, "vehicle_tolerance"),
    ({"vehicle_tolerance": float("nan")}, ValueError, "vehicle_tolerance"),
    ({"method": "riccati", "road": (1e-6, 2.5)}, ValueError, "method"),
    ({"method": "riccati", "sensors": NOISY.replace(accelerometer=rpms.Accelerometer(noise_sd=0.02, bias_instability=1e-3, sample_rate_hz=4000.0))},
     ValueError, "method"),
])
def test_bad_input_names_the_parameter(kwargs, error, name):
    with pytest.raises(error, match=name):
        accuracy_bound(**kwargs)
