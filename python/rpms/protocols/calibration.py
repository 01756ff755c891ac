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

The same two tests run as diagnostics of one simulated device, outside a
calibration, with what they measured: :func:`bounce_test` (a vehicle
model's body bounced by a force over a flat road; the measured profile, its
IRI judged by the bounce limit, and its deviation from flat in mm) and
:func:`block_test` (the laser read on the base and on each block; the
height change read in mm).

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

import numpy as np

from rpms import _core
from rpms import _validation
from rpms.units import G, KMH_PER_MPS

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


# ------------------------------------------------ the tests as diagnostics
@dataclass(frozen=True, eq=False)
class BounceResult:
    """What :func:`bounce_test` measured."""

    profile: object  #: the measured profile (:class:`rpms.Profile`), m; it should be flat
    max_abs_mm: float  #: largest deviation from flat, mm
    rms_mm: float  #: RMS deviation from flat, mm
    body_motion_mm: float  #: peak-to-peak motion of the sensor point, mm
    #: IRI of the measured profile, m/km (None for a record too short for the index)
    iri_m_per_km: float | None
    limit_m_per_km: float  #: the bounce test's pass limit on the IRI, m/km
    draws: dict[str, float]

    def passed(self, tolerance_mm: float | None = None) -> bool:
        """The bounce test's verdict: the IRI at most :attr:`limit_m_per_km`
        (as :class:`BounceCheck` judges it) or, with ``tolerance_mm``, the
        largest deviation from flat at most that many mm."""
        if tolerance_mm is not None:
            return self.max_abs_mm <= _validation.non_negative("tolerance_mm", tolerance_mm)
        if self.iri_m_per_km is None:
            raise ValueError("tolerance_mm: the record is too short for an IRI; judge it by its deviation in mm")
        return self.iri_m_per_km <= self.limit_m_per_km


def bounce_test(
    vehicle=None,
    sensors=None,
    algorithm=None,
    *,
    force_n: float = 300.0,
    frequency_hz: float = 1.0,
    cycles: int = 5,
    speed_kmh: float = 10.0,
    length: float = 25.0,
    limit_m_per_km: float = BounceCheck.limit_m_per_km,
    seed: int = 0,
    run: int = 0,
) -> BounceResult:
    """The bounce test on a vehicle model: the body bounced while the car
    stands, or rolls, on a flat road, and the profile it measures.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default :meth:`rpms.HalfCar.paper`.
    sensors : Sensors, optional
        Default :meth:`rpms.Sensors.perfect`; drawn once (``seed``, ``run``).
    algorithm : MeasuringAlgorithm, optional
    force_n : float
        Amplitude of the vertical force ``force_n sin(2 pi f t)`` at the
        sensors, N, applied for ``cycles`` periods, after which the body rings out.
    frequency_hz : float
        ``f``, Hz.
    cycles : int
    speed_kmh : float
        The encoder's speed, km/h (for a linear model on a flat road standing
        and rolling are one motion).
    length : float
        Length of the measured profile, m.
    limit_m_per_km : float
        Pass limit on the profile's IRI, m/km; by default
        :class:`BounceCheck`'s (8 in/mi).

    Returns
    -------
    BounceResult
        The measured profile and its deviation from flat; whatever it shows
        is error.

    Even perfect sensors do not read exactly flat on a half car: the
    accelerometer tilts with the body and reads ``(z'' + g) cos(theta)``,
    and removing a constant ``g`` leaves ``g (1 - cos theta)``. With the
    default 300 N (about 43 mm of peak-to-peak motion at the sensor) that
    leaves 0.065 mm at 10 km/h; the error grows with the square of the
    bounce and as the encoder speed falls (0.35 mm at 5 km/h). A quarter car
    (no pitch) reads flat within 0.001 mm.

    References
    ----------
    AASHTO R 57, Operating inertial profiling systems (the bounce test and
    its limit as commonly quoted; the standard's text was not verified).
    """
    from rpms.measuring.algorithm import MeasuringAlgorithm, Profile
    from rpms.measuring.system import Readings, check_seed, sensor_offset
    from rpms.metrics.roughness import BASE_LENGTH, INIT_LENGTH, iri
    from rpms.sensors.models import Sensors
    from rpms.vehicles.models import HalfCar

    check_seed(seed, run)
    vehicle = vehicle or HalfCar.paper()
    sensors = sensors or Sensors.perfect()
    algorithm = algorithm or MeasuringAlgorithm()
    f0 = _validation.finite("force_n", force_n)
    freq = _validation.positive("frequency_hz", frequency_hz)
    v = _validation.positive("speed_kmh", speed_kmh) / KMH_PER_MPS
    limit = _validation.non_negative("limit_m_per_km", limit_m_per_km)
    n = int(np.floor(_validation.positive("length", length) / algorithm.dx + 1e-9)) + 1
    dt = algorithm.dx / v
    t = np.arange(n) * dt
    force = np.where(t < cycles / freq, f0 * np.sin(2 * np.pi * freq * t), 0.0)
    offset = sensor_offset(vehicle, sensors)
    out = _core.body_force_response(vehicle._core_model, force, dt, offset)
    flat = np.zeros(n)
    f, h, _, _ = _core.sensor_truth_of(vehicle._core_model, out["states"], out["accelerations"], offset, flat,
                                       sensors.laser.standoff, G)
    raw, drawn = _core.read_sensors((f, h, t, t * v), sensors._spec(), seed, run)
    r = Readings(**raw)
    d, z = _core.chain_measure(algorithm._chain, r.acceleration, r.laser, r.time, r.distance)
    body = h - sensors.laser.standoff
    profile = Profile(d, z, name="bounce test")
    return BounceResult(
        profile=profile,
        max_abs_mm=1e3 * float(np.max(np.abs(z))),
        rms_mm=1e3 * float(np.sqrt(np.mean(z**2))),
        body_motion_mm=1e3 * float(body.max() - body.min()),
        iri_m_per_km=iri(profile).iri if profile.length > INIT_LENGTH + BASE_LENGTH else None,
        limit_m_per_km=limit,
        draws=dict(zip(Sensors.drawn_terms(), drawn)),
    )


def block_test(sensors=None, check: BlockCheck | None = None, *, heights_m=None, samples: int | None = None,
               seed: int = 0, run: int = 0):
    """The block test on a bench: the laser read on its base and raised by
    each block, one unit drawn once (``seed``, ``run``) for the whole test.

    Parameters
    ----------
    sensors : Sensors, optional
        Default :meth:`rpms.Sensors.perfect`.
    check : BlockCheck, optional
        The blocks and readings; by default :class:`BlockCheck`'s (0.25, 0.5,
        1 and 2 in, 100 readings each).
    heights_m : sequence of float, optional
        Block heights above the base, m, instead of the check's.
    samples : int, optional
        Readings per position, at least 2, instead of the check's.

    Returns
    -------
    pandas.DataFrame
        One row per block: ``block_mm``, the change of the mean reading
        from the base ``measured_mm`` and its ``error_mm``, the readings'
        standard deviation ``reading_sd_mm`` (mm), and the unit's drawn
        ``laser_scale_error``.
    """
    import pandas as pd

    from rpms.measuring.system import check_seed
    from rpms.sensors.models import Sensors

    check_seed(seed, run)
    sensors = sensors or Sensors.perfect()
    check = check or BlockCheck()
    if not isinstance(check, BlockCheck):
        raise TypeError(f"check: expected a BlockCheck or None, got {check!r}")
    base_plate = check.heights_m[0]
    heights = _validation.vector("heights_m", [h - base_plate for h in check.heights_m[1:]]
                                 if heights_m is None else heights_m)
    samples = check.readings if samples is None else samples
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise ValueError(f"samples: must be an integer of at least 2, got {samples!r}")
    base = sensors.laser.standoff
    levels = np.concatenate([[0.0], heights])
    truth_h = np.repeat(base + levels, samples)
    k = truth_h.size
    t = np.arange(k) * 1e-3
    raw, drawn = _core.read_sensors((np.full(k, G), truth_h, t, t), sensors._spec(), seed, run)
    reading = raw["laser"].reshape(levels.size, samples)
    mean = reading.mean(axis=1)
    change = mean[1:] - mean[0]
    return pd.DataFrame({
        "block_mm": heights * 1e3,
        "measured_mm": change * 1e3,
        "error_mm": (change - heights) * 1e3,
        "reading_sd_mm": reading[1:].std(axis=1, ddof=1) * 1e3,
        "laser_scale_error": drawn[Sensors.drawn_terms().index("laser_scale_error")],
    })

