"""Certification of a profiler design: the probability that a device built
from one sensor specification passes AASHTO R 56 (with ASTM E950-22) at
each speed.

A *device* is one draw of the sensor terms fixed for a device (the
``per_run`` False rows of :data:`rpms.sensors.models.TERMS`), calibrated once when
a :class:`rpms.protocols.calibration.Calibration` is given; it drives ``repeat_runs``
runs over the test section at each speed, each with fresh noise and its
per-run terms redrawn. Per device and speed the Rust core
(``rust/core/src/certify.rs``, where the streams are derived) gives:

- repeatability: the mean certification correlation
  (:func:`rpms.certification_correlation`, IRI-filtered with a lag search
  and the amplitude penalty) over every pair of runs, %;
- accuracy: the mean of each run's certification correlation with the
  reference (the true road through the chain, or a reference device), %;
  the pass uses this mean, as R 56 is commonly described (the text of the
  standard was not at hand to verify); the worst run is ``accuracy_min_pct``;
- the IRI of each run, the IRI repeatability (sample standard deviation over
  the mean of the runs' IRI, %) and the IRI bias (mean run IRI against the
  reference's, %).

A device passes at a speed when repeatability and accuracy both reach their
thresholds. Over ``devices`` devices the pass probability per speed comes
with its binomial 95 % confidence interval (Clopper-Pearson, exact, from
``scipy.stats.binomtest``: it never claims more than the draws show, even
at 0 or all passes).

The configuration file (``rpms certify CONFIG.toml``, see
``examples/certify.toml``)::

    [certification]   section_length_m, road_class | road_file, road_seed, speeds_kmh,
                      devices, repeat_runs, repeatability_pct, accuracy_pct, max_lag_m,
                      method = "rk4" | "exact", seed
    [vehicle]         model = "half" | "quarter", and any of its parameters
    [algorithm]       as in study files
    [accelerometer], [laser], [encoder], [sensors]   as in study files; a section or key
                      left out is a perfect sensor (Sensors.perfect())
    [calibration]     rpms.protocols.calibration.Calibration.from_dict (none: uncalibrated)
    [reference.accelerometer], [reference.laser], ...   a reference device (none: the true road)

A relative ``road_file`` in a file is read from the file's folder. Units:
m, km/h, %.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpms import _validation
from rpms import _core
from rpms.io.files import Outputs
from rpms.io.config import algorithm_from, algorithm_to_dict, fields_from, refuse_unknown, sensors_from, sensors_to_dict, table_of
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.roads.road import ISO_8608_GD_N0
from rpms.sensors.models import TERMS, Sensors

# rpms.vehicles.models (and scipy.linalg with it) is imported where used: `import
# rpms` binds rpms.certify eagerly and should stay light.

#: Length of the test section, m: 528 ft (0.1 mile, 160.9 m), as R 56 is
#: commonly described; rounded to the metre.
SECTION_LENGTH_M = 161.0
#: Default thresholds, %: AASHTO R 56 as commonly quoted (92 % repeatability,
#: 90 % accuracy; not verified against the standard's text). The core holds them.
REPEATABILITY_PCT = 100.0 * _core.CERTIFY_REPEATABILITY
ACCURACY_PCT = 100.0 * _core.CERTIFY_ACCURACY
#: Default lag search of the correlation, m (the standard metrics' default).
MAX_LAG_M = _core.DEFAULT_MAX_LAG_M
#: Confidence level of the pass probability's interval.
CONFIDENCE = 0.95
#: Fields written as sections of their own (the others go in [certification]).
SECTIONS = ("vehicle", "algorithm", "sensors", "reference_sensors", "calibration")
#: Top-level tables of a certification file.
_TABLES = {"certification", "vehicle", "algorithm", "accelerometer", "laser", "encoder", "sensors", "calibration",
           "reference"}
#: [certification] keys that must be TOML integers.
_INTEGER_KEYS = ("devices", "repeat_runs", "seed", "road_seed")
#: Devices per chunk per worker thread, for a device of the example
#: protocol's work (:data:`_REFERENCE_WORK`) or less: a chunk is one core
#: call, between which the progress bar moves (about 0.1 s per device at 3
#: speeds x 5 runs of 161 m). A heavier device makes the chunk smaller, down
#: to one device (:func:`chunk_devices`); Ctrl-C stops a chunk within a run.
DEVICES_PER_THREAD = 4
#: A device's work in runs measured plus pairs correlated, over its speeds,
#: for ``examples/certify.toml`` (3 speeds x (5 runs + 10 pairs)).
_REFERENCE_WORK = 3 * (5 + 10)
#: Memory a device keeps per repeat run and sample of the section's grid,
#: bytes: the run's IRI-filtered profile, one float per sample (the core
#: keeps only these across a speed's runs).
_KEPT_BYTES_PER_SAMPLE = 8
#: Memory a device keeps per repeat run besides its profile, bytes (the
#: run's scores, IRI and counts, its place in the buffer). Measured with
#: the above: 129.6 kB per run of 161 m (16101 samples), 1200 runs.
_KEPT_BYTES_PER_RUN = 64
#: Memory of one returned profile per sample, bytes: distance and
#: elevation in the core, as numpy arrays, and as the Profile's own copies.
_PROFILE_BYTES_PER_SAMPLE = 48
#: Repeat runs a device measures side by side, whose filtered profiles are
#: held twice while they join the others.
_RUN_BLOCK = _core.CERTIFY_RUN_BLOCK
#: Memory of one run being measured, per sample of the grid, bytes: the
#: readings, the chain's buffers and the profile, freed after the run. An
#: upper bound (not verified separately: within the noise, under 1 MB at
#: 161 m, of a measured 16 MB for one device of 64 runs on one thread).
_MEASURE_BYTES_PER_SAMPLE = 200


@dataclass(frozen=True)
class Certification:
    """A certification (see the module docstring). Units: m, km/h, %.

    ``road_class`` is an ISO 8608 class (A to H) of a random road drawn from
    ``road_seed`` (class C when neither it nor ``road_file`` is given);
    ``road_file`` a profile CSV (``distance_m,elevation_m``) instead: giving
    both is refused. Speeds are checked by :func:`rpms._validation.speed_kmh`
    (refused above 300 km/h, warned above 130); the thresholds are
    percentages (a value below 1 is refused as a likely fraction).
    ``method`` is the vehicle simulation's integration (see
    :func:`rpms.simulate`): ``"exact"`` for a stiff linear vehicle that
    RK4's 1 cm step cannot integrate. ``sensors`` is the specification every
    device is drawn from; ``reference_sensors`` a reference device
    measuring the reference profile (None: the true road); ``calibration``
    the checks each device goes through before its runs (None:
    uncalibrated).
    """

    section_length_m: float = SECTION_LENGTH_M
    road_class: str | None = None  #: None: class C, unless road_file is given
    road_file: str | None = None
    road_seed: int = 0
    speeds_kmh: tuple[float, ...] = (30.0, 60.0, 90.0)
    devices: int = 1000
    repeat_runs: int = 5
    repeatability_pct: float = REPEATABILITY_PCT
    accuracy_pct: float = ACCURACY_PCT
    max_lag_m: float = MAX_LAG_M
    method: str = "rk4"
    vehicle: HalfCar | QuarterCar = field(default_factory=lambda: _models()["half"]())
    sensors: Sensors = field(default_factory=Sensors.perfect)
    reference_sensors: Sensors | None = None
    algorithm: MeasuringAlgorithm = field(default_factory=MeasuringAlgorithm)
    calibration: object | None = None  #: an rpms.protocols.calibration.Calibration
    seed: int = 0

    def __post_init__(self):
        from rpms.vehicles.simulation import METHODS

        _validation.positive("section_length_m", self.section_length_m)
        if self.road_file is not None:
            if self.road_class is not None:
                raise ValueError(f"road_class: {self.road_class!r} is given beside road_file {str(self.road_file)!r}; "
                                 "a certification runs on one road: give one of them (road_class=None with a file)")
            object.__setattr__(self, "road_file", str(self.road_file))
        elif self.road_class is None:
            object.__setattr__(self, "road_class", "C")
        elif not isinstance(self.road_class, str) or self.road_class not in ISO_8608_GD_N0:
            raise ValueError(f"road_class: expected one of {', '.join(ISO_8608_GD_N0)} or a road_file, "
                             f"got {self.road_class!r}")
        v = self.speeds_kmh
        v = (v,) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
        if not isinstance(v, (tuple, list, np.ndarray)) or len(v) == 0:
            raise ValueError(f"speeds_kmh: expected one or more speeds (km/h), got {self.speeds_kmh!r}")
        object.__setattr__(self, "speeds_kmh", tuple(_validation.speed_kmh("speeds_kmh", x) for x in v))
        if len(set(self.speeds_kmh)) != len(self.speeds_kmh):
            raise ValueError(f"speeds_kmh: each speed once, got {self.speeds_kmh}")
        for name, low in (("road_seed", 0), ("devices", 1), ("repeat_runs", 2), ("seed", 0)):
            _validation.count(name, getattr(self, name), low)
        for name in ("repeatability_pct", "accuracy_pct"):
            _validation.percentage(name, getattr(self, name))
        _validation.non_negative("max_lag_m", self.max_lag_m)
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {', '.join(map(repr, METHODS))}, got {self.method!r}")
        if not isinstance(self.vehicle, (_models()["half"], _models()["quarter"])):
            raise TypeError(f"vehicle: expected a HalfCar or QuarterCar (certification measures one wheel path), "
                            f"got {type(self.vehicle).__name__}")
        for name in ("sensors", "reference_sensors"):
            value = getattr(self, name)
            if not (isinstance(value, Sensors) or (value is None and name == "reference_sensors")):
                raise TypeError(f"{name}: expected a Sensors, got {value!r}")
        if not isinstance(self.algorithm, MeasuringAlgorithm):
            raise TypeError(f"algorithm: expected a MeasuringAlgorithm, got {self.algorithm!r}")
        if self.calibration is not None:
            from rpms.protocols.calibration import Calibration

            if not isinstance(self.calibration, Calibration):
                raise TypeError(f"calibration: expected an rpms.protocols.calibration.Calibration or None, got {self.calibration!r}")

    def replace(self, **changes) -> Certification:
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------ file
    def to_dict(self) -> dict:
        """The configuration file as a TOML-shaped dict (read back by
        :meth:`from_dict`; a relative ``road_file`` is written absolute, so
        the file names the same road read from any folder)."""
        from rpms.study.description import absolute_path

        table = table_of(self, skip=SECTIONS)
        if "road_file" in table:
            table["road_file"] = absolute_path(table["road_file"])
        out = {"certification": table,
               "vehicle": {"model": self.vehicle.model_kind, **table_of(self.vehicle)},
               "algorithm": algorithm_to_dict(self.algorithm), **sensors_to_dict(self.sensors)}
        if self.calibration is not None:
            out["calibration"] = self.calibration.to_dict()
        if self.reference_sensors is not None:
            out["reference"] = sensors_to_dict(self.reference_sensors)
        return out

    @classmethod
    def from_dict(cls, data: dict, base=None) -> Certification:
        """The certification of a TOML-shaped dict; unknown keys are refused by name.

        Parameters
        ----------
        data : dict
            The configuration file's tables (see the module docstring).
        base : path, optional
            The folder a relative ``road_file`` is read from (the
            configuration file's; None: kept as given, read from the working
            folder). Errors of a ``[certification]`` key name it as the file
            spells it (``certification.repeat_runs: ...``).
        """
        if not isinstance(data, dict):
            raise TypeError(f"config: expected the tables of a certification file as a dict, got {type(data).__name__}")
        refuse_unknown("", data, _TABLES)
        table = data.get("certification", {})
        kw = fields_from("certification.", table, cls, skip=SECTIONS)
        if base is not None and isinstance(kw.get("road_file"), str) and not Path(kw["road_file"]).is_absolute():
            kw["road_file"] = str((Path(base) / kw["road_file"]).resolve())
        for k in _INTEGER_KEYS:
            if k in table and (isinstance(table[k], bool) or not isinstance(table[k], int)):
                raise TypeError(f"certification.{k}: expected an integer, got {type(table[k]).__name__}")
        if "vehicle" in data:
            kw["vehicle"] = _vehicle_from(data["vehicle"])
        if "algorithm" in data:
            kw["algorithm"] = algorithm_from(data["algorithm"])
        kw["sensors"] = sensors_from(data, base=Sensors.perfect())
        if "reference" in data:
            ref = data["reference"]
            refuse_unknown("reference.", ref, {"accelerometer", "laser", "encoder", "sensors"})
            kw["reference_sensors"] = sensors_from(ref, base=Sensors.perfect(), prefix="reference.")
        if "calibration" in data:
            from rpms.protocols.calibration import Calibration

            kw["calibration"] = Calibration.from_dict(data["calibration"])
        keys = {f.name: f.name for f in dataclasses.fields(cls) if f.name not in SECTIONS}
        return _validation.in_table("certification.", keys, lambda: cls(**kw))

    @classmethod
    def from_toml(cls, path) -> Certification:
        """Reads a configuration file (see ``examples/certify.toml``); a
        relative ``road_file`` is read from the file's folder."""
        from rpms.io.toml import load

        return cls.from_dict(load(path), base=Path(path).parent)

    def to_toml(self, path) -> None:
        """Writes the file :meth:`from_toml` reads back as this certification (atomically)."""
        from rpms.io.files import publish
        from rpms.io.toml import dumps

        text = dumps(self.to_dict())
        publish(path, lambda tmp: tmp.write_text(text))

    # ------------------------------------------------------------ engine
    def study(self):
        """The :class:`rpms.study.Study` whose cases are this certification's
        sections: one per speed, simulated by the study machinery."""
        from rpms.study import RoadSpec, Study

        road = (RoadSpec(file=self.road_file, seed=self.road_seed) if self.road_file is not None
                else RoadSpec(road_class=self.road_class, seed=self.road_seed))
        with warnings.catch_warnings():
            # This certification warned of its speeds when it was made.
            warnings.simplefilter("ignore", _validation.PlausibilityWarning)
            return Study(roads=(road,), vehicles=(("vehicle", self.vehicle),), speeds_kmh=self.speeds_kmh,
                         sensors=self.sensors, algorithm=self.algorithm, draws=1, seed=self.seed,
                         length=self.section_length_m, method=self.method)

    def engine(self, *, threads: int = 0, memory_limit=None):
        """The sections simulated and handed to the Rust core: the
        ``rpms._core.Certification`` and each section's lift-off flag, once
        the certification run on ``threads`` threads is known to fit in
        ``memory_limit`` (:func:`check_size`)."""
        from rpms.study.engine import simulate_cases

        check_size(self, threads, memory_limit)
        cases, lift_off = simulate_cases(self.study(), road_file_key="certification.road_file",
                                         length_key="certification.section_length_m")
        core = _core.Certification(
            cases, self.sensors._spec(), self.algorithm._chain, self.devices, self.repeat_runs, self.seed,
            self.max_lag_m, self.repeatability_pct / 100.0, self.accuracy_pct / 100.0,
            calibration=None if self.calibration is None else self.calibration.to_dict(),
            reference=None if self.reference_sensors is None else self.reference_sensors._spec())
        return core, lift_off


def _models() -> dict:
    from rpms.vehicles.models import MODELS

    return MODELS


def _vehicle_from(table: dict):
    if not isinstance(table, dict):
        raise TypeError("vehicle: expected a table [vehicle]")
    table = dict(table)
    kind = table.pop("model", "half")
    if not isinstance(kind, str) or kind not in ("half", "quarter"):
        raise ValueError(f"vehicle.model: expected 'half' or 'quarter' (certification measures one wheel path), "
                         f"got {kind!r}")
    cls = _models()[kind]
    kw = fields_from("vehicle.", table, cls)
    return _validation.in_table("vehicle.", {f.name: f.name for f in dataclasses.fields(cls)}, lambda: cls(**kw))


#: The drawn terms a device keeps for all its runs (columns of the devices table).
DEVICE_TERMS = tuple(t["name"] for t in TERMS if t["drawn"] and not t["per_run"])


class CertificationResult:
    """The devices a certification ran: ``devices`` has one row per device
    and speed (with the device's drawn terms and, when calibrated, its
    calibration estimates as ``cal_*``), ``summary`` one row per speed (the
    ``certification.csv`` table). ``complete`` is False when stopped early
    (Ctrl-C): the tables then hold the devices finished. ``warnings`` holds
    where the physics left the models (:func:`physics_warnings`); each is
    also issued as a :class:`rpms.vehicles.simulation.PhysicsWarning` and
    stated in ``report.md``."""

    def __init__(self, config: Certification, devices, reference_iri, lift_off, complete: bool):
        from rpms.vehicles.simulation import PhysicsWarning

        self.config = config
        self.devices = devices
        self.complete = complete
        self.reference_iri = tuple(float(v) for v in reference_iri)  #: per speed, m/km
        self.lift_off = tuple(bool(v) for v in lift_off)  #: per speed: a tyre force went to zero or below
        self.summary = summarize(devices, config, self.reference_iri, self.lift_off)
        self.warnings = tuple(physics_warnings(config, devices, self.lift_off))
        for line in self.warnings:
            warnings.warn(line, PhysicsWarning, stacklevel=2)

    @property
    def done(self) -> int:
        """Devices finished."""
        return int(self.devices.device.nunique()) if len(self.devices) else 0

    def to_pandas(self):
        return self.devices

    #: The output folder's rule (rpms.io.files.Outputs): the files :meth:`write` writes.
    FOLDER = Outputs("rpms certify", ("certification.csv", "devices.csv", "pass_probability.png",
                                      "margins_repeatability.png", "margins_accuracy.png", "report.md",
                                      "certify.toml"))

    def write(self, out) -> list[Path]:
        """Writes certification.csv, devices.csv, the figures, report.md and
        the configuration (certify.toml) into the folder ``out``, which must
        be new or hold only an earlier certification's outputs
        (:data:`FOLDER`) and is replaced whole only once everything is
        written, by one writer at a time. Refuses an incomplete result."""
        from rpms.io.toml import dumps
        from rpms.plotting import save_figure

        if not self.complete:
            raise ValueError(f"out: the certification stopped after {self.done} of {self.config.devices} devices; "
                             "run it again to write its results")
        with self.FOLDER.staged(out) as stage:
            self.summary.to_csv(stage / "certification.csv", index=False)
            self.devices.to_csv(stage / "devices.csv", index=False)
            save_figure(plot_pass_probability(self.summary), stage / "pass_probability.png")
            for which in ("repeatability", "accuracy"):
                save_figure(plot_margins(self.devices, which), stage / f"margins_{which}.png")
            (stage / "report.md").write_text(report(self), encoding="utf-8")
            (stage / "certify.toml").write_text(dumps(self.config.to_dict()), encoding="utf-8")
        return [Path(out) / n for n in self.FOLDER.names]


def physics_warnings(config: Certification, devices, lift_off=()) -> list[str]:
    """One line per way the physics left the models, worded by the study's
    one table (:data:`rpms.study.answers.PHYSICS_MEANING`), each led by the
    ``devices.csv`` column it counts: a lift-off is the section's run at a
    speed (every device drives it); a saturated accelerometer or a laser
    out of range, how many devices it hit at each speed."""
    from rpms.study.answers import PHYSICS_MEANING

    lines = []
    for share, meaning in PHYSICS_MEANING.items():
        name = share.removeprefix("share_")
        if name == "lift_off":
            hit = [f"{v:g}" for v, lifted in zip(config.speeds_kmh, lift_off) if lifted]
            if hit:
                lines.append(f"{name}: at {', '.join(hit)} km/h (the section's run, which every device drives) "
                             f"{meaning}")
            continue
        if name not in devices.columns or devices.empty:
            continue
        per = [(v, int((g[name] > 0).sum()), len(g)) for v, g in devices.groupby("speed_kmh", sort=True)]
        if any(k for _, k, _ in per):
            counts = ", ".join(f"{k} of {n} devices at {v:g} km/h" for v, k, n in per if k)
            lines.append(f"{name}: {counts}: {meaning}")
    return lines



def _device_table(columns: dict, config: Certification):
    """The core's per (device, speed) columns as the devices table."""
    import pandas as pd

    speeds = np.asarray(config.speeds_kmh)
    table = pd.DataFrame({"device": columns["device"].astype(np.int64), "speed_kmh": speeds[columns["speed"]],
                          "passed": columns["passed"]})
    for name in ("repeatability", "accuracy"):
        table[f"{name}_pct"] = columns[f"{name}_pct"]
        table[f"{name}_margin_pct"] = columns[f"{name}_pct"] - getattr(config, f"{name}_pct")
    for name in ("accuracy_min_pct", "iri_m_per_km", "iri_repeatability_pct", "iri_bias_pct", "acc_saturated",
                 "laser_out_of_range"):
        table[name] = columns[name]
    drawn = Sensors.drawn_terms()
    for name in DEVICE_TERMS:
        table[name] = columns["drawn"][:, drawn.index(name)]
    for name, values in columns.get("calibration", {}).items():
        table[f"cal_{name}"] = values
    return table


def summarize(devices, config: Certification, reference_iri=(), lift_off=()):
    """One row per speed with devices: the devices, how many passed, the pass
    probability with its Clopper-Pearson 95 % interval, the 5th, 50th and
    95th percentiles of repeatability and accuracy (%), of the IRI
    repeatability and bias (%), the share of devices meeting each
    threshold, the reference's IRI (m/km) and whether the section's run
    lifted a wheel."""
    import pandas as pd
    from scipy.stats import binomtest

    rows = []
    for k, speed in enumerate(config.speeds_kmh):
        g = devices[devices.speed_kmh == speed]
        if g.empty:  # stopped before any device finished: nothing to estimate
            continue
        n, passed = len(g), int(g.passed.sum())
        ci = binomtest(passed, n).proportion_ci(confidence_level=CONFIDENCE, method="exact")
        row = {"speed_kmh": speed, "devices": n, "passed": passed, "pass_probability": passed / n,
               "pass_probability_low": ci.low, "pass_probability_high": ci.high}
        for m in ("repeatability_pct", "accuracy_pct", "iri_repeatability_pct", "iri_bias_pct"):
            for p in (5, 50, 95):
                row[f"{m}_p{p}"] = float(np.percentile(g[m], p))
        for m in ("repeatability", "accuracy"):
            row[f"share_{m}_passed"] = float((g[f"{m}_margin_pct"] >= 0).mean())
        if k < len(reference_iri):
            row["reference_iri_m_per_km"] = reference_iri[k]
        if k < len(lift_off):
            row["lift_off"] = lift_off[k]
        rows.append(row)
    return pd.DataFrame(rows)


def certify(config, out=None, threads: int = 0, progress: bool = True, memory_limit=None) -> CertificationResult:
    """Runs the certification ``config`` (a :class:`Certification`, or the
    path of its TOML file) on ``threads`` threads (0: all cores), in chunks of
    devices with a progress bar; with ``out``, writes the outputs there
    (:meth:`CertificationResult.write`). Results are identical for any
    thread count and chunking. Ctrl-C stops the chunk in flight within a
    run (or a block of pair correlations, or of a calibration's samples)
    and returns at once with ``complete=False``; nothing is written then.
    A certification estimated to need more than ``memory_limit`` (bytes or
    a size such as ``"4GB"``; default ``$RPMS_MEMORY_LIMIT`` or half the
    machine's memory) is refused before anything is built
    (:func:`check_size`)."""
    from tqdm.auto import tqdm

    config = _config_of(config)
    if out is not None:
        CertificationResult.FOLDER.check(out)  # before the work, not after it
    threads = _validation.count("threads", threads, 0)
    check_size(config, threads, memory_limit)  # before the engine simulates anything
    core, lift_off = config.engine(threads=threads, memory_limit=memory_limit)
    size = chunk_devices(config, threads)
    tables, complete = [], True
    bar = tqdm(total=config.devices, unit="device", disable=not progress, desc="rpms certify")
    try:
        for start in range(0, config.devices, size):
            end = min(config.devices, start + size)
            tables.append(core.run_devices(start, end, threads))
            bar.update(end - start)
    except KeyboardInterrupt:
        complete = False
    finally:
        bar.close()
    columns = _concat(tables) if tables else core.run_devices(0, 0, threads)
    result = CertificationResult(config, _device_table(columns, config), core.reference_iri, lift_off, complete)
    if out is not None and complete:
        result.write(out)
    return result


def _config_of(config) -> Certification:
    """``certify``'s ``config``: a Certification, a TOML-shaped dict
    (:meth:`Certification.from_dict`) or the path of a file."""
    if isinstance(config, Certification):
        return config
    if isinstance(config, dict):
        return Certification.from_dict(config)
    if isinstance(config, (str, os.PathLike)):
        return Certification.from_toml(config)
    raise TypeError(f"config: expected a Certification, a dict of its tables or the path of its TOML file, "
                    f"got {type(config).__name__}")


def chunk_devices(config: Certification, threads: int = 0) -> int:
    """Devices per core call of :func:`certify` on ``threads`` threads (0:
    every core): :data:`DEVICES_PER_THREAD` per thread for a device of the
    example's work or less, proportionally fewer for a heavier one (more
    runs, whose pairs grow as their square), at least one. The results do
    not depend on it."""
    workers = threads or os.cpu_count() or 1
    r = config.repeat_runs
    work = len(config.speeds_kmh) * (r + r * (r - 1) // 2)
    size = DEVICES_PER_THREAD * workers
    return max(1, min(size, size * _REFERENCE_WORK // work))


def memory_parts(config: Certification, threads: int = 0) -> dict[str, float]:
    """What running ``config`` on ``threads`` threads (0: every core) holds
    at its peak, bytes, by the parameter that sets each part, estimated
    from the sizes alone (nothing is built):

    - ``section_length_m``: the sections' traces, as the study engine
      estimates them (:func:`rpms.study.engine.estimate_size`, with the
      acquisition's raw samples at datasheet rates), and each thread's run
      being measured;
    - ``repeat_runs``: the filtered profiles of every device in flight (a
      chunk's devices, :func:`chunk_devices`), one speed at a time, all its
      runs, and the block of runs joining them;
    - ``calibration.bounce.length_m``: the bounce record of each device in
      flight (:func:`rpms.protocols.calibration.bounce_record_bytes`);
    - ``devices``: the table rows (:func:`_row_bytes`).
    """
    from rpms.protocols.calibration import bounce_record_bytes
    from rpms.study.engine import estimate_size

    workers = threads or os.cpu_count() or 1
    samples = config.section_length_m / config.algorithm.dx + 1
    in_flight = min(config.devices, chunk_devices(config, threads))
    runs = config.repeat_runs
    bounce = 0.0 if config.calibration is None else bounce_record_bytes(config.calibration.bounce)
    return {
        "section_length_m": estimate_size(config.study()).memory + workers * samples * _MEASURE_BYTES_PER_SAMPLE,
        "repeat_runs": in_flight * ((runs + min(runs, _RUN_BLOCK)) * samples * _KEPT_BYTES_PER_SAMPLE
                                    + runs * _KEPT_BYTES_PER_RUN),
        "calibration.bounce.length_m": in_flight * bounce,
        "devices": config.devices * len(config.speeds_kmh) * _row_bytes(config),
    }


def check_size(config: Certification, threads: int = 0, memory_limit=None) -> float:
    """Refuses a certification whose memory (:func:`memory_parts`) exceeds
    ``memory_limit`` (default ``$RPMS_MEMORY_LIMIT`` or half the machine's
    memory) before anything is built: ``ValueError`` naming the parameter
    of the largest part, with the estimate and the limit. Returns the
    estimate, bytes."""
    parts = memory_parts(config, threads)
    total = float(sum(parts.values()))
    _validation.check_memory(max(parts, key=parts.__getitem__), total, _validation.memory_limit_bytes(memory_limit))
    return total


def _row_bytes(config: Certification) -> int:
    """Memory of one device row while the tables are assembled, bytes:
    the core's columns (8 bytes each: the measures, the drawn terms, the
    calibration report) held about three times over (the chunks, their
    concatenation, the table): about 1 kB, so 10^6 devices at 3 speeds
    need about 3 GB."""
    columns = 16 + len(Sensors.drawn_terms()) + (12 if config.calibration is not None else 0)
    return 3 * 8 * columns


def _concat(tables: list[dict]) -> dict:
    out = {}
    for key, first in tables[0].items():
        if isinstance(first, dict):
            out[key] = {k: np.concatenate([t[key][k] for t in tables]) for k in first}
        else:
            out[key] = np.concatenate([t[key] for t in tables])
    return out


def device_profiles(config: Certification, device: int):
    """The measured profiles of device ``device``: per speed, a list of one
    ``rpms.Profile`` per repeat run (exactly those the certification scores),
    and the reference profile per speed."""
    from rpms.measuring.algorithm import Profile

    device = _validation.count("device", device)
    samples = config.section_length_m / config.algorithm.dx + 1
    _validation.check_memory("repeat_runs", len(config.speeds_kmh) * config.repeat_runs * samples
                             * _PROFILE_BYTES_PER_SAMPLE, _validation.memory_limit_bytes(None))
    core, _ = config.engine()
    runs = core.device_profiles(device)
    refs = [Profile(d, z, name=f"reference {v:g} km/h") for (d, z), v in zip(core.reference_profiles(), config.speeds_kmh)]
    return [[Profile(d, z, name=f"device {device} run {r}") for r, (d, z) in enumerate(per)] for per in runs], refs


# ------------------------------------------------------------ report
def plot_pass_probability(summary, ax=None):
    """Pass probability against speed with its 95 % Clopper-Pearson interval."""
    from rpms.plotting import _axes

    fig, ax = _axes(ax)
    s = summary.sort_values("speed_kmh")
    p = s.pass_probability.to_numpy()
    err = np.vstack([p - s.pass_probability_low.to_numpy(), s.pass_probability_high.to_numpy() - p])
    ax.errorbar(s.speed_kmh, p, yerr=err, fmt="o-", capsize=4,
                label=f"pass probability, {CONFIDENCE:.0%} interval (Clopper-Pearson)")
    ax.set_xlabel("speed (km/h)")
    ax.set_ylabel("probability of passing (1)")
    ax.set_ylim(-0.02, 1.05)
    ax.set_title("probability that a device passes certification")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left")
    return fig


def plot_margins(devices, which: str = "repeatability", ax=None):
    """Distribution over the devices of ``which`` (``"repeatability"`` or
    ``"accuracy"``) minus its threshold, percentage points, per speed: a
    device passes that criterion at or above 0."""
    from rpms.plotting import _axes

    if which not in ("repeatability", "accuracy"):
        raise ValueError(f"which: expected 'repeatability' or 'accuracy', got {which!r}")
    fig, ax = _axes(ax)
    speeds = sorted(devices.speed_kmh.unique())
    data = [devices.loc[devices.speed_kmh == v, f"{which}_margin_pct"].to_numpy() for v in speeds]
    if speeds:
        ax.boxplot(data, positions=range(len(speeds)), whis=(5, 95), showfliers=False)
        ax.set_xticks(range(len(speeds)), [f"{v:g}" for v in speeds])
    ax.axhline(0.0, color="tab:red", lw=1, label="threshold (pass at or above)")
    ax.plot([], [], color="tab:orange", label="median; box 25-75 %, whiskers 5-95 % of the devices")
    ax.set_xlabel("speed (km/h)")
    ax.set_ylabel(f"{which} - threshold (percentage points)")
    ax.set_title(f"{which} margin per device")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, frameon=False)  # off the boxes
    return fig


def report(result: CertificationResult) -> str:
    """``report.md``: the protocol, the pass probability per speed and the figures."""
    from rpms.study.answers import _markdown

    c = result.config
    road = f"the profile file {c.road_file}" if c.road_file else f"an ISO 8608 class {c.road_class} road (seed {c.road_seed})"
    lines = [
        "# rpms certification", "",
        f"{c.devices} devices x {c.repeat_runs} repeat runs x {len(c.speeds_kmh)} speeds on a "
        f"{c.section_length_m:g} m section of a {road}; {type(c.vehicle).__name__} ({c.vehicle.model_kind}); "
        f"{'calibrated' if c.calibration is not None else 'uncalibrated'} devices; reference: "
        f"{'a reference device' if c.reference_sensors is not None else 'the true road through the chain'}; "
        f"seed {c.seed}.", "",
        f"A device passes at a speed when its repeatability (mean certification correlation over the pairs of "
        f"runs) is at least {c.repeatability_pct:g} % and its accuracy (mean certification correlation of its "
        f"runs with the reference) at least {c.accuracy_pct:g} %, lags searched within +-{c.max_lag_m:g} m "
        "(thresholds: AASHTO R 56 as commonly quoted, not verified against its text). Pass probability with "
        f"its {CONFIDENCE:.0%} Clopper-Pearson interval; percentiles over the devices.", "",
        "## Pass probability per speed", "",
        *_markdown(result.summary[["speed_kmh", "devices", "passed", "pass_probability", "pass_probability_low",
                                   "pass_probability_high", "share_repeatability_passed",
                                   "share_accuracy_passed"]]), "",
        "![pass probability](pass_probability.png)", "",
        "## Repeatability and accuracy (%)", "",
        *_markdown(result.summary[["speed_kmh", *(f"{m}_pct_p{p}" for m in ("repeatability", "accuracy")
                                                   for p in (5, 50, 95))]]), "",
        "![repeatability margins](margins_repeatability.png)", "",
        "![accuracy margins](margins_accuracy.png)", "",
        "## IRI (%)", "",
        "IRI repeatability: the sample standard deviation of a device's runs' IRI over their mean; IRI bias: "
        "their mean against the reference's IRI.", "",
        *_markdown(result.summary[["speed_kmh", "reference_iri_m_per_km", "iri_repeatability_pct_p50",
                                   "iri_repeatability_pct_p95", "iri_bias_pct_p5", "iri_bias_pct_p50",
                                   "iri_bias_pct_p95"]]),
    ]
    lines += ["", "## Where the physics leaves the model", ""]
    lines += [f"- **{w}**" for w in result.warnings] or [
        "No section's run lifts a wheel; no device saturates its accelerometer or leaves its laser's range."]
    return "\n".join(lines) + "\n"

