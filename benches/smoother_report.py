"""The smoother's report figure: the median RMS error of the measuring chain
and of the smoother against the accuracy limit (rpms.accuracy_bound), 5 to
130 km/h, for the seed paper's sensors and two datasheet presets, on the
paper's half car over 25 m of the study's class C road.

    python benches/smoother_report.py out/smoother_report.png [--draws 40]

Prints the medians (mm) and writes the figure (one panel per sensor set).
The bound counts the noise terms of section 7.1 of docs/model.md; the
scale factors' floor is drawn apart.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

import rpms
import rpms.study
from rpms.sensors.datasheets import PRESETS
from rpms.study.engine import build_batch

SPEEDS_KMH = (5.0, 10.0, 20.0, 30.0, 60.0, 100.0, 130.0)
SENSORS = {"seed paper": rpms.Sensors.paper, "mems_point": PRESETS["mems_point"], "servo_line": PRESETS["servo_line"]}
ALGORITHMS = {"chain": rpms.MeasuringAlgorithm(), "smoother": rpms.MeasuringAlgorithm(method="smoother")}


def medians(sensors, algorithm, draws: int) -> pd.DataFrame:
    """Median RMS error (mm) per speed of ``draws`` runs."""
    study = rpms.study.Study(speeds_kmh=SPEEDS_KMH, sensors=sensors, algorithm=algorithm, draws=draws)
    batch = build_batch(study, standard_metrics=False)
    out = batch.run_range(0, batch.n_runs, 0)
    rms = np.asarray(out["rms_error_mm"]).reshape(len(SPEEDS_KMH), draws)
    return pd.DataFrame({"speed_kmh": SPEEDS_KMH, "rms_error_mm": np.median(rms, axis=1)})


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rpms.plotting import plot_accuracy_bound

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="figure file (PNG)")
    parser.add_argument("--draws", type=int, default=40, help="runs per speed (default 40)")
    args = parser.parse_args()
    fig, axes = plt.subplots(1, len(SENSORS), figsize=(5.5 * len(SENSORS), 4.5), sharey=True)
    rows = []
    for ax, (name, make) in zip(axes, SENSORS.items()):
        sensors = make()
        bound = rpms.accuracy_bound(rpms.HalfCar(), list(SPEEDS_KMH), sensors=sensors)
        achieved = {f"{alg}, median of {args.draws}": medians(sensors, a, args.draws) for alg, a in ALGORITHMS.items()}
        plot_accuracy_bound(bound, ax=ax, achieved=achieved)
        ax.set_title(f"{name} sensors, paper half car")
        for (label, table), alg in zip(achieved.items(), ALGORITHMS):
            rows += [{"sensors": name, "algorithm": alg, "speed_kmh": v, "rms_error_mm": e}
                     for v, e in zip(table["speed_kmh"], table["rms_error_mm"])]
        rows += [{"sensors": name, "algorithm": col.removesuffix("_mm"), "speed_kmh": v, "rms_error_mm": e}
                 for col in ("bound_mm", "model_free_mm", "scale_floor_mm")
                 for v, e in zip(bound.speed_kmh, getattr(bound, col))]
    table = pd.DataFrame(rows).pivot_table(index=["sensors", "algorithm"], columns="speed_kmh", values="rms_error_mm")
    print(table.round(3).to_string())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"figure: {args.out}")


if __name__ == "__main__":
    main()
