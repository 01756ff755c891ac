"""The profile-measuring algorithm and the profiles it produces.

``rpms.measure`` turns accelerometer and laser readings into a road profile
on a 1 cm grid; the steps (run in the Rust core) are

1. gravity removal, ``a = reading - g``;
2. double integration of ``a`` in time (first-order hold, from rest);
3. subtraction of the laser height, ``raw = z - h``;
4. removal of the least-squares quadratic in time, which takes out exactly
   the unknown initial position and velocity and a constant accelerometer
   bias (``b t^2 / 2``) at constant speed;
5. resampling onto a uniform grid of reported distance;
6. a zero-phase Butterworth high-pass in the distance domain (cut-off given
   as a wavelength, designed here with scipy, run in Rust as second-order
   sections forwards and backwards with odd extension), optionally a
   low-pass.

The result does not depend on speed: every filter acts on distance. Steps 4
to 6 applied to the true road give the reference a measurement is compared
with (:meth:`MeasuringAlgorithm.reference`).

:func:`measure_valid` (used for real logs) adds a robust step between 3 and
4, for a laser that may miss readings (drop-outs) or read spikes (cracks,
joints): a Hampel detector on the raw profile (median and median absolute
deviation over ``hampel_half_window`` samples each side, after the window's
local slope; Hampel 1974, Pearson et al. 2016 "Generalized Hampel filters")
marks spikes, and every sample without a valid reading is filled by linear
interpolation of the raw profile between its valid neighbours (the body's
motion, from the accelerometer, is kept). It returns the validity mask with
the profile; the profile never holds a NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rpms import _validation
from rpms import _core
from rpms.units import G


@dataclass(frozen=True)
class Profile:
    """A profile on a uniform distance grid: ``distance`` (m) and
    ``elevation`` (m)."""

    distance: np.ndarray
    elevation: np.ndarray
    name: str = "profile"
    #: per sample, whether the laser gave a valid reading there (False where
    #: a drop-out or a spike was filled by the robust chain); None: all valid
    valid: np.ndarray | None = None

    @property
    def valid_share(self) -> float:
        """Share of the samples with a valid laser reading, fraction."""
        return 1.0 if self.valid is None else float(np.mean(self.valid))

    @property
    def dx(self) -> float:
        return float(self.distance[1] - self.distance[0])

    @property
    def length(self) -> float:
        return float(self.distance[-1] - self.distance[0])

    def to_road(self):
        """As an :class:`rpms.Road` (e.g. to drive another model over it)."""
        from rpms.roads.road import Road

        return Road(self.distance, self.elevation, name=self.name)

    def to_pandas(self):
        import pandas as pd

        cols = {"distance_m": self.distance, "elevation_m": self.elevation}
        if self.valid is not None:
            cols["valid"] = self.valid
        return pd.DataFrame(cols)


@dataclass(frozen=True)
class MeasuringAlgorithm:
    """Settings of the measuring algorithm (see the module docstring).

    ``cutoff_wavelength`` (m): high-pass cut-off, applied identically to
    the true profile for comparisons. ``order``: Butterworth order of each
    pass (the zero-phase result has twice the roll-off). ``padlen``: odd
    extension at each end, samples (None: one cut-off wavelength). The
    ``hampel_*`` fields set the spike detector of :func:`measure_valid`
    (see the module docstring); :func:`measure` does not use them.
    """

    cutoff_wavelength: float = 20.0
    order: int = 4
    lowpass_wavelength: float | None = None
    dx: float = 0.01
    detrend_degree: int = 2
    padlen: int | None = None
    gravity: float = G
    #: spike detector's half window, samples each side (5: 11 cm at 1 cm, so a
    #: crack up to 5 cm wide covers less than half of it)
    hampel_half_window: int = 5
    #: spike threshold, robust standard deviations (1.4826 MAD); 0 turns the detector off
    hampel_sigmas: float = 3.0
    #: least deviation from the local median called a spike, m
    hampel_floor_m: float = 0.003
    #: None (or "chain"): the chain of steps 1 to 6; "smoother": the
    #: model-based estimator of :mod:`rpms.measuring.smoother` in place of
    #: steps 1 to 4 (it needs the vehicle and the sensors, so it runs where
    #: they are known: :func:`rpms.simulate_measurement` and studies)
    method: str | None = None
    #: the smoother's road spectrum: an ISO 8608 class letter or Gd(n0) in
    #: m^3 (None: class C)
    smoother_road: str | float | None = None
    #: the smoother's relative uncertainty of the vehicle's parameters
    #: (None: 0, the vehicle known exactly)
    vehicle_tolerance: float | None = None
    _chain: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.method not in (None, "chain", "smoother"):
            raise ValueError(f"method: expected 'chain' or 'smoother', got {self.method!r}")
        if self.method == "chain":
            object.__setattr__(self, "method", None)  # one spelling, so one study identity
        if self.method is None:
            for name in ("smoother_road", "vehicle_tolerance"):
                if getattr(self, name) is not None:
                    raise ValueError(f"{name}: is a setting of method = 'smoother'")
        else:
            from rpms.roads.road import road_spectrum

            road_spectrum("C" if self.smoother_road is None else self.smoother_road, "smoother_road")
            if self.vehicle_tolerance is not None:
                tol = _validation.non_negative("vehicle_tolerance", self.vehicle_tolerance)
                if tol >= 1.0:
                    raise ValueError(f"vehicle_tolerance: must be below 1 (a relative uncertainty), got {tol}")
        dx = _validation.positive("dx", self.dx)
        cut = _validation.positive("cutoff_wavelength", self.cutoff_wavelength)
        if cut <= 2 * dx:
            raise ValueError(
                f"cutoff_wavelength: {cut} m is at or beyond the Nyquist limit (2 dx = {2 * dx} m)"
            )
        if isinstance(self.order, bool) or not isinstance(self.order, (int, np.integer)) or not 1 <= self.order <= 10:
            raise ValueError(f"order: must be an integer from 1 to 10, got {self.order!r}")
        if not isinstance(self.detrend_degree, (int, np.integer)) or not 0 <= self.detrend_degree <= 3:
            raise ValueError(f"detrend_degree: must be 0 to 3, got {self.detrend_degree!r}")
        from scipy.signal import butter  # here, so importing rpms loads no scipy.signal

        fs = 1.0 / dx
        hp = butter(self.order, 1.0 / cut, btype="highpass", fs=fs, output="sos")
        lp = None
        if self.lowpass_wavelength is not None:
            lw = _validation.positive("lowpass_wavelength", self.lowpass_wavelength)
            if lw <= 2 * dx:
                raise ValueError(f"lowpass_wavelength: {lw} m is at or beyond the Nyquist limit (2 dx = {2 * dx} m)")
            if lw >= cut:
                raise ValueError(f"lowpass_wavelength: {lw} m must be shorter than cutoff_wavelength {cut} m")
            lp = butter(self.order, 1.0 / lw, btype="lowpass", fs=fs, output="sos")
        pad = int(round(cut / dx)) if self.padlen is None else self.padlen
        if isinstance(pad, bool) or pad < 0:
            raise ValueError(f"padlen: must be a non-negative integer, got {self.padlen!r}")
        chain = _core.Chain(
            gravity=_validation.positive("gravity", self.gravity),
            dx=dx,
            cutoff_wavelength=cut,
            detrend_degree=int(self.detrend_degree),
            highpass=np.ascontiguousarray(hp),
            lowpass=None if lp is None else np.ascontiguousarray(lp),
            padlen=int(pad),
            hampel_half_window=_validation.count("hampel_half_window", self.hampel_half_window, low=1),
            hampel_sigmas=_validation.non_negative("hampel_sigmas", self.hampel_sigmas),
            hampel_floor_m=_validation.non_negative("hampel_floor_m", self.hampel_floor_m),
        )
        object.__setattr__(self, "_chain", chain)

    @property
    def highpass_sos(self) -> np.ndarray:
        from scipy.signal import butter

        return butter(self.order, 1.0 / self.cutoff_wavelength, btype="highpass", fs=1.0 / self.dx, output="sos")

    def reference(self, elevation, time, distance, *, name: str = "reference") -> Profile:
        """Steps 4 to 6 applied to the true road ``elevation`` (m) under the
        sensor at each sample's ``time`` (s) and true ``distance`` (m).
        A record shorter than ``cutoff_wavelength`` is refused (so is one in
        :func:`measure`): it holds less than one period of the longest
        wavelength the filter keeps."""
        d, z = _core.chain_finish(self._chain, _arr("elevation", elevation), _arr("time", time),
                                  _arr("distance", distance))
        return Profile(d, z, name=name)


def _arr(name: str, v) -> np.ndarray:
    return _validation.vector(name, v, min_len=2)


def _cumulative(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    from scipy.integrate import cumulative_trapezoid

    return cumulative_trapezoid(y, x, initial=0.0)


def measure(
    acceleration,
    laser_height,
    *,
    distance=None,
    time=None,
    speed_mps=None,
    algorithm: MeasuringAlgorithm | None = None,
    name: str = "measured",
    pitch_rate=None,
    vehicle=None,
    sensors=None,
) -> Profile:
    """The measured profile on a uniform grid (``algorithm.dx``, 1 cm) from
    logged readings.

    ``acceleration``: accelerometer output, m/s^2 (specific force, gravity
    included). ``laser_height``: laser output, m. Sampling: give any two of
    ``distance`` (m), ``time`` (s) and ``speed_mps`` (m/s, a number or one
    value per sample); the third follows.

    ``pitch_rate`` (rad/s per sample, from a pitch-rate gyro; optional)
    turns on pitch correction, for runs at varying speed: see
    :func:`pitch_corrected`.

    With ``algorithm.method == "smoother"``, ``vehicle`` (the instrumented
    car's model) and ``sensors`` (its sensors' datasheet,
    :class:`rpms.Sensors`) are needed: the smoother's model is made for them
    at the record's mean speed. It fuses ``pitch_rate`` as a measurement of
    the body's pitch, with the noise of ``sensors.gyro`` (which it then
    needs), instead of correcting the accelerometer with it.
    """
    alg = algorithm or MeasuringAlgorithm()
    h = _arr("laser_height", laser_height)
    fused = _fused_rate(alg, sensors, pitch_rate, h.size)
    acc, t, s = _sampling(acceleration, h.size, distance, time, speed_mps, None if fused is not None else pitch_rate)
    d, z, _ = _core.chain_measure(alg._chain, acc, h, t, s, smoother=_smoother(alg, vehicle, sensors, t, s),
                                  pitch_rate=fused)
    return Profile(d, z, name=name)


def _fused_rate(alg: MeasuringAlgorithm, sensors, pitch_rate, n: int):
    """The gyro's readings (rad/s per sample) the smoother fuses, or None
    where the chain corrects the accelerometer with them (or there are
    none). The smoother's model takes the gyro's noise from ``sensors``."""
    if alg.method != "smoother" or sensors is None:
        return None
    if pitch_rate is None:
        if sensors.gyro is not None:
            raise ValueError("pitch_rate: sensors has a gyro; the smoother needs its readings (pitch_rate=...)")
        return None
    if sensors.gyro is None:
        raise ValueError("sensors.gyro: the smoother fuses pitch_rate with the gyro's noise; give sensors with a "
                         "gyro (rpms.Gyro)")
    rate = _arr("pitch_rate", pitch_rate)
    if rate.size != n:
        raise ValueError(f"pitch_rate: needs one value per sample ({n}), got {rate.size}")
    return rate


def _smoother(alg: MeasuringAlgorithm, vehicle, sensors, t: np.ndarray, s: np.ndarray):
    """The core's smoother for a record at ``t`` (s) and ``s`` (m), or None
    for the chain."""
    if alg.method != "smoother":
        if vehicle is not None or sensors is not None:
            raise ValueError("vehicle: only the smoother (method = 'smoother') uses the vehicle and the sensors")
        return None
    if vehicle is None or sensors is None:
        raise ValueError("vehicle: the smoother (method = 'smoother') needs the vehicle and the sensors "
                         "(vehicle=..., sensors=...)")
    from rpms.measuring.smoother import for_algorithm

    if getattr(vehicle, "cg_height", 0.0) > 0.0:
        check_times(t, s, "the smoother")
    varying = bool(np.any(_core.encoder_acceleration(t, s)))
    return for_algorithm(alg, vehicle, sensors, (s[-1] - s[0]) / (t[-1] - t[0]), varying)


def measure_valid(
    acceleration,
    laser_height,
    laser_valid=None,
    *,
    distance=None,
    time=None,
    speed_mps=None,
    algorithm: MeasuringAlgorithm | None = None,
    name: str = "measured",
    pitch_rate=None,
    vehicle=None,
    sensors=None,
) -> tuple[Profile, np.ndarray]:
    """:func:`measure` with the robust step (module docstring), for a laser
    that may have no reading at some samples: those where ``laser_height``
    is not finite (NaN: a drop-out) or ``laser_valid`` (booleans per
    sample, optional) is False. Returns the profile and, per input sample,
    whether its laser reading was used (False where dropped or a spike,
    and filled). A record without any valid reading is refused.

    With ``algorithm.method == "smoother"`` (``vehicle`` and ``sensors`` as
    for :func:`measure`), the chain's robust step still decides which
    readings are used (its spike detector needs no model), and the smoother
    measures the record with the others filled from the used readings
    around them (and fuses ``pitch_rate`` as :func:`measure` does)."""
    alg = algorithm or MeasuringAlgorithm()
    h = _laser(laser_height)
    valid = np.isfinite(h)
    if laser_valid is not None:
        given = np.asarray(laser_valid)
        if given.dtype != bool or given.shape != h.shape:
            raise ValueError(f"laser_valid: expected {h.size} booleans, got {given.dtype} of shape {given.shape}")
        valid &= given
    fused = _fused_rate(alg, sensors, pitch_rate, h.size)
    acc, t, s = _sampling(acceleration, h.size, distance, time, speed_mps, pitch_rate)
    smoother = _smoother(alg, vehicle, sensors, t, s)
    d, z, used = _core.chain_measure(alg._chain, acc, h, t, s, valid)
    if smoother is not None:
        if fused is not None:
            acc = _sampling(acceleration, h.size, distance, time, speed_mps, None)[0]
        d, z, _ = _core.chain_measure(alg._chain, acc, np.where(used, h, 0.0), t, s, used, smoother=smoother,
                                      pitch_rate=fused)
    return Profile(d, z, name=name), used


def _laser(laser_height) -> np.ndarray:
    """The laser readings as a 1-D float array, NaN allowed (a drop-out)."""
    return _validation.vector("laser_height", laser_height, min_len=2, finite=False)


def _sampling(acceleration, n_laser: int, distance, time, speed_mps, pitch_rate):
    """``(acceleration m/s^2, time s, distance m)`` per sample, checked: any
    two of distance, time and speed give the third; the acceleration
    pitch-corrected when ``pitch_rate`` is given."""
    acc = _arr("acceleration", acceleration)
    n = acc.size
    if n_laser != n:
        raise ValueError(f"laser_height: has {n_laser} samples, acceleration has {n}")
    given = [v is not None for v in (distance, time, speed_mps)]
    if sum(given) < 2:
        raise ValueError("distance: give two of distance (m), time (s) and speed_mps (m/s)")
    speed = None
    if speed_mps is not None:
        speed = np.broadcast_to(np.asarray(speed_mps, dtype=float), (n,)).copy()
        if not np.all(np.isfinite(speed)) or np.any(speed <= 0):
            raise ValueError("speed_mps: must be finite and positive")
    t = None if time is None else _arr("time", time)
    s = None if distance is None else _arr("distance", distance)
    for nm, v in (("time", t), ("distance", s)):
        if v is not None and v.size != n:
            raise ValueError(f"{nm}: has {v.size} samples, acceleration has {n}")
    if t is None:
        t = _cumulative(1.0 / speed, s)
    if s is None:
        s = _cumulative(speed, t)
    if pitch_rate is not None:
        acc = pitch_corrected(acc, _arr("pitch_rate", pitch_rate), t, s)
    return acc, t, s


def pitch_corrected(acceleration, pitch_rate, time, distance) -> np.ndarray:
    """The accelerometer reading (m/s^2) as if the body had not pitched.

    A body-fixed accelerometer reads ``f = (z'' + g) cos(theta) - a_x
    sin(theta)``: when the speed varies, pitch ``theta`` projects the
    longitudinal acceleration ``a_x`` onto it (braking at 0.4 g with a few
    milliradians of road-induced pitch puts about 0.5 mm into a 20 m
    profile; only a pitch measurement separates it). With ``theta`` from the
    time integral of a pitch-rate gyro (rad/s, starting level) and ``a_x``
    from the encoder (the time derivative of the speed ``ds/dt``, as
    ``numpy.gradient`` takes it twice; the smoother's estimate), this
    returns ``(f + a_x sin(theta)) / cos(theta)``. An unknown constant
    initial pitch leaves ``a_x`` times a constant, which the detrending
    removes at constant deceleration.
    """
    from scipy.integrate import cumulative_trapezoid

    f = _arr("acceleration", acceleration)
    q, t, s = (_arr(n, v) for n, v in (("pitch_rate", pitch_rate), ("time", time), ("distance", distance)))
    if not (q.size == t.size == s.size == f.size):
        raise ValueError(f"pitch_rate: needs one value per sample ({f.size}), got {q.size}")
    theta = cumulative_trapezoid(q, t, initial=0.0)
    check_times(t, s, "the pitch correction")
    ax = _core.encoder_acceleration(t, s)
    return (f + ax * np.sin(theta)) / np.cos(theta)


def check_times(time: np.ndarray, distance: np.ndarray, user: str) -> None:
    """Warns (:class:`rpms.PlausibilityWarning`) when ``time`` (s) is too
    coarse to give the car's longitudinal acceleration from ``distance``
    (m): differenced twice it reaches more than
    ``rpms._core.ENCODER_CEILING`` (1 g), which is the clock's rounding,
    not the car. The core's ``encoder_acceleration`` then gives zeros, so
    ``user`` goes without a braking or pull-away input."""
    a = np.gradient(np.gradient(distance, time), time)
    peak = float(np.max(np.abs(a)))
    if not peak <= _core.ENCODER_CEILING:
        import warnings

        warnings.warn(
            f"time: differenced twice, the record's times give a longitudinal acceleration of up to {peak:.3g} "
            f"m/s^2, more than 1 g: they are rounded or jitter (a coarse logger clock), so {user} takes no "
            "braking or pull-away input; log finer times, or hold the speed",
            _validation.PlausibilityWarning, stacklevel=4)
