"""Checks a real profiler passes, run on simulated sensors.

- :func:`bounce_test`: the body is bounced by a vertical force while the car
  stands, or rolls, on a flat road (for a linear model on a flat road the
  two are the same motion; the encoder runs at ``speed_kmh``). The measured
  profile must stay flat: whatever it shows is error.
- :func:`block_test`: the laser is raised by blocks of known height (ASTM
  E950 style: 6.35, 12.7, 25.4 and 50.8 mm by default); the change in its
  mean reading must equal the block height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from rpms import _validation
from rpms import _core
from rpms.measuring.system import Readings, check_seed, sensor_offset
from rpms.measuring.algorithm import MeasuringAlgorithm, Profile
from rpms.sensors.models import Sensors
from rpms.units import G, KMH_PER_MPS
from rpms.vehicles.models import HalfCar, Vehicle


@dataclass(frozen=True, eq=False)
class BounceResult:
    profile: Profile  #: the measured profile, m (should be flat)
    max_abs_mm: float  #: largest deviation from flat, mm
    rms_mm: float
    body_motion_mm: float  #: peak-to-peak motion of the sensor point, mm
    draws: dict[str, float]

    def passed(self, tolerance_mm: float = 0.1) -> bool:
        return self.max_abs_mm <= tolerance_mm


def bounce_test(
    vehicle: Vehicle | None = None,
    sensors: Sensors | None = None,
    algorithm: MeasuringAlgorithm | None = None,
    *,
    force_n: float = 300.0,
    frequency_hz: float = 1.0,
    cycles: int = 5,
    speed_kmh: float = 10.0,
    length: float = 25.0,
    seed: int = 0,
    run: int = 0,
) -> BounceResult:
    """Bounce the body with ``force_n * sin(2 pi f t)`` (N, at the sensors)
    for ``cycles`` periods, then let it ring out, and measure a ``length`` m
    profile of the flat road.

    Even perfect sensors do not read exactly flat on a half car: the
    accelerometer tilts with the body and reads ``(z'' + g) cos(theta)``,
    and removing a constant ``g`` leaves ``g (1 - cos theta)``. With the
    default 300 N (about 43 mm of peak-to-peak motion at the sensor) that
    leaves 0.065 mm at 10 km/h; the error grows with the square of the
    bounce and as the encoder speed falls (0.35 mm at 5 km/h). A quarter car
    (no pitch) reads flat within 0.001 mm.
    """
    check_seed(seed, run)
    vehicle = vehicle or HalfCar.paper()
    sensors = sensors or Sensors.perfect()
    algorithm = algorithm or MeasuringAlgorithm()
    f0 = _validation.finite("force_n", force_n)
    freq = _validation.positive("frequency_hz", frequency_hz)
    v = _validation.positive("speed_kmh", speed_kmh) / KMH_PER_MPS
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
    return BounceResult(
        profile=Profile(d, z, name="bounce test"),
        max_abs_mm=1e3 * float(np.max(np.abs(z))),
        rms_mm=1e3 * float(np.sqrt(np.mean(z**2))),
        body_motion_mm=1e3 * float(body.max() - body.min()),
        draws=dict(zip(Sensors.drawn_terms(), drawn)),
    )


def block_test(
    sensors: Sensors | None = None,
    *,
    heights_m=(0.00635, 0.0127, 0.0254, 0.0508),
    samples: int = 500,
    seed: int = 0,
    run: int = 0,
) -> pd.DataFrame:
    """Laser readings on a base and raised by each block: one row per block
    with the measured height change, its error (mm) and the reading's
    standard deviation (mm). The sensors are drawn once (``seed``, ``run``)
    for the whole test, as one unit on the bench."""
    check_seed(seed, run)
    sensors = sensors or Sensors.perfect()
    heights = _validation.vector("heights_m", heights_m)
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
