"""Calibration (rpms.protocols.calibration) against independent answers: the spread of
the estimates over 1000 devices against the uncertainty the checks predict,
the corrections as the single-run and batch paths apply them, the bounce
test against the IRI of the residual it must leave, the study file's
``[calibration]`` table, and the accuracy targets with the paper's sensors
calibrated."""

import dataclasses

import numpy as np
import pytest

import rpms
from rpms import _core
from rpms.protocols.calibration import (BlockCheck, BounceCheck, Calibration, EncoderCheck, FlipCheck, block_test,
                                        bounce_test, calibrate)
from rpms.measuring.system import sensor_truth
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.sensors.models import Accelerometer, DistanceEncoder, LaserSensor, Sensors
from rpms.vehicles.simulation import simulate
from rpms.study import RoadSpec, Study, run_study
from rpms.io.toml import dumps
from rpms.vehicles.models import HalfCar
from tests.study.test_description import random_calibration

G = _core.GRAVITY


# ------------------------------------------------------------ estimates
def _spread(sensors, calibration, picks, n=1000):
    """Per pick (estimate, sd, planted term): the observed sd of the error
    over ``n`` devices, the mean predicted sd, and the mean error."""
    results = [calibrate(sensors, calibration, seed=3, run=k) for k in range(n)]
    out = {}
    for est, sd, term in picks:
        err = np.array([getattr(r, est) - r.drawn[term] for r in results]) if term else \
            np.array([getattr(r, est) for r in results])
        out[est] = (err.std(ddof=1), np.mean([getattr(r, sd) for r in results]), err.mean())
    return out


@pytest.mark.parametrize("sensors", [Sensors.paper(), Sensors(accelerometer=Accelerometer.paper(),
                                                              laser=LaserSensor(scale_error=rpms.Uniform(-0.03, 0.03),
                                                                                noise_sd=5e-5))])
def test_planted_scale_errors_are_recovered_within_the_predicted_uncertainty(sensors):
    """Over 1000 drawn devices the observed spread of (estimated - planted)
    laser and accelerometer scale (and the accelerometer's bias) agrees with
    the predicted standard uncertainty within 10 %, and the mean error is
    within 3 sd / sqrt(1000) of 0."""
    cal = Calibration(laser=BlockCheck(), accelerometer=FlipCheck())
    picks = [("laser_scale", "laser_scale_sd", "laser_scale_error"), ("acc_scale", "acc_scale_sd", "acc_scale_error"),
             ("acc_bias", "acc_bias_sd", "acc_bias")]
    for name, (observed, predicted, mean) in _spread(sensors, cal, picks).items():
        assert predicted > 0, name
        assert abs(observed / predicted - 1) < 0.10, (name, observed, predicted)
        assert abs(mean) < 3 * observed / np.sqrt(1000), (name, mean, observed)


def test_encoder_check_recovers_the_scale_within_its_predicted_uncertainty():
    sensors = dataclasses.replace(Sensors.paper(), encoder=DistanceEncoder(scale_error=rpms.Uniform(-0.01, 0.01)))
    cal = Calibration(encoder=EncoderCheck(tolerance_m=0.05))
    observed, predicted, mean = _spread(sensors, cal, [("encoder_scale", "encoder_scale_sd", "encoder_scale_error")])[
        "encoder_scale"]
    # Independent answer: a length uniform on +-0.05 m over 528 ft.
    assert predicted == pytest.approx(0.05 / np.sqrt(3) / 160.9344, rel=0.011)
    assert abs(observed / predicted - 1) < 0.10 and abs(mean) < 3 * observed / np.sqrt(1000)


def test_a_calibrated_device_is_left_with_small_residual_errors():
    for run in range(20):
        r = calibrate(Sensors.paper(), Calibration.operator(), seed=0, run=run)
        assert abs(r.residual_laser_scale_error) < 4 * r.laser_scale_sd + 1e-12
        assert abs(r.residual_acc_scale_error) < 4 * r.acc_scale_sd
        assert abs(r.residual_acc_bias) < 4 * r.acc_bias_sd
        assert r.bounce_passed
    # The bounce test alone sets no correction: identity corrections, no estimates.
    r = calibrate(Sensors.paper(), Calibration(bounce=BounceCheck()))
    assert r.corrections == rpms.protocols.calibration.Corrections() and r.laser_scale == 0.0 and r.bounce_passed


# ---------------------------------------------------------- corrections
def _truth(n=3000, dx=0.01, v=15.0):
    t = np.arange(n) * dx / v
    f = G + 0.4 * np.sin(7 * t) + 0.05 * np.cos(40 * t)
    h = 0.3 + 0.003 * np.sin(3 * t)
    return f, h, t, t * v


@pytest.mark.parametrize("sensors", [
    Sensors.paper(),
    Sensors(accelerometer=dataclasses.replace(Accelerometer.paper(), resolution=0.004, sample_rate_hz=2000.0),
            laser=LaserSensor(scale_error=0.01, noise_sd=1e-4, resolution=1e-5)),
])
def test_single_run_corrections_are_reading_less_offset_times_gain_exactly(sensors):
    c = {"acc_offset": 0.31, "acc_gain": 0.987, "laser_offset": -0.002, "laser_gain": 1.021, "distance_gain": 0.993}
    plain, drawn = _core.read_sensors(_truth(), sensors._spec(), 4, 7, 0.01)
    fixed, again = _core.read_sensors(_truth(), sensors._spec(), 4, 7, 0.01, corrections=c)
    assert drawn == again
    np.testing.assert_array_equal(fixed["acceleration"], (plain["acceleration"] - 0.31) * 0.987)
    np.testing.assert_array_equal(fixed["laser"], (plain["laser"] + 0.002) * 1.021)
    np.testing.assert_array_equal(fixed["distance"], plain["distance"] * 0.993)
    same, _ = _core.read_sensors(_truth(), sensors._spec(), 4, 7, 0.01, corrections={})
    np.testing.assert_array_equal(same["acceleration"], plain["acceleration"])


def _study(**kw):
    base = dict(roads=(RoadSpec("C"),), speeds_kmh=(30.0, 90.0), draws=40, length=25.0)
    return Study(**{**base, **kw})


def test_the_identity_calibration_leaves_a_study_bitwise_unchanged():
    # The bounce test alone sets no correction: its draws must not move the study's.
    plain = run_study(_study(), progress=False).runs
    none = run_study(_study(calibration=Calibration(bounce=BounceCheck())), progress=False).runs
    metrics = ["rms_error_mm", "max_error_mm", "correlation_pct", "reference_rms_mm"]
    np.testing.assert_array_equal(plain[metrics].to_numpy(), none[metrics].to_numpy())


def test_a_calibrated_study_measures_the_same_devices_with_smaller_errors():
    plain = run_study(_study(), progress=False).runs
    cal = run_study(_study(calibration=Calibration.operator()), progress=False).runs
    drawn = list(Sensors.drawn_terms())
    np.testing.assert_array_equal(plain[drawn].to_numpy(), cal[drawn].to_numpy())
    assert cal.rms_error_mm.mean() < 0.3 * plain.rms_error_mm.mean()


# --------------------------------------------------------------- bounce
def _with_scales(laser: float, acc: float = 0.0) -> Sensors:
    return Sensors(accelerometer=Accelerometer(scale_error=acc), laser=LaserSensor(scale_error=laser))


def test_bounce_passes_a_perfect_device_and_fails_one_with_a_large_laser_scale_error():
    """The bounce leaves ``-(e_laser - e_acc) z(t)`` with ``z = a (1 - cos
    2 pi f t)``: its IRI (rpms.iri on that residual, detrended by a
    quadratic in time with numpy) per unit mismatch sets the mismatch at
    which the test fails."""
    check = BounceCheck()
    only = Calibration(bounce=check)
    v = check.speed_kmh / 3.6
    x = np.arange(int(check.length_m / check.dx_m) + 1) * check.dx_m
    t = x / v
    z = check.amplitude_m * (1 - np.cos(2 * np.pi * check.frequency_hz * t))
    flat = z - np.polyval(np.polyfit(t, z, 2), t)
    per_unit = rpms.iri(flat, dx=check.dx_m).iri
    threshold = check.limit_m_per_km / per_unit
    perfect = calibrate(Sensors.perfect(), only)
    assert perfect.bounce_passed and perfect.bounce_iri_m_per_km < 0.01 * check.limit_m_per_km
    for laser, acc in [(0.15, 0.0), (0.5 * threshold, 0.0), (2 * threshold, 0.0), (0.0, -2 * threshold),
                       (0.05, 0.05)]:
        r = calibrate(_with_scales(laser, acc), only)
        expected = abs(laser - acc) * per_unit
        assert r.bounce_iri_m_per_km == pytest.approx(expected, rel=0.02, abs=5e-4), (laser, acc)
        assert r.bounce_passed == (abs(laser - acc) < threshold), (laser, acc, threshold)
    # The block check corrects the laser before the bounce: it then passes.
    assert calibrate(_with_scales(0.15), Calibration(laser=BlockCheck(), bounce=check)).bounce_passed


# ----------------------------------------------------------- bad input
@pytest.mark.parametrize("make, name", [
    (lambda: Calibration(laser=BlockCheck(tolerance_m=-1e-4)), "calibration.laser.tolerance_m"),
    (lambda: Calibration(laser=BlockCheck(heights_m=())), "calibration.laser.heights_m"),
    (lambda: Calibration(laser=BlockCheck(heights_m=(0.0, float("nan")))), "calibration.laser.heights_m"),
    (lambda: Calibration(laser=BlockCheck(readings=0)), "calibration.laser.readings"),
    (lambda: Calibration(encoder=EncoderCheck(distance_m=0.0)), "calibration.encoder.distance_m"),
    (lambda: Calibration(encoder=EncoderCheck(tolerance_m=float("nan"))), "calibration.encoder.tolerance_m"),
    (lambda: Calibration(accelerometer=FlipCheck(samples=0)), "calibration.accelerometer.samples"),
    (lambda: Calibration(bounce=BounceCheck(speed_kmh=float("nan"))), "calibration.bounce.speed_kmh"),
    (lambda: Calibration(bounce=BounceCheck(limit_m_per_km=-1.0)), "calibration.bounce.limit_m_per_km"),
    (lambda: Calibration.from_dict({"laser": {"tolerance": 1e-5}}), "calibration.laser.tolerance"),
    (lambda: Calibration.from_dict({"gyro": {}}), "calibration.gyro"),
])
def test_bad_checks_are_refused_naming_the_field(make, name):
    with pytest.raises((ValueError, TypeError)) as e:
        make()
    assert str(e.value).startswith(name), str(e.value)


def test_bad_calibration_inputs_reach_no_engine():
    with pytest.raises(TypeError, match="^calibration:"):
        _study(calibration={"laser": {}})
    with pytest.raises(ValueError, match="^calibration.laser.tolerance_m:"):
        _core.Batch([(_truth(), np.arange(3000) * 0.01, np.zeros(3000))], Sensors.paper()._spec(),
                    MeasuringAlgorithm(cutoff_wavelength=5.0)._chain, 2, 0, calibration={"laser": {"tolerance_m": -1.0}})
    with pytest.raises(ValueError, match="^calibration.laser.heights_m:"):  # a block outside the laser's range
        run_study(_study(calibration=Calibration(laser=BlockCheck(heights_m=(0.0, 0.25)))), progress=False)
    with pytest.raises(ValueError, match="^acc_gain:"):
        _core.read_sensors(_truth(), Sensors.paper()._spec(), 0, 0, corrections={"acc_gain": 0.0})


# ----------------------------------------------------------- study file
def test_calibration_round_trips_through_the_study_file_and_is_part_of_its_identity(tmp_path):
    rng = np.random.default_rng(12)
    base = _study()
    seen = {base.config_hash()}
    for k in range(60):
        study = base.replace(calibration=random_calibration(rng))
        path = tmp_path / f"s{k}.toml"
        study.to_toml(path)
        back = Study.from_toml(path)
        assert back == study and back.config_hash() == study.config_hash()
        seen.add(study.config_hash())
        # Every single field changes the hash.
        for name in rpms.protocols.calibration.CHECKS:
            check = getattr(study.calibration, name)
            for f in dataclasses.fields(check) if check is not None else ():
                value = getattr(check, f.name)
                changed = value[:-1] + (value[-1] * 1.5 + 1e-3,) if isinstance(value, tuple) else \
                    (value + 1 if isinstance(value, int) else value * 1.5 + 1e-3)
                if f.name == "tolerance_m":  # a looser tolerance could pass the most a check accepts
                    changed = 0.5 * value if value > 0 else 1e-9
                other = dataclasses.replace(study.calibration, **{name: dataclasses.replace(check, **{f.name: changed})})
                assert study.replace(calibration=other).config_hash() != study.config_hash(), (name, f.name)
            if check is not None and sum(getattr(study.calibration, n) is not None for n in
                                         rpms.protocols.calibration.CHECKS) == 1:
                continue  # the only check: dropping it leaves no calibration, refused
            dropped = dataclasses.replace(study.calibration, **{name: None if check is not None else
                                                                rpms.protocols.calibration.CHECKS[name]()})
            assert study.replace(calibration=dropped).config_hash() != study.config_hash(), name
    assert len(seen) > 50
    # An uncalibrated study writes no [calibration] table (its hash is as before).
    assert "calibration" not in base.to_dict() and "[calibration" not in dumps(base.to_dict())


def test_the_example_study_file_reads():
    study = Study.from_toml("examples/study_calibrated.toml")
    assert study.calibration == Calibration(laser=BlockCheck(), accelerometer=FlipCheck(), encoder=EncoderCheck(),
                                            bounce=dataclasses.replace(BounceCheck(), limit_m_per_km=0.1263))


# -------------------------------------------------------------- targets
SPEEDS = (10.0, 20.0, 40.0, 60.0, 90.0, 130.0)


@pytest.fixture(scope="module")
def rms_pct():
    """Mean RMS error (% of the profile's RMS) per (road, speed) over 200
    devices on 25 m sections: the paper's sensors calibrated, the same
    uncalibrated, and noise only (uncalibrated)."""
    paper = Sensors.paper()
    out = {}
    for label, sensors, cal in [("cal", paper, Calibration.operator()), ("uncal", paper, None),
                                ("noise", paper.only("acc_noise_sd", "laser_noise_sd"), None)]:
        runs = run_study(Study(roads=tuple(RoadSpec(c) for c in "BCDE"), speeds_kmh=SPEEDS, draws=200,
                               sensors=sensors, calibration=cal), progress=False).runs
        pct = 100 * runs.rms_error_mm / runs.reference_rms_mm
        out[label] = pct.groupby([runs.road, runs.speed_kmh]).mean()
    return out


def test_calibrated_paper_sensors_meet_the_rms_target_at_40_to_130_kmh(rms_pct):
    high = [(r, v) for r in "BCDE" for v in SPEEDS if v >= 40]
    assert all(rms_pct["cal"][k] <= 1.0 for k in high), rms_pct["cal"]
    # The target has teeth: uncalibrated, the scale errors set about 2 %.
    assert all(rms_pct["uncal"][k] > 1.5 for k in high), rms_pct["uncal"]


def test_calibrated_paper_sensors_at_low_speed_are_within_20_pct_of_noise_only(rms_pct):
    low = [(r, v) for r in "BCDE" for v in SPEEDS if v < 40]
    ratio = {k: rms_pct["cal"][k] / rms_pct["noise"][k] for k in low}
    assert all(abs(x - 1) <= 0.2 for x in ratio.values()), ratio


def _iri_errors(sensors, calibration, road_class, speed, runs, length=200.0):
    """IRI error (%) of ``runs`` devices over one ``length`` m section, each
    calibrated as the study engine calibrates run ``r`` (seed 0)."""
    alg = MeasuringAlgorithm()
    car = HalfCar()
    sim = simulate(car, RoadSpec(road_class).build(length + float(car.wheel_lags.max()) + 0.05), speed,
                   distance=length)
    truth = sensor_truth(sim, sensors)
    ref = alg.reference(truth.road_under_sensor, truth.time, truth.distance)
    iri_ref = rpms.iri(ref.elevation, dx=alg.dx).iri
    errors = []
    for run in range(runs):
        c = None if calibration is None else dataclasses.asdict(calibrate(sensors, calibration, 0, run).corrections)
        raw, _ = _core.read_sensors(truth.arrays(), sensors._spec(), 0, run, alg.dx, corrections=c)
        assert raw["acc_saturated"] == 0
        _, z, _ = _core.chain_measure(alg._chain, raw["acceleration"], raw["laser"], raw["time"], raw["distance"])
        errors.append(100 * (rpms.iri(z, dx=alg.dx).iri - iri_ref) / iri_ref)
    return np.abs(errors)


#: (class, speeds) of the IRI target. Class E above 90 km/h is left out: on
#: 200 m there even perfect sensors miss the IRI by 0.42 % at 100 km/h and
#: 4.5 % at 110 km/h (the body pitches: the accelerometer reads (z'' + g)
#: cos(theta)), and the paper's +-2 g accelerometer saturates on some
#: devices, which no calibration corrects (measured: see the report).
IRI_CASES = [("B", (20.0, 60.0, 90.0, 130.0)), ("C", (20.0, 60.0, 90.0, 130.0)), ("D", (20.0, 60.0, 90.0, 130.0)),
             ("E", (20.0, 60.0, 90.0))]


@pytest.mark.parametrize("road_class, speeds", IRI_CASES)
def test_calibrated_paper_sensors_meet_the_iri_target_on_200_m_sections(road_class, speeds):
    """|IRI error| <= 1 % in 95 % of runs (200 devices per case; no sample
    saturates), where uncalibrated fewer than half the runs are."""
    for speed in speeds:
        cal = _iri_errors(Sensors.paper(), Calibration.operator(), road_class, speed, 200)
        assert np.mean(cal <= 1.0) >= 0.95, (road_class, speed, np.quantile(cal, 0.95))
    uncal = _iri_errors(Sensors.paper(), None, road_class, 60.0, 200)
    assert np.mean(uncal <= 1.0) < 0.5  # today's figure: up to about 3 %


def test_a_calibrated_study_meets_the_iri_target_in_the_batch_engine():
    """The same target through the study engine's ``iri_error_pct`` column
    (the batch calibrates each run's device itself), on the cases of
    :data:`IRI_CASES`."""
    runs = run_study(Study(roads=tuple(RoadSpec(c) for c in "BCDE"), speeds_kmh=(20.0, 60.0, 90.0, 130.0),
                           draws=200, length=200.0, calibration=Calibration.operator()), progress=False).runs
    share = (runs.iri_error_pct.abs() <= 1.0).groupby([runs.road, runs.speed_kmh]).mean()
    for road_class, speeds in IRI_CASES:
        for speed in speeds:
            assert share[(road_class, speed)] >= 0.95, (road_class, speed, share[(road_class, speed)])


# ------------------------------------------- the bounce and block tests alone
@pytest.mark.parametrize("seed, run", [(0, 0), (3, 7), (42, 1)])
def test_the_standalone_tests_are_calibrations_checks_bit_for_bit(seed, run):
    """Drawn for the same (seed, run), the standalone tests use the noise
    streams calibration gives its checks."""
    sensors = Sensors.paper()
    check = BounceCheck(amplitude_m=0.02)
    b = bounce_test(sensors, check, seed=seed, run=run)
    r = calibrate(sensors, Calibration(bounce=check), seed, run)
    assert b.iri_m_per_km == r.bounce_iri_m_per_km and b.passed() == r.bounce_passed
    assert b.draws == r.drawn
    # The block check's fitted scale from the block test's means: the mean
    # readings it fits come from the same draws (the fit's arithmetic differs,
    # so to rounding).
    blocks = BlockCheck(readings=50)
    table = block_test(sensors, blocks, seed=seed, run=run)
    est = calibrate(sensors, Calibration(laser=blocks), seed, run)
    slope = np.polyfit(np.r_[0.0, table.block_mm], np.r_[0.0, table.measured_mm], 1)[0]  # the plate at 0
    assert slope - 1 == pytest.approx(est.laser_scale, abs=1e-12)
    assert table.laser_scale_error.iloc[0] == r.drawn["laser_scale_error"]


def test_bounce_test_of_a_perfect_device_reads_flat_and_passes():
    b = bounce_test()
    check = BounceCheck()
    assert b.body_motion_mm == pytest.approx(2e3 * check.amplitude_m, rel=1e-6)  # the body really moves
    assert b.iri_m_per_km < 0.01 * check.limit_m_per_km and b.passed() and b.passed(0.01)
    assert b.limit_m_per_km == check.limit_m_per_km == pytest.approx(8 * 0.0254 / 1.609344)
    assert b.iri_m_per_km == rpms.iri(b.profile).iri  # the IRI of the measured profile
    np.testing.assert_allclose(np.diff(b.profile.distance), check.dx_m, rtol=1e-9)


def _golden_car_iri(amplitude_m: float, wavelength_m: float) -> float:
    """IRI (m/km) of a sinusoid in steady state: the golden car's
    suspension rate ``|H(w)| A w`` averaged over a period (``2/pi`` of its
    peak) over the IRI's 80 km/h (Sayers, 1995, the IRI's reference
    quarter car)."""
    ks, kt, cs, mu, speed = _core.GOLDEN_CAR_K2, _core.GOLDEN_CAR_K1, _core.GOLDEN_CAR_C, _core.GOLDEN_CAR_MU, \
        _core.GOLDEN_CAR_SPEED
    w = 2 * np.pi * speed / wavelength_m
    s = 1j * w
    zs, zu = np.linalg.solve(np.array([[s**2 + cs * s + ks, -(cs * s + ks)],
                                       [-(cs * s + ks), mu * s**2 + cs * s + ks + kt]]), [0, kt])
    return 1e3 * (2 / np.pi) * abs(zs - zu) * amplitude_m * w / speed


@pytest.mark.parametrize("acc, laser", [(0.05, 0.0), (0.0, 0.05), (0.025, -0.025)])
def test_a_5_percent_scale_mismatch_fails_with_the_sinusoid_the_check_predicts(acc, laser):
    """A mismatch ``e_acc - e_laser`` leaves a sinusoid of amplitude
    ``|e_acc - e_laser| a`` and wavelength ``v / f``; its IRI fails the limit."""
    check = BounceCheck()
    b = bounce_test(_with_scales(laser, acc), check)
    amplitude = abs(acc - laser) * check.amplitude_m
    wavelength = check.speed_kmh / 3.6 / check.frequency_hz
    x = np.arange(int(check.length_m / check.dx_m) + 1) * check.dx_m
    assert b.iri_m_per_km == pytest.approx(rpms.iri(amplitude * np.cos(2 * np.pi * x / wavelength),
                                                    dx=check.dx_m).iri, rel=0.01)
    # Within the transient the 161 m record leaves of the steady state.
    assert b.iri_m_per_km == pytest.approx(_golden_car_iri(amplitude, wavelength), rel=0.05)
    assert b.max_abs_mm == pytest.approx(1e3 * amplitude, rel=0.1)
    assert not b.passed() and b.iri_m_per_km > b.limit_m_per_km


def test_block_test_reads_each_block_through_the_lasers_scale():
    """A laser of scale error e reads a block of height h as (1 + e) h,
    within the mean readings' noise (blocks exact here)."""
    e, sd, n = 0.03, 2e-4, 2000
    check = BlockCheck(tolerance_m=0.0, readings=n)
    table = block_test(Sensors(laser=LaserSensor(scale_error=e, noise_sd=sd)), check, seed=5)
    heights = np.array(check.heights_m[1:])
    np.testing.assert_allclose(table.block_mm, heights * 1e3, rtol=1e-12)
    # The difference of two means: sd sqrt(2/n) of a reading's, 4 of it.
    np.testing.assert_allclose(table.measured_mm, (1 + e) * table.block_mm, rtol=0, atol=4e3 * sd * np.sqrt(2 / n))
    assert table.reading_sd_mm.to_numpy() == pytest.approx(sd * 1e3, rel=0.1)
    assert (table.laser_scale_error == e).all()
    perfect = block_test(check=check)
    np.testing.assert_allclose(perfect.error_mm, 0.0, atol=1e-9)
    # With the blocks' tolerance, the error stays within it (two blocks' worth).
    loose = block_test(check=BlockCheck())
    assert (loose.error_mm.abs() <= 2e3 * BlockCheck().tolerance_m + 1e-9).all()
    few = block_test(Sensors(laser=LaserSensor(noise_sd=1e-3)), BlockCheck(heights_m=(0.0, 0.01), readings=4))
    assert list(few.block_mm) == [10.0] and few.reading_sd_mm.iloc[0] > 0


def test_bounce_and_block_tests_refuse_bad_input_naming_it():
    with pytest.raises(ValueError, match="^run: expected a non-negative integer"):
        rpms.bounce_test(run=-1)
    with pytest.raises(ValueError, match="^seed: expected a non-negative integer"):
        rpms.block_test(seed=-3)
    with pytest.raises(TypeError, match="^check:"):
        block_test(Sensors.perfect(), check=BounceCheck())
    with pytest.raises(TypeError, match="^check:"):
        bounce_test(Sensors.perfect(), check=BlockCheck())
    with pytest.raises(TypeError, match="^sensors:"):
        bounce_test("paper")
    with pytest.raises(ValueError, match="^calibration.bounce.speed_kmh:"):
        bounce_test(check=BounceCheck(speed_kmh=-1.0))
    with pytest.raises(ValueError, match="^calibration.laser.heights_m:"):
        block_test(check=BlockCheck(heights_m=(0.0, 0.0)))
    with pytest.raises(ValueError, match="^tolerance_mm:"):
        bounce_test().passed(-1.0)
    # The bindings take the check as the [calibration] section's dict.
    spec = Sensors.perfect()._spec()
    with pytest.raises(TypeError, match="^check:"):
        _core.calibration_check(spec, "bounce", [], 0, 0)
    with pytest.raises(ValueError, match="^calibration.bounce.force_n: not a field"):
        _core.calibration_check(spec, "bounce", {"force_n": 300.0}, 0, 0)
    with pytest.raises(TypeError, match="^calibration.laser.readings:"):
        _core.calibration_check(spec, "laser", {"readings": 2.5}, 0, 0)
    with pytest.raises(ValueError, match="^calibration.bounce.dx_m:"):
        _core.calibration_check(spec, "bounce", {"dx_m": 0.0}, 0, 0)
    with pytest.raises(ValueError, match="^section:"):
        _core.calibration_check(spec, "encoder", {}, 0, 0)



# ------------------------------------------------------------ a calibration names its checks
def test_a_calibration_without_checks_is_refused_and_the_operator_runs_them_all():
    with pytest.raises(ValueError, match=r"^calibration: no check named.*Calibration\.operator\(\)"):
        Calibration()
    for table in ({}, ):
        with pytest.raises(ValueError, match=r"^calibration: names no check \(\[calibration\.laser\]"):
            Calibration.from_dict(table)
    with pytest.raises(ValueError, match=r"^calibration: names no check"):
        Study.from_dict({"calibration": {}})
    operator = Calibration.operator()
    assert all(getattr(operator, name) == check() for name, check in rpms.protocols.calibration.CHECKS.items())
    # An empty sub-table runs that check at its defaults.
    assert Calibration.from_dict({"laser": {}}) == Calibration(laser=BlockCheck())
    assert Calibration.from_dict(operator.to_dict()) == operator


def test_the_defaults_sit_inside_the_plausible_figures():
    from rpms.protocols.calibration import _DEFAULTS

    block = BlockCheck()
    steps = np.diff(np.sort(block.heights_m))
    assert block.tolerance_m <= 0.1 * steps.min()  # 0.001 in against 0.25 in
    assert EncoderCheck().tolerance_m <= 0.01 * EncoderCheck().distance_m
    assert BounceCheck().amplitude_m <= 0.1
    Calibration.operator()  # accepted whole
    assert set(_DEFAULTS) == set(rpms.protocols.calibration.CHECKS)
    # A tenth of the smallest step is the most a block check accepts.
    Calibration(laser=BlockCheck(tolerance_m=0.1 * steps.min()))
    with pytest.raises(ValueError, match="^calibration.laser.tolerance_m: "):
        Calibration(laser=BlockCheck(tolerance_m=0.11 * steps.min()))
