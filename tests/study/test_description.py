"""A study's identity: the study file written and read back gives the same
study and hash for random values of every field, every single-field change
changes the hash, and bad study arguments are refused naming the field."""

import dataclasses
import tomllib

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.roads.surface import kind_names, kinds
from rpms.protocols.calibration import BlockCheck, BounceCheck, Calibration, EncoderCheck, FlipCheck
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.sensors.models import TERMS, Accelerometer, DistanceEncoder, LaserSensor, Normal, Sensors, Uniform
from rpms.vehicles.simulation import METHODS
from rpms.study import RoadSpec, SpeedProfile, Study, run_study
from rpms.io.toml import dumps
from rpms.vehicles.models import MODELS, FullCar, HalfCar, QuarterCar

# Names that stress the TOML writer: quotes, backslashes, spaces, dots, unicode.
NAMES = ("C1", "road x", 'q"uote', "back\\slash", "dot.ted", "ünï €", "tab\there", "a/b", "x-y_z", "del\x7f")


def _name(rng) -> str:
    return NAMES[rng.integers(len(NAMES))] + str(rng.integers(1000))


def _term(rng, scale: float, floor: float | None = None):
    """A fixed number, a Uniform or a Normal on about [-scale, scale], or on
    [floor, scale] when the term has a floor (a noise is never negative, a
    scale error never reaches -100 %): then a Normal is always truncated."""
    lo = -scale if floor is None else floor
    kind = rng.integers(4 if floor is None else 3)
    if kind == 0:
        return float(rng.uniform(lo, scale))
    if kind == 1:
        a, b = sorted(rng.uniform(lo, scale, 2))
        return Uniform(float(a), float(b))
    mean = float(rng.uniform(lo, scale))
    sd = float(rng.uniform(0, scale / 3))
    if kind == 3:
        return Normal(mean, sd)
    return Normal(mean, sd, float(rng.uniform(lo, mean)), mean + float(rng.uniform(0, scale)))


def _maybe(rng, value):
    return None if rng.random() < 0.4 else value


#: Typical magnitude of drawn terms (their draws fall within about +-this),
#: so that the random studies look like real ones; a term not listed draws
#: within :data:`_OTHER_SCALE`, since the round trip needs only a value
#: inside its limit, and so covers a new term without an entry here.
_OTHER_SCALE = 1e-3
_TERM_SCALE = {"acc_bias": 1.0, "acc_noise_sd": 0.05, "acc_noise_density": 2e-4, "acc_bias_instability": 1e-3,
               "acc_rate_random_walk": 1e-4, "acc_bias_drift_rate": 1e-4, "acc_nonlinearity": 1e-5,
               "acc_pitch_misalignment": 0.01, "acc_roll_misalignment": 0.01, "acc_cross_axis": 0.01,
               "laser_noise_sd": 2e-4, "laser_dropout_probability": 0.1, "laser_dropout_length_m": 0.05,
               "laser_spike_rate_per_m": 0.2, "laser_spike_depth_m": 0.02, "laser_spike_width_m": 0.01,
               "laser_latency_s": 1e-3, "encoder_radius_growth": 1e-5, "encoder_slip": 1e-3, "encoder_jitter_s": 1e-6}


def _drawn_value(rng, t: dict):
    """A random draw specification for the core table's term ``t``, inside its limit."""
    if t["limit"] == "above -1":
        return _term(rng, 0.03 if t["group"] != "encoder" else 0.01, floor=-0.5)
    floor = None if t["limit"] == "finite" else 0.0
    return _term(rng, _TERM_SCALE.get(t["name"], _OTHER_SCALE), floor=floor)


def _setting_value(rng, t: dict):
    """A random value for a setting of the core table (ranges are set by
    :func:`random_laser`, which keeps the standoff inside them)."""
    if t["limit"] == "whole, 1 to 8":
        return int(rng.integers(1, 9))
    if t["limit"] == "whole, 0 to 32":
        return int(rng.integers(8, 25))
    default = t["default"] or 1.0
    value = float(rng.uniform(0.5, 2.0) * default)
    if "pulses" in t["name"]:
        value = int(rng.integers(100, 5000))
    elif t["name"].endswith("_hz"):
        value = float(rng.uniform(20, 20000))
    elif t["name"] in ("acc_resolution", "laser_resolution", "laser_spot_m"):
        value = float(rng.uniform(0, 1e-3 if "laser" in t["name"] else 0.01))
    elif t["name"] == "laser_line_length_m":
        value = float(rng.choice([0.0, rng.uniform(0.01, 0.2)]))
    elif t["name"] == "laser_loss_depth_m":
        value = float(rng.choice([0.0, rng.uniform(1e-3, 0.01)]))
    elif t["name"] == "acc_full_scale":
        value = float(rng.uniform(10, 200))
    return _maybe(rng, value) if t["optional"] else value


def _random_group(rng, group: str, **fixed) -> dict:
    """Random values for every field of a sensor group, from the core's term table."""
    values = dict(fixed)
    for t in TERMS:
        if t["group"] == group and t["element"] is None and t["field"] not in values:
            values[t["field"]] = _drawn_value(rng, t) if t["drawn"] else _setting_value(rng, t)
    return values


def random_accelerometer(rng) -> Accelerometer:
    values = _random_group(rng, "accelerometer")
    if values["sample_rate_hz"] is None:  # encoder-triggered: no anti-alias filter, and noise needs a bandwidth
        values["antialias_hz"] = None
        values["bandwidth_hz"] = values["bandwidth_hz"] or float(rng.uniform(20, 400))
    return Accelerometer(**values)


def random_laser(rng) -> LaserSensor:
    lo = float(rng.uniform(0.02, 0.2))
    hi = lo + float(rng.uniform(0.2, 0.6))
    return LaserSensor(**_random_group(rng, "laser", standoff=float(rng.uniform(lo, hi)), range=(lo, hi)))


def random_encoder(rng) -> DistanceEncoder:
    return DistanceEncoder(**_random_group(rng, "encoder"))


def random_sensors(rng) -> Sensors:
    left = float(rng.uniform(0.1, 1.0))
    acc, laser = random_accelerometer(rng), random_laser(rng)
    if acc.sample_rate_hz is None:  # encoder-triggered sensors: the laser has no rate of its own
        laser = dataclasses.replace(laser, sample_rate_hz=None)
    return Sensors(accelerometer=acc, laser=laser,
                   encoder=random_encoder(rng), position=_maybe(rng, float(rng.uniform(-1, 2))),
                   lateral=_maybe(rng, (left, left - float(rng.uniform(0.2, 1.5)))))


def random_algorithm(rng) -> MeasuringAlgorithm:
    dx = float(rng.choice([0.01, 0.005, 0.02]))
    cut = float(rng.uniform(5, 60))
    smoother = rng.random() < 0.4
    road = str(rng.choice(["A", "B", "C", "D", "E"])) if rng.random() < 0.5 else float(rng.uniform(1e-6, 1e-3))
    return MeasuringAlgorithm(cutoff_wavelength=cut, order=int(rng.integers(1, 11)),
                              lowpass_wavelength=_maybe(rng, float(rng.uniform(3 * dx, 1.0))), dx=dx,
                              detrend_degree=int(rng.integers(0, 4)), padlen=_maybe(rng, int(rng.integers(0, 5000))),
                              gravity=float(rng.uniform(9.7, 9.9)), hampel_half_window=int(rng.integers(1, 20)),
                              hampel_sigmas=float(rng.uniform(0, 6)), hampel_floor_m=float(rng.uniform(0, 0.01)),
                              method="smoother" if smoother else None,
                              smoother_road=_maybe(rng, road) if smoother else None,
                              vehicle_tolerance=_maybe(rng, float(rng.uniform(0, 0.5))) if smoother else None)


def random_vehicle(rng, cls=None):
    """Every parameter of a random model scaled from its default (the
    non-negative ones sometimes 0), every flag random."""
    cls = cls or list(MODELS.values())[rng.integers(len(MODELS))]
    kw = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if f.name in cls._flags:
            kw[f.name] = bool(rng.integers(2))
        elif f.name in cls._non_negative and rng.random() < 0.2:
            kw[f.name] = 0.0
        else:
            kw[f.name] = float((f.default or 1.0) * rng.uniform(0.5, 2.0))
    return cls(**kw)


def random_road(rng, files) -> RoadSpec:
    kind, seed, wav = rng.integers(3), int(rng.integers(0, 2**63)), float(rng.uniform(1.5, 3.0))
    texture = _maybe(rng, str(rng.choice(kind_names())))
    lo, hi = kinds()[texture]["mpd_range_m"] if texture else (2e-4, 3e-3)
    mpd = _maybe(rng, float(rng.uniform(lo, hi)))
    iri = _maybe(rng, float(rng.uniform(0.5, 6.0)))
    surface = {"texture_mpd_m": mpd, "texture": texture}
    if kind == 0:
        cls = "ABCDEFGH"[rng.integers(8)]
        return RoadSpec(_maybe(rng, _name(rng)), cls, waviness=wav, seed=seed, iri_m_per_km=iri, **surface)
    if kind == 1:
        return RoadSpec(_maybe(rng, _name(rng)), gd_n0=float(rng.uniform(1e-6, 1e-3)), waviness=wav, seed=seed,
                        iri_m_per_km=iri, **surface)
    return RoadSpec(_maybe(rng, _name(rng)), file=str(files[rng.integers(len(files))]), waviness=wav, seed=seed,
                    **surface)


def random_profile(rng) -> SpeedProfile:
    n = int(rng.integers(2, 5))
    return SpeedProfile(_name(rng), tuple(np.cumsum(rng.uniform(1, 20, n)) - 1.0),
                        tuple(rng.uniform(5, 130, n)))


def random_block(rng) -> BlockCheck:
    """Blocks at least 1 mm apart known within 0.1 mm: within a tenth of
    the smallest step, the most a block check accepts."""
    heights = (0.0, *np.cumsum(rng.uniform(0.001, 0.03, rng.integers(1, 6))).tolist())
    return BlockCheck(heights_m=heights, tolerance_m=float(rng.uniform(0, 1e-4)), readings=int(rng.integers(1, 500)))


def random_flip(rng) -> FlipCheck:
    return FlipCheck(samples=int(rng.integers(1, 2000)))


def random_distance_check(rng) -> EncoderCheck:
    return EncoderCheck(distance_m=float(rng.uniform(10, 500)), tolerance_m=float(rng.uniform(0, 0.1)))


def random_bounce(rng) -> BounceCheck:
    return BounceCheck(speed_kmh=float(rng.uniform(20, 85)), amplitude_m=float(rng.uniform(0, 0.03)),
                       frequency_hz=float(rng.uniform(0.5, 3)), length_m=float(rng.uniform(50, 300)),
                       dx_m=float(rng.choice([0.01, 0.05, 0.25])), limit_m_per_km=float(rng.uniform(0, 1)))


def random_calibration(rng) -> Calibration:
    """Each check run or not (None; at least one is run), every field of a run check random."""
    checks = dict(laser=_maybe(rng, random_block(rng)), accelerometer=_maybe(rng, random_flip(rng)),
                  encoder=_maybe(rng, random_distance_check(rng)), bounce=_maybe(rng, random_bounce(rng)))
    if all(c is None for c in checks.values()):
        checks["laser"] = random_block(rng)
    return Calibration(**checks)


def random_study(rng, files) -> Study:
    roads = {}
    for _ in range(rng.integers(1, 4)):
        r = random_road(rng, files)
        roads[r.name] = r
    profiles = {p.name: p for p in (random_profile(rng) for _ in range(rng.integers(0, 3)))}
    speeds = tuple(float(v) for v in rng.uniform(5, 130, rng.integers(0 if profiles else 1, 4)))
    sensors = random_sensors(rng)
    sobol = rpms.study.sobol_problem(sensors)["names"] and rng.random() < 0.5
    algorithm = random_algorithm(rng)
    # The smoother models the planar vehicles only.
    models = [HalfCar, QuarterCar] if algorithm.method == "smoother" else [None]
    vehicles = tuple((_name(rng), random_vehicle(rng, models[rng.integers(len(models))]))
                     for _ in range(rng.integers(1, 4)))
    return Study(roads=tuple(roads.values()), vehicles=vehicles,
                 speeds_kmh=speeds, speed_profiles=tuple(profiles.values()), sensors=sensors,
                 algorithm=algorithm, draws=int(rng.integers(1, 10**6)), seed=int(rng.integers(0, 2**63)),
                 length=float(rng.uniform(5, 200)), method=METHODS[rng.integers(len(METHODS))],
                 plan="sobol" if sobol else "random", calibration=_maybe(rng, random_calibration(rng)),
                 standard_metrics=bool(rng.random() < 0.5))


@pytest.fixture
def road_files(tmp_path):
    files = []
    for k in range(2):
        f = tmp_path / f"road{k}.csv"
        d = np.arange(0, 40, 0.01)
        f.write_text("distance_m,elevation_m\n" + "".join(f"{x:.2f},{0.002 * np.sin(x * (k + 1)):.6f}\n" for x in d))
        files.append(f)
    return files


def test_random_studies_round_trip_through_toml_text_with_the_same_hash(road_files):
    rng = np.random.default_rng(20261215)
    seen = {}
    for _ in range(150):
        study = random_study(rng, road_files)
        text = dumps(study.to_dict())
        back = Study.from_dict(tomllib.loads(text))
        assert back == study, text
        assert back.config_hash() == study.config_hash()
        seen[study.config_hash()] = study
    assert len(seen) == 150  # distinct random studies, distinct identities
    covered = {type(v) for s in seen.values() for _, v in s.vehicles}
    assert covered == {HalfCar, QuarterCar, FullCar}


#: Study fields that hold tuples of dataclasses (changed item by item).
_TUPLES = ("roads", "speed_profiles", "vehicles")
#: Fields a study refuses to set (see test_study_arguments_are_refused_naming_the_field).
_REFUSED = ("gyro",)


def _leaf_changes(obj, make, rng, path=""):
    """(path, copy of ``obj`` with one leaf field changed), for every leaf
    field of ``obj`` and of the dataclasses in it: the new value is that
    field of another random object of the same class (``make[cls]``), kept
    when it is valid and differs. A vehicle's path names its model kind."""
    # dataclasses.replace re-runs validation, so every change is a study
    # that could be run; invalid candidates are skipped.
    for f in dataclasses.fields(obj):
        if not f.init or f.name in _REFUSED:
            continue
        value = getattr(obj, f.name)
        if f.name in _TUPLES:
            for i, item in enumerate(value):
                for p, new in _item_changes(f.name, item, make, rng):
                    yield from _valid(f"{path}.{p}", obj, f.name, value[:i] + (new,) + value[i + 1:])
            continue
        if type(value) in make:
            for p, new in _leaf_changes(value, make, rng, f"{path}.{f.name}"):
                yield from _valid(p, obj, f.name, new)
            continue
        for _ in range(100):
            other = getattr(make[type(obj)](rng), f.name)
            if other == value:
                continue
            try:
                changed = dataclasses.replace(obj, **{f.name: other})
            except (TypeError, ValueError):  # e.g. a low-pass beyond the new cut-off
                continue
            yield f"{path}.{f.name}", changed
            break
        # else: no valid single change here (e.g. gd_n0 on a road named "D"
        # for its class); the caller checks every field changed somewhere.


def _valid(path, obj, name, value):
    """(path, obj with ``name`` = value), or nothing when the whole is
    invalid (e.g. a laser standoff moved outside the laser's range)."""
    try:
        yield path, dataclasses.replace(obj, **{name: value})
    except (TypeError, ValueError):
        pass


def _item_changes(field, item, make, rng):
    if field != "vehicles":
        yield from _leaf_changes(item, make, rng, field)
        return
    name, car = item
    yield "vehicles.name", (name + "~", car)  # names are unique (random suffixes), so this one is too
    for p, new in _leaf_changes(car, make, rng, f"vehicles.{car.model_kind}"):
        yield p, (name, new)


def test_changing_any_single_field_changes_the_hash(road_files):
    rng = np.random.default_rng(7)
    make = {Study: lambda g: random_study(g, road_files), RoadSpec: lambda g: random_road(g, road_files),
            SpeedProfile: random_profile, MeasuringAlgorithm: random_algorithm, Sensors: random_sensors,
            Accelerometer: random_accelerometer, LaserSensor: random_laser,
            DistanceEncoder: random_encoder, Calibration: random_calibration, BlockCheck: random_block,
            FlipCheck: random_flip, EncoderCheck: random_distance_check, BounceCheck: random_bounce,
            **{cls: (lambda c: lambda g: random_vehicle(g, c))(cls) for cls in MODELS.values()}}
    checked = set()
    for _ in range(8):
        study = random_study(rng, road_files)
        if not study.speed_profiles:
            study = study.replace(speed_profiles=(random_profile(rng),))
        digest = study.config_hash()
        for path, changed in _leaf_changes(study, make, rng):
            if changed == study:  # e.g. a class beside gd_n0 is cleared: the same road
                continue
            assert changed.config_hash() != digest, path
            checked.add(path)
    # Every leaf field of every study dataclass was changed at least once.
    expected = {f".{f.name}" for f in dataclasses.fields(Study)
                if f.name not in (*_TUPLES, "sensors", "algorithm", "calibration")}
    for cls, prefix in ((RoadSpec, ".roads"), (SpeedProfile, ".speed_profiles"), (MeasuringAlgorithm, ".algorithm"),
                        (Accelerometer, ".sensors.accelerometer"), (LaserSensor, ".sensors.laser"),
                        (DistanceEncoder, ".sensors.encoder"), (BlockCheck, ".calibration.laser"),
                        (FlipCheck, ".calibration.accelerometer"), (EncoderCheck, ".calibration.encoder"),
                        (BounceCheck, ".calibration.bounce"),
                        *((cls, f".vehicles.{cls.model_kind}") for cls in MODELS.values())):
        expected |= {f"{prefix}.{f.name}" for f in dataclasses.fields(cls) if f.init}
    expected |= {".sensors.position", ".sensors.lateral", ".vehicles.name"}
    assert expected <= checked, sorted(expected - checked)


def test_study_file_written_and_read_gives_the_same_study(tmp_path, road_files):
    study = random_study(np.random.default_rng(3), road_files)
    path = tmp_path / "study.toml"
    study.to_toml(path)
    back = Study.from_toml(path)
    assert back == study and back.config_hash() == study.config_hash()
    lateral = Study(vehicles=(("full", FullCar(lift_off=True)),), sensors=Sensors.paper().replace(lateral=(0.6, -0.6)))
    lateral.to_toml(path)
    assert "lateral_m = [0.6, -0.6]" in path.read_text() and "lift_off = true" in path.read_text()
    assert Study.from_toml(path) == lateral


def test_rerunning_a_folder_with_another_speed_profile_is_not_the_old_table(tmp_path):
    """A braking case changed from 80 -> 60 into 100 -> 40 km/h: the same
    folder refuses it (its hash differs), and --new gives the new answer."""
    def braking(v0, v1):
        return Study(speeds_kmh=(), speed_profiles=(SpeedProfile("brake", (0.0, 25.0), (v0, v1)),), draws=4)

    out = tmp_path / "s"
    first = run_study(braking(80.0, 60.0), out, progress=False).runs
    second = braking(100.0, 40.0)
    assert second.config_hash() != braking(80.0, 60.0).config_hash()
    with pytest.raises(ValueError, match="^out: .* holds a different study"):
        run_study(second, out, progress=False)
    again = run_study(second, out, progress=False, new=True).runs
    fresh = run_study(second, tmp_path / "fresh", progress=False).runs
    assert again.rms_error_mm.tolist() == fresh.rms_error_mm.tolist()
    # Harder braking pitches the body more: a different, larger error.
    assert np.median(again.rms_error_mm) > 5 * np.median(first.rms_error_mm)  # about 17 mm against 1.5 mm


def test_the_standard_metrics_switch_is_part_of_the_identity_and_its_default_keeps_earlier_hashes(tmp_path):
    study = Study(speeds_kmh=(60,), draws=3)
    off = study.replace(standard_metrics=False)
    assert off.config_hash() != study.config_hash()
    # The default is what every study computed before the switch: its
    # identity is the configuration without the key, so earlier folders
    # keep their hash and resume.
    assert "standard_metrics" not in study.config()["study"]["study"]
    assert off.config()["study"]["study"]["standard_metrics"] is False
    path = tmp_path / "study.toml"
    off.to_toml(path)
    assert "standard_metrics = false" in path.read_text()
    assert Study.from_toml(path) == off and Study.from_toml(path).config_hash() == off.config_hash()
    with pytest.raises(TypeError, match="standard_metrics"):
        Study(standard_metrics="yes")
    with pytest.raises(TypeError, match="study.standard_metrics"):
        Study.from_dict({"study": {"standard_metrics": 1}})


def test_a_study_without_the_standard_metrics_has_the_same_runs_without_their_columns(tmp_path):
    study = Study(speeds_kmh=(60,), draws=40, length=20.0)
    on = rpms.study.run_study(study, threads=1).runs
    off = rpms.study.run_study(study.replace(standard_metrics=False), threads=1).runs
    assert {"certification_pct", "iri_error_pct"} <= set(on.columns)
    assert not {"certification_pct", "iri_error_pct"} & set(off.columns)
    pd.testing.assert_frame_equal(on[off.columns], off)


def test_a_changed_road_file_changes_the_hash(tmp_path, road_files):
    study = Study(roads=(RoadSpec("measured", file=str(road_files[0])),), speeds_kmh=(60.0,))
    digest = study.config_hash()
    assert Study(roads=(RoadSpec("measured", file=str(road_files[0])),), speeds_kmh=(60.0,)).config_hash() == digest
    text = road_files[0].read_text()
    road_files[0].write_text(text.replace("0.00", "0.01", 1))
    assert study.config_hash() != digest
    road_files[0].unlink()
    with pytest.raises(ValueError, match=r"^roads\.measured\.file: cannot read"):
        study.config_hash()


def test_equal_studies_have_equal_hashes_whatever_the_number_types():
    a = Study(speeds_kmh=[60, 100], vehicles=[("paper", HalfCar(m3=1200))],
              algorithm=MeasuringAlgorithm(cutoff_wavelength=20))
    b = Study(speeds_kmh=(60.0, 100.0), vehicles=(("paper", HalfCar(m3=1200.0)),))
    assert a == b and a.config_hash() == b.config_hash() and hash(a) == hash(b)


def test_a_road_label_and_class_never_disagree():
    assert RoadSpec("D").road_class == "D" and RoadSpec(road_class="B").name == "B"
    assert RoadSpec() == RoadSpec("C") == RoadSpec("C", "C")
    assert RoadSpec("highway").road_class == "C" and RoadSpec("A1", "A").road_class == "A"
    assert RoadSpec(gd_n0=3e-4).name == "Gd 0.0003" and RoadSpec(gd_n0=3e-4).road_class is None
    with pytest.raises(ValueError, match=r"^road_class: 'C' disagrees with the name 'D'"):
        RoadSpec("D", "C")
    with pytest.raises(ValueError, match=r"^name: 'B' is an ISO 8608 class but the road is given by gd_n0"):
        RoadSpec("B", gd_n0=1e-5)
    with pytest.raises(TypeError, match="^name: expected a non-empty string"):
        RoadSpec(4)


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"vehicles": (HalfCar(),)}, TypeError, r"^vehicles: expected \(name, vehicle\) pairs"),
    ({"vehicles": HalfCar()}, TypeError, r"^vehicles: expected \(name, vehicle\) pairs"),
    ({"vehicles": (("a", HalfCar()), ("a", QuarterCar()))}, ValueError, "^vehicles: names must be unique"),
    ({"vehicles": ()}, ValueError, "^vehicles: a study needs at least one vehicle"),
    ({"roads": ("D",)}, TypeError, r"^roads: expected a tuple of RoadSpec"),
    ({"roads": ()}, ValueError, "^roads: a study needs at least one road"),
    ({"speeds_kmh": []}, ValueError, "^speeds_kmh: a study needs at least one speed"),
    ({"speeds_kmh": "60"}, TypeError, "^speeds_kmh: expected a number or a tuple"),
    ({"speeds_kmh": (60, -5)}, ValueError, "^speeds_kmh: must be positive"),
    ({"speed_profiles": ((0, 1), (30, 40))}, TypeError, "^speed_profiles: expected a tuple of SpeedProfile"),
    ({"sensors": "paper"}, TypeError, "^sensors: expected a Sensors"),
    ({"algorithm": 20.0}, TypeError, "^algorithm: expected a MeasuringAlgorithm"),
    ({"sensors": Sensors(gyro=rpms.Gyro())}, ValueError, "^sensors.gyro:"),
])
def test_study_arguments_are_refused_naming_the_field(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        Study(**kwargs)


def test_a_single_speed_road_or_profile_stands_for_a_one_item_tuple():
    brake = SpeedProfile("brake", (0.0, 25.0), (80.0, 60.0))
    s = Study(speeds_kmh=60, roads=RoadSpec("D"), speed_profiles=brake)
    assert s == Study(speeds_kmh=(60.0,), roads=(RoadSpec("D"),), speed_profiles=(brake,))
    assert s.n_cases == 2


def test_a_relative_road_file_is_read_from_the_study_files_folder_and_resumes_from_anywhere(tmp_path, monkeypatch,
                                                                                          road_files):
    from pathlib import Path

    from rpms.cli import main

    conf = tmp_path / "conf"
    conf.mkdir()
    (conf / "road.csv").write_bytes(road_files[0].read_bytes())
    (conf / "s.toml").write_text("[study]\ndraws = 2\nspeeds_kmh = [60.0]\nlength_m = 12.0\n[algorithm]\ncutoff_wavelength_m = 10.0\n"
                                 '[[roads]]\nname = "measured"\nfile = "road.csv"\n')
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir()
    two.mkdir()
    monkeypatch.chdir(one)
    study = Study.from_toml(Path("..") / "conf" / "s.toml")
    assert Path(study.roads[0].file) == (conf / "road.csv").resolve()
    # The same bytes by any spelling are the same study; a Python RoadSpec keeps its path as given,
    # and the file it writes names the same road from anywhere.
    assert RoadSpec("measured", file="road.csv").file == "road.csv"
    monkeypatch.chdir(conf)
    given = study.replace(roads=(RoadSpec("measured", file="road.csv"),))
    given.to_toml(two / "given.toml")
    assert Study.from_toml(two / "given.toml") == study
    monkeypatch.chdir(one)
    same = Study(roads=(RoadSpec("measured", file=str(road_files[0])),), draws=2, speeds_kmh=(60.0,), length=12.0,
                 algorithm=MeasuringAlgorithm(cutoff_wavelength=10.0))
    assert same.config_hash() == study.config_hash()
    out = tmp_path / "out"
    assert main(["study", "../conf/s.toml", "--out", str(out), "--no-progress"]) == 0
    # From another working folder the file names the same study: the folder is reused, not refused.
    monkeypatch.chdir(two)
    assert main(["study", str(conf / "s.toml"), "--out", str(out), "--no-progress"]) == 0
    assert main(["study", "../conf/s.toml", "--out", str(out), "--no-progress"]) == 0
