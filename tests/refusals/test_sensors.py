"""Sensor terms a real sensor cannot have, malformed sensor tables and
sensors of the wrong kind: each refused by the name the user set it under
(``accelerometer.bias`` in the API, ``accelerometer.bias_m_s2`` in a file)
with the value, the plausible range and why, or warned about with a
:class:`~rpms.sensors.models.PlausibilityWarning` where an unusual real
device could sit."""

from __future__ import annotations

from pathlib import Path

import pytest

import rpms
from rpms.io.config import sensors_from
from rpms.io.toml import load
from rpms.protocols.certification import Certification
from rpms.sensors.models import (Accelerometer, DistanceEncoder, Gyro, LaserSensor, Normal, PlausibilityWarning,
                                 Sensors, Uniform)
from rpms.study import Study
from tests.refusals.harness import Case, CliCase, table_tests


def acc(**kw):
    return lambda tmp: Sensors(accelerometer=Accelerometer(**kw))


def laser(**kw):
    return lambda tmp: Sensors(laser=LaserSensor(**kw))


def encoder(**kw):
    return lambda tmp: Sensors(encoder=DistanceEncoder(**kw))


def study(**sections):
    """A small study with the sensor ``sections`` (TOML-shaped)."""
    return lambda tmp: Study.from_dict({"study": {"draws": 2, "speeds_kmh": [60.0], "length_m": 20.0}, **sections})


def certification(**sections):
    return lambda tmp: Certification.from_dict({"certification": {"devices": 2, "repeat_runs": 2}, **sections})


def measured(sensors: Sensors, speed_kmh: float = 60.0):
    """A measurement of a short road by ``sensors``."""
    def call(tmp):
        road = rpms.Road.iso8608("C", length=20.0, seed=0)
        return rpms.simulate_measurement(rpms.HalfCar.paper(), road, speed_kmh, sensors=sensors)
    return call


CASES = [
    # ------------------------------------------------ refused: no mounted sensor
    Case("misalignment_10_rad", acc(pitch_misalignment=10.0),
         ["accelerometer.pitch_misalignment: 10 rad is outside the plausible range, within +-0.1 rad", "mrad"]),
    Case("roll_misalignment_drawn_beyond", acc(roll_misalignment=Uniform(-0.01, 0.2)),
         ["accelerometer.roll_misalignment: draws from -0.01 to 0.2 rad", "within +-0.1 rad"]),
    Case("misalignment_normal_3_sd_beyond", acc(pitch_misalignment=Normal(0.0, 0.05)),
         ["accelerometer.pitch_misalignment: draws from -0.15", "(mean +- 3 sd)"]),
    Case("cross_axis_5", acc(cross_axis=5.0),
         ["accelerometer.cross_axis: 5 is outside the plausible range, within +-0.1", "2 % is 0.02"]),
    Case("bias_instability_3_m_s2", acc(bias_instability=3.0),
         ["accelerometer.bias_instability: 3 m/s^2 is outside the plausible range, 0 to 0.1 m/s^2", "3 ug is"]),
    Case("noise_density_in_ug", acc(noise_density=7.0),
         ["accelerometer.noise_density: 7 m/s^2/sqrt(Hz) is outside", "7 ug/sqrt(Hz) is 6.9e-5"]),
    Case("full_scale_in_g", acc(full_scale=2.0), ["accelerometer.full_scale: 2 m/s^2", "saturates standing still"]),
    Case("bias_of_2_g", acc(bias=2 * 9.80665), ["accelerometer.bias: 19.6133 m/s^2 is outside", "80 mg is"]),
    Case("scale_error_as_percent", acc(scale_error=2.0), ["accelerometer.scale_error: 2 is outside", "2 % is 0.02"]),
    Case("latency_1000_s", laser(latency_s=1000.0),
         ["laser.latency_s: 1000 s is outside the plausible range, within +-0.1 s", "5 ms is 0.005 s"]),
    Case("dropout_probability_0_999", laser(dropout_probability=0.999),
         ["laser.dropout_probability: 0.999 is outside the plausible range, 0 to 0.5", "filled in"]),
    Case("standoff_in_mm", laser(standoff=300.0, range=(100.0, 500.0)),
         ["laser.standoff: 300 m is outside", "300 mm is 0.3 m"]),
    Case("laser_noise_in_mm", laser(noise_sd=0.5), ["laser.noise_sd: 0.5 m is outside", "0.05 mm is 5e-5 m"]),
    Case("spot_in_mm", laser(spot_m=1.0), ["laser.spot_m: 1 m is outside", "1 mm is 0.001 m"]),
    Case("slip_1e6", encoder(slip=1e6), ["encoder.slip: 1000000 s^2/m is outside the plausible range, within +-0.1"]),
    Case("radius_growth", encoder(radius_growth=0.01), ["encoder.radius_growth: 0.01 s^2/m^2 is outside"]),
    Case("tyre_radius_in_mm", encoder(tyre_radius_m=300.0), ["encoder.tyre_radius_m: 300 m is outside", "300 mm"]),
    Case("jitter_1_s", encoder(jitter_s=1.0), ["encoder.jitter_s: 1 s is outside"]),
    # ----------------------------------------------------- counts are whole
    Case("pulses_per_rev_2_5", encoder(pulses_per_rev=2.5),
         ["encoder.pulses_per_rev: must be a whole number, 0 or more, got 2.5"]),
    Case("pulses_per_rev_bool", encoder(pulses_per_rev=True), ["encoder.pulses_per_rev: expected a real number"],
         error=TypeError),
    Case("antialias_order_fraction", acc(sample_rate_hz=4000.0, antialias_hz=1000.0, antialias_order=2.5),
         ["accelerometer.antialias_order: must be a whole number from 1 to 8, got 2.5"]),
    Case("adc_bits_fraction", acc(adc_bits=12.5), ["accelerometer.adc_bits: must be a whole number of bits"]),
    # ------------------------------------------- warned: a real device could
    Case("drift_rate_hot_box", acc(bias_drift_rate=Uniform(-0.2, 0.2)),
         ["accelerometer.bias_drift_rate: draws from -0.2 to 0.2 m/s^3 is outside the plausible range, "
          "within +-0.01 m/s^3", "ADXL355"], error=None, warning=PlausibilityWarning),
    Case("coarse_encoder", encoder(pulses_per_rev=20),
         ["encoder.pulses_per_rev: 20 is outside the plausible range, 100 to 100000", "19 mm"],
         error=None, warning=PlausibilityWarning),
    Case("few_adc_bits", acc(adc_bits=4), ["accelerometer.adc_bits: 4 is outside the plausible range, 8 to 32"],
         error=None, warning=PlausibilityWarning),
    Case("low_bandwidth", acc(bandwidth_hz=1.0), ["accelerometer.bandwidth_hz: 1 Hz is outside", "wheel hop"],
         error=None, warning=PlausibilityWarning),
    Case("long_dropouts", laser(dropout_length_m=5.0), ["laser.dropout_length_m: 5 m is outside", "wet patch"],
         error=None, warning=PlausibilityWarning),
    Case("dense_spikes", laser(spike_rate_per_m=50.0), ["laser.spike_rate_per_m: 50 1/m is outside"],
         error=None, warning=PlausibilityWarning),
    # ---------------------------------------------- sensors of the wrong kind
    Case("laser_as_accelerometer", lambda tmp: Sensors(accelerometer=LaserSensor()),
         ["accelerometer: expected an rpms.Accelerometer, got LaserSensor"], error=TypeError),
    Case("accelerometer_as_laser", lambda tmp: Sensors(laser=Accelerometer()),
         ["laser: expected an rpms.LaserSensor, got Accelerometer"], error=TypeError),
    Case("string_as_encoder", lambda tmp: Sensors(encoder="wheel"),
         ["encoder: expected an rpms.DistanceEncoder, got str"], error=TypeError),
    Case("number_as_gyro", lambda tmp: Sensors(gyro=0.1), ["gyro: expected an rpms.Gyro or None, got float"],
         error=TypeError),
    Case("gyro_as_encoder", lambda tmp: Sensors(encoder=Gyro()), ["encoder: expected an rpms.DistanceEncoder"],
         error=TypeError),
    Case("gyro_bias_a_string", lambda tmp: Sensors(gyro=Gyro(bias="x")), ["gyro.bias: expected a real number"],
         error=TypeError),
    Case("gyro_noise_negative", lambda tmp: Sensors(gyro=Gyro(noise_sd=-1.0)), ["gyro.noise_sd: must not be negative"]),
    Case("lateral_a_number", lambda tmp: Sensors(lateral=0.5), ["lateral: expected (left, right) positions"]),
    Case("toml_lateral_a_number", study(sensors={"lateral_m": 0.5}),
         ["sensors.lateral_m: expected (left, right) positions"]),
    Case("bias_a_string", acc(bias="big"), ["accelerometer.bias: expected a real number, got str"], error=TypeError),
    Case("range_of_three", laser(range=(0.1, 0.3, 0.5)), ["laser.range: expected a pair"]),
    Case("draw_of_a_setting", laser(standoff=Uniform(0.2, 0.4)), ["laser.standoff: a setting of the sensor"],
         error=TypeError),
    # ------------------------------------- sample rates that fill few intervals
    Case("accelerometer_at_10_hz", measured(Sensors(accelerometer=Accelerometer(sample_rate_hz=10.0))),
         ["accelerometer.sample_rate_hz: 10 Hz at 16.", "puts its samples 1.667 m apart",
          "leaves 0.6 % of the 0.01 m output intervals", "sample at 56 Hz or more", "1667 Hz fills every interval"]),
    Case("laser_at_100_hz", measured(Sensors(accelerometer=Accelerometer(sample_rate_hz=4000.0),
                                             laser=LaserSensor(sample_rate_hz=40.0))),
         ["laser.sample_rate_hz: 40 Hz at 16.", "puts its samples 0.417 m apart", "leaves 2.4 %"]),
    # -------------------------------------------- study and certification files
    Case("toml_uniform_of_one", study(accelerometer={"bias_m_s2": {"uniform": ["x"]}}),
         ["accelerometer.bias_m_s2: {uniform = [low, high]} needs two numbers, got ['x']"]),
    Case("toml_uniform_of_three", study(accelerometer={"bias_m_s2": {"uniform": [0.0, 1.0, 2.0]}}),
         ["accelerometer.bias_m_s2: {uniform = [low, high]} needs two numbers, got [0.0, 1.0, 2.0]"]),
    Case("toml_uniform_not_a_list", study(laser={"scale_error": {"uniform": 0.02}}),
         ["laser.scale_error: {uniform = [low, high]} needs two numbers, got 0.02"]),
    Case("toml_normal_of_one", study(accelerometer={"noise_sd_m_s2": {"normal": [0.01]}}),
         ["accelerometer.noise_sd_m_s2: {normal = [mean, sd]} needs two numbers, got [0.01]"]),
    Case("toml_normal_bool", study(accelerometer={"noise_sd_m_s2": {"normal": [True, 0.01]}}),
         ["accelerometer.noise_sd_m_s2: {normal = [mean, sd]} needs two numbers, got [True, 0.01]"]),
    Case("toml_normal_low_a_string", study(accelerometer={"bias_m_s2": {"normal": [0.0, 0.1], "low": "a"}}),
         ["accelerometer.bias_m_s2.low: expected a number, got 'a'"]),
    Case("toml_normal_limits_beside_the_mean", study(accelerometer={"bias_m_s2": {"normal": [0.0, 0.1], "low": 0.5}}),
         ["accelerometer.bias_m_s2: low: limits [0.5, inf] must bracket the mean 0.0"]),
    Case("toml_term_a_string", study(accelerometer={"bias_m_s2": "0.1"}),
         ["accelerometer.bias_m_s2: expected a number", "got '0.1'"]),
    Case("toml_term_a_bool", study(laser={"latency_s": True}), ["laser.latency_s: expected a number", "got True"]),
    Case("toml_range_with_a_string", study(laser={"range_m": [0.1, "far"]}),
         ["laser.range_m[1]: expected a real number, got str"], error=TypeError),
    Case("toml_misalignment_10_rad", study(accelerometer={"pitch_misalignment_rad": 10.0}),
         ["accelerometer.pitch_misalignment_rad: 10 rad is outside the plausible range, within +-0.1 rad"]),
    Case("toml_bias_instability_3", study(accelerometer={"bias_instability_m_s2": 3.0}),
         ["accelerometer.bias_instability_m_s2: 3 m/s^2 is outside"]),
    Case("toml_noise_density_needs_a_rate", study(accelerometer={"noise_density_m_s2_rthz": 1e-4}),
         ["accelerometer.noise_density_m_s2_rthz: needs a bandwidth", "sample_rate_hz"]),
    Case("toml_drift_warned", study(accelerometer={"bias_drift_rate_m_s3": 0.2}),
         ["accelerometer.bias_drift_rate_m_s3: 0.2 m/s^3 is outside the plausible range, within +-0.01 m/s^3"],
         error=None, warning=PlausibilityWarning),
    Case("certify_latency_1000", certification(laser={"latency_s": 1000.0}),
         ["laser.latency_s: 1000 s is outside"]),
    Case("certify_pulses_2_5", certification(encoder={"pulses_per_rev": 2.5}),
         ["encoder.pulses_per_rev: must be a whole number, 0 or more, got 2.5"]),
    Case("certify_dropouts_0_999", certification(laser={"dropout_probability": 0.999}),
         ["laser.dropout_probability: 0.999 is outside"]),
    Case("certify_cross_axis_5", certification(accelerometer={"cross_axis": 5.0}),
         ["accelerometer.cross_axis: 5 is outside"]),
    Case("certify_slip_1e6", certification(encoder={"slip_s2_m": 1e6}), ["encoder.slip_s2_m: 1000000 s^2/m"]),
    Case("certify_reference_standoff_in_mm", certification(reference={"laser": {"standoff_m": 300.0}}),
         ["reference.laser.standoff_m: 300 m is outside", "300 mm is 0.3 m"]),
]




def write(name: str, text: str):
    return lambda tmp: (tmp / name).write_text(text, encoding="utf-8")


CERTIFY = """[certification]
section_length_m = 40.0
speeds_kmh = [60.0]
devices = 2
repeat_runs = 2
"""

STUDY = """[study]
speeds_kmh = [60.0]
draws = 2
length_m = 20.0
"""

CLI = [
    CliCase("certify_misalignment", lambda tmp: ["certify", str(tmp / "c.toml"), "--out", str(tmp / "out")],
            ["accelerometer.pitch_misalignment_rad: 10 rad is outside the plausible range"],
            setup=write("c.toml", CERTIFY + "[accelerometer]\npitch_misalignment_rad = 10.0\n"),
            untouched=["c.toml", "out"]),
    CliCase("certify_10_hz_accelerometer", lambda tmp: ["certify", str(tmp / "c.toml"), "--out", str(tmp / "out")],
            ["accelerometer.sample_rate_hz: 10 Hz at 16.", "sample at 56 Hz or more"],
            setup=write("c.toml", CERTIFY + "[accelerometer]\nsample_rate_hz = 10.0\n"), untouched=["c.toml", "out"]),
    CliCase("study_uniform_of_one", lambda tmp: ["study", str(tmp / "s.toml"), "--out", str(tmp / "out")],
            ["accelerometer.bias_m_s2: {uniform = [low, high]} needs two numbers, got [0.1]"],
            setup=write("s.toml", STUDY + "[accelerometer]\nbias_m_s2 = {uniform = [0.1]}\n"),
            untouched=["s.toml", "out"]),
    CliCase("study_pulses_fraction", lambda tmp: ["study", str(tmp / "s.toml"), "--out", str(tmp / "out")],
            ["encoder.pulses_per_rev: must be a whole number, 0 or more, got 2.5"],
            setup=write("s.toml", STUDY + "[encoder]\npulses_per_rev = 2.5\n"), untouched=["s.toml", "out"]),
    # The warning is printed as read, before a later refusal (which keeps the case quick).
    CliCase("study_drift_warned", lambda tmp: ["study", str(tmp / "s.toml"), "--out", str(tmp / "out")],
            ["rpms: WARNING: accelerometer.bias_drift_rate_m_s3: 0.2 m/s^3 is outside the plausible range",
             "rpms: error: study.draws:"],
            setup=write("s.toml", STUDY.replace("draws = 2", "draws = -3")
                        + "[accelerometer]\nbias_drift_rate_m_s3 = 0.2\n"), untouched=["s.toml", "out"]),
]


test_api, test_cli = table_tests(CASES, CLI)


@pytest.mark.parametrize("name", sorted(rpms.sensors.PRESETS))
def test_every_preset_loads_without_a_warning(name, recwarn):
    rpms.sensors.PRESETS[name]()
    assert not [w for w in recwarn if issubclass(w.category, PlausibilityWarning)]


EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_every_example_file_loads_its_sensors_without_a_warning(path, recwarn):
    data = load(path)
    sensors_from(data, base=Sensors.perfect())
    if "reference" in data:
        sensors_from(data["reference"], base=Sensors.perfect(), prefix="reference.")
    assert not [str(w.message) for w in recwarn if issubclass(w.category, PlausibilityWarning)]
