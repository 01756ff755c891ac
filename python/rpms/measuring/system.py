"""A measuring system driven over a known road: vehicle, sensors, algorithm,
and the measured profile beside its reference."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from rpms import _core
from rpms.units import G
from rpms.metrics.comparison import Comparison, TransferFunction, common, compare, transfer_function
from rpms.measuring.algorithm import MeasuringAlgorithm, Profile, pitch_corrected
from rpms.sensors.models import Sensors
from rpms.vehicles.simulation import PhysicsWarning, SimulationResult, lift_off_message, simulate, wheel_tracks
from rpms.vehicles.models import Vehicle


@dataclass(frozen=True)
class Intervals:
    """Clocked sensors' samples averaged into the output intervals (centred on
    the grid points of reported distance): what the chain measures from."""

    time: np.ndarray  #: mean logged time of the interval's accelerometer samples, s
    distance: np.ndarray  #: reported distance of the grid point, m
    acceleration: np.ndarray  #: mean accelerometer reading, m/s^2
    laser: np.ndarray  #: mean of the valid laser readings, m (any value where not valid)
    valid: np.ndarray  #: whether the interval had a valid laser reading

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({"time_s": self.time, "distance_m": self.distance,
                             "acceleration_m_s2": self.acceleration, "laser_m": self.laser, "valid": self.valid})


@dataclass(frozen=True)
class Readings:
    """What a logger records. With encoder-triggered sensors (the paper's
    mode) one sample per interval; with clocked sensors
    (``sample_rate_hz``), each sensor's samples at its own rate, and their
    interval averages in :attr:`intervals`."""

    acceleration: np.ndarray  #: accelerometer output, m/s^2, at its own sample times
    laser: np.ndarray  #: laser output, m, at :attr:`laser_time`
    time: np.ndarray  #: accelerometer sample times, s
    distance: np.ndarray  #: reported distance at the accelerometer's samples, m
    acc_saturated: int  #: samples clipped at full scale
    laser_out_of_range: int  #: samples outside the measuring range
    laser_time: np.ndarray | None = None  #: laser sample times, s (None: :attr:`time`)
    laser_valid: np.ndarray | None = None  #: False at drop-outs (None: all valid)
    laser_dropped: int = 0  #: laser samples lost to drop-outs
    intervals: Intervals | None = None  #: interval averages (None: triggered samples are the intervals)

    def __post_init__(self):
        if isinstance(self.intervals, dict):
            object.__setattr__(self, "intervals", Intervals(**self.intervals))

    def to_pandas(self):
        """The accelerometer's samples (and the laser's, when it samples at
        the same times) as a table."""
        import pandas as pd

        cols = {"time_s": self.time, "distance_m": self.distance, "acceleration_m_s2": self.acceleration}
        if self.laser.size == self.time.size:
            cols["laser_m"] = self.laser
            if self.laser_valid is not None:
                cols["laser_valid"] = self.laser_valid
        return pd.DataFrame(cols)


@dataclass(frozen=True)
class SensorTruth:
    """What the sensors see during a run (before their errors)."""

    specific_force: np.ndarray  #: along the body's vertical axis, m/s^2
    laser_distance: np.ndarray  #: mount to road, m
    road_under_sensor: np.ndarray  #: road elevation below the sensors, m
    time: np.ndarray  #: s
    distance: np.ndarray  #: true distance travelled, m
    #: specific force along the body's forward and left axes, m/s^2 (what a
    #: tilted or cross-axis-sensitive accelerometer also reads)
    longitudinal_force: np.ndarray | None = None
    lateral_force: np.ndarray | None = None
    #: macrotexture of the surface under the laser (None: smooth)
    texture: object | None = None

    def arrays(self) -> tuple:
        """The truth as the core takes it: ``(specific_force, laser_distance,
        time, distance, longitudinal_force, lateral_force)``, then
        ``(texture_dx, texture_heights)`` when there is a texture."""
        n = self.specific_force.size
        fx = np.zeros(n) if self.longitudinal_force is None else self.longitudinal_force
        fy = np.zeros(n) if self.lateral_force is None else self.lateral_force
        out = (self.specific_force, self.laser_distance, self.time, self.distance,
               np.ascontiguousarray(fx, dtype=float), np.ascontiguousarray(fy, dtype=float))
        if self.texture is not None:
            out += (float(self.texture.dx), np.ascontiguousarray(self.texture.heights, dtype=float))
        return out


def sensor_offset(vehicle, sensors: Sensors) -> float:
    """Sensor position ahead of the CG, m (default: above the front axle)."""
    return vehicle.sensor_lever_arm(sensors.position)


def track_lateral(vehicle, track: str | None, sensors: Sensors | None = None) -> float:
    """Lateral position (m, left positive) of the measuring point of
    ``track`` ("left" or "right": by default above that front wheel's path,
    else ``sensors.lateral``); 0 for the planar models, which have one
    point."""
    tracks = vehicle.tracks
    if track not in tracks:
        if tracks == (None,):
            raise ValueError(f"track: a {type(vehicle).__name__} has one measuring point; give no track")
        raise ValueError(f"track: expected one of {tracks} for a {type(vehicle).__name__}, got {track!r}")
    if track is None:
        return vehicle.track_laterals[0]
    if sensors is not None and sensors.lateral is not None:
        return float(sensors.lateral[tracks.index(track)])
    return vehicle.track_laterals[tracks.index(track)]


def _road_across(vehicle, road, lateral: float) -> tuple[np.ndarray, np.ndarray]:
    """``(distance, elevation)`` of the road at ``lateral`` m from the car's
    centre line: the left and right tracks are the profiles under the front
    wheels' paths (+-track/2), linear across between them and constant
    beyond (as rpms.io.crg.write_crg builds a surface)."""
    tracks = wheel_tracks(vehicle, road)
    if len(vehicle.tracks) == 1:
        return tracks[0].distance, tracks[0].elevation
    left, right = (tracks[vehicle.wheel_tracks.index(t)] for t in vehicle.tracks)
    at_left, at_right = vehicle.track_laterals
    w = float(np.clip((at_left - lateral) / (at_left - at_right), 0.0, 1.0))
    return left.distance, (1 - w) * left.elevation + w * right.elevation


def sensor_truth(sim: SimulationResult, sensors: Sensors, track: str | None = None) -> SensorTruth:
    """The sensors' view of a simulated run; for a full car, of the pair
    over ``track``. The accelerometer reads the specific force along the
    body's vertical axis, ``(z'' + g) cos(theta) cos(phi) - a_x sin(theta)``,
    so pitch, roll and (at varying speed) the longitudinal acceleration all
    enter it."""
    vehicle = sim.vehicle
    offset = sensor_offset(vehicle, sensors)
    lateral = track_lateral(vehicle, track, sensors)
    behind_front = vehicle.front_axle_position - offset
    distance, elevation = _road_across(vehicle, sim.road, lateral)
    where = sim.front_position - behind_front
    if where[0] < distance[0] - 1e-9 or where[-1] > distance[-1] + 1e-9:
        raise ValueError(f"position: the sensors at {offset} m ahead of the CG leave the road during the run")
    road_under = np.interp(where, distance, elevation)
    varying = sim.longitudinal_acceleration is not None and np.any(sim.longitudinal_acceleration != 0.0)
    f, h, fx, fy = _core.sensor_truth_of(vehicle._core_model, sim.states, sim.accelerations, offset, road_under,
                                         sensors.laser.standoff, G, lateral,
                                         np.ascontiguousarray(sim.longitudinal_acceleration) if varying else None)
    texture = _texture_under(sim.road, track, sensors.laser, float(sim.distance[-1]) + TEXTURE_MARGIN_M)
    return SensorTruth(f, h, road_under, sim.t, sim.distance, fx, fy, texture)


#: Texture beyond a run's last distance, m: a laser's latency and jitter
#: look a little past it.
TEXTURE_MARGIN_M = 1.0


def _texture_under(road, track: str | None, laser, length_m: float):
    """The macrotexture under ``laser`` over ``track`` (None: smooth): a
    tile, or a surface type's texture read through the laser's footprint
    over ``length_m`` m."""
    if track is not None and hasattr(road, track):
        road = getattr(road, track)
    texture = getattr(road, "texture", None)
    return texture.tile(laser, length_m) if hasattr(texture, "tile") else texture


@dataclass(frozen=True, eq=False)
class Measurement:
    """One measuring run: the simulation, the sensors' draws and readings,
    the measured profile and its reference (true road through the same
    detrend and filters)."""

    simulation: SimulationResult
    sensors: Sensors
    algorithm: MeasuringAlgorithm
    seed: int
    run: int
    draws: dict[str, float]
    readings: Readings
    measured: Profile
    reference: Profile

    truth: SensorTruth  #: what the sensors saw, before their errors
    track: str | None  #: the wheel track the sensors rode over (None on a planar model)

    @property
    def speed_kmh(self) -> float:
        return self.simulation.speed_kmh

    def out_of_range_message(self) -> str | None:
        """What the accelerometer's saturation and the laser's leaving its
        range (counted in :attr:`readings`) did, where and how much; None
        when every reading was in range."""
        r, truth, parts = self.readings, self.truth, []
        where = f" over the {self.track} track" if self.track else ""
        n = r.distance.size
        if r.acc_saturated:
            fs = self.sensors.accelerometer.full_scale
            f = np.abs(truth.specific_force)
            parts.append(f"the accelerometer{where} saturated on {r.acc_saturated} of {n} samples"
                         f"{_span(truth.distance[f > fs])}: the specific force reached {f.max():.3g} m/s^2 "
                         f"against a full scale of +/-{fs:.3g} m/s^2")
        if r.laser_out_of_range:
            lo, hi = self.sensors.laser.range
            h = truth.laser_distance
            parts.append(f"the laser{where} left its range ({lo:g} to {hi:g} m) on {r.laser_out_of_range} of {n} "
                         f"samples{_span(truth.distance[(h < lo) | (h > hi)])}: the distance to the road went "
                         f"from {h.min():.4g} to {h.max():.4g} m")
        if not parts:
            return None
        return "; ".join(parts) + "; the measured profile is wrong there"

    def compare(self, **kwargs) -> Comparison:
        """Metrics of measured against reference (see :func:`rpms.compare`)."""
        return compare(self.measured, self.reference, **kwargs)

    def error(self) -> tuple[np.ndarray, np.ndarray]:
        """``(distance m, measured - reference m)`` over the samples the two
        profiles share (:func:`rpms.metrics.comparison.common`)."""
        s, m, r = common(self.measured, self.reference)
        return s, m - r

    def psd(self, *, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(n cycles/m, reference PSD m^3, measured PSD m^3)`` of the shared
        samples, both by :func:`rpms.metrics.spectrum.psd` with one segment
        length (``nperseg``, by default that function's), so on one grid."""
        from rpms.metrics.spectrum import psd

        # The shared samples are of one length, so one default segment.
        s, m, r = common(self.measured, self.reference)
        dx = float(s[1] - s[0])
        n, ref = psd(r, dx, nperseg=nperseg)
        return n, ref, psd(m, dx, nperseg=nperseg)[1]

    def transfer_function(self, *, nperseg: int | None = None) -> TransferFunction:
        """Measured over reference (:func:`rpms.transfer_function`)."""
        return transfer_function(self.measured, self.reference, nperseg=nperseg)

    def plot_error(self, ax=None):
        """Measured minus reference (mm) over distance (m); returns the figure."""
        from rpms.plotting import plot_error

        return plot_error([(f"{self.speed_kmh:g} km/h", *self.error())], ax=ax)

    def plot_psd(self, ax=None, *, nperseg: int | None = None):
        """Reference and measured PSDs (:meth:`psd`) over wavelength; returns the figure."""
        from rpms.plotting import plot_psd

        return plot_psd(*self.psd(nperseg=nperseg), ax=ax, label=f"{self.speed_kmh:g} km/h")

    def plot_transfer(self, fig=None, *, nperseg: int | None = None):
        """Gain, phase and coherence of :meth:`transfer_function`; returns the figure."""
        from rpms.plotting import plot_transfer

        return plot_transfer(self.transfer_function(nperseg=nperseg), fig=fig,
                             title=f"measured / reference at {self.speed_kmh:g} km/h")


def _span(distances: np.ndarray) -> str:
    """`` between a and b m of the run`` for the distances where something
    happened ('' for none: the sensor's own errors alone took it there)."""
    return f" between {distances.min():.2f} and {distances.max():.2f} m of the run" if distances.size else ""


def _reference(algorithm: MeasuringAlgorithm, truth: SensorTruth) -> Profile:
    return algorithm.reference(truth.road_under_sensor, truth.time, truth.distance)


def simulate_measurement(
    vehicle: Vehicle,
    road,
    speed_kmh,
    *,
    sensors: Sensors | None = None,
    algorithm: MeasuringAlgorithm | None = None,
    seed: int = 0,
    run: int = 0,
    method: str = "rk4",
    distance: float | None = None,
    substeps: int = 1,
    memory_limit: float | str | None = None,
):
    """Drive ``vehicle`` over ``road`` with ``sensors`` (default: the seed
    paper's, drawn for ``run`` of ``seed``) and measure the profile.

    ``speed_kmh`` may vary (see :func:`rpms.simulate`). A :class:`FullCar`
    carries a sensor pair over each wheel track and gives a
    :class:`TwoTrackMeasurement`; its two pairs are different instruments,
    so the left one draws from run ``2 run`` and the right from ``2 run + 1``.
    ``memory_limit`` is :func:`rpms.simulate`'s.

    Warns (:class:`rpms.PhysicsWarning`) where the run leaves the models'
    range: a tyre that would pull (:attr:`SimulationResult.lift_off`), an
    accelerometer that saturated, a laser out of its range.
    """
    sensors = Sensors.paper() if sensors is None else sensors
    algorithm = algorithm or MeasuringAlgorithm()
    check_seed(seed, run)
    sim = simulate(vehicle, road, speed_kmh, method=method, distance=distance, substeps=substeps,
                   memory_limit=memory_limit)
    if len(vehicle.tracks) == 2:
        result = TwoTrackMeasurement(*(_measure(sim, sensors, algorithm, seed, 2 * run + k, track)
                                       for k, track in enumerate(vehicle.tracks)))
        measurements = (result.left, result.right)
    else:
        result = _measure(sim, sensors, algorithm, seed, run, None)
        measurements = (result,)
    for message in filter(None, [lift_off_message(sim), *(m.out_of_range_message() for m in measurements)]):
        warnings.warn(message, PhysicsWarning, stacklevel=2)
    return result


def _check_standstill(truth: SensorTruth, sensors: Sensors) -> None:
    """Refuses a standstill seen by time-sampled sensors: their logger
    averages every sample of one interval of reported distance, so a stop
    becomes one interval seconds long, through which the chain integrates
    blind and which the smoother cannot model; the encoder-triggered mode
    keeps sampling a standstill on its clock."""
    if sensors.accelerometer.sample_rate_hz is None or np.all(np.diff(truth.distance) > 0):
        return
    k = int(np.flatnonzero(np.diff(truth.distance) <= 0)[0])
    raise ValueError(
        f"speed_kmh: the run stands still at {truth.distance[k]:.2f} m, and time-sampled sensors "
        f"(accelerometer.sample_rate_hz = {sensors.accelerometer.sample_rate_hz:g}) average a standstill into one "
        f"interval of reported distance; measure it with encoder-triggered sensors (sample_rate_hz None)")


def _measure(sim, sensors, algorithm, seed, run, track) -> Measurement:
    truth = sensor_truth(sim, sensors, track)
    _check_standstill(truth, sensors)
    raw, drawn = _core.read_sensors(truth.arrays(), sensors._spec(), seed, run, algorithm.dx)
    readings = Readings(**raw)
    name = f"measured {track or ''}".strip()
    if algorithm.method == "smoother":
        measured = _smoothed(sim, sensors, algorithm, truth, readings, name, seed, run)
    elif readings.intervals is not None:  # datasheet sensors: the robust chain on the interval averages
        if sensors.gyro is not None:
            raise ValueError("gyro: the pitch correction works on encoder-triggered sensors (no sample_rate_hz "
                             "and no datasheet terms)")
        iv = readings.intervals
        d, z, valid = _core.chain_measure(algorithm._chain, iv.acceleration, iv.laser, iv.time, iv.distance,
                                          iv.valid)
        measured = Profile(d, z, name=name, valid=valid)
    else:
        acc = readings.acceleration
        if sensors.gyro is not None:
            acc = pitch_corrected(acc, gyro_reading(sim, sensors.gyro, seed, run), readings.time, readings.distance)
        d, z, _ = _core.chain_measure(algorithm._chain, acc, readings.laser, readings.time, readings.distance)
        measured = Profile(d, z, name=name)
    return Measurement(
        simulation=sim,
        sensors=sensors,
        algorithm=algorithm,
        seed=seed,
        run=run,
        draws=dict(zip(Sensors.drawn_terms(), drawn)),
        readings=readings,
        measured=measured,
        reference=_reference(algorithm, truth),
        truth=truth,
        track=track,
    )


def _smoothed(sim, sensors, algorithm, truth, readings, name, seed, run) -> Profile:
    """The smoother's profile of a run: its model is the simulated vehicle
    as designed at the run's mean speed; a laser's drop-outs are filled
    from the readings around them (spikes are not detected). A gyro's
    readings are fused as a measurement of their own."""
    iv = readings.intervals
    if sensors.gyro is not None and iv is not None:
        raise ValueError("gyro: a gyro is read on encoder-triggered sensors (no sample_rate_hz and no datasheet "
                         "terms)")
    speed = (truth.distance[-1] - truth.distance[0]) / (truth.time[-1] - truth.time[0])
    from rpms.measuring.smoother import for_algorithm

    varying = bool(np.any(_core.encoder_acceleration(truth.time, truth.distance)))
    smoother = for_algorithm(algorithm, sim.vehicle, sensors, speed, varying)
    if iv is None:
        rate = None if sensors.gyro is None else gyro_reading(sim, sensors.gyro, seed, run)
        d, z, _ = _core.chain_measure(algorithm._chain, readings.acceleration, readings.laser, readings.time,
                                      readings.distance, smoother=smoother, pitch_rate=rate)
        return Profile(d, z, name=name)
    d, z, _ = _core.chain_measure(algorithm._chain, iv.acceleration, iv.laser, iv.time, iv.distance, iv.valid,
                                  smoother=smoother)
    return Profile(d, z, name=name, valid=iv.valid if iv.valid.size == d.size and not iv.valid.all() else None)


def gyro_reading(sim: SimulationResult, gyro, seed: int, run: int) -> np.ndarray:
    """Pitch-rate gyro output (rad/s) of a run: the body's pitch rate plus
    the gyro's bias and noise (drawn from ``(seed, run)`` on a stream of its
    own)."""
    if "theta_dot" not in sim.state_names:
        raise ValueError(f"gyro: a {type(sim.vehicle).__name__} does not pitch")
    rate = sim.state("theta_dot") + gyro.bias
    if gyro.noise_sd > 0:
        rate = rate + gyro.noise_sd * np.random.default_rng([seed, run, 0x6779]).standard_normal(rate.size)
    return rate


@dataclass(frozen=True, eq=False)
class TwoTrackMeasurement:
    """A full car's run measured over both wheel tracks."""

    left: Measurement
    right: Measurement

    @property
    def simulation(self) -> SimulationResult:
        return self.left.simulation

    def compare(self, **kwargs) -> dict[str, Comparison]:
        """Metrics of each measured track against its own reference."""
        return {"left": self.left.compare(**kwargs), "right": self.right.compare(**kwargs)}


def check_seed(seed, run) -> None:
    """Seeds and run indices key the sensor draws: non-negative integers
    (the core takes them as unsigned 64-bit)."""
    for name, v in (("seed", seed), ("run", run)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name}: expected a non-negative integer, got {v!r}")
        if v < 0 or v >= 2**64:
            raise ValueError(f"{name}: expected a non-negative integer below 2**64, got {v!r}")


@dataclass(frozen=True, eq=False)
class DrawSet:
    """Many sensor draws over one simulated run (the vehicle's motion does
    not depend on the sensors, so it is simulated once)."""

    simulation: SimulationResult
    reference: Profile
    runs: np.ndarray  #: run indices
    draws: np.ndarray  #: (runs, terms), columns ``Sensors.drawn_terms()``
    measured: list[Profile]
    acc_saturated: np.ndarray
    laser_out_of_range: np.ndarray

    def comparisons(self, **kwargs) -> list[Comparison]:
        return [compare(m, self.reference, **kwargs) for m in self.measured]


def measure_draws(
    sim: SimulationResult,
    sensors: Sensors,
    algorithm: MeasuringAlgorithm,
    *,
    seed: int,
    runs,
    track: str | None = None,
) -> DrawSet:
    """Measured profiles of ``runs`` (indices) over the simulated run ``sim``
    (for a full car, of the sensor pair over ``track``)."""
    if algorithm.method is not None:
        raise ValueError("algorithm.method: measure_draws runs the chain; the smoother runs through "
                         "rpms.simulate_measurement and studies")
    runs = list(runs)
    check_seed(seed, 0)
    for r in runs:
        check_seed(seed, r)
    runs = np.asarray(runs, dtype=np.uint64)
    truth = sensor_truth(sim, sensors, track)
    out = _core.measure_runs(truth.arrays(), sensors._spec(), algorithm._chain, seed, [int(r) for r in runs])
    measured = [Profile(d, z, name=f"run {r}", valid=None if v.all() else v)
                for d, z, v, r in zip(out["distance"], out["elevation"], out["valid"], runs)]
    return DrawSet(
        simulation=sim,
        reference=_reference(algorithm, truth),
        runs=runs,
        draws=out["draws"],
        measured=measured,
        acc_saturated=np.asarray(out["acc_saturated"]),
        laser_out_of_range=np.asarray(out["laser_out_of_range"]),
    )
