"""Stopping: the chain's and the smoother's median RMS error (mm, 10 runs)
over a stop-and-go run (12.5 m at the speed, braking at 1.5 m/s^2, a 5 s
standstill, pulling away at 1.0 m/s^2, 12.5 m), over the same run without
the standstill, and at constant speed over the same distance: the table in
docs/guide/measuring.md. Each run has its own class C road of the study's
kind. Run: python docs/standstill_table.py [runs]"""

import dataclasses
import sys
import warnings

import numpy as np

import rpms
from rpms.study.description import RoadSpec
from rpms.units import KMH_PER_MPS

RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 10
PAPER = rpms.Sensors.paper()
WITH_GYRO = dataclasses.replace(PAPER, gyro=rpms.Gyro())


def stop_and_go(kmh, standstill_s):
    cruise_s = 12.5 / (kmh / KMH_PER_MPS)
    return rpms.TimedSpeed.stop_and_go(kmh, standstill_s, before_s=cruise_s, after_s=cruise_s)


def median_rms(car, speed, sensors, algorithm, distance=None):
    errors = []
    for run in range(RUNS):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", rpms.PhysicsWarning)
            m = rpms.simulate_measurement(car, RoadSpec(seed=run).build(120.0), speed, sensors=sensors,
                                          algorithm=algorithm, run=run, distance=distance)
        errors.append(m.compare().rms_error_mm)
    return float(np.median(errors))


CASES = [
    ("seed car, CG at road height", rpms.HalfCar(cg_height=0.0), "seed", PAPER, (None, "smoother")),
    ("seed car", rpms.HalfCar(), "seed", PAPER, (None, "smoother")),
    ("seed car", rpms.HalfCar(), "seed + ideal pitch gyro", WITH_GYRO, (None, "smoother")),
]
print("| car | sensors | estimator | km/h | 5 s standstill | no standstill | constant speed |")
print("|---|---|---|---|---|---|---|")
for label, car, sensor_label, sensors, methods in CASES:
    for kmh in (10, 30):
        for method in methods:
            algorithm = rpms.MeasuringAlgorithm(method=method)
            stopping = stop_and_go(kmh, 5.0)
            row = (median_rms(car, stopping, sensors, algorithm), median_rms(car, stop_and_go(kmh, 0.0), sensors, algorithm),
                   median_rms(car, float(kmh), sensors, algorithm, distance=stopping.length_m))
            print(f"| {label} | {sensor_label} | {method or 'chain'} | {kmh} | " + " | ".join(f"{x:.2f}" for x in row)
                  + " |", flush=True)
