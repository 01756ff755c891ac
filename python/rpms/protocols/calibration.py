"""Calibration as operators do it: the checks of AASHTO R 57
(operating inertial profilers) and an accelerometer flip, run on one
simulated device, whose estimates become the corrections the device's
software applies to every reading.

- :class:`BlockCheck` (``[calibration.laser]``): the laser over a base plate
  at its standoff and over blocks of known heights (m), each read
  ``readings`` times; a least-squares line of the mean readings against the
  nominal distances gives the laser's scale and offset. A block's true
  height lies within +-``tolerance_m`` of nominal (rectangular).
- :class:`FlipCheck` (``[calibration.accelerometer]``): ``samples`` readings
  at rest at +1 g and as many at -1 g; their half difference over g is the
  scale, their mean the bias. At rest the paper's accelerometer carries its
  per-sample white noise ``noise_sd`` (0.1 % of full scale) in each sample.
- :class:`EncoderCheck` (``[calibration.encoder]``): a surveyed length
  ``distance_m`` (true length within +-``tolerance_m``) driven once; reported
  over known distance is the encoder's scale.
- :class:`BounceCheck` (``[calibration.bounce]``): the body bounced on the
  spot (amplitude m, frequency Hz) while recording at a simulated speed;
  the IRI of the result (m/km) must stay at most ``limit_m_per_km``. It sets
  no correction: a residual scale mismatch of the two sensors shows here.

The bounce and block checks also run alone on one simulated device, with
what they measured, from the noise streams calibration gives them:
:func:`bounce_test` (the measured profile, its IRI judged by the bounce
limit, and its deviation from flat in mm) and :func:`block_test` (the
laser's mean reading on the plate and on each block; the height change
read in mm).

Corrections (``corrected = (reading - offset) * gain``, distance times
``distance_gain``) are applied after the sensor, after saturation and
quantisation, by every reading path. Estimates come with predicted
standard uncertainties (GUM type B for the tolerances: ``a / sqrt(3)``).

Defaults come from the Rust core (one home); the figures of R 57 itself
were not verified (the commonly quoted ones are used, see
``rust/core/src/protocols/calibration.rs`` and docs/model.md, "Calibration").
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from rpms import _core
from rpms import _validation

#: The core's defaults of every check: the one home of these numbers.
_DEFAULTS: dict = _core.calibration_defaults()


def _default(section: str, name: str):
    value = _DEFAULTS[section][name]
    return tuple(value) if isinstance(value, list) else value


@dataclass(frozen=True)
class BlockCheck:
    """The laser block check (see the module docstring). Units: m."""

    heights_m: tuple[float, ...] = _default("laser", "heights_m")  #: 0 (base plate) and 0.25, 0.5, 1, 2 in
    tolerance_m: float = _default("laser", "tolerance_m")  #: +-0.001 in
    readings: int = _default("laser", "readings")  #: readings averaged per position


@dataclass(frozen=True)
class FlipCheck:
    """The accelerometer's +/-1 g flip."""

    samples: int = _default("accelerometer", "samples")  #: samples averaged per orientation


@dataclass(frozen=True)
class EncoderCheck:
    """The distance check over a surveyed length. Units: m."""

    distance_m: float = _default("encoder", "distance_m")  #: 528 ft
    tolerance_m: float = _default("encoder", "tolerance_m")


@dataclass(frozen=True)
class BounceCheck:
    """The bounce test: pass when the IRI of the bounce is at most the limit."""

    speed_kmh: float = _default("bounce", "speed_kmh")  #: simulated speed, km/h
    amplitude_m: float = _default("bounce", "amplitude_m")  #: bounce amplitude, m
    frequency_hz: float = _default("bounce", "frequency_hz")
    length_m: float = _default("bounce", "length_m")  #: simulated length recorded, m
    dx_m: float = _default("bounce", "dx_m")  #: its sample interval, m
    limit_m_per_km: float = _default("bounce", "limit_m_per_km")  #: 8 in/mi (not verified)


#: Section of the ``[calibration]`` table -> its check.
CHECKS: dict[str, type] = {"laser": BlockCheck, "accelerometer": FlipCheck, "encoder": EncoderCheck,
                           "bounce": BounceCheck}


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


@dataclass(frozen=True)
class Calibration:
    """The checks an operator runs on each device (None: that check is not
    run and its correction stays the identity). A study or certification
    without a calibration (``calibration=None``) measures uncalibrated
    devices.

    A calibration names at least one check: ``Calibration()`` (in a file, a
    ``[calibration]`` table without a check's sub-table) is refused rather
    than taken to change nothing; :meth:`operator` is every check at its
    default, and in a file an empty sub-table (``[calibration.laser]``)
    runs that check at its defaults. Errors name the file's key
    (``calibration.laser.tolerance_m: ...``); figures no operator's check
    could have are refused (see ``rust/core/src/protocols/calibration.rs``:
    a block tolerance above a tenth of the smallest step between the
    positions, a distance tolerance above 1 % of the length, a bounce above
    0.1 m or, once run on a device, beyond its laser's range, a bounce under
    two samples per cycle, a bounce record shorter than its IRI needs) and
    the bounce's speed is checked as every speed is
    (:func:`rpms._validation.speed_kmh`).
    """

    laser: BlockCheck | None = None
    accelerometer: FlipCheck | None = None
    encoder: EncoderCheck | None = None
    bounce: BounceCheck | None = None

    def __post_init__(self):
        for name, cls in CHECKS.items():
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise TypeError(f"calibration.{name}: expected a {cls.__name__} or None, got {v!r}")
        if all(getattr(self, name) is None for name in CHECKS):
            raise ValueError(f"calibration: no check named, so it would change nothing; name the checks to run "
                             f"({', '.join(CHECKS)}), e.g. Calibration.operator() for every check at its default "
                             "(in a file: a sub-table per check, [calibration.laser] and so on, empty for its "
                             "defaults), or leave the calibration out for uncalibrated devices")
        if self.laser is not None:
            heights = self.laser.heights_m
            if isinstance(heights, (str, bytes)) or not hasattr(heights, "__iter__"):
                raise TypeError(f"calibration.laser.heights_m: expected a sequence of heights (m), got {heights!r}")
            object.__setattr__(self, "laser", dataclasses.replace(self.laser, heights_m=tuple(heights)))
        for name in CHECKS:
            check = getattr(self, name)
            for f in dataclasses.fields(check) if check is not None else ():
                _check_number(f"calibration.{name}.{f.name}", getattr(check, f.name))
        if self.bounce is not None and self.bounce.speed_kmh > 0:  # the core refuses the rest by name
            _validation.speed_kmh("calibration.bounce.speed_kmh", self.bounce.speed_kmh)
        _core.validate_calibration(self.to_dict())

    @classmethod
    def operator(cls) -> Calibration:
        """Every check at its default: what an operator following R 57 and
        a flip calibration runs."""
        return cls(**{name: check() for name, check in CHECKS.items()})

    def to_dict(self) -> dict:
        """The ``[calibration]`` table: one sub-table per check run."""
        return {name: {f.name: _plain(getattr(check, f.name)) for f in dataclasses.fields(check)}
                for name in CHECKS if (check := getattr(self, name)) is not None}

    @classmethod
    def from_dict(cls, table: dict, prefix: str = "calibration.") -> Calibration:
        """The calibration of a ``[calibration]`` table; unknown sections and
        fields are refused by name."""
        if not isinstance(table, dict):
            raise TypeError(f"{prefix.rstrip('.')}: expected a table of checks ({', '.join(CHECKS)})")
        if not table:
            raise ValueError(f"{prefix.rstrip('.')}: names no check ([{prefix}laser], [{prefix}accelerometer], "
                             f"[{prefix}encoder] or [{prefix}bounce], each empty for its defaults), so it would "
                             "change nothing; name the checks to run, or leave the table out for uncalibrated devices")
        kw = {}
        for name, sub in table.items():
            if name not in CHECKS:
                raise ValueError(f"{prefix}{name}: not a check (checks: {', '.join(CHECKS)})")
            check = CHECKS[name]
            if not isinstance(sub, dict):
                raise TypeError(f"{prefix}{name}: expected a table of fields")
            names = [f.name for f in dataclasses.fields(check)]
            for k in sub:
                if k not in names:
                    raise ValueError(f"{prefix}{name}.{k}: not a field of {check.__name__} (fields: {', '.join(names)})")
            kw[name] = check(**sub)
        return cls(**kw)


def _check_number(name: str, v) -> None:
    values = v if isinstance(v, tuple) else (v,)
    for x in values:
        if isinstance(x, bool) or not isinstance(x, numbers.Real):
            raise TypeError(f"{name}: expected a number, got {x!r}")
        if not math.isfinite(x):
            raise ValueError(f"{name}: must be finite, got {x!r}")


@dataclass(frozen=True)
class Corrections:
    """What the device's software applies after the sensors:
    ``(reading - acc_offset) * acc_gain`` (m/s^2), ``(reading - laser_offset)
    * laser_gain`` (m), reported distance ``* distance_gain``."""

    acc_offset: float = 0.0
    acc_gain: float = 1.0
    laser_offset: float = 0.0
    laser_gain: float = 1.0
    distance_gain: float = 1.0


@dataclass(frozen=True)
class CalibrationResult:
    """One device calibrated (:func:`calibrate`): the checks' estimates with
    their predicted standard uncertainties (``*_sd``; scales are
    scale-factor errors, fractions; 0 for a check not run), the bounce
    test's IRI (m/km) and verdict, the corrections set, and the device's
    drawn terms."""

    laser_scale: float
    laser_scale_sd: float
    laser_offset: float  #: m
    laser_offset_sd: float
    acc_scale: float
    acc_scale_sd: float
    acc_bias: float  #: m/s^2
    acc_bias_sd: float
    encoder_scale: float
    encoder_scale_sd: float
    bounce_iri_m_per_km: float
    bounce_passed: bool
    corrections: Corrections
    drawn: dict[str, float] = field(repr=False)

    def _drawn(self, name: str) -> float:
        return self.drawn[name]

    @property
    def residual_acc_scale_error(self) -> float:
        """The accelerometer's scale error after correction, fraction."""
        return (1.0 + self._drawn("acc_scale_error")) * self.corrections.acc_gain - 1.0

    @property
    def residual_acc_bias(self) -> float:
        """The accelerometer's bias after correction, m/s^2."""
        return (self._drawn("acc_bias") - self.corrections.acc_offset) * self.corrections.acc_gain

    @property
    def residual_laser_scale_error(self) -> float:
        """The laser's scale error after correction, fraction."""
        return (1.0 + self._drawn("laser_scale_error")) * self.corrections.laser_gain - 1.0

    @property
    def residual_encoder_scale_error(self) -> float:
        """The encoder's scale error after correction, fraction."""
        return (1.0 + self._drawn("encoder_scale_error")) * self.corrections.distance_gain - 1.0


#: Memory of the bounce test's record per sample, bytes: what the device
#: sees (4 arrays), its readings, the raw and detrended profiles and the
#: IRI's buffers, and the arrays returned. Measured: 92 (2 x 10^7 samples).
BOUNCE_BYTES_PER_SAMPLE = 160


def bounce_record_bytes(check: BounceCheck | None) -> float:
    """Memory of ``check``'s record at its peak, bytes (0 without a check):
    its samples (``length_m / dx_m + 1``) times :data:`BOUNCE_BYTES_PER_SAMPLE`."""
    if check is None:
        return 0.0
    return (math.floor(check.length_m / check.dx_m) + 1) * BOUNCE_BYTES_PER_SAMPLE


def check_bounce_size(check: BounceCheck | None, name: str = "bounce.length_m", memory_limit=None) -> None:
    """Refuses a bounce record larger than ``memory_limit`` (default
    ``$RPMS_MEMORY_LIMIT`` or half the machine's memory) before it is
    built: ``ValueError`` naming ``name`` with the estimate and the limit."""
    _validation.check_memory(name, bounce_record_bytes(check), _validation.memory_limit_bytes(memory_limit))


def calibrate(sensors, calibration: Calibration, seed: int = 0, run: int = 0) -> CalibrationResult:
    """Calibrates run ``run``'s device of a study seeded ``seed``: the
    device drawn from ``sensors`` as the study engine draws it, its checks'
    noise from the run's calibration stream (as ``Study(calibration=...)``
    calibrates that run). Ctrl-C stops it (``KeyboardInterrupt``)."""
    from rpms.sensors.models import Sensors

    if not isinstance(sensors, Sensors):
        raise TypeError(f"sensors: expected a Sensors, got {sensors!r}")
    if not isinstance(calibration, Calibration):
        raise TypeError(f"calibration: expected a Calibration, got {calibration!r}")
    _validation.count("seed", seed)
    _validation.count("run", run)
    check_bounce_size(calibration.bounce, "calibration.bounce.length_m")
    report, corrections, drawn = _core.calibrate(sensors._spec(), calibration.to_dict(), int(seed), int(run))
    return CalibrationResult(**report, corrections=Corrections(**corrections),
                             drawn=dict(zip(Sensors.drawn_terms(), drawn)))


# ------------------------------------------------ the tests as diagnostics
def _device(sensors, seed, run):
    from rpms.measuring.system import check_seed
    from rpms.sensors.models import Sensors

    check_seed(seed, run)
    sensors = Sensors.perfect() if sensors is None else sensors
    if not isinstance(sensors, Sensors):
        raise TypeError(f"sensors: expected a Sensors or None, got {sensors!r}")
    return sensors


def _section(name: str, cls: type, check):
    """The check (its default for None) and its ``[calibration]`` section,
    validated as a calibration validates it (errors name the field)."""
    check = cls() if check is None else check
    if not isinstance(check, cls):
        raise TypeError(f"check: expected a {cls.__name__} or None, got {check!r}")
    return check, Calibration(**{name: check}).to_dict()[name]


@dataclass(frozen=True, eq=False)
class BounceResult:
    """What :func:`bounce_test` measured."""

    profile: object  #: the measured profile, detrended (:class:`rpms.Profile`), m; it should be flat
    max_abs_mm: float  #: largest deviation from flat, mm
    rms_mm: float  #: RMS deviation from flat, mm
    body_motion_mm: float  #: peak-to-peak motion of the sensor point, mm
    iri_m_per_km: float  #: IRI of the measured profile, m/km
    limit_m_per_km: float  #: the bounce test's pass limit on the IRI, m/km
    draws: dict[str, float]  #: the device's drawn terms

    def passed(self, tolerance_mm: float | None = None) -> bool:
        """The bounce test's verdict.

        Parameters
        ----------
        tolerance_mm : float, optional
            Judge the flatness instead: pass when the largest deviation from
            flat is at most this many mm.

        Returns
        -------
        bool
            By default the IRI at most :attr:`limit_m_per_km`, as
            :class:`BounceCheck` judges it in a calibration.
        """
        if tolerance_mm is not None:
            return self.max_abs_mm <= _validation.non_negative("tolerance_mm", tolerance_mm)
        return self.iri_m_per_km <= self.limit_m_per_km


def bounce_test(sensors=None, check: BounceCheck | None = None, *, seed: int = 0, run: int = 0) -> BounceResult:
    """The bounce test of one simulated device, outside a calibration.

    The body is bounced on the spot, ``z(t) = a (1 - cos 2 pi f t)``, while
    the device records at a simulated speed; the raw profile (double
    integral of the acceleration less g, less the laser), detrended by a
    quadratic in time, should be flat. It is :class:`BounceCheck` as
    :func:`calibrate` runs it, with the same noise: for the same ``seed`` and
    ``run``, the IRI is ``calibrate(sensors, Calibration(bounce=check), seed,
    run).bounce_iri_m_per_km`` bit for bit.

    Parameters
    ----------
    sensors : Sensors, optional
        The device's specification, drawn once as run ``run`` of a study
        seeded ``seed`` draws it, read with identity corrections; default
        :meth:`rpms.Sensors.perfect`.
    check : BounceCheck, optional
        Speed (km/h), amplitude ``a`` (m), frequency ``f`` (Hz), length and
        sample interval (m) and the IRI limit (m/km); default
        :class:`BounceCheck`'s (80 km/h, 10 mm at 1.5 Hz over 528 ft, 8
        in/mi).
    seed, run : int
        The device's draw and the test's noise stream, non-negative.

    Returns
    -------
    BounceResult
        The measured profile (m) and its deviation from flat (mm), the
        sensor point's peak-to-peak motion (mm), the IRI (m/km) and its
        limit; whatever the profile shows is error. A perfect device reads
        flat (IRI near 0); a scale mismatch of the two sensors leaves a
        sinusoid of amplitude ``|e_acc - e_laser| a`` and wavelength ``v / f``.

    References
    ----------
    AASHTO R 57, Operating inertial profiling systems (the bounce test and
    its limit as commonly quoted; the standard's text was not verified).
    """
    from rpms.measuring.algorithm import Profile
    from rpms.sensors.models import Sensors

    sensors = _device(sensors, seed, run)
    check, table = _section("bounce", BounceCheck, check)
    check_bounce_size(check, "check.length_m")
    record, drawn = _core.calibration_check(sensors._spec(), "bounce", table, int(seed), int(run))
    z = record["elevation"]
    return BounceResult(
        profile=Profile(record["distance"], z, name="bounce test"),
        max_abs_mm=1e3 * float(np.max(np.abs(z))),
        rms_mm=1e3 * float(np.sqrt(np.mean(z**2))),
        body_motion_mm=1e3 * record["body_motion_m"],
        iri_m_per_km=record["iri_m_per_km"],
        limit_m_per_km=check.limit_m_per_km,
        draws=dict(zip(Sensors.drawn_terms(), drawn)),
    )


def block_test(sensors=None, check: BlockCheck | None = None, *, seed: int = 0, run: int = 0):
    """The block test of one simulated device's laser, outside a
    calibration: the laser over the base plate and over each block, its
    readings as :class:`BlockCheck` takes them in :func:`calibrate` (the
    same draws for the same ``seed`` and ``run``).

    Parameters
    ----------
    sensors : Sensors, optional
        The device's specification, drawn once as run ``run`` of a study
        seeded ``seed`` draws it; default :meth:`rpms.Sensors.perfect`.
    check : BlockCheck, optional
        The positions (m, the first the base plate), the blocks' tolerance
        (m) and the readings per position; default :class:`BlockCheck`'s
        (0.25, 0.5, 1 and 2 in on the plate, +-0.001 in, 100 readings).
    seed, run : int
        The device's draw and the test's noise stream, non-negative.

    Returns
    -------
    pandas.DataFrame
        One row per block: its nominal height above the plate
        ``block_mm``, the change of the mean reading from the plate's
        ``measured_mm`` and its ``error_mm`` (which holds the block's
        height error, within the tolerance), the readings' standard
        deviation ``reading_sd_mm`` (mm; NaN for a single reading), and the
        device's drawn ``laser_scale_error``. A laser of scale error ``e``
        reads a block of height ``h`` as ``(1 + e) h``.

    References
    ----------
    AASHTO R 57, Operating inertial profiling systems (the block check as
    commonly quoted; the standard's text was not verified).
    """
    import pandas as pd

    from rpms.sensors.models import Sensors

    sensors = _device(sensors, seed, run)
    check, table = _section("laser", BlockCheck, check)
    readings, drawn = _core.calibration_check(sensors._spec(), "laser", table, int(seed), int(run))
    heights = np.asarray(check.heights_m, dtype=float)
    mean = readings["mean_m"]
    # The laser reads distance: a block brings the surface closer.
    block = heights[1:] - heights[0]
    change = mean[0] - mean[1:]
    return pd.DataFrame({
        "block_mm": block * 1e3,
        "measured_mm": change * 1e3,
        "error_mm": (change - block) * 1e3,
        "reading_sd_mm": readings["sd_m"][1:] * 1e3,
        "laser_scale_error": drawn[Sensors.drawn_terms().index("laser_scale_error")],
    })
