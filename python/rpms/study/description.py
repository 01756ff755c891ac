"""What a study is: its roads, vehicles, speeds, sensors and algorithm, and
the sampling plan of its sensor-error terms (units: m, km/h); and the study
file (TOML) it is read from and written to.

The study file is read with every unknown key refused by name, and written
back so that reading it gives the same study (and hash). Both directions
iterate the dataclass fields (:func:`rpms.io.config.table_of`,
:func:`rpms.io.config.fields_from`); :data:`KEYS` holds the only TOML keys
that differ from their field names. Layout::

    [study]                draws, seed, speeds_kmh, length_m, method, plan, standard_metrics
    [[roads]]              name, class | gd_n0 (+ waviness), seed; or file
    [[speed_profiles]]     name, distance_m, speed_kmh
    [vehicles.NAME]        model = "half" | "quarter" | "full", and any of its parameters
    [algorithm]            see rpms.io.config.algorithm_from
    [accelerometer], [laser], [encoder], [sensors]   see rpms.io.config.sensors_from
    [calibration.laser], [calibration.accelerometer], [calibration.encoder], [calibration.bounce]
                           the checks run on each device (rpms.protocols.calibration); none: uncalibrated

A relative road ``file`` in a study file is read from the study file's
folder (:meth:`Study.from_toml`); a :class:`RoadSpec` made in Python keeps
its path as given. Errors of a key name it as the file spells it
(``study.length_m: ...``, ``roads[0].class: ...``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import numbers
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rpms import _validation
from rpms import _core
from rpms.io import toml
from rpms.io.config import (algorithm_from, algorithm_to_dict, fields_from, refuse_unknown, sensors_from,
                            sensors_to_dict, table_of)
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.roads.road import ISO_8608_GD_N0, Road
from rpms.protocols.calibration import Calibration
from rpms.sensors.models import Sensors
from rpms.vehicles.simulation import METHODS
from rpms.roads.two_track import TwoTrackRoad
from rpms.vehicles.models import MODELS, FullCar, HalfCar, QuarterCar

FORMAT = 2  #: configuration layout version (part of the study's identity; 2: the whole study file)
#: The per-run metric columns, from the core's metric table (name, unit).
METRIC_COLUMNS = tuple(m["name"] for m in _core.metric_terms())


@dataclass(frozen=True)
class RoadSpec:
    """A road of the study: an ISO 8608 random road (class or Gd(n0)) or a
    profile file (a CSV ``distance_m,elevation_m``, or an OpenCRG file's
    reference line).

    ``name`` labels the road's cases. A label and a class never disagree:
    ``RoadSpec("D")`` is class D, ``RoadSpec(road_class="D")`` is named "D",
    ``RoadSpec()`` is class C, and a class-letter name beside another class
    (or beside ``gd_n0`` or ``file``) is refused. Any other name with
    neither a class nor ``gd_n0``/``file`` is a class C road.
    """

    name: str | None = None
    road_class: str | None = None
    gd_n0: float | None = None  #: m^3 (ISO 8608 displacement PSD at 0.1 cycle/m)
    waviness: float = 2.0
    seed: int = 0
    file: str | None = None
    #: mean profile depth of the surface macrotexture under the laser, m
    #: (ISO 13473-1; e.g. 0.0005 smooth asphalt, 0.0015 surface dressing;
    #: None: a smooth surface, or the surface type's typical); drawn from
    #: the road's seed
    texture_mpd_m: float | None = None
    #: the surface type whose macrotexture the laser's footprint reads
    #: along the track (rpms.roads.surface.kind_names(); None: a random-phase
    #: tile of texture_mpd_m, or smooth)
    texture: str | None = None
    #: IRI the generated road is scaled to over the study's length, m/km
    #: (ASTM E1926; None: the class's own level); not for a file
    iri_m_per_km: float | None = None

    def __post_init__(self):
        if self.texture_mpd_m is not None:
            _validation.positive("texture_mpd_m", self.texture_mpd_m)
        if self.texture is not None:
            from rpms.roads.surface import Surface

            # The surface's own checks of a type and its MPD, named as a road's keys.
            _validation.in_table("", {"surface.texture": "texture", "surface.mpd_m": "texture_mpd_m"},
                                 lambda: Surface(texture=self.texture, mpd_m=self.texture_mpd_m))
        if self.iri_m_per_km is not None:
            _validation.positive("iri_m_per_km", self.iri_m_per_km)
            if self.file is not None:
                raise ValueError("iri_m_per_km: a road file has its own roughness; a target IRI scales a generated road")
        if self.file is not None and not isinstance(self.file, (str, Path)):
            raise TypeError(f"file: expected the path of a profile CSV, got {self.file!r}")
        if isinstance(self.file, Path):
            object.__setattr__(self, "file", str(self.file))
        name, cls = self.name, self.road_class
        if name is not None and not (isinstance(name, str) and name):
            raise TypeError(f"name: expected a non-empty string, got {name!r}")
        if cls is not None and not isinstance(cls, str):
            raise TypeError(f"road_class: expected an ISO 8608 class letter ({', '.join(ISO_8608_GD_N0)}), got {cls!r}")
        other = "gd_n0" if self.gd_n0 is not None else "file" if self.file is not None else None
        if other is not None:
            # A class means nothing once Gd(n0) or a file is given; clearing it
            # keeps one description (and one config hash) per road.
            cls = None
            if name in ISO_8608_GD_N0:
                raise ValueError(f"name: {name!r} is an ISO 8608 class but the road is given by {other}; "
                                 "use another name")
            if name is None:
                name = f"Gd {self.gd_n0:g}" if other == "gd_n0" else Path(self.file).stem
        elif cls is None:
            cls = name if name in ISO_8608_GD_N0 else "C"
        elif name in ISO_8608_GD_N0 and name != cls:
            raise ValueError(f"road_class: {cls!r} disagrees with the name {name!r}, an ISO 8608 class; "
                             "give one of them or another name")
        object.__setattr__(self, "name", cls if name is None else name)
        object.__setattr__(self, "road_class", cls)

    def build(self, length: float, section: float | None = None) -> Road:
        """The road over ``length`` m; a target IRI is reached over its first
        ``section`` m (None: all of it)."""
        if self.file is not None:
            road = _read_road(self.file)
        else:
            road = Road.iso8608(None if self.gd_n0 is not None else self.road_class, gd_n0=self.gd_n0,
                                waviness=self.waviness, length=length, seed=self.seed)
            if self.iri_m_per_km is not None:
                road = road.scaled_to_iri(self.iri_m_per_km, section)
        return road.with_texture(self.texture_under())

    def texture_under(self, lateral_m: float = 0.0):
        """The surface macrotexture of this road along the line ``lateral_m``
        m left of its track: the surface type's field
        (:class:`rpms.roads.surface.SurfaceTexture`, read by each laser's
        footprint), or :func:`rpms.roads.texture.macrotexture` of
        ``texture_mpd_m`` from the road's seed, or None for a smooth one."""
        if self.texture is not None:
            from rpms.roads.surface import SurfaceTexture

            return SurfaceTexture(self.texture, self.texture_mpd_m, self.seed, lateral_m)
        if self.texture_mpd_m is None:
            return None
        from rpms.roads.texture import macrotexture

        return macrotexture(self.texture_mpd_m, seed=self.seed)

    def build_two_track(self, length: float, track_width: float, section: float | None = None) -> TwoTrackRoad:
        """Left and right tracks for a full car: the left is :meth:`build`'s
        road, the right has the isotropic left/right coherence (a file gives
        the same profile on both)."""
        if self.file is not None:
            road = TwoTrackRoad.same(_read_road(self.file), track_width)
        else:
            road = TwoTrackRoad.iso8608(None if self.gd_n0 is not None else self.road_class, gd_n0=self.gd_n0,
                                        waviness=self.waviness, length=length, seed=self.seed,
                                        track_width=track_width)
            if self.iri_m_per_km is not None:
                # One scale for both tracks, from the left's IRI: the surface
                # keeps its left/right coherence.
                k = road.left.iri_scale(self.iri_m_per_km, section)
                road = dataclasses.replace(road, **{t: Road(r.distance, r.elevation * k, name=r.name, texture=r.texture)
                                                    for t, r in (("left", road.left), ("right", road.right))})
        if self.texture_mpd_m is None and self.texture is None:
            return road
        # One surface, but the two lasers see different stretches of its texture.
        if self.texture is not None:
            left, right = self.texture_under(0.5 * track_width), self.texture_under(-0.5 * track_width)
        else:
            left, right = self.texture_under(), dataclasses.replace(self, seed=self.seed + 1).texture_under()
        return dataclasses.replace(road, left=road.left.with_texture(left), right=road.right.with_texture(right))


def _read_road(file) -> Road:
    """A road file: a profile CSV, or an OpenCRG file's reference line (v =
    0), its distance counted from the file's first cross section."""
    if Path(file).suffix.lower() != ".crg":
        return Road.from_csv(file)
    from rpms.io.crg import crg_tracks

    line = crg_tracks(file, {"reference line": 0.0})
    return Road(line.distance - line.distance[0], line.channels["reference line"], name=Path(file).stem)


@dataclass(frozen=True)
class SpeedProfile:
    """A varying speed for study cases: ``speed_kmh`` (km/h) at the distances
    ``distance_m`` (m from the start of the measured length), linear between
    and held beyond. Samples still come every 1 cm of distance."""

    name: str
    distance_m: tuple[float, ...]
    speed_kmh: tuple[float, ...]

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name):
            raise TypeError(f"name: expected a non-empty string, got {self.name!r}")
        try:
            d = np.asarray(self.distance_m, dtype=float)
            v = np.asarray(self.speed_kmh, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"speed_profiles.{self.name}: distance_m and speed_kmh must be lists of numbers, "
                            f"got {self.distance_m!r} and {self.speed_kmh!r}") from None
        if d.ndim != 1 or d.size < 2 or d.size != v.size:
            raise ValueError(f"speed_profiles.{self.name}: needs matching distance_m and speed_kmh lists of 2 or more")
        if not (np.all(np.isfinite(d)) and np.all(np.diff(d) > 0)):
            raise ValueError(f"speed_profiles.{self.name}.distance_m: must be finite and strictly increasing")
        if not (np.all(np.isfinite(v)) and np.all(v > 0)):
            raise ValueError(f"speed_profiles.{self.name}.speed_kmh: must be finite and positive")
        _validation.speed_kmh(f"speed_profiles.{self.name}.speed_kmh", float(v.max()))
        object.__setattr__(self, "distance_m", tuple(float(x) for x in d))
        object.__setattr__(self, "speed_kmh", tuple(float(x) for x in v))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.distance_m), np.asarray(self.speed_kmh)

    def mean_speed_kmh(self, length: float) -> float:
        """Distance over time across ``length`` m, km/h."""
        s = np.linspace(0.0, length, 2001)
        from scipy.integrate import trapezoid

        v = np.interp(s, *self.arrays())
        return float(length / trapezoid(1.0 / v, s))



@dataclass(frozen=True)
class Study:
    """A Monte Carlo study (see the module docstring). Units: m, km/h.

    ``roads``, ``speeds_kmh`` and ``speed_profiles`` take a tuple (or list);
    a single RoadSpec, number or SpeedProfile stands for a one-item tuple.
    ``vehicles`` are (name, vehicle) pairs: a bare vehicle is refused, since
    its cases need a name. Its identity (:meth:`config_hash`) is its study
    file (:meth:`to_dict`) and the bytes of its road files.
    """

    roads: tuple[RoadSpec, ...] = (RoadSpec(),)
    vehicles: tuple[tuple[str, HalfCar | QuarterCar | FullCar], ...] = (("paper", HalfCar()),)
    speeds_kmh: tuple[float, ...] = (30.0, 60.0, 100.0)
    #: Varying-speed cases, after the constant speeds (see SpeedProfile). The
    #: engine measures them without pitch correction: braking shows its
    #: ``a_x sin(theta)`` error, as a single-point profiler would.
    speed_profiles: tuple[SpeedProfile, ...] = ()
    sensors: Sensors = field(default_factory=Sensors.paper)
    algorithm: MeasuringAlgorithm = field(default_factory=MeasuringAlgorithm)
    draws: int = 100
    seed: int = 0
    length: float = 25.0  #: measured length per case, m
    method: str = "rk4"
    #: "random": each run draws its terms; "sobol": a Saltelli/Sobol design of
    #: the varying terms (SALib), ``draws`` being its base size N, so each case
    #: has N (D + 2) runs for D varying terms (a power of two N is best). Under
    #: a plan every run of a case shares one noise realisation, from stream
    #: (seed, case): common random numbers make the metric a deterministic
    #: function of the planned terms (plan ``acc_noise_sd`` to study noise).
    plan: str = "random"
    #: Whether every run also gets the standard metrics, ``certification_pct``
    #: (the certification cross-correlation of the IRI-filtered profiles,
    #: AASHTO R 56 / ASTM E950) and ``iri_error_pct`` (ASTM E1926): on by
    #: default, computed on every case at least as long as the IRI needs
    #: (rpms.metrics.correlation.MIN_LENGTH_M, 11.25 m at 1 cm); a study of
    #: shorter cases has no such columns. Off leaves the four distance-domain
    #: metrics, at the basic chain's speed (docs/performance.md).
    standard_metrics: bool = True
    #: The checks each run's device goes through before it is measured (see
    #: :mod:`rpms.protocols.calibration`; run ``r`` calibrates from its own calibration
    #: stream, so its sensor and noise draws stay those of the uncalibrated
    #: study). None: uncalibrated devices.
    calibration: Calibration | None = None

    def __post_init__(self):
        self._normalise_collections()
        for nm, what in (("roads", "road"), ("vehicles", "vehicle")):
            if not getattr(self, nm):
                raise ValueError(f"{nm}: a study needs at least one {what}")
        if not (self.speeds_kmh or self.speed_profiles):
            raise ValueError("speeds_kmh: a study needs at least one speed (speeds_kmh or speed_profiles)")
        names = [p.name for p in self.speed_profiles]
        if len(set(names)) != len(names) or "" in names:
            raise ValueError(f"speed_profiles: names must be unique and non-empty, got {names}")
        names = [n for n, _ in self.vehicles]
        if len(set(names)) != len(names):
            raise ValueError(f"vehicles: names must be unique, got {names}")
        if self.algorithm.method == "smoother":
            self._check_smoother()
        if self.sensors.gyro is not None:
            raise ValueError("sensors.gyro: the study engine does not apply pitch correction; "
                             "use rpms.simulate_measurement for gyro-corrected runs")
        _validation.count("draws", self.draws, 1)
        _validation.count("seed", self.seed)
        _validation.positive("length", self.length)
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {self.method!r}")
        if not isinstance(self.standard_metrics, (bool, np.bool_)):
            raise TypeError(f"standard_metrics: expected true or false, got {self.standard_metrics!r}")
        object.__setattr__(self, "standard_metrics", bool(self.standard_metrics))
        if self.plan not in ("random", "sobol"):
            raise ValueError(f"plan: expected 'random' or 'sobol', got {self.plan!r}")
        if self.plan == "sobol" and not sobol_problem(self.sensors)["names"]:
            raise ValueError("plan: a Sobol design needs at least one sensor-error term given as a distribution")
        for r in self.roads:
            if r.file is None and r.gd_n0 is None and r.road_class not in ISO_8608_GD_N0:
                raise ValueError(f"roads.{r.name}.class: expected one of {''.join(ISO_8608_GD_N0)}, got {r.road_class!r}")
        names = [r.name for r in self.roads]
        if len(set(names)) != len(names):
            raise ValueError(f"roads: names must be unique, got {names}")

    def _normalise_collections(self) -> None:
        """Lists become tuples (a study is hashable and compares equal to its
        file's); a single road, profile or speed stands for a one-item tuple;
        anything else is refused naming the field."""
        items = {"roads": RoadSpec, "speed_profiles": SpeedProfile}
        for nm, cls in items.items():
            v = getattr(self, nm)
            v = (v,) if isinstance(v, cls) else v
            if not isinstance(v, (tuple, list)) or not all(isinstance(x, cls) for x in v):
                raise TypeError(f"{nm}: expected a tuple of {cls.__name__}, e.g. ({cls.__name__}(...),), got {v!r}")
            object.__setattr__(self, nm, tuple(v))
        v = self.speeds_kmh
        v = (v,) if isinstance(v, numbers.Real) and not isinstance(v, bool) else v
        if not isinstance(v, (tuple, list, np.ndarray)):
            raise TypeError(f"speeds_kmh: expected a number or a tuple of numbers (km/h), got {v!r}")
        object.__setattr__(self, "speeds_kmh", tuple(_validation.speed_kmh("speeds_kmh", x) for x in v))
        v = self.vehicles
        if not isinstance(v, (tuple, list)) or not all(_is_vehicle_pair(x) for x in v):
            raise TypeError(f'vehicles: expected (name, vehicle) pairs, e.g. (("paper", HalfCar()),), got {v!r}')
        object.__setattr__(self, "vehicles", tuple((n, car) for n, car in v))
        for nm, cls in (("sensors", Sensors), ("algorithm", MeasuringAlgorithm)):
            if not isinstance(getattr(self, nm), cls):
                raise TypeError(f"{nm}: expected a {cls.__name__}, got {getattr(self, nm)!r}")
        if self.calibration is not None and not isinstance(self.calibration, Calibration):
            raise TypeError(f"calibration: expected a rpms.protocols.calibration.Calibration or None, got {self.calibration!r}")

    def replace(self, **changes) -> Study:
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------- cases
    def cases(self) -> pd.DataFrame:
        """One row per case, in run order: case, vehicle, road, speed_kmh. A
        full car measures two tracks, so each of its roads appears twice, as
        ``<road>/left`` and ``<road>/right``."""
        rows = [(v, label, s, name) for v, car in self.vehicles for r in self.roads for s, name in self._speeds()
                for label in _track_labels(car, r.name)]
        return (pd.DataFrame(rows, columns=["vehicle", "road", "speed_kmh", "speed_profile"])
                .rename_axis("case").reset_index())

    def _check_smoother(self) -> None:
        """Refuses, by name and before any run, a vehicle the smoother cannot
        model: a full car, or a model with non-linear effects."""
        for name, vehicle in self.vehicles:
            if vehicle.model_kind not in ("half", "quarter") or not vehicle.is_linear:
                raise ValueError(f"algorithm.method: the smoother models linear planar vehicles (HalfCar, "
                                 f"QuarterCar); vehicles.{name} is a {type(vehicle).__name__}"
                                 + ("" if vehicle.is_linear else " with non-linear effects"))

    def _speeds(self) -> list[tuple[float, str]]:
        """(speed_kmh, profile name) per speed case: constant speeds with
        name "", then each profile at its mean speed."""
        return ([(float(v), "") for v in self.speeds_kmh]
                + [(p.mean_speed_kmh(self.length), p.name) for p in self.speed_profiles])

    def _speed_of(self, name: str, speed_kmh: float):
        """What rpms.simulate takes for the case: a number or a profile."""
        if not name:
            return speed_kmh
        return next(p for p in self.speed_profiles if p.name == name).arrays()

    @property
    def draws_per_case(self) -> int:
        """Runs per case: ``draws``, or N (D + 2) for a Sobol plan."""
        if self.plan == "sobol":
            return self.draws * (len(sobol_problem(self.sensors)["names"]) + 2)
        return self.draws

    @property
    def n_cases(self) -> int:
        tracks = sum(len(car.tracks) for _, car in self.vehicles)
        return tracks * len(self.roads) * (len(self.speeds_kmh) + len(self.speed_profiles))

    @property
    def n_runs(self) -> int:
        return self.n_cases * self.draws_per_case

    def plan_matrix(self) -> np.ndarray | None:
        """The Sobol design, one row of every drawn term per draw
        (``Sensors.drawn_terms()`` order, fixed terms at their value), or
        None for random draws."""
        if self.plan != "sobol":
            return None
        from SALib.sample import sobol as sobol_sample

        problem = sobol_problem(self.sensors)
        x = sobol_sample.sample(problem, self.draws, calc_second_order=False, seed=self.seed)
        full = np.tile(_fixed_terms(self.sensors), (x.shape[0], 1))
        names = Sensors.drawn_terms()
        for j, name in enumerate(problem["names"]):
            full[:, names.index(name)] = x[:, j]
        return full

    def config(self) -> dict:
        """Everything that decides the results, as plain data: the whole
        study file (:meth:`to_dict`, so whatever is written is hashed), the
        layout version, and the SHA-256 of each road file's bytes (a changed
        file is a changed study). A road file enters by its bytes alone, not
        its path: the same file reached by another spelling (relative or
        absolute, from another working folder) is the same study. Numbers
        are canonical (an integral float as an int), so equal studies give
        equal configurations."""
        study = self.to_dict()
        for road in study["roads"]:
            road.pop("file", None)
        if study["study"].get("standard_metrics") is True:
            # The default, what every study computed before the switch
            # existed: left out so that their folders keep their hash.
            del study["study"]["standard_metrics"]
        return _canonical({"format": FORMAT, "study": study,
                           "road_files": {r.name: _file_sha256(r) for r in self.roads if r.file is not None}})

    def config_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.config(), sort_keys=True).encode()).hexdigest()

    # -------------------------------------------------------------- TOML
    @classmethod
    def from_toml(cls, path) -> Study:
        """Reads a study file (see ``examples/*.toml`` and this module's
        docstring); a relative road ``file`` is read from its folder."""
        return study_from_dict(toml.load(path), base=Path(path).parent)

    def to_toml(self, path) -> None:
        """Writes the study file that :meth:`from_toml` reads back as this
        study, with the same hash (published atomically)."""
        toml.write(path, _study_dict(self))

    @classmethod
    def from_dict(cls, data: dict, base=None) -> Study:
        """The study of a TOML-shaped dict (the study file's layout, in this
        module's docstring); a relative road ``file`` is read from the folder
        ``base`` (None: kept as given)."""
        return study_from_dict(data, base)

    def to_dict(self) -> dict:
        """The study as a TOML-shaped dict: ``Study.from_dict(s.to_dict()) == s``
        (a relative road file path comes back absolute: the dict is what a
        file holds, read from anywhere)."""
        return _study_dict(self)


def _fixed_terms(sensors: Sensors) -> np.ndarray:
    from rpms.sensors.models import Normal, Uniform

    return np.array([0.0 if isinstance(t, (Uniform, Normal)) else float(t)
                     for t in (sensors.term(n) for n in Sensors.drawn_terms())])


def sobol_problem(sensors: Sensors) -> dict:
    """The SALib problem of the terms given as distributions: uniform, or
    truncated normal (SALib's ``truncnorm``: low, high, mean, sd)."""
    from rpms.sensors.models import Normal, Uniform

    names, bounds, dists = [], [], []
    for name in Sensors.drawn_terms():
        t = sensors.term(name)
        if isinstance(t, Uniform) and t.low < t.high:
            names.append(name)
            bounds.append([t.low, t.high])
            dists.append("unif")
        elif isinstance(t, Normal) and t.sd > 0:
            names.append(name)
            if np.isfinite(t.low) and np.isfinite(t.high):
                bounds.append([t.low, t.high, t.mean, t.sd])
                dists.append("truncnorm")
            elif not np.isfinite(t.low) and not np.isfinite(t.high):
                bounds.append([t.mean, t.sd])
                dists.append("norm")
            else:
                raise ValueError(f"{name}: a Sobol plan needs a normal with both limits or neither")
    return {"num_vars": len(names), "names": names, "bounds": bounds, "dists": dists}


def _is_vehicle_pair(x) -> bool:
    return (isinstance(x, (tuple, list)) and len(x) == 2 and isinstance(x[0], str)
            and isinstance(x[1], tuple(MODELS.values())))


def _canonical(value):
    """``value`` with every integral float as an int (60.0 and 60 are the
    same speed) and numpy scalars as Python ones, recursively."""
    if isinstance(value, dict):
        return {k: _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        v = float(value)
        return int(v) if v.is_integer() else v
    return value


def _file_sha256(road: RoadSpec) -> str:
    try:
        return hashlib.sha256(Path(road.file).read_bytes()).hexdigest()
    except OSError as exc:
        raise ValueError(f"roads.{road.name}.file: cannot read {road.file}: {exc}") from None


def _track_labels(vehicle, road: str) -> list[str]:
    return [road if t is None else f"{road}/{t}" for t in vehicle.tracks]


# ------------------------------------------------------------ study file
#: TOML key of each field whose key differs from its name (units in the key).
KEYS: dict[type, dict[str, str]] = {Study: {"length": "length_m"}, RoadSpec: {"road_class": "class"},
                                    SpeedProfile: {}}
#: Study fields written as sections of their own (the others go in [study]).
SECTIONS = ("roads", "speed_profiles", "vehicles", "algorithm", "sensors", "calibration")
#: The sensor sections (rpms.io.config.sensors_from / sensors_to_dict).
SENSOR_SECTIONS = ("accelerometer", "laser", "encoder", "sensors")
#: [study] keys that must be TOML integers (a float seed is a typo, not a seed).
_INTEGER_KEYS = ("draws", "seed")


def _vehicle_from(name: str, table: dict):
    if not isinstance(table, dict):
        raise TypeError(f"vehicles.{name}: expected a table [vehicles.{name}] of the model and its parameters")
    table = dict(table)
    kind = table.pop("model", "half")
    if not isinstance(kind, str) or kind not in MODELS:
        raise ValueError(f"vehicles.{name}.model: expected one of {', '.join(map(repr, MODELS))}, got {kind!r}")
    return built(f"vehicles.{name}.", MODELS[kind], fields_from(f"vehicles.{name}.", table, MODELS[kind]))


def built(prefix: str, cls, kw: dict, keys: dict[str, str] | None = None):
    """``cls(**kw)`` read from the table ``prefix``: an error of a field
    names it as the file spells it (``keys``: field -> key where they
    differ)."""
    names = {f.name: (keys or {}).get(f.name, f.name) for f in dataclasses.fields(cls) if f.init}
    return _validation.in_table(prefix, names, lambda: cls(**kw))


def absolute_path(path: str) -> str:
    """``path`` as a file holds it: absolute (a relative one is where the
    working folder finds it now), so the file names the same file read
    from anywhere, though a path in a file is read from the file's folder."""
    return str(Path(path).resolve()) if not Path(path).is_absolute() else path


def _study_dict(study: Study) -> dict:
    """The study as a TOML-shaped dict (round-trips through study_from_dict;
    a relative road file comes back absolute, see :func:`absolute_path`)."""
    roads = [table_of(r, KEYS[RoadSpec]) for r in study.roads]
    for road in roads:
        if "file" in road:
            road["file"] = absolute_path(road["file"])
    out = {"study": table_of(study, KEYS[Study], skip=SECTIONS), "roads": roads}
    if study.speed_profiles:
        out["speed_profiles"] = [table_of(p, KEYS[SpeedProfile]) for p in study.speed_profiles]
    out["vehicles"] = {n: {"model": v.model_kind, **table_of(v)} for n, v in study.vehicles}
    out["algorithm"] = algorithm_to_dict(study.algorithm)
    out.update(sensors_to_dict(study.sensors))
    if study.calibration is not None:
        # Left out when None, so an uncalibrated study keeps its hash.
        out["calibration"] = study.calibration.to_dict()
    return out


def _tables(name: str, value) -> list:
    if not isinstance(value, list):
        raise TypeError(f"{name}: expected an array of tables ([[{name}]])")
    return value


#: Keys a [[speed_profiles]] table must give (the others have defaults).
_PROFILE_KEYS = ("name", "distance_m", "speed_kmh")


def study_from_dict(data: dict, base=None) -> Study:
    """The study of a TOML-shaped dict; unknown keys are refused by name; a
    relative road ``file`` is read from the folder ``base`` (None: kept as
    given)."""
    refuse_unknown("", data, {"study", "roads", "speed_profiles", "vehicles", "algorithm", "calibration", *SENSOR_SECTIONS})
    table = data.get("study", {})
    kw = fields_from("study.", table, Study, KEYS[Study], skip=SECTIONS)
    for k in _INTEGER_KEYS:
        if k in table and (isinstance(table[k], bool) or not isinstance(table[k], int)):
            raise TypeError(f"study.{k}: expected an integer, got {type(table[k]).__name__}")
    for nm, cls in (("roads", RoadSpec), ("speed_profiles", SpeedProfile)):
        if nm in data:
            items = []
            for i, t in enumerate(_tables(nm, data[nm])):
                fields = fields_from(f"{nm}[{i}].", t, cls, KEYS[cls])
                if cls is SpeedProfile:
                    missing = [k for k in _PROFILE_KEYS if k not in fields]
                    if missing:
                        raise ValueError(f"{nm}[{i}].{missing[0]}: missing (a speed profile gives "
                                         f"{', '.join(_PROFILE_KEYS)})")
                elif base is not None and isinstance(fields.get("file"), str) and not Path(fields["file"]).is_absolute():
                    fields["file"] = str((Path(base) / fields["file"]).resolve())
                items.append(built(f"{nm}[{i}].", cls, fields, KEYS[cls]))
            kw[nm] = tuple(items)
    if "vehicles" in data:
        if not isinstance(data["vehicles"], dict):
            raise TypeError("vehicles: expected tables [vehicles.NAME]")
        kw["vehicles"] = tuple((n, _vehicle_from(n, t)) for n, t in data["vehicles"].items())
    if "algorithm" in data:
        kw["algorithm"] = algorithm_from(data["algorithm"])
    if any(k in data for k in SENSOR_SECTIONS):
        kw["sensors"] = sensors_from(data)
    if "calibration" in data:
        kw["calibration"] = Calibration.from_dict(data["calibration"])
    names = {f.name: KEYS[Study].get(f.name, f.name) for f in dataclasses.fields(Study) if f.name not in SECTIONS}
    return _validation.in_table("study.", names, lambda: Study(**kw))
