"""What a study is: its roads, vehicles, speeds, sensors and algorithm, and
the sampling plan of its sensor-error terms (units: m, km/h)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import _checks, _core
from ..measuring import MeasuringAlgorithm
from ..road import ISO_8608_GD_N0, Road
from ..sensors import Sensors
from ..simulation import METHODS
from ..two_track import TwoTrackRoad
from ..vehicles import FullCar, HalfCar, QuarterCar

FORMAT = 1  #: configuration layout version (part of the study's identity)
#: The per-run metric columns, from the core's metric table (name, unit).
METRIC_COLUMNS = tuple(m["name"] for m in _core.metric_terms())


@dataclass(frozen=True)
class RoadSpec:
    """A road of the study: an ISO 8608 random road (class or Gd(n0)) or a
    CSV profile file (``distance_m,elevation_m``)."""

    name: str = "C"
    road_class: str | None = "C"
    gd_n0: float | None = None
    waviness: float = 2.0
    seed: int = 0
    file: str | None = None

    def __post_init__(self):
        # A class means nothing once Gd(n0) or a file is given; clearing it
        # keeps one description (and one config hash) per road.
        if self.gd_n0 is not None or self.file is not None:
            object.__setattr__(self, "road_class", None)

    def build(self, length: float) -> Road:
        if self.file is not None:
            return Road.from_csv(self.file)
        return Road.iso8608(None if self.gd_n0 is not None else self.road_class, gd_n0=self.gd_n0,
                            waviness=self.waviness, length=length, seed=self.seed)

    def build_two_track(self, length: float, track_width: float) -> TwoTrackRoad:
        """Left and right tracks for a full car: the left is :meth:`build`'s
        road, the right has the isotropic left/right coherence (a file gives
        the same profile on both)."""
        if self.file is not None:
            return TwoTrackRoad.same(Road.from_csv(self.file), track_width)
        return TwoTrackRoad.iso8608(None if self.gd_n0 is not None else self.road_class, gd_n0=self.gd_n0,
                                    waviness=self.waviness, length=length, seed=self.seed,
                                    track_width=track_width)


@dataclass(frozen=True)
class SpeedProfile:
    """A varying speed for study cases: ``speed_kmh`` (km/h) at the distances
    ``distance_m`` (m from the start of the measured length), linear between
    and held beyond. Samples still come every 1 cm of distance."""

    name: str
    distance_m: tuple[float, ...]
    speed_kmh: tuple[float, ...]

    def __post_init__(self):
        d = np.asarray(self.distance_m, dtype=float)
        v = np.asarray(self.speed_kmh, dtype=float)
        if d.ndim != 1 or d.size < 2 or d.size != v.size:
            raise ValueError(f"speed_profiles.{self.name}: needs matching distance_m and speed_kmh lists of 2 or more")
        if not (np.all(np.isfinite(d)) and np.all(np.diff(d) > 0)):
            raise ValueError(f"speed_profiles.{self.name}.distance_m: must be finite and strictly increasing")
        if not (np.all(np.isfinite(v)) and np.all(v > 0)):
            raise ValueError(f"speed_profiles.{self.name}.speed_kmh: must be finite and positive")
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
    """A Monte Carlo study (see the module docstring). Units: m, km/h."""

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

    def __post_init__(self):
        if not self.roads or not self.vehicles or not (self.speeds_kmh or self.speed_profiles):
            raise ValueError("roads: a study needs at least one road, vehicle and speed")
        names = [p.name for p in self.speed_profiles]
        if len(set(names)) != len(names) or "" in names:
            raise ValueError(f"speed_profiles: names must be unique and non-empty, got {names}")
        if self.sensors.gyro is not None:
            raise ValueError("sensors.gyro: the study engine does not apply pitch correction; "
                             "use rpms.simulate_measurement for gyro-corrected runs")
        for v in self.speeds_kmh:
            _checks.positive("speeds_kmh", v)
        for nm in ("draws", "seed"):
            v = getattr(self, nm)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < (1 if nm == "draws" else 0):
                raise ValueError(f"{nm}: must be a {'positive' if nm == 'draws' else 'non-negative'} integer, got {v!r}")
        _checks.positive("length", self.length)
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {self.method!r}")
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
        """Everything that decides the results, as plain data."""
        def plain(obj):
            return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init}

        return {
            "format": FORMAT,
            "roads": [plain(r) for r in self.roads],
            "vehicles": [[n, type(v).__name__, v.parameters()] for n, v in self.vehicles],
            "speeds_kmh": [float(v) for v in self.speeds_kmh],
            "sensors": json.loads(json.dumps(dataclasses.asdict(self.sensors), default=str)),
            "algorithm": plain(self.algorithm),
            "draws": int(self.draws),
            "seed": int(self.seed),
            "length": float(self.length),
            "method": self.method,
            "plan": self.plan,
        }

    def config_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.config(), sort_keys=True).encode()).hexdigest()

    # -------------------------------------------------------------- TOML
    @classmethod
    def from_toml(cls, path) -> Study:
        """Reads a study file (see ``examples/*.toml`` and :mod:`rpms.study.toml`)."""
        from .toml import read_toml

        return read_toml(path)

    @classmethod
    def from_dict(cls, data: dict) -> Study:
        """The study of a TOML-shaped dict (see :mod:`rpms.study.toml`)."""
        from .toml import study_from_dict

        return study_from_dict(data)

    def to_dict(self) -> dict:
        """The study as a TOML-shaped dict: ``Study.from_dict(s.to_dict()) == s``."""
        from .toml import _study_dict

        return _study_dict(self)


def _fixed_terms(sensors: Sensors) -> np.ndarray:
    from ..sensors import Normal, Uniform

    return np.array([0.0 if isinstance(t, (Uniform, Normal)) else float(t)
                     for t in (sensors.term(n) for n in Sensors.drawn_terms())])


def sobol_problem(sensors: Sensors) -> dict:
    """The SALib problem of the terms given as distributions: uniform, or
    truncated normal (SALib's ``truncnorm``: low, high, mean, sd)."""
    from ..sensors import Normal, Uniform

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


def _track_labels(vehicle, road: str) -> list[str]:
    return [road if t is None else f"{road}/{t}" for t in vehicle.tracks]

