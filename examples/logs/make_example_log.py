"""Makes the example log shipped with rpms: a simulated run of the paper's
half car at 60 km/h over 150 m of an ISO 8608 class C road (seed 42), read
by a calibrated profiler's sensors with realistic errors. Writes, next to
this script:

- ``example_run.csv``: the log, one row per 1 cm encoder pulse: ``time_s``,
  ``distance_m`` (encoder), ``acc_mps2`` (accelerometer output, gravity
  included), ``laser_mm`` (laser reading), ``speed_kmh`` (the encoder's
  pulse rate, as profilers log their speed: with all three of time,
  distance and speed, ``rpms measure`` can tell a column in the wrong
  unit);
- ``example_road.csv``: the true road under the sensors at the same
  samples, ``distance_m``, ``elevation_mm``, to judge the measurement by.

Run: ``python examples/logs/make_example_log.py``; then
``rpms measure examples/logs/example_run.csv --out out/log``.
"""

from pathlib import Path

import numpy as np

import rpms
from rpms.measuring.system import sensor_truth
from rpms.sensors.models import G, Accelerometer, DistanceEncoder, LaserSensor, Sensors

HERE = Path(__file__).resolve().parent
LENGTH_M = 150.0
SPEED_KMH = 60.0

#: A calibrated profiler: errors fixed at plausible values, so the log is
#: one concrete run (drawn terms would be just as possible).
SENSORS = Sensors(
    accelerometer=Accelerometer(scale_error=0.005, bias=0.05, noise_sd=0.0196, full_scale=2 * G, resolution=1e-3),
    laser=LaserSensor(scale_error=0.002, noise_sd=5e-5, resolution=1e-5),
    encoder=DistanceEncoder(scale_error=0.0),
)


def main() -> None:
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608("C", length=LENGTH_M + car.wheelbase + 5.0, seed=42)
    m = rpms.simulate_measurement(car, road, SPEED_KMH, sensors=SENSORS, seed=1, run=0, distance=LENGTH_M)
    r = m.readings
    truth = sensor_truth(m.simulation, SENSORS)
    speed_kmh = np.gradient(r.distance, r.time) * rpms.units.KMH_PER_MPS
    np.savetxt(
        HERE / "example_run.csv",
        np.column_stack([r.time, r.distance, r.acceleration, r.laser * 1e3, speed_kmh]),
        delimiter=",", fmt=("%.6f", "%.4f", "%.5f", "%.3f", "%.2f"), comments="",
        header="time_s,distance_m,acc_mps2,laser_mm,speed_kmh",
    )
    np.savetxt(
        HERE / "example_road.csv",
        np.column_stack([truth.distance, truth.road_under_sensor * 1e3]),
        delimiter=",", fmt=("%.4f", "%.5f"), comments="", header="distance_m,elevation_mm",
    )
    print(f"wrote {HERE / 'example_run.csv'} and {HERE / 'example_road.csv'} ({r.time.size} samples)")


if __name__ == "__main__":
    main()
