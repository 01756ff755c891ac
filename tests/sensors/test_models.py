"""The core's tables (sensor terms, metrics) and everything derived from
them; records shorter than the cut-off; metrics that are never NaN."""

import dataclasses
import inspect
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rpms
from rpms import _core
from rpms.metrics.comparison import compare
from rpms.io.config import sensors_from, sensors_to_dict
from rpms.measuring.algorithm import MeasuringAlgorithm, Profile, measure
from rpms.sensors.models import TERMS, Accelerometer, DistanceEncoder, LaserSensor, Normal, Sensors, Uniform
from rpms.study import METRIC_COLUMNS, Study, run_study

GROUPS = {"accelerometer": Accelerometer, "laser": LaserSensor, "encoder": DistanceEncoder}


def _unit_pattern(unit: str) -> str:
    """How a unit of the core table reads in a dataclass field comment:
    fractions in words, other units as written, as a whole word."""
    return r"\bfraction\b" if unit == "1" else r"(?<![\w/^])" + re.escape(unit) + r"(?![\w/^])"


def _field_comments(cls) -> dict[str, str]:
    """The ``#:`` comment of each field of a dataclass, from its source."""
    found = re.findall(r"^\s+(\w+): [^=\n]+=[^#\n]*#: (.*)$", inspect.getsource(cls), flags=re.M)
    return dict(found)


# ----------------------------------------------------------- sensor terms
def test_python_sensors_agree_with_the_core_table():
    names = [t["name"] for t in TERMS]
    assert len(set(names)) == len(names)
    for t in TERMS:
        cls = GROUPS[t["group"]]
        fields = {f.name: f for f in dataclasses.fields(cls)}
        assert t["field"] in fields, f"{t['name']}: no field {cls.__name__}.{t['field']} (added in Rust, not Python?)"
        default = fields[t["field"]].default
        if t["element"] is not None:
            default = default[t["element"]]
        if default is None:
            assert t["optional"], f"{t['name']}: None in Python but not optional in the core"
            default = 0.0
        assert default == pytest.approx(t["default"], rel=0, abs=0), f"{t['name']}: default {default} vs {t['default']}"
        comment = _field_comments(cls).get(t["field"], "")
        assert re.search(_unit_pattern(t["unit"]), comment), f"{t['name']}: unit {t['unit']} not in '#: {comment}'"
        accepts_draws = fields[t["field"]].type == "Term"
        assert accepts_draws == t["drawn"], f"{t['name']}: drawn={t['drawn']} but the field is typed {fields[t['field']].type}"
    # ... and every Python field is a term (or one of a pair).
    for group, cls in GROUPS.items():
        assert {f.name for f in dataclasses.fields(cls)} == {t["field"] for t in TERMS if t["group"] == group}


def test_drawn_terms_keep_the_study_column_names_and_order():
    # Today's study columns come first, in today's order: a new term is
    # appended, so existing tables and draws keep their meaning.
    today = ("acc_scale_error", "acc_bias", "acc_noise_sd", "laser_scale_error", "laser_noise_sd",
             "encoder_scale_error")
    assert Sensors.drawn_terms()[:len(today)] == today
    assert Sensors.drawn_terms() == tuple(t["name"] for t in _core.sensor_terms() if t["drawn"])


def test_gravity_is_the_cores_standard_gravity():
    assert rpms.sensors.models.G == _core.GRAVITY == 9.80665  # 3rd CGPM (1901)
    assert MeasuringAlgorithm().gravity == _core.GRAVITY


def test_term_accessor_reads_every_term_by_name():
    s = Sensors.paper().replace(laser=LaserSensor(scale_error=Uniform(-0.03, 0.03), range=(0.05, 0.6)))
    assert s.term("acc_bias") == Uniform(-0.04 * 2 * rpms.sensors.models.G, 0.04 * 2 * rpms.sensors.models.G)
    assert (s.term("laser_range_min"), s.term("laser_range_max")) == (0.05, 0.6)
    assert s.term("acc_bandwidth_hz") is None
    assert list(s.terms()) == [t["name"] for t in TERMS]
    with pytest.raises(ValueError, match="^name: 'no_such_term' is not a sensor term"):
        s.term("no_such_term")


def test_a_setting_cannot_be_drawn_and_bad_terms_are_named():
    with pytest.raises(TypeError, match="^laser.standoff: a setting"):
        Sensors(laser=LaserSensor(standoff=Uniform(0.2, 0.4)))
    with pytest.raises(ValueError, match="^laser.scale_error: values down to -1.5"):
        Sensors(laser=LaserSensor(scale_error=Uniform(-1.5, 0.0)))
    with pytest.raises(ValueError, match="^accelerometer.noise_sd: values down to -inf are negative"):
        Sensors(accelerometer=Accelerometer(noise_sd=Normal(0.01, 0.01)))
    with pytest.raises(ValueError, match="^accelerometer.full_scale: must be positive"):
        Sensors(accelerometer=Accelerometer(full_scale=0.0))
    with pytest.raises(ValueError, match="^accelerometer.bandwidth_hz: must be positive"):
        Sensors(accelerometer=Accelerometer(bandwidth_hz=0.0))  # None, not 0, means unlimited
    with pytest.raises(ValueError, match="^laser.range: expected a pair"):
        Sensors(laser=LaserSensor(range=(0.1,)))


def test_the_sensors_guide_lists_each_terms_plausible_range_as_the_core_does():
    guide = (Path(__file__).resolve().parents[2] / "docs" / "guide" / "sensors.md").read_text()
    rows = re.findall(r"^\| `(\w+)` \| `([\w.\[\]]+)` \| (.+?) \| (refused|warned|-) \| (.+) \|$", guide, re.M)
    want = []
    for t in TERMS:
        p = t["plausible"]
        key = f"{t['group']}.{t['toml_key']}" + ("" if t["element"] is None else f"[{t['element']}]")
        outside = "-" if math.isinf(p["low"]) and math.isinf(p["high"]) else {"refuse": "refused", "warn": "warned"}[p["beyond"]]
        want.append((t["name"], key, p["text"], outside, p["reason"]))
    assert rows == want


def test_core_spec_refuses_missing_and_unknown_terms():
    full = {t["name"]: t["default"] for t in TERMS}
    _core.SensorSpec(full)
    with pytest.raises(ValueError, match="^acc_bias: missing"):
        _core.SensorSpec({k: v for k, v in full.items() if k != "acc_bias"})
    with pytest.raises(ValueError, match="^no_such_term: not a sensor term"):
        _core.SensorSpec({**full, "no_such_term": 0.0})
    with pytest.raises(TypeError, match="^acc_full_scale: a setting is one number"):
        _core.SensorSpec({**full, "acc_full_scale": ("uniform", 1.0, 2.0)})


def test_study_file_sections_keep_todays_keys_and_round_trip():
    table = {
        "accelerometer": {"scale_error": {"uniform": [-0.01, 0.01]}, "bias_m_s2": 0.2,
                          "noise_sd_m_s2": {"normal": [0.02, 0.005], "low": 0.0}, "full_scale_m_s2": 30.0,
                          "resolution_m_s2": 0.001, "bandwidth_hz": 80.0},
        "laser": {"standoff_m": 0.25, "scale_error": 0.01, "noise_sd_m": 1e-4, "resolution_m": 1e-5,
                  "range_m": [0.05, 0.45]},
        "encoder": {"scale_error": {"uniform": [-0.002, 0.002]}},
        "sensors": {"position_m": 1.1},
    }
    s = sensors_from(table)
    assert s == Sensors(
        accelerometer=Accelerometer(scale_error=Uniform(-0.01, 0.01), bias=0.2, noise_sd=Normal(0.02, 0.005, low=0.0),
                                    full_scale=30.0, resolution=0.001, bandwidth_hz=80.0),
        laser=LaserSensor(standoff=0.25, scale_error=0.01, noise_sd=1e-4, resolution=1e-5, range=(0.05, 0.45)),
        encoder=DistanceEncoder(scale_error=Uniform(-0.002, 0.002)), position=1.1)
    written = sensors_to_dict(s)  # today's keys (a term added later adds its own)
    assert {group: {k: written[group][k] for k in keys} for group, keys in table.items()} == table
    assert sensors_from(written) == s
    assert sensors_from(sensors_to_dict(Sensors.paper())) == Sensors.paper()
    assert "bandwidth_hz" not in sensors_to_dict(Sensors.paper())["accelerometer"]
    with pytest.raises(ValueError, match="^laser.range_m: expected a list of 2 numbers"):
        sensors_from({"laser": {"range_m": [0.1]}})
    with pytest.raises(ValueError, match="^accelerometer.bias_m: unknown key"):
        sensors_from({"accelerometer": {"bias_m": 0.1}})


def test_plan_rows_are_checked_per_term():
    study = Study(draws=4, speeds_kmh=(60.0,), length=20.0, plan="sobol")
    plan = study.plan_matrix()
    assert plan.shape[1] == len(Sensors.drawn_terms())
    bad = plan.copy()
    bad[2, Sensors.drawn_terms().index("laser_noise_sd")] = -1e-3
    with pytest.raises(ValueError, match="^plan: row 2: laser_noise_sd: values down to -0.001 are negative"):
        engine_batch(study, bad)
    with pytest.raises(ValueError, match=f"^plan: expected shape \\(draws, {plan.shape[1]}\\)"):
        engine_batch(study, plan[:, :-1])
    assert engine_batch(study, plan).n_runs == plan.shape[0]


def engine_batch(study, plan):
    """A core Batch of the study's first case with ``plan`` (rows per
    draw), built as the study engine builds it."""
    car = study.vehicles[0][1]
    road = study.roads[0].build(study.length + car.wheelbase + 0.05)
    sim = rpms.simulate(car, road, study.speeds_kmh[0], distance=study.length)
    truth = rpms.measuring.system.sensor_truth(sim, study.sensors)
    ref = study.algorithm.reference(truth.road_under_sensor, truth.time, truth.distance)
    arrays = (truth.arrays(), ref.distance, ref.elevation)
    return _core.Batch([arrays], study.sensors._spec(), study.algorithm._chain, plan.shape[0], 0, plan)


# ----------------------------------------------------------------- metrics
def test_metric_columns_come_from_the_core_table():
    table = _core.metric_terms()
    assert METRIC_COLUMNS == tuple(m["name"] for m in table) == (
        "rms_error_mm", "max_error_mm", "correlation_pct", "reference_rms_mm", "valid_pct", "certification_pct",
        "iri_error_pct")
    suffix = {"mm": "_mm", "%": "_pct"}
    assert all(m["name"].endswith(suffix[m["unit"]]) and m["doc"] for m in table)
    assert [m["name"] for m in table if m["standard"]] == ["certification_pct", "iri_error_pct"]


def _measured_and_reference():
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608("C", length=25.0 + car.wheelbase + 0.05, seed=3)
    m = rpms.simulate_measurement(car, road, 50.0, sensors=Sensors.paper(), seed=4, run=2, distance=25.0)
    return m.measured, m.reference


def test_python_compare_agrees_with_the_core():
    measured, reference = _measured_and_reference()
    py = compare(measured, reference)
    core = _core.compare(measured.elevation, reference.elevation)
    # The standard metrics need the grid step: the core's compare leaves them to rpms.metrics.correlation.
    plain = [m["name"] for m in _core.metric_terms() if not m["standard"]]
    assert list(core) == plain
    for name in plain:
        assert getattr(py, name) == pytest.approx(core[name], rel=1e-12, abs=1e-12), name


def test_no_metric_comes_back_nan():
    measured, reference = _measured_and_reference()
    flat = Profile(reference.distance, np.full_like(reference.elevation, 0.002))
    with pytest.raises(ValueError, match="^reference: is constant"):
        _core.compare(measured.elevation, flat.elevation)
    with pytest.raises(ValueError, match="^reference: is constant"):
        compare(measured, flat)
    zero = Profile(measured.distance, np.zeros_like(measured.elevation))
    core = _core.compare(zero.elevation, reference.elevation)
    py = compare(zero, reference)
    assert core["correlation_pct"] == 0.0 == py.correlation_pct
    assert py.spectral_correlation_pct == 0.0 and py.waveband_correlation_pct == 0.0
    assert not any(np.isnan(v) for v in py.as_dict().values())
    assert core["rms_error_mm"] == pytest.approx(core["reference_rms_mm"], rel=1e-12)
    with pytest.raises(ValueError, match="^measured: the profiles share 1 samples"):
        _core.compare(measured.elevation[:1], reference.elevation)
    with pytest.raises(ValueError, match="^band: a record of 0.12 m has 0 spectral line"):
        compare(Profile(measured.distance[:12], measured.elevation[:12]),
                Profile(reference.distance[:12], reference.elevation[:12]))


# ------------------------------------------------- cut-off against record
def test_a_record_shorter_than_the_cutoff_is_refused_by_the_chain():
    s = np.arange(1001) * 0.01  # a 10 m record
    t = s / 15.0
    z = 0.01 * np.sin(2 * np.pi * s / 3.0)
    alg = MeasuringAlgorithm(cutoff_wavelength=20.0)
    msg = r"^cutoff_wavelength: 20 m is longer than the record \(10 m\)"
    with pytest.raises(ValueError, match=msg):
        alg.reference(z, t, s)
    with pytest.raises(ValueError, match=msg):
        measure(np.full(s.size, rpms.sensors.models.G), np.full(s.size, 0.3), distance=s, time=t, algorithm=alg)
    assert MeasuringAlgorithm(cutoff_wavelength=10.0).reference(z, t, s).elevation.size == s.size


def test_a_study_of_1_m_with_a_20_m_cutoff_is_refused():
    study = Study(draws=2, speeds_kmh=(60.0,), length=1.0, algorithm=MeasuringAlgorithm(cutoff_wavelength=20.0))
    with pytest.raises(ValueError, match=r"^cutoff_wavelength: 20 m is longer than the record \(1 m\)"):
        run_study(study, progress=False)


def test_rpms_paper_on_a_1_m_record_exits_with_the_reason(tmp_path):
    out = tmp_path / "p"
    proc = subprocess.run([sys.executable, "-m", "rpms.cli", "paper", "--length", "1", "--draws", "2", "--speeds", "60",
                           "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode != 0
    assert "cutoff_wavelength: 20 m is longer than the record (1 m)" in proc.stderr
    assert "%" not in proc.stdout and "targets met" not in proc.stdout + proc.stderr
    assert not out.exists()


def test_error_budget_holds_each_drawn_term_alone_at_its_limit():
    budget = Sensors.paper().budget()
    assert list(budget) == ["acc_scale_error = 0.02", "acc_bias = 0.785 m/s^2", "acc_noise_sd = 0.0196 m/s^2",
                            "laser_scale_error = 0.03", "all at limits", "no error terms"]
    assert budget["all at limits"] == Sensors.paper_limits()
    assert budget["no error terms"] == Sensors()
    alone = budget["acc_bias = 0.785 m/s^2"]
    assert alone.terms()["acc_bias"] == pytest.approx(0.04 * 2 * rpms.sensors.models.G)
    assert all(v == 0.0 for k, v in alone.terms().items() if k != "acc_bias" and _core_drawn(k))
    # Settings stay; a Normal's limit is two sd from its mean, inside its truncation.
    s = Sensors(accelerometer=Accelerometer(bias=Normal(0.1, 0.2, -1.0, 0.4), sample_rate_hz=5000.0,
                                            full_scale=40.0))
    assert s.limit("acc_bias") == pytest.approx(0.4)
    assert s.only("acc_bias").accelerometer.sample_rate_hz == 5000.0
    assert Sensors(accelerometer=Accelerometer(scale_error=Uniform(-0.05, 0.01))).limit("acc_scale_error") == -0.05


def _core_drawn(name: str) -> bool:
    return next(t for t in TERMS if t["name"] == name)["drawn"]
