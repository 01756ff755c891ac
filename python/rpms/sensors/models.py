"""Sensor models of the measuring system, with every error term explicit.

Each error term is a number (fixed) or a distribution drawn once per run:
``Uniform(low, high)`` or ``Normal(mean, sd, low=-inf, high=inf)``
(truncated). Draws come from the run's own generator (study seed, run
index), so a run's sensors never depend on the others.

Default interpretation of the seed paper's Table 2 (``docs/model.md`` section 6.7),
used by :meth:`Sensors.paper`: the percentages are limits within which a
given unit's error lies, drawn uniformly per run;

- accelerometer (Silicon Designs 2220 class, +/-2 g): scale-factor error
  2 % of the reading; bias 4 % of full scale = 0.785 m/s^2; random error
  0.1 % of full scale = 0.0196 m/s^2, white noise per 1 cm sample;
- laser height sensor: scale-factor error 3 % of the reading.

:meth:`Sensors.paper_limits` holds every error at its limit instead.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from dataclasses import dataclass

import numpy as np

from rpms import _validation
from rpms._validation import PlausibilityWarning
from rpms import _core
from rpms.units import G


#: The core's table of sensor terms, in draw order: one dict per term with
#: ``name`` (as in study tables), ``group`` and ``field`` (where it lives on
#: :class:`Sensors`), ``element`` (of a pair field), ``unit``, ``toml_key``,
#: ``default``, ``optional`` (None allowed, meaning 0), ``drawn``, ``limit``,
#: ``plausible`` (``low``, ``high``, ``beyond``: ``"refuse"`` or ``"warn"``,
#: ``reason`` and the range in words, ``text``) and ``doc``.
TERMS: tuple[dict, ...] = tuple(_core.sensor_terms())
_BY_NAME = {t["name"]: t for t in TERMS}


def user_name(info: dict) -> str:
    """The term ``info`` (a row of :data:`TERMS`) as the API spells it:
    ``accelerometer.bias``, ``laser.range[0]``."""
    element = "" if info["element"] is None else f"[{info['element']}]"
    return f"{info['group']}.{info['field']}{element}"


_CORE_NAME = re.compile(r"\b(" + "|".join(map(re.escape, _BY_NAME)) + r")\b")


def _as_set(message: str) -> str:
    """A core message with each term's core name (``acc_bias``) replaced by
    its name on the sensor dataclasses (``accelerometer.bias``)."""
    return _CORE_NAME.sub(lambda m: user_name(_BY_NAME[m.group(1)]), message)


@dataclass(frozen=True)
class Uniform:
    """Uniform on ``[low, high]``."""

    low: float
    high: float

    def __post_init__(self):
        lo, hi = _validation.finite("low", self.low), _validation.finite("high", self.high)
        if lo > hi:
            raise ValueError(f"high: must not be below low ({hi} < {lo})")

    def _core(self):
        return ("uniform", float(self.low), float(self.high))


@dataclass(frozen=True)
class Normal:
    """Normal with ``mean`` and standard deviation ``sd``, truncated to
    ``[low, high]``."""

    mean: float
    sd: float
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self):
        _validation.finite("mean", self.mean)
        _validation.non_negative("sd", self.sd)
        if not self.low <= self.mean <= self.high:
            raise ValueError(f"low: limits [{self.low}, {self.high}] must bracket the mean {self.mean}")

    def _core(self):
        return ("normal", float(self.mean), float(self.sd), float(self.low), float(self.high))


Term = float | Uniform | Normal


def _core_value(info: dict, value):
    """A term's value as the core's SensorSpec takes it."""
    name = info["name"]
    if value is None and info["optional"]:
        return 0.0
    if isinstance(value, (Uniform, Normal)):
        if not info["drawn"]:
            raise TypeError(f"{name}: a setting of the sensor is one number, got {type(value).__name__}")
        return value._core()
    if info["optional"]:
        # None spells the core's 0 (off), so a value given must be positive.
        return _validation.positive(name, value)
    return _validation.finite(name, value)


@dataclass(frozen=True)
class Accelerometer:
    """Vertical accelerometer on the body; reads specific force along the
    body's vertical axis (gravity, and its projection when the body pitches,
    included). Units: m/s^2 unless a name says otherwise."""

    scale_error: Term = 0.0  #: fraction of the reading
    bias: Term = 0.0  #: constant offset, m/s^2
    noise_sd: Term = 0.0  #: white noise per sample, m/s^2
    full_scale: float = 2 * G  #: saturation, +/- m/s^2 (a +/-2 g part)
    resolution: float = 0.0  #: quantisation step, m/s^2 (0: none)
    bandwidth_hz: float | None = None  #: first-order low-pass corner, Hz (None: unlimited)
    # Datasheet terms (IEEE Std 1293-2018 noise model; see docs/model.md).
    noise_density: Term = 0.0  #: white-noise density, m/s^2/sqrt(Hz) (1 ug/sqrt(Hz) = 9.80665e-6)
    bias_instability: Term = 0.0  #: flicker floor of the Allan deviation, m/s^2
    rate_random_walk: Term = 0.0  #: bias random walk K (Allan deviation K sqrt(tau/3)), m/s^2/sqrt(s)
    bias_drift_rate: Term = 0.0  #: bias ramp over the run (temperature drift), m/s^3
    nonlinearity: Term = 0.0  #: quadratic coefficient k2 (the reading adds k2 f^2), s^2/m
    pitch_misalignment: Term = 0.0  #: tilt of the sensitive axis forwards, rad
    roll_misalignment: Term = 0.0  #: tilt of the sensitive axis to the left, rad
    cross_axis: Term = 0.0  #: sensitivity to the specific force along travel, fraction
    sample_rate_hz: float | None = None  #: sample rate, Hz (None: one sample per interval, encoder-triggered)
    antialias_order: int = 2  #: order of the Butterworth anti-alias low-pass, 1 to 8 (a count)
    antialias_hz: float | None = None  #: anti-alias corner, Hz (None: no anti-alias filter)
    adc_bits: int | None = None  #: ADC bits over +/- full scale (a count; None: no ADC step)

    @classmethod
    def paper(cls, *, full_scale_g: float = 2.0) -> Accelerometer:
        """Table 2 of the seed as limits drawn uniformly: scale 2 % of the
        reading, bias 4 % and noise 0.1 % of the full-scale range."""
        fs = full_scale_g * G
        return cls(scale_error=Uniform(-0.02, 0.02), bias=Uniform(-0.04 * fs, 0.04 * fs),
                   noise_sd=0.001 * fs, full_scale=fs)


@dataclass(frozen=True)
class LaserSensor:
    """Laser height sensor: distance (m) from its mount on the body to the
    road under it."""

    standoff: float = 0.30  #: distance to the road at static equilibrium, m
    scale_error: Term = 0.0  #: fraction of the reading
    noise_sd: Term = 0.0  #: white noise per sample, m
    resolution: float = 0.0  #: quantisation step, m (0: none)
    range: tuple[float, float] = (0.10, 0.50)  #: measuring range, m
    sample_rate_hz: float | None = None  #: sample rate, Hz (None: the accelerometer's)
    spot_m: float = 0.0  #: length of the uniform spot along travel, m (0: a point)
    line_length_m: float = 0.0  #: length of a line laser's footprint across travel, m (0: a spot)
    loss_depth_m: float = 0.0  #: depth below the mean surface where a return is lost, m (0: never)
    dropout_probability: Term = 0.0  #: share of samples lost to drop-outs, fraction
    dropout_length_m: Term = 0.0  #: mean drop-out burst length, m (0: single samples)
    spike_rate_per_m: Term = 0.0  #: spikes at cracks and joints, 1/m
    spike_depth_m: Term = 0.0  #: spike depth, m (positive: the reading grows)
    spike_width_m: Term = 0.0  #: spike width along travel, m
    latency_s: Term = 0.0  #: delay of the laser reading behind the accelerometer's, s

    @classmethod
    def paper(cls) -> LaserSensor:
        """Table 2 of the seed: scale-factor error 3 % (drawn uniformly)."""
        return cls(scale_error=Uniform(-0.03, 0.03))


@dataclass(frozen=True)
class DistanceEncoder:
    """Triggers a sample every ``dx`` of reported distance; reported distance
    is the true one times ``1 + scale_error``."""

    scale_error: Term = 0.0  #: fraction of the true distance
    pulses_per_rev: int | None = None  #: pulses per wheel revolution (a count; None: continuous distance)
    tyre_radius_m: float = 0.30  #: rolling radius of the encoder wheel at rest, m
    radius_growth: Term = 0.0  #: rolling radius r0 (1 + k v^2): k, s^2/m^2
    slip: Term = 0.0  #: longitudinal slip per unit longitudinal acceleration, s^2/m
    jitter_s: Term = 0.0  #: sample-clock jitter (both channels), standard deviation, s


@dataclass(frozen=True)
class Gyro:
    """A pitch-rate gyro on the body (optional): reading = pitch rate +
    ``bias`` (rad/s) + white noise of ``noise_sd`` (rad/s per sample). The
    chain corrects the accelerometer for pitch with it at varying speed
    (:func:`rpms.measuring.algorithm.pitch_corrected`); the smoother fuses
    it as a measurement of the body's pitch (``docs/model.md`` 7.2)."""

    bias: float = 0.0
    noise_sd: float = 0.0

    def __post_init__(self):
        _validation.finite("gyro.bias", self.bias)
        _validation.non_negative("gyro.noise_sd", self.noise_sd)


@dataclass(frozen=True)
class Sensors:
    """The sensor set of a measuring system. ``position`` is the sensors'
    distance ahead of the body's CG, m (None: above the front axle).

    A term outside the values real sensors take (``plausible`` in
    :data:`TERMS`) is refused, or warned about with
    :class:`PlausibilityWarning` where an unusual real device could sit
    there; either names it as set here (``accelerometer.bias``)."""

    accelerometer: Accelerometer = Accelerometer()
    laser: LaserSensor = LaserSensor()
    encoder: DistanceEncoder = DistanceEncoder()
    position: float | None = None
    #: Optional pitch-rate gyro for pitch correction (None: none fitted).
    gyro: Gyro | None = None
    #: A full car's two measuring points, (left, right) lateral positions
    #: from the CG, m, left positive (None: over the front wheel tracks).
    lateral: tuple[float, float] | None = None

    def __post_init__(self):
        for name, cls in (("accelerometer", Accelerometer), ("laser", LaserSensor), ("encoder", DistanceEncoder)):
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise TypeError(f"{name}: expected an rpms.{cls.__name__}, got {type(value).__name__}")
        if self.gyro is not None and not isinstance(self.gyro, Gyro):
            raise TypeError(f"gyro: expected an rpms.Gyro or None, got {type(self.gyro).__name__}")
        spec = self._spec()  # validates, naming the term
        for name, why in spec.warnings():
            warnings.warn(f"{user_name(_BY_NAME[name])}: {why}", PlausibilityWarning, stacklevel=3)
        if self.lateral is not None:
            pair = self.lateral
            if (not isinstance(pair, (tuple, list)) or len(pair) != 2
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pair)):
                raise ValueError(f"lateral: expected (left, right) positions in m, got {pair!r}")
            if not pair[0] > pair[1]:
                raise ValueError(f"lateral: the left point must lie left of the right one, got {pair!r}")

    @classmethod
    def perfect(cls) -> Sensors:
        return cls()

    @classmethod
    def paper(cls) -> Sensors:
        """The seed paper's sensor errors (Table 2), drawn per run."""
        return cls(accelerometer=Accelerometer.paper(), laser=LaserSensor.paper())

    @classmethod
    def paper_limits(cls) -> Sensors:
        """The seed's errors all held at their (positive) limits."""
        fs = 2 * G
        return cls(accelerometer=Accelerometer(scale_error=0.02, bias=0.04 * fs, noise_sd=0.001 * fs),
                   laser=LaserSensor(scale_error=0.03))

    def replace(self, **changes) -> Sensors:
        return dataclasses.replace(self, **changes)

    def limit(self, name: str) -> float:
        """The drawn term ``name`` at its limit: the end of a Uniform or
        truncated Normal farther from 0 (a Normal without limits: mean +- 2 sd,
        away from 0), or its fixed value."""
        value = self.term(name)
        if isinstance(value, Uniform):
            return value.high if abs(value.high) >= abs(value.low) else value.low
        if isinstance(value, Normal):
            sign = 1.0 if value.mean >= 0 else -1.0
            return float(np.clip(value.mean + sign * 2 * value.sd, value.low, value.high))
        return float(value)

    def only(self, *names: str) -> Sensors:
        """These sensors with the drawn terms ``names`` at their
        :meth:`limit` and every other drawn term off (0); settings (rates,
        ranges, spot, filters) kept."""
        groups = {g: dataclasses.asdict(getattr(self, g)) for g in ("accelerometer", "laser", "encoder")}
        for t in TERMS:
            if t["drawn"]:
                groups[t["group"]][t["field"]] = self.limit(t["name"]) if t["name"] in names else 0.0
        with warnings.catch_warnings():
            # These sensors warned when they were made; a term at its limit
            # says nothing new.
            warnings.simplefilter("ignore", PlausibilityWarning)
            return dataclasses.replace(self, accelerometer=Accelerometer(**groups["accelerometer"]),
                                       laser=LaserSensor(**groups["laser"]), encoder=DistanceEncoder(**groups["encoder"]))

    def error_terms(self) -> tuple[str, ...]:
        """The drawn terms these sensors have (not 0 at their limit), in draw order."""
        return tuple(n for n in self.drawn_terms() if self.limit(n) != 0.0)

    def budget(self) -> dict[str, Sensors]:
        """An error budget's sensor sets: each of :meth:`error_terms` alone at
        its limit (labelled ``"name = value unit"``), ``"all at limits"``, and
        ``"no error terms"`` (the settings alone: what the chain and the
        sensors' rates, filters and ranges cost by themselves)."""
        out = {}
        for n in self.error_terms():
            unit = _BY_NAME[n]["unit"]
            out[f"{n} = {self.limit(n):.3g}" + ("" if unit == "1" else f" {unit}")] = self.only(n)
        out["all at limits"] = self.only(*self.error_terms())
        out["no error terms"] = self.only()
        return out

    def term(self, name: str):
        """The value of the sensor term ``name`` (see :data:`TERMS`): a
        number, a :class:`Uniform` or :class:`Normal`, or None for an
        optional setting left off."""
        info = _BY_NAME.get(name)
        if info is None:
            raise ValueError(f"name: {name!r} is not a sensor term (terms: {', '.join(_BY_NAME)})")
        value = getattr(getattr(self, info["group"]), info["field"])
        if info["element"] is None:
            return value
        if not isinstance(value, (tuple, list)) or len(value) != 2:
            raise ValueError(f"{info['group']}.{info['field']}: expected a pair, got {value!r}")
        return value[info["element"]]

    def terms(self) -> dict:
        """Every sensor term's value, ``{name: value}`` in draw order."""
        return {t["name"]: self.term(t["name"]) for t in TERMS}

    def _spec(self):
        """The core's spec of these sensors; a refusal names the term as the
        sensor dataclasses spell it (``accelerometer.bias``)."""
        if self.position is not None:
            _validation.finite("position", self.position)
        try:
            return _core.SensorSpec({t["name"]: _core_value(t, self.term(t["name"])) for t in TERMS})
        except (TypeError, ValueError) as exc:
            raise type(exc)(_as_set(str(exc))) from None

    @staticmethod
    def drawn_terms() -> tuple[str, ...]:
        """Names of the terms drawn per run (columns of ``draws`` tables)."""
        return tuple(t["name"] for t in TERMS if t["drawn"])
