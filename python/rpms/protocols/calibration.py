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

Corrections (``corrected = (reading - offset) * gain``, distance times
``distance_gain``) are applied after the sensor, after saturation and
quantisation, by every reading path. Estimates come with predicted
standard uncertainties (GUM type B for the tolerances: ``a / sqrt(3)``).

Defaults come from the Rust core (one home); the figures of R 57 itself
were not verified (the commonly quoted ones are used, see
``rust/core/src/calibration.rs`` and docs/model.md, "Calibration").
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

from rpms import _core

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
    devices."""

    laser: BlockCheck | None = None
    accelerometer: FlipCheck | None = None
    encoder: EncoderCheck | None = None
    bounce: BounceCheck | None = None

    def __post_init__(self):
        for name, cls in CHECKS.items():
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise TypeError(f"{name}: expected a {cls.__name__} or None, got {v!r}")
        if self.laser is not None:
            heights = self.laser.heights_m
            if isinstance(heights, (str, bytes)) or not hasattr(heights, "__iter__"):
                raise TypeError(f"laser.heights_m: expected a sequence of heights (m), got {heights!r}")
            object.__setattr__(self, "laser", dataclasses.replace(self.laser, heights_m=tuple(heights)))
        for name in CHECKS:
            check = getattr(self, name)
            for f in dataclasses.fields(check) if check is not None else ():
                _check_number(f"{name}.{f.name}", getattr(check, f.name))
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


def calibrate(sensors, calibration: Calibration, seed: int = 0, run: int = 0) -> CalibrationResult:
    """Calibrates run ``run``'s device of a study seeded ``seed``: the
    device drawn from ``sensors`` as the study engine draws it, its checks'
    noise from the run's calibration stream (as ``Study(calibration=...)``
    calibrates that run)."""
    from rpms import _validation
    from rpms.sensors.models import Sensors

    if not isinstance(sensors, Sensors):
        raise TypeError(f"sensors: expected a Sensors, got {sensors!r}")
    if not isinstance(calibration, Calibration):
        raise TypeError(f"calibration: expected a Calibration, got {calibration!r}")
    _validation.count("seed", seed)
    _validation.count("run", run)
    report, corrections, drawn = _core.calibrate(sensors._spec(), calibration.to_dict(), int(seed), int(run))
    return CalibrationResult(**report, corrections=Corrections(**corrections),
                             drawn=dict(zip(Sensors.drawn_terms(), drawn)))
