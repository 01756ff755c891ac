"""The 7-DOF full car: against the half car, its own transfer function
(matrices typed in here from the physics), measured on two tracks, lift-off,
varying speed."""

import numpy as np
import pytest

import rpms
from rpms import FullCar, TwoTrackRoad

from tests.vehicles.test_simulation import sampled_sine_response

CAR = FullCar.paper()


def full_car_state_space(car):
    """A, B, E of the full car assembled here from the deflection each spring
    sees (d = zs + x theta + y phi - z_wheel), independently of the core."""
    hf, hr = car.track_front / 2, car.track_rear / 2
    pos = [(car.a, hf), (car.a, -hf), (-car.b, hr), (-car.b, -hr)]
    ks = [car.ks_front] * 2 + [car.ks_rear] * 2
    cs = [car.cs_front] * 2 + [car.cs_rear] * 2
    kt = [car.kt_front] * 2 + [car.kt_rear] * 2
    ct = [car.ct_front] * 2 + [car.ct_rear] * 2
    M = np.diag([car.ms, car.i_pitch, car.i_roll, car.mu_front, car.mu_front, car.mu_rear, car.mu_rear])
    K, C = np.zeros((7, 7)), np.zeros((7, 7))
    Ky, Cy = np.zeros((7, 4)), np.zeros((7, 4))
    for i, (x, y) in enumerate(pos):
        g = np.zeros(7)
        g[:3] = 1.0, x, y
        g[3 + i] = -1.0
        K += ks[i] * np.outer(g, g)
        C += cs[i] * np.outer(g, g)
        K[3 + i, 3 + i] += kt[i]
        C[3 + i, 3 + i] += ct[i]
        Ky[3 + i, i], Cy[3 + i, i] = kt[i], ct[i]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((7, 7)), np.eye(7)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros((7, 4)), Mi @ Ky])
    E = np.vstack([np.zeros((7, 4)), Mi @ Cy])
    return A, B, E


def test_state_space_equals_the_physics():
    A, B, E = full_car_state_space(CAR)
    ss = CAR.state_space()
    np.testing.assert_allclose(ss.A, A, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ss.B, B, rtol=1e-12)
    np.testing.assert_allclose(ss.E, E, rtol=1e-12)


def test_modes_contain_the_half_car_and_roll():
    full = CAR.natural_frequencies()
    half = rpms.HalfCar.paper().natural_frequencies()
    assert len(full.frequency_hz) == 7
    for f in half.frequency_hz:
        assert np.min(np.abs(full.frequency_hz - f)) < 1e-9 * f
    # The extra body mode is roll: its shape is mostly phi.
    extra = [k for k, f in enumerate(full.frequency_hz) if np.min(np.abs(half.frequency_hz - f)) > 1e-6][0]
    shape = np.abs(full.shapes[:, extra])
    assert np.argmax(shape[:3]) == 2 and 0.5 < full.frequency_hz[extra] < 2.0


@pytest.mark.parametrize("method", ["exact", "rk4"])
def test_equal_tracks_give_the_half_car_response(method):
    road = rpms.Road.iso8608("C", length=40.0, seed=3)
    half = rpms.simulate(rpms.HalfCar.paper(), road, 70.0, method=method)
    full = rpms.simulate(CAR, TwoTrackRoad.same(road), 70.0, method=method)
    pairs = {"zs": "x3", "theta": "theta", "z_fl": "x1", "z_rr": "x2", "zs_dot": "x3_dot", "theta_dot": "theta_dot"}
    for f, h in pairs.items():
        want = half.state(h)
        assert np.max(np.abs(full.state(f) - want)) <= 1e-6 * np.max(np.abs(want)), f
    assert np.max(np.abs(full.state("phi"))) < 1e-12


@pytest.mark.parametrize("speed_kmh", [10, 60, 130])
@pytest.mark.parametrize("wavelength", [0.5, 2.0, 8.0, 30.0])
def test_sine_steady_state_matches_the_transfer_function(speed_kmh, wavelength):
    # Right track a quarter wavelength behind the left: bounce, pitch and roll.
    v = speed_kmh / 3.6
    h = 0.01 / v
    omega = 2 * np.pi * v / wavelength
    amp, shift = 0.01, np.pi / 2
    settle, window = 40.0, 5.0
    length = v * (settle + window) + CAR.wheelbase + 0.5
    road = TwoTrackRoad.from_roads(rpms.Road.sine(wavelength, amp, length=length),
                                   rpms.Road.sine(wavelength, amp, length=length, phase=-shift), 1.45)
    L = CAR.wheelbase
    delays = [0.0, shift / omega, L / v, L / v + shift / omega]
    want_amp = sampled_sine_response(*full_car_state_space(CAR), omega, h, delays)
    res = rpms.simulate(CAR, road, speed_kmh, method="exact")
    keep = res.t > settle
    phase = omega * res.t[keep] + 2 * np.pi * L / wavelength
    want = amp * np.imag(want_amp[None, :] * np.exp(1j * phase)[:, None])
    err = np.abs(res.states[keep] - want).max(axis=0) / (amp * np.abs(want_amp))
    assert err.max() < 1e-6, err


@pytest.mark.parametrize("speed_kmh", list(range(10, 131, 10)))
def test_perfect_sensors_measure_both_tracks(speed_kmh):
    road = TwoTrackRoad.iso8608("C", length=25.0 + CAR.wheelbase + 0.05, seed=5)
    alg = rpms.MeasuringAlgorithm(cutoff_wavelength=10.0)
    m = rpms.simulate_measurement(CAR, road, speed_kmh, sensors=rpms.Sensors.perfect(), algorithm=alg,
                                  distance=25.0, substeps=4)
    for track, c in m.compare().items():
        assert c.rms_error_mm < 0.05, (track, c.rms_error_mm)
        assert c.correlation_pct > 99.9
    # The two tracks are different profiles, and each is measured as its own.
    assert np.std(m.left.reference.elevation - m.right.reference.elevation) > 1e-3


def bump_road(height):
    left = rpms.Road.half_sine_bump(height, 0.3, position=CAR.wheelbase + 3.0, length=20.0)
    return TwoTrackRoad.from_roads(left, rpms.Road.flat(20.0), 1.45)


def test_a_large_bump_lifts_a_wheel_off():
    road = bump_road(0.08)
    on = rpms.simulate(CAR.replace(lift_off=True), road, 80.0, substeps=4)
    off = rpms.simulate(CAR, road, 80.0, substeps=4)
    assert np.all(on.tyre_forces >= 0.0)
    assert np.min(off.tyre_forces[:, 0]) < 0.0  # a linear tyre would pull
    flights = on.lift_offs()
    first = flights[flights.wheel == "fl"].iloc[0]
    # The front wheel meets the bump 3 m into the run and flies off its crest.
    assert first.duration_s > 1e-3 and 3.0 < first.start_m < 4.0, first
    assert set(flights.wheel) <= {"fl", "rl"}
    with pytest.raises(ValueError, match="exact"):
        rpms.simulate(CAR.replace(lift_off=True), road, 80.0, method="exact")


def test_lift_off_on_but_never_reached_leaves_the_linear_model():
    road = bump_road(0.005)
    on = rpms.simulate(CAR.replace(lift_off=True), road, 80.0, substeps=4)
    lin = rpms.simulate(CAR, road, 80.0, substeps=4)
    assert on.lift_offs().empty
    assert np.max(np.abs(on.states - lin.states)) <= 1e-9 * np.max(np.abs(lin.states))


@pytest.mark.parametrize("vehicle", [rpms.HalfCar.paper(), CAR])
def test_braking_run_measures_the_constant_speed_profile(vehicle):
    # 100 -> 20 km/h at constant deceleration over a 100 m patch (0.38 g; a
    # 25 m patch would need 1.5 g, beyond a tyre's grip).
    length = 100.0
    lead = float(vehicle.wheel_lags.max())
    road = rpms.Road.iso8608("C", length=length + lead + 0.05, seed=2)
    if isinstance(vehicle, FullCar):
        road = TwoTrackRoad.same(road)
    v0, v1 = 100.0, 20.0
    braking = lambda s: np.sqrt(v0**2 + (v1**2 - v0**2) * np.clip(s / length, 0, 1))  # noqa: E731
    alg = rpms.MeasuringAlgorithm(cutoff_wavelength=20.0)

    def rms_difference(sensors):
        kw = dict(sensors=sensors, algorithm=alg, distance=length)
        brake = rpms.simulate_measurement(vehicle, road, braking, **kw)
        steady = rpms.simulate_measurement(vehicle, road, 60.0, **kw)
        pairs = [(brake.left, steady.left), (brake.right, steady.right)] if isinstance(vehicle, FullCar) else [(brake, steady)]
        worst = 0.0
        for b, s in pairs:
            n = min(b.measured.elevation.size, s.measured.elevation.size)
            worst = max(worst, np.sqrt(np.mean((b.measured.elevation[:n] - s.measured.elevation[:n]) ** 2)) * 1e3)
        return worst, pairs[0][0].simulation

    corrected, sim = rms_difference(rpms.Sensors(gyro=rpms.Gyro()))
    assert corrected < 0.2, corrected
    assert sim.speeds[0] * 3.6 == pytest.approx(100.0) and sim.speeds[-1] * 3.6 == pytest.approx(20.0)
    assert np.min(sim.longitudinal_acceleration) < -3.0
    # The body dives under braking: the test is not vacuous.
    assert np.min(sim.state("theta")) < -0.01
    # Without a pitch measurement the accelerometer's a_x sin(theta) stays in
    # the profile: the physics the gyro is there for.
    uncorrected, _ = rms_difference(rpms.Sensors.perfect())
    assert uncorrected > 0.3, uncorrected


def test_pitch_correction_is_exact_for_the_projection():
    t = np.linspace(0, 3, 3001)
    s = 20 * t - 2 * t**2  # decelerating at 4 m/s^2
    theta = 0.01 * np.sin(5 * t)
    zdd = 0.3 * np.sin(7 * t)
    f = (zdd + 9.80665) * np.cos(theta) - (-4.0) * np.sin(theta)
    rate = 0.05 * np.cos(5 * t)
    got = rpms.measuring.algorithm.pitch_corrected(f, rate, t, s)
    # np.gradient is exact for a quadratic distance away from the ends.
    np.testing.assert_allclose(got[5:-5], zdd[5:-5] + 9.80665, rtol=0, atol=1e-6)


def test_measuring_points_can_sit_anywhere_across():
    road = TwoTrackRoad.iso8608("C", length=25.0 + CAR.wheelbase + 0.05, seed=5)
    alg = rpms.MeasuringAlgorithm(cutoff_wavelength=10.0)
    inner = rpms.Sensors(lateral=(0.3, -0.3))
    m = rpms.simulate_measurement(CAR, road, 60.0, sensors=inner, algorithm=alg, distance=25.0, substeps=4)
    perfect = rpms.simulate_measurement(CAR, road, 60.0, sensors=rpms.Sensors.perfect().replace(lateral=(0.3, -0.3)),
                                        algorithm=alg, distance=25.0, substeps=4)
    for c in perfect.compare().values():
        assert c.rms_error_mm < 0.05
    # The reference of an inner point lies between the two track references.
    outer = rpms.simulate_measurement(CAR, road, 60.0, sensors=rpms.Sensors.perfect(), algorithm=alg, distance=25.0)
    w = (0.725 - 0.3) / 1.45
    want = (1 - w) * outer.left.reference.elevation + w * outer.right.reference.elevation
    np.testing.assert_allclose(perfect.left.reference.elevation, want, atol=1e-12)
    assert m.left.compare().correlation_pct > 99.0
    with pytest.raises(ValueError, match="lateral"):
        rpms.Sensors(lateral=(-0.3, 0.3))


def test_speed_given_against_time():
    # 90 km/h falling by 10 km/h each second, given as a function of time.
    profile = rpms.vehicles.simulation.speed_from_time(lambda t: 90.0 - 10.0 * t, 4.0)
    road = rpms.Road.iso8608("C", length=80.0, seed=1)
    sim = rpms.simulate(rpms.HalfCar.paper(), road, profile, distance=60.0)
    want = 90.0 - 10.0 * sim.t
    assert np.max(np.abs(sim.speeds * 3.6 - want)) < 1e-3
    np.testing.assert_allclose(np.diff(sim.distance), 0.01)
    assert np.allclose(sim.longitudinal_acceleration[5:-5], -10.0 / 3.6, atol=1e-3)
