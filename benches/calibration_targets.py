"""The calibrated-paper-sensor targets, measured.

- RMS error as a share of the profile's RMS (%), mean and 95th percentile
  over ``DRAWS`` runs per case, for the paper's sensors calibrated
  (``Calibration.operator()`` without the distance check, ``cal``: the
  paper's encoder has no error, and the check's own tolerance adds one; and
  with it, ``cal_dist``), uncalibrated,
  and with only their white noise (``Sensors.only("acc_noise_sd",
  "laser_noise_sd")``), on 25 m of ISO 8608 classes B to E at 10 to 130
  km/h. Targets: calibrated at most 1 % at 40 to 130 km/h; at 10 and 20
  km/h within 20 % of the noise-only error.
- IRI error (%) on 200 m sections, calibrated and not: the 95th percentile
  of its magnitude and the share of runs within 1 % (target: 95 %).

``tests/test_calibration.py`` asserts the same targets; this prints the
table the README quotes::

    python benches/calibration_targets.py [DRAWS]     # default 200
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pandas as pd

import rpms
from rpms import _core
from rpms.protocols.calibration import Calibration, calibrate
from rpms.measuring.system import sensor_truth
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.vehicles.simulation import simulate
from rpms.study import RoadSpec, Study, run_study
from rpms.vehicles.models import HalfCar

SPEEDS_KMH = (10.0, 20.0, 40.0, 60.0, 90.0, 130.0)
CLASSES = "BCDE"
#: The operator's checks, with and without the distance check.
OPERATOR = Calibration.operator()
CALIBRATION = dataclasses.replace(OPERATOR, encoder=None)


def rms_table(sensors, calibration, draws: int) -> pd.DataFrame:
    study = Study(roads=tuple(RoadSpec(c) for c in CLASSES), speeds_kmh=SPEEDS_KMH, draws=draws, sensors=sensors,
                  calibration=calibration)
    runs = run_study(study, progress=False, threads=2).runs
    pct = 100 * runs.rms_error_mm / runs.reference_rms_mm
    return pct.groupby([runs.road, runs.speed_kmh]).agg(["mean", lambda x: np.quantile(x, 0.95)])


def iri_errors_pct(calibration, road_class: str, speed_kmh: float, runs: int, length: float = 200.0) -> np.ndarray:
    """IRI error (%) of ``runs`` runs of a ``length`` m section, single-run path."""
    sensors, alg, car = rpms.Sensors.paper(), MeasuringAlgorithm(), HalfCar()
    road = RoadSpec(road_class).build(length + float(car.wheel_lags.max()) + 0.05)
    truth = sensor_truth(simulate(car, road, speed_kmh, distance=length), sensors)
    ref = alg.reference(truth.road_under_sensor, truth.time, truth.distance)
    iri_ref = _core.iri(np.ascontiguousarray(ref.elevation), alg.dx, None)[0]
    spec, out = sensors._spec(), []
    for run in range(runs):
        corr = None if calibration is None else dataclasses.asdict(calibrate(sensors, calibration, 0, run).corrections)
        raw, _ = _core.read_sensors(truth.arrays(), spec, 0, run, alg.dx, corrections=corr)
        _, z, _ = _core.chain_measure(alg._chain, raw["acceleration"], raw["laser"], raw["time"], raw["distance"])
        out.append(100 * (_core.iri(np.ascontiguousarray(z), alg.dx, None)[0] - iri_ref) / iri_ref)
    return np.array(out)


def main(draws: int) -> None:
    paper = rpms.Sensors.paper()
    rms = pd.concat([rms_table(paper, CALIBRATION, draws), rms_table(paper, OPERATOR, draws),
                     rms_table(paper, None, draws),
                     rms_table(paper.only("acc_noise_sd", "laser_noise_sd"), None, draws)], axis=1)
    rms.columns = ["cal_mean", "cal_p95", "cal_dist_mean", "cal_dist_p95", "uncal_mean", "uncal_p95", "noise_mean",
                   "noise_p95"]
    rms["cal/noise"] = rms.cal_mean / rms.noise_mean
    pd.set_option("display.width", 200)
    pd.set_option("display.max_columns", 20)
    print("RMS error, % of the profile's RMS (25 m)\n", rms.round(3), "\n")
    rows = []
    for c in CLASSES:
        for v in SPEEDS_KMH:
            cal, dist = iri_errors_pct(CALIBRATION, c, v, draws), iri_errors_pct(OPERATOR, c, v, draws)
            unc = iri_errors_pct(None, c, v, draws)
            rows.append({"road": c, "speed_kmh": v, "cal_abs_p95": np.quantile(abs(cal), 0.95),
                         "cal_share_within_1pct": np.mean(abs(cal) <= 1), "cal_dist_abs_p95": np.quantile(abs(dist), 0.95),
                         "cal_dist_share_within_1pct": np.mean(abs(dist) <= 1),
                         "uncal_abs_p95": np.quantile(abs(unc), 0.95)})
    print("IRI error, % (200 m)\n", pd.DataFrame(rows).round(3))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
