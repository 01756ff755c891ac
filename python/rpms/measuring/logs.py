"""Real sensor logs: a logged run (accelerometer, laser, and time or
distance) read from CSV and turned into a measured profile with its IRI and
ISO 8608 class.

A log is a CSV file with a header row. The columns are chosen by name
(:class:`LogColumns`) with their units; any two of time, distance and speed
give the sampling (distance from the encoder is best; speed with time is
integrated). Everything inside is SI: s, m, m/s, m/s^2.

Real logs go wrong in ways that still measure: acceleration logged in g,
time in ms, a file cut off mid-line, a laser digit lost. The laser may have
no reading at some samples (an empty cell, NaN, or the sensor's
out-of-range code, :attr:`LogColumns.laser_invalid`) and read spikes at
cracks: :func:`measure_log_valid` measures with the robust chain
(:func:`rpms.measuring.algorithm.measure_valid`), which fills both, and refuses a log
whose laser is more than :data:`MAX_LASER_INVALID_SHARE` invalid. :func:`check_log`
refuses what no road run can give (a mean reading far from 1 g, a speed
outside 1 to 200 km/h, many laser jumps) naming the unit or option to
fix, and warns of the rest; :func:`read_log` drops a cut-off last line
with a warning. :func:`process_log` (``rpms measure``) writes its outputs
into a temporary folder swapped in whole.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from rpms import _validation
from rpms import units
from rpms.io.files import Outputs
from rpms.measuring.algorithm import MeasuringAlgorithm, Profile, _cumulative, measure_valid
from rpms.units import G

#: Per log column: its quantity in :data:`rpms.units.UNITS` and the stem of
#: its command-line options (``--acc-column``, ``--acc-unit``).
COLUMNS: dict[str, tuple[str, str]] = {
    "time": ("time", "time"),
    "distance": ("distance", "distance"),
    "speed": ("speed", "speed"),
    "acceleration": ("acceleration", "acc"),
    "laser": ("elevation", "laser"),
}

#: Unit -> factor to SI, per log column (derived from :data:`rpms.units.UNITS`).
UNITS: dict[str, dict[str, float]] = {q: units.UNITS[kind] for q, (kind, _) in COLUMNS.items()}

#: The cut-off used for logs by default: 300 ft, common IRI practice.
IRI_CUTOFF_M = 91.44

#: The largest share of a log's laser samples the robust chain may fill
#: (drop-outs and spikes): beyond it the profile is more straight lines than
#: measurement.
MAX_LASER_INVALID_SHARE = 0.2

#: Files :func:`process_log` writes into its output folder.
OUTPUTS = ("profile.erd", "profile.csv", "profile.crg", "iri.csv", "profile.png", "iri.png",
           "iso8608.png", "summary.txt")
#: The output folder's rule (rpms.io.files.Outputs): new, or holding these only.
FOLDER = Outputs("rpms measure", OUTPUTS)


class LogWarning(UserWarning):
    """A log passed its checks but something in it is suspect."""


def option(quantity: str, what: str) -> str:
    """The command-line option of a column's ``what`` ("column" or "unit")."""
    return f"--{COLUMNS[quantity][1]}-{what}"


@dataclass(frozen=True)
class LogColumns:
    """Column names of a log and their units (see :data:`UNITS`). A column
    set to ``None`` (or absent from the file) is not used; two of time,
    distance and speed are needed. ``laser_invalid``: the value the laser
    column holds where the sensor had no reading (its out-of-range code, in
    the column's own unit; None: only empty cells and NaN mark one)."""

    time: str | None = "time_s"
    distance: str | None = "distance_m"
    speed: str | None = "speed_kmh"
    acceleration: str = "acc_mps2"
    laser: str = "laser_mm"
    time_unit: str = "s"
    distance_unit: str = "m"
    speed_unit: str = "km/h"
    acceleration_unit: str = "m/s^2"
    laser_unit: str = "mm"
    laser_invalid: float | None = None

    def __post_init__(self):
        for q in COLUMNS:
            self.scale(q)
        if self.laser_invalid is not None:
            object.__setattr__(self, "laser_invalid", _validation.finite("laser_invalid", self.laser_invalid))

    def scale(self, quantity: str) -> float:
        """SI per unit of the ``quantity`` column."""
        return units.to_si(f"{quantity}_unit", COLUMNS[quantity][0], getattr(self, f"{quantity}_unit"))

    def replace(self, **changes) -> LogColumns:
        import dataclasses

        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class SensorLog:
    """A logged run in SI units: accelerometer output (m/s^2, gravity
    included), laser reading (m; NaN where the sensor had no reading), and
    the sampling: time (s), distance (m) and speed (m/s), each None when the
    log does not have it. ``warnings``: what reading it found suspect (a
    cut-off last line, dropped)."""

    acceleration: np.ndarray
    laser: np.ndarray
    time: np.ndarray | None = None
    distance: np.ndarray | None = None
    speed: np.ndarray | None = None
    name: str = "log"
    source: dict = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return int(self.acceleration.size)

    @property
    def laser_valid(self) -> np.ndarray:
        """Per sample, whether the laser had a reading."""
        return np.isfinite(self.laser)


# How many lines before the last one show a column's format, and the
# fewest that do.
_CUT_LOOKBACK, _CUT_MIN_LINES = 100, 10


def _shape(cell: str) -> tuple[int, int]:
    """(characters, digits after the decimal point; -1 without one)."""
    return len(cell), len(cell) - cell.index(".") - 1 if "." in cell else -1


def _cut_off_reason(lines: list[str], last: int, header: list[str]) -> str | None:
    """Why line ``last`` (0-based, the log's last data line) looks cut off
    mid-line: fewer fields than the header, or a value with fewer decimals
    than its column's fixed format in the lines before (a logger stopped
    while writing ``290.120`` leaves ``29``; in a column of integers all
    of one width, fewer digits); None if it looks whole. Columns whose
    format varies (``%g``) cannot tell and are not judged."""
    cells = [c.strip() for c in lines[last].split(",")]
    if len(cells) < len(header):
        return f"{len(cells)} of the header's {len(header)} fields"
    before = [[c.strip() for c in ln.split(",")] for ln in lines[max(1, last - _CUT_LOOKBACK):last]
              if ln.strip() and not ln.lstrip().startswith("#")]
    before = [row for row in before if len(row) == len(cells)]
    if len(before) < _CUT_MIN_LINES:
        return None
    for j, cell in enumerate(cells):
        shapes = {_shape(row[j]) for row in before}
        decimals = {d for _, d in shapes}
        if len(decimals) != 1:
            continue
        usual = decimals.pop()
        width = min(w for w, _ in shapes)
        size, places = _shape(cell)
        if (usual >= 0 and places < usual) or (usual < 0 and len(shapes) == 1 and size < width):
            what = f"{usual} decimals" if usual >= 0 else f"{width} digits"
            return f"{header[j]!r} is {cell!r}, where the {len(before)} lines before all have {what}"
    return None


def _truncated_last_line(path: Path, text: str, header: list[str]) -> str | None:
    """A warning if the log's last data line was cut off (the logger lost
    power or the copy stopped): a file that does not end with a line break,
    or a last line with missing fields or a value shorter than its column's
    usual digits. None if the last line looks whole."""
    lines = text.splitlines()
    last = next((k for k in range(len(lines) - 1, 0, -1) if lines[k].strip()), 0)
    if last == 0 or lines[last].lstrip().startswith("#"):
        return None
    reasons = []
    if not text.endswith(("\n", "\r")):
        reasons.append("no line break at the end of the file")
    cut = _cut_off_reason(lines, last, header)
    if cut is not None:
        reasons.append(cut)
    if not reasons:
        return None
    return (f"{path}:{last + 1}: the last line {lines[last]!r} looks cut off ({'; '.join(reasons)}); "
            "it is dropped. Check how the log was copied or why the logger stopped")


def read_log(path, columns: LogColumns | None = None) -> SensorLog:
    """Reads a CSV log. Errors name the file, and the line for a bad value.
    A last line cut off mid-line is dropped with a warning in
    :attr:`SensorLog.warnings` (see :func:`_truncated_last_line`)."""
    import pandas as pd

    cols = columns or LogColumns()
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
        df = pd.read_csv(io.StringIO(text), comment="#", skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a readable CSV log ({exc})") from None
    header = [str(c).strip() for c in df.columns]
    df.columns = header
    notes = []
    cut = _truncated_last_line(path, text, header)
    if cut is not None:
        df = df.iloc[:-1]
        notes.append(cut)

    def column(quantity: str, required: bool) -> np.ndarray | None:
        name = getattr(cols, quantity)
        if name is None or name not in header:
            if required:
                raise ValueError(f"{path}: no {quantity} column {name!r} in header {header} "
                                 f"(set it with {option(quantity, 'column')})")
            return None
        values = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float, copy=True)
        if quantity == "laser":
            # No reading: an empty cell or NaN (read as NaN), an infinity, or the sensor's code.
            missing = df[name].isna().to_numpy() | np.isinf(values)
            if cols.laser_invalid is not None:
                missing |= values == cols.laser_invalid
            bad = np.flatnonzero(np.isnan(values) & ~missing)
            values[missing] = np.nan
        else:
            bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            # +2: one header line, and lines count from 1.
            raise ValueError(f"{path}:{bad[0] + 2}: expected a number in column {name!r}, got {df[name].iloc[bad[0]]!r}")
        return values * cols.scale(quantity)

    acc = column("acceleration", True)
    laser = column("laser", True)
    t, s, v = column("time", False), column("distance", False), column("speed", False)
    if sum(x is not None for x in (t, s, v)) < 2:
        raise ValueError(f"{path}: needs two of the time ({cols.time!r}), distance ({cols.distance!r}) "
                         f"and speed ({cols.speed!r}) columns; header is {header}")
    if acc.size < 3:
        raise ValueError(f"{path}: needs at least 3 samples, got {acc.size}")
    used = {f.name: getattr(cols, f.name) for f in fields(cols)}
    return SensorLog(acc, laser, t, s, v, name=path.stem, source=used, warnings=tuple(notes))


def measure_log(log: SensorLog, algorithm: MeasuringAlgorithm | None = None) -> Profile:
    """The measured profile (m, on the algorithm's 1 cm grid) of a log; see
    :func:`measure_log_valid`."""
    return measure_log_valid(log, algorithm)[0]


def measure_log_valid(log: SensorLog, algorithm: MeasuringAlgorithm | None = None) -> tuple[Profile, np.ndarray]:
    """The measured profile (m, on the algorithm's 1 cm grid) of a log, by
    the robust chain (:func:`rpms.measuring.algorithm.measure_valid`: drop-outs and
    spikes filled), and per log sample whether its laser reading was used.
    With distance and time both present, speed is not used. A log whose
    laser is more than :data:`MAX_LASER_INVALID_SHARE` invalid (without a
    reading, or spikes) is refused, naming the column."""
    alg = algorithm or MeasuringAlgorithm(cutoff_wavelength=IRI_CUTOFF_M)
    _check_invalid_share(log, log.laser_valid, "without a reading")
    sampling = {"distance": log.distance, "time": log.time}
    if log.distance is None or log.time is None:
        sampling["speed_mps"] = log.speed
    given = {k: v for k, v in sampling.items() if v is not None}
    profile, used = measure_valid(log.acceleration, log.laser, algorithm=alg, name=log.name, **given)
    _check_invalid_share(log, used, "without a reading or spikes")
    return profile, used


def _check_invalid_share(log: SensorLog, valid: np.ndarray, what: str) -> None:
    share = 1.0 - float(np.mean(valid))
    if share > MAX_LASER_INVALID_SHARE:
        column = log.source.get("laser", LogColumns().laser)
        raise ValueError(
            f"laser: {100 * share:.1f} % of the readings in column {column!r} are {what}, more than the "
            f"{100 * MAX_LASER_INVALID_SHARE:g} % the chain may fill; check the sensor and its out-of-range "
            f"code (--laser-invalid)"
        )


@dataclass(frozen=True)
class LaserFill:
    """What the robust chain filled in a log's laser: ``dropped`` samples
    had no reading, ``spikes`` were removed by the spike detector, of ``n``;
    ``largest_gap_m`` is the longest distance bridged by one straight line
    (between the valid readings either side of a run of filled samples, or
    from the record's end to the nearest valid one), at ``largest_gap_at_m``."""

    n: int
    dropped: int
    spikes: int
    largest_gap_m: float
    largest_gap_at_m: float

    @property
    def share(self) -> float:
        """Filled share of the samples."""
        return (self.dropped + self.spikes) / self.n

    def summary_line(self) -> str:
        text = (f"laser filled {self.dropped + self.spikes} of {self.n} samples ({100 * self.share:.2f} %): "
                f"{self.dropped} without a reading, {self.spikes} spikes")
        if self.dropped + self.spikes:
            text += f"; largest gap {self.largest_gap_m:.3f} m at {self.largest_gap_at_m:.2f} m"
        return text


def laser_fill(log: SensorLog, used: np.ndarray) -> LaserFill:
    """:class:`LaserFill` of a log measured with the validity ``used``
    (from :func:`measure_log_valid`)."""
    _, s, _, _ = _sampling(log)
    had = log.laser_valid
    filled = ~used
    gap, at = 0.0, 0.0
    if filled.any():
        # Runs of filled samples [start, stop): bridged from the valid sample before to the one after.
        edges = np.diff(np.concatenate(([0], filled.view(np.int8), [0])))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lo = s[np.maximum(starts - 1, 0)]
        hi = s[np.minimum(stops, log.n - 1)]
        k = int(np.argmax(hi - lo))
        gap, at = float(hi[k] - lo[k]), float(s[starts[k]])
    return LaserFill(log.n, int(np.count_nonzero(~had)), int(np.count_nonzero(had & filled)), gap, at)


def _range(name: str, value, unit: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected (low, high) in {unit}, got {value!r}") from None
    lo, hi = _validation.positive(name, lo), _validation.positive(name, hi)
    if not lo < hi:
        raise ValueError(f"{name}: low {lo:g} must be below high {hi:g} {unit}")
    return lo, hi


@dataclass(frozen=True)
class LogChecks:
    """The plausibility bounds :func:`check_log` holds a real log to; each
    bound's physics is given with its check there.

    ``specific_force_g``: range of the mean accelerometer reading, in g.
    ``speed_kmh``: range of the mean speed, km/h. ``laser_max_slope``
    (m/m) and ``body_max_speed`` (m/s): the fastest the road and the body
    can change the laser reading. ``laser_max_jump_share``: the share of
    sample steps allowed to exceed that before the log is refused.
    """

    specific_force_g: tuple[float, float] = (0.8, 1.2)
    speed_kmh: tuple[float, float] = (1.0, 200.0)
    laser_max_slope: float = 1.0
    body_max_speed: float = 0.5
    laser_max_jump_share: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "specific_force_g", _range("specific_force_g", self.specific_force_g, "g"))
        object.__setattr__(self, "speed_kmh", _range("speed_kmh", self.speed_kmh, "km/h"))
        object.__setattr__(self, "laser_max_slope", _validation.positive("laser_max_slope", self.laser_max_slope))
        object.__setattr__(self, "body_max_speed", _validation.non_negative("body_max_speed", self.body_max_speed))
        share = _validation.non_negative("laser_max_jump_share", self.laser_max_jump_share)
        if share >= 1.0:
            raise ValueError(f"laser_max_jump_share: must be below 1, got {share}")
        object.__setattr__(self, "laser_max_jump_share", share)


@dataclass(frozen=True)
class LogStats:
    """What :func:`check_log` measured of a log: the speed (km/h: min,
    mean and max of the per-sample speed, and what it came from), the mean
    accelerometer reading (m/s^2), the laser range (m), the laser jumps
    (distances, m) and the warnings."""

    speed_kmh: tuple[float, float, float]
    speed_source: str
    mean_acceleration: float
    laser_range: tuple[float, float]
    laser_jumps: np.ndarray
    warnings: tuple[str, ...]

    def summary_lines(self) -> list[str]:
        lo, mean, hi = self.speed_kmh
        return [
            f"speed        {lo:.2f} / {mean:.2f} / {hi:.2f} km/h (min / mean / max, {self.speed_source})",
            f"acceleration mean {self.mean_acceleration:.4f} m/s^2 = {self.mean_acceleration / G:.4f} g",
            f"laser        {self.laser_range[0] * 1e3:.2f} to {self.laser_range[1] * 1e3:.2f} mm",
            f"laser jumps  {self.laser_jumps.size}",
        ]


def _unit_hints(quantity: str, cols: LogColumns, fix, good, unit: str) -> list[str]:
    """The other units of a column under which the checked value
    ``fix(ratio of the unit's scale to the current one)`` is ``good``, as
    option hints with that value (``--time-unit ms (60 km/h)``)."""
    kind = COLUMNS[quantity][0]
    current = cols.scale(quantity)
    return [f"{option(quantity, 'unit')} {u} ({fix(f / current):.3g} {unit})" for u, f in units.UNITS[kind].items()
            if f != current and good(fix(f / current))]


def _sampling(log: SensorLog) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """``(time s, distance m, per-step speed m/s, source)`` as
    :func:`measure_log` samples the log: time and distance if both are
    there, else the missing one integrated from the speed."""
    if log.time is not None and log.distance is not None:
        t, s = log.time, log.distance
        return t, s, np.diff(s) / np.diff(t), "from time and distance"
    v = log.speed
    if log.time is None:
        t, s = _cumulative(1.0 / v, log.distance), log.distance
    else:
        t, s = log.time, _cumulative(v, log.time)
    return t, s, 0.5 * (v[1:] + v[:-1]), "from the speed column"


def _check_specific_force(log: SensorLog, cols: LogColumns, checks: LogChecks) -> float:
    """The mean accelerometer reading, m/s^2, refused outside
    ``checks.specific_force_g``.

    Over a run the body returns to its ride height, so its mean vertical
    acceleration is nil and a vertical accelerometer reads on average the
    specific force of gravity along its axis, g cos(grade): 0.94 g on the
    steepest public streets (about 35 %), more on any road in use. Add the
    bias of a +/-2 g part (up to 4 % of full scale, 0.08 g) and its scale
    error: 0.8 to 1.2 g holds every plausible run. A log in g reads ~0.1
    of that, one in mm/s^2 ~1000 times it, a sensor mounted upside down -1 g.
    """
    mean = float(np.mean(log.acceleration))
    lo, hi = checks.specific_force_g
    if lo <= mean / G <= hi:
        return mean
    hints = _unit_hints("acceleration", cols, lambda r: mean * r / G, lambda g: lo <= g <= hi, "g")
    advice = (f"The log looks to be in other units: pass {' or '.join(hints)}" if hints else
              f"Check the acceleration column {cols.acceleration!r}, its unit ({option('acceleration', 'unit')}) "
              "and the sensor's mounting (a negative mean: mounted upside down)")
    name = "acceleration_unit" if hints else "acceleration"
    raise ValueError(
        f"{name}: the mean accelerometer reading is {mean:.4g} m/s^2 ({mean / G:.4g} g), but a vertical "
        f"accelerometer on a road vehicle reads {lo:g} to {hi:g} g on average. {advice}"
    )


def _check_speed(log: SensorLog, cols: LogColumns, checks: LogChecks, t, s, v) -> tuple[float, float, float]:
    """The per-step speed's (min, mean, max), km/h; the mean refused outside
    ``checks.speed_kmh``, min or max outside it warned of by the caller.

    An inertial profiler needs speed for its accelerometer to see the road
    (below walking pace, 1 km/h, the long waves drown in its noise), and no
    road vehicle profiles above 200 km/h. A time logged in ms read as s
    makes a 60 km/h run crawl at 0.06 km/h; a distance in ft read as m
    makes it 3.3 times faster."""
    lo, hi = checks.speed_kmh
    kmh = units.UNITS["speed"]["km/h"]
    mean = float((s[-1] - s[0]) / (t[-1] - t[0])) / kmh
    stats = (float(np.min(v)) / kmh, mean, float(np.max(v)) / kmh)
    if lo <= mean <= hi:
        return stats
    good = lambda kmh: lo <= kmh <= hi  # noqa: E731
    if log.time is not None and log.distance is not None:
        # Time divides the speed, distance multiplies it.
        suspects = [("time", lambda r: mean / r), ("distance", lambda r: mean * r)]
    else:
        suspects = [("speed", lambda r: mean * r)]
    hints = {q: _unit_hints(q, cols, fix, good, "km/h") for q, fix in suspects}
    names = [q for q, _ in suspects]
    first = next((q for q in names if hints[q]), names[0])
    hints = [h for q in names for h in hints[q]]
    advice = (f"Its units look wrong: pass {' or '.join(hints)}" if hints else
              f"Check the {' and '.join(names)} columns and their units")
    raise ValueError(
        f"{first}_unit: the log implies a mean speed of {mean:.4g} km/h ({s[-1] - s[0]:.4g} m in "
        f"{t[-1] - t[0]:.4g} s), outside the {lo:g} to {hi:g} km/h a road profiler runs at. {advice}"
    )


def _laser_jumps(log: SensorLog, checks: LogChecks, t, s, used) -> tuple[np.ndarray, np.ndarray]:
    """``(k, j)``: indices of the laser readings that step from the reading
    at ``j``, the previous one the chain used (``used``), faster than road
    and body can move it. Readings the chain did not use (none, or a spike
    it removed) are not judged: what is left would be measured as a bump.

    The laser reads the body's height above the road. Between two samples
    the road under it rises at most ``laser_max_slope`` times the distance
    travelled (1 m/m: a 45 degree face, far steeper than road grades (about
    35 % at most) or the texture a laser spot sees) and the body moves at
    most ``body_max_speed`` times the time taken (0.5 m/s: a body bouncing
    50 mm at 1.5 Hz). A larger step is a fault the spike detector cannot
    remove, wider than half its window: digits lost over many lines, a
    kerb or a pothole edge."""
    kept = np.flatnonzero(used)
    bound = checks.laser_max_slope * np.abs(np.diff(s[kept])) + checks.body_max_speed * np.diff(t[kept])
    step = np.flatnonzero(np.abs(np.diff(log.laser[kept])) > bound)
    return kept[step + 1], kept[step]


def _jumps_text(log: SensorLog, s, jumps: tuple[np.ndarray, np.ndarray], steps_judged: int, checks: LogChecks) -> str:
    k, j = jumps
    shown = ", ".join(f"{s[i]:.2f}" for i in k[:8]) + (", ..." if k.size > 8 else "")
    size = np.abs(log.laser[k] - log.laser[j])
    return (f"{k.size} laser jump(s) ({100 * k.size / steps_judged:.3g} % of the steps) faster than the "
            f"road and the body can move the reading (road slope {checks.laser_max_slope:g} m/m: "
            f"laser_max_slope, --laser-max-slope; body {checks.body_max_speed:g} m/s) at {shown} m; the largest is "
            f"{size.max() * 1e3:.1f} mm. The spike detector kept them (wider than half its window): they are "
            "measured as bumps")


def check_log(log: SensorLog, checks: LogChecks | None = None, used=None) -> LogStats:
    """Plausibility checks of a real log (:class:`LogChecks` gives the
    bounds): the mean accelerometer reading against g
    (:func:`_check_specific_force`), the implied speed
    (:func:`_check_speed`) and laser jumps (:func:`_laser_jumps`) among the
    readings the chain used (``used``, per sample, from
    :func:`measure_log_valid`; by default those the log has).
    Refusals raise ValueError naming the unit (of the columns the log was
    read with) or the option to fix; what is only suspect is in
    :attr:`LogStats.warnings`."""
    cols = LogColumns(**log.source) if log.source else LogColumns()
    checks = checks or LogChecks()
    used = log.laser_valid if used is None else np.asarray(used, dtype=bool) & log.laser_valid
    mean_acc = _check_specific_force(log, cols, checks)
    t, s, v, source = _sampling(log)
    speed = _check_speed(log, cols, checks, t, s, v)
    notes = []
    lo, hi = checks.speed_kmh
    if speed[0] < lo or speed[2] > hi:
        notes.append(f"speed: the per-sample speed ({source}) runs from {speed[0]:.3g} to {speed[2]:.3g} km/h, "
                     f"leaving {lo:g} to {hi:g} km/h at places: a stop, a missed encoder pulse or a time glitch")
    jumps = _laser_jumps(log, checks, t, s, used)
    judged = max(int(np.count_nonzero(used)) - 1, 1)
    if jumps[0].size > checks.laser_max_jump_share * judged:
        raise ValueError(f"laser: {_jumps_text(log, s, jumps, judged, checks)}. That is more than the "
                         f"{checks.laser_max_jump_share:g} of the steps allowed (laser_max_jump_share, "
                         f"--laser-max-jump-share): check the "
                         f"laser column {cols.laser!r} and its unit ({option('laser', 'unit')})")
    if jumps[0].size:
        notes.append(f"laser: {_jumps_text(log, s, jumps, judged, checks)}")
    return LogStats(speed, source, mean_acc, (float(np.nanmin(log.laser)), float(np.nanmax(log.laser))),
                    _validation.frozen(s[jumps[0]].copy()), tuple(notes))


@dataclass(frozen=True)
class LogResult:
    """What :func:`process_log` found: the profile, its IRI and class, the
    files it wrote, the log's checks, every warning (the log's when read,
    then the checks'), and what the robust chain filled in the laser."""

    profile: Profile
    iri: object
    classification: object
    written: list[Path]
    stats: LogStats | None = None
    warnings: tuple[str, ...] = ()
    fill: LaserFill | None = None


def _default_warning(message: str) -> None:
    warnings.warn(message, LogWarning, stacklevel=3)


def process_log(
    path,
    out,
    *,
    columns: LogColumns | None = None,
    algorithm: MeasuringAlgorithm | None = None,
    checks: LogChecks | None = None,
    segment: float = 100.0,
    crg_width: float = 3.0,
    on_warning=None,
) -> LogResult:
    """Reads the log at ``path``, checks it (:func:`check_log`), measures
    it and writes into the folder ``out``: ``profile.erd``,
    ``profile.csv``, ``profile.crg`` (a straight road ``crg_width`` m
    wide), ``iri.csv`` (per ``segment`` m), ``summary.txt`` and plots
    ``profile.png``, ``iri.png``, ``iso8608.png``.

    Everything is computed before anything is written, and the files are
    written into a temporary folder that replaces ``out`` whole only when
    complete: a failing run leaves an earlier run's results as they were.
    ``out`` must be new or hold only such results. Each warning (also in
    ``summary.txt``) goes to ``on_warning(message)``, by default
    :func:`warnings.warn` with :class:`LogWarning`.
    """
    import matplotlib.pyplot as plt

    from rpms.roads import iso8608
    from rpms.io import crg, erd, table
    from rpms.io.profile_set import ProfileSet
    from rpms.metrics.roughness import iri
    from rpms.plotting import plot_iri, plot_road

    segment = _validation.positive("segment", segment)
    crg_width = _validation.positive("crg_width", crg_width)
    cols = columns or LogColumns()
    alg = algorithm or MeasuringAlgorithm(cutoff_wavelength=IRI_CUTOFF_M)
    warn = on_warning or _default_warning
    out = FOLDER.check(out)
    log = read_log(path, cols)
    for note in log.warnings:
        warn(note)  # now: a refusal below must not hide it
    profile, used = measure_log_valid(log, alg)
    fill = laser_fill(log, used)
    stats = check_log(log, checks, used)
    for note in stats.warnings:
        warn(note)
    notes = log.warnings + stats.warnings
    roughness = iri(profile, segment=segment, name=log.name)
    try:
        cls = iso8608.classify(profile)
    except ValueError as exc:  # too short for the ISO band: say so, carry on
        cls = None
        cls_note = f"not classified: {exc}"
    else:
        cls_note = (f"ISO 8608 class {cls.road_class}: Gd(n0) = {cls.gd_n0 * 1e6:.1f}e-6 m^3, "
                    f"waviness {cls.waviness:.2f}")
    profiles = ProfileSet.from_profiles(profile, names=["measured"])
    lines = [
        f"log          {Path(path)} ({log.n} samples)",
        *stats.summary_lines(),
        fill.summary_line(),
        f"profile      {profile.length:.2f} m at {profile.dx * 100:g} cm, high-pass cut-off "
        f"{alg.cutoff_wavelength:g} m, rms {np.std(profile.elevation) * 1e3:.2f} mm",
        f"IRI          {roughness.iri:.3f} m/km overall; per {segment:g} m: "
        + ", ".join(f"{v:.3f}" for v in roughness.segment_iri),
        cls_note,
        *(f"WARNING      {note}" for note in notes),
    ]
    writers = {
        "profile.erd": lambda p: erd.write_erd(p, profiles),
        "profile.csv": lambda p: table.write_csv(p, profiles),
        # One track is level across the road, so a coarse lateral step suffices.
        "profile.crg": lambda p: crg.write_crg(p, profiles, width=crg_width, dv=crg_width / 12,
                                               comment=f"rpms measure {Path(path).name}"),
        "iri.csv": lambda p: roughness.to_pandas().to_csv(p, index=False),
    }
    figures = {"profile.png": lambda: plot_road(profile.to_road()), "iri.png": lambda: plot_iri(roughness)}
    if cls is not None:
        figures["iso8608.png"] = cls.plot
    written = []
    with FOLDER.staged(out) as stage:
        for name, write in writers.items():
            write(stage / name)
            written.append(name)
        for name, draw in figures.items():
            fig = draw()
            try:
                fig.savefig(stage / name, dpi=110)
            finally:
                plt.close(fig)
            written.append(name)
        (stage / "summary.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
        written.append("summary.txt")
    return LogResult(profile, roughness, cls, [out / name for name in written], stats, notes, fill)
