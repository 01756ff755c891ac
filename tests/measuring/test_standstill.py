"""Low speed and standstills: a speed given against time that stops
(rpms.TimedSpeed), the simulation that keeps sampling a standing car on a
clock, and both estimators on records whose distance stands still."""

import dataclasses

import numpy as np
import pytest

import rpms
from rpms.sensors.datasheets import PRESETS
from rpms.study.description import RoadSpec
from rpms.units import KMH_PER_MPS

SMOOTHER = rpms.MeasuringAlgorithm(method="smoother")
CHAIN = rpms.MeasuringAlgorithm()


def _stop_and_go(kmh, standstill_s, cruise_m=12.5):
    cruise_s = cruise_m / (kmh / KMH_PER_MPS)
    return rpms.TimedSpeed.stop_and_go(kmh, standstill_s, before_s=cruise_s, after_s=cruise_s)


def _median_rms(vehicle, speed, sensors, algorithm, runs, distance=None):
    errors = []
    for run in range(runs):
        road = RoadSpec(seed=run).build(120.0)
        m = rpms.simulate_measurement(vehicle, road, speed, sensors=sensors, algorithm=algorithm, run=run,
                                      distance=distance)
        errors.append(m.compare().rms_error_mm)
    return float(np.median(errors))


def test_stop_and_go_samples_by_distance_and_on_the_clock_while_standing():
    profile = _stop_and_go(10, 5.0)
    d, t, v, ax = profile.samples(1e3, 0.01)
    brake = (10 / KMH_PER_MPS) / 1.5
    pull = (10 / KMH_PER_MPS) / 1.0
    # The distance the profile covers, by hand: two cruises and two ramps.
    assert d[-1] == pytest.approx(25.0 + 0.5 * (10 / KMH_PER_MPS) * (brake + pull), rel=1e-12)
    assert np.all(np.diff(t) > 0) and np.all(np.diff(d) >= 0)
    assert np.diff(t).max() <= profile.clock_s * (1 + 1e-9)
    standing = np.diff(d) == 0
    assert standing.sum() == pytest.approx(5.0 / profile.clock_s, abs=1)
    assert np.all(v[1:][standing] == 0) and np.all(ax[1:][standing] == 0)
    # Every multiple of 1 cm is a sample, at the time the car reaches it.
    cm = np.round(d / 0.01)
    on_grid = np.abs(d - cm * 0.01) < 1e-12
    assert np.array_equal(np.unique(cm[on_grid]), np.arange(int(d[-1] / 0.01) + 1))
    cruise_s = 12.5 / (10 / KMH_PER_MPS)
    k = np.searchsorted(d, 1.0)
    assert t[k] == pytest.approx(1.0 / (10 / KMH_PER_MPS), rel=1e-12) and t[k] < cruise_s


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(time_s=[0, 1, 1], speed_kmh=[1, 1, 1]), "time_s"),
        (dict(time_s=[1, 2], speed_kmh=[1, 1]), "time_s"),
        (dict(time_s=[0, 1], speed_kmh=[1, -1]), "speed_kmh"),
        (dict(time_s=[0, 1], speed_kmh=[0, 0]), "speed_kmh"),
        (dict(time_s=[0, 1], speed_kmh=[1, 2, 3]), "speed_kmh"),
        (dict(time_s=[0, 1], speed_kmh=[1, np.nan]), "speed_kmh"),
        (dict(time_s=[0, 1], speed_kmh=[1, 1], clock_s=0), "clock_s"),
    ],
)
def test_bad_timed_speeds_are_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        rpms.TimedSpeed(**kwargs)


def test_a_profile_longer_than_the_road_is_refused():
    road = RoadSpec().build(30.0)
    with pytest.raises(ValueError, match="speed_kmh"):
        rpms.simulate(rpms.HalfCar(), road, _stop_and_go(10, 1.0))
    with pytest.raises(ValueError, match="exact"):
        rpms.simulate(rpms.HalfCar(), road, _stop_and_go(10, 1.0), method="exact", distance=10.0)


def test_a_standing_car_comes_to_rest_on_its_springs():
    # Stopped for 5 s, the car settles: the body's and axles' velocities
    # decay with the suspension's damping (body modes of about 1 Hz, damped
    # a few tenths), and nothing moves the road under it.
    car = rpms.HalfCar(cg_height=0.0)
    sim = rpms.simulate(car, RoadSpec().build(120.0), _stop_and_go(10, 5.0))
    standing = np.flatnonzero(np.diff(sim.distance) == 0) + 1
    assert standing.size > 900
    end = standing[-1]
    rates = [n for n in sim.state_names if n.endswith("_dot")]
    for name in rates:
        assert abs(sim.state(name)[end]) < 1e-4, name
    assert np.ptp(sim.wheel_road[standing], axis=0).max() == 0.0


def test_the_chain_takes_a_bias_out_over_a_standstill_exactly():
    # A bias alone, on a car that cannot pitch (a body that pitches tilts
    # the accelerometer into the braking): its double integral is a parabola
    # in time, which the standstill's settling and the detrend take out
    # exactly, so the profile is the reference to the integration's own
    # error (under 1 um here, as without the bias).
    sensors = rpms.Sensors.perfect().only("acc_bias").replace(
        accelerometer=dataclasses.replace(rpms.Sensors.perfect().accelerometer, bias=0.5))
    road = RoadSpec().build(120.0)
    m = rpms.simulate_measurement(rpms.QuarterCar(), road, _stop_and_go(10, 5.0), sensors=sensors)
    assert m.compare().rms_error_mm < 2e-3
    # Without the settling, the stop's 5 s of bias read as a step and a
    # kink: merged into their first sample, the same readings are off by
    # millimetres.
    r = m.readings
    keep = np.concatenate([[True], np.diff(r.distance) > 0])
    d, z, _ = rpms._core.chain_measure(CHAIN._chain, r.acceleration[keep], r.laser[keep], r.time[keep],
                                       r.distance[keep])
    assert np.sqrt(np.mean((z - m.reference.elevation) ** 2)) > 1e-3


@pytest.mark.parametrize("kmh", [10, 30])
@pytest.mark.parametrize("algorithm", [CHAIN, SMOOTHER], ids=["chain", "smoother"])
def test_a_five_second_standstill_costs_at_most_half_again(kmh, algorithm):
    # The standstill against the same run without it (braking to 0 and
    # pulling away at once): the stop's own cost, seed sensors. The car's
    # CG height is 0 so that braking does not pitch it; the pitch a real
    # car's braking adds is the next test's.
    car = rpms.HalfCar(cg_height=0.0)
    sensors = rpms.Sensors.paper()
    stopping = _median_rms(car, _stop_and_go(kmh, 5.0), sensors, algorithm, runs=6)
    rolling = _median_rms(car, _stop_and_go(kmh, 0.0), sensors, algorithm, runs=6)
    assert stopping <= 1.5 * rolling


def test_a_pitch_gyro_keeps_the_chain_through_a_real_stop():
    # The seed car's CG height pitches its body under braking, which tilts
    # the accelerometer into the deceleration; a pitch gyro corrects it.
    car = rpms.HalfCar()
    gyro = dataclasses.replace(rpms.Sensors.paper(), gyro=rpms.Gyro())
    stopping = _median_rms(car, _stop_and_go(10, 5.0), gyro, CHAIN, runs=6)
    rolling = _median_rms(car, _stop_and_go(10, 0.0), gyro, CHAIN, runs=6)
    blind = _median_rms(car, _stop_and_go(10, 5.0), rpms.Sensors.paper(), CHAIN, runs=6)
    assert stopping <= 1.5 * rolling
    assert blind > 2 * stopping


def test_time_sampled_sensors_refuse_a_standstill():
    with pytest.raises(ValueError, match="speed_kmh.*stands still"):
        rpms.simulate_measurement(rpms.HalfCar(cg_height=0.0), RoadSpec().build(120.0), _stop_and_go(30, 1.0),
                                  sensors=PRESETS["mems_point"]())


def test_the_smoother_takes_the_braking_pitch_from_the_encoder():
    # The seed car brakes to a stop: its CG pitches the body by some
    # 14 mrad, which the chain without a gyro reads as road; the smoother
    # drives its model with the encoder's deceleration instead.
    car = rpms.HalfCar()
    sensors = rpms.Sensors.paper()
    smoothed = _median_rms(car, _stop_and_go(10, 5.0), sensors, SMOOTHER, runs=6)
    chain = _median_rms(car, _stop_and_go(10, 5.0), sensors, CHAIN, runs=6)
    assert smoothed < 0.5 * chain


@pytest.mark.parametrize("kmh, standstill_s", [(10, 5.0), (10, 0.0), (30, 0.0)])
def test_the_smoother_reads_the_scale_errors_through_the_braking(kmh, standstill_s):
    # Braking dives the seed car's body by centimetres: a laser scale error
    # of some percent reads that as a millimetre of road, and an
    # accelerometer's as an error acceleration. On a record whose speed
    # varies, the smoother gives each a state read through what the
    # braking drives: the same readings measured with and without them
    # (medians of 4 runs, with and without: 1.12 and 2.33 mm at 10 km/h with
    # the stop, 0.48 and 2.31 without it, 0.51 and 2.05 at 30 km/h; with a
    # stop at 30 km/h, 0.38 and 0.49).
    from rpms.measuring.smoother import smoother

    car, sensors = rpms.HalfCar(), rpms.Sensors.paper()
    errors = {True: [], False: []}
    for run in range(4):
        m = rpms.simulate_measurement(car, RoadSpec(seed=run).build(120.0), _stop_and_go(kmh, standstill_s), sensors=sensors,
                                      algorithm=SMOOTHER, run=run)
        r = m.readings
        speed = (r.distance[-1] - r.distance[0]) / (r.time[-1] - r.time[0])
        for varying in errors:
            d, z, _ = rpms._core.chain_measure(SMOOTHER._chain, r.acceleration, r.laser, r.time, r.distance,
                                               smoother=smoother(car, sensors, speed, varying_speed=varying))
            n = min(z.size, m.reference.elevation.size)
            errors[varying].append(1e3 * np.sqrt(np.mean((z[:n] - m.reference.elevation[:n]) ** 2)))
    with_states, without = np.median(errors[True]), np.median(errors[False])
    assert with_states < 0.6 * without
    assert with_states < 1.3


def test_the_braking_input_is_the_vehicles():
    # The pitch moment per m/s^2 of a CG h above the road, m h / I (rad/s^2),
    # on the pitch rate; nothing on a quarter car.
    car = rpms.HalfCar()
    col = rpms._core.longitudinal_column(car._core_model, car.cg_height)
    assert col[car.state_names.index("theta_dot")] == pytest.approx(car.m3 * car.cg_height / car.i_pitch)
    assert np.count_nonzero(col) == 1
    assert not np.any(rpms._core.longitudinal_column(rpms.QuarterCar()._core_model, 0.5))
    with pytest.raises(ValueError, match="cg_height"):
        rpms._core.longitudinal_column(car._core_model, -1.0)
