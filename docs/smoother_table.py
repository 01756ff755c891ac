"""The chain's and the smoother's median RMS error on the seed paper's system
(half car, seed sensors, 25 m of the study's class C road, 10 runs per speed):
the table in docs/guide/measuring.md. Run: python docs/smoother_table.py"""

import numpy as np

import rpms
from rpms.study.description import RoadSpec

ROAD = RoadSpec().build(45.0)
ALGORITHMS = {"chain": rpms.MeasuringAlgorithm(), "smoother": rpms.MeasuringAlgorithm(method="smoother")}

for kmh in (10, 30, 60, 100):
    medians = {}
    for name, alg in ALGORITHMS.items():
        errors = [rpms.simulate_measurement(rpms.HalfCar(), ROAD, kmh, algorithm=alg, distance=25.0, run=run)
                  .compare().rms_error_mm for run in range(10)]
        medians[name] = float(np.median(errors))
    print(f"{kmh:4d} km/h  " + "  ".join(f"{k} {v:.3f} mm" for k, v in medians.items()))
