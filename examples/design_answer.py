"""The design answer: which accelerometer and laser pass AASHTO R 56
certification with 95 % probability at 30, 60 and 90 km/h on ISO 8608 class
B to D test sections, calibrated as operators do it and not?

For every sensor set of :data:`rpms.sensors.datasheets.PRESETS` (the paper's
idealised sensors and the three datasheet sets), every road class and both
calibration states, ``rpms.certify`` draws ``--devices`` devices from the
set's specification, drives each 5 repeat runs over a 161 m section at each
speed and counts the devices whose repeatability and accuracy (IRI-filtered
cross-correlation, 92 % and 90 %, see ``rpms.certify``) pass. A set *passes
with 95 % probability* where the estimated pass probability is at least
0.95; the table gives the estimate with its Clopper-Pearson 95 % interval,
so a reader sees how sure the verdict is (with 200 devices the interval is
about +-3 points near 0.95).

Usage::

    python examples/design_answer.py --out out/design_answer            # 200 devices
    python examples/design_answer.py --devices 1000 --sets paper,mems_point

Writes ``design_answer.csv`` (one row per set, calibration, class and speed)
and ``design_answer.md`` (the table the README shows) in ``--out``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from rpms.io.files import atomic_text
from rpms.protocols.calibration import Calibration
from rpms.protocols.certification import Certification, certify
from rpms.sensors.datasheets import PRESETS, on_surface, preset

SPEEDS_KMH = (30.0, 60.0, 90.0)
CLASSES = ("B", "C", "D")
#: The verdict's bar: the estimated probability of passing.
TARGET = 0.95


def sensors_of(name: str, surface: bool):
    """The preset, or with ``surface`` its laser over the difficult surface
    of :func:`rpms.sensors.datasheets.on_surface` (drop-outs and spikes)."""
    sensors = preset(name)
    return sensors.replace(laser=on_surface(sensors.laser)) if surface else sensors


def run(sets, classes, devices: int, threads: int, seed: int, surface: bool = False) -> pd.DataFrame:
    """One certification per (set, class, calibration); one row per speed."""
    rows = []
    for name in sets:
        for road_class in classes:
            for calibrated in (False, True):
                config = Certification(
                    road_class=road_class, speeds_kmh=SPEEDS_KMH, devices=devices, sensors=sensors_of(name, surface),
                    calibration=Calibration.operator() if calibrated else None, seed=seed)
                t0 = time.perf_counter()
                result = certify(config, threads=threads, progress=False)
                if not result.complete:
                    raise KeyboardInterrupt
                elapsed = time.perf_counter() - t0
                print(f"{name:15s} class {road_class} {'calibrated  ' if calibrated else 'uncalibrated'} "
                      f"{elapsed:6.1f} s", file=sys.stderr)
                for r in result.summary.to_dict("records"):
                    rows.append({"sensors": name, "calibrated": calibrated, "road_class": road_class, **r})
    return pd.DataFrame(rows)


def verdict_table(table: pd.DataFrame) -> str:
    """Markdown: a row per set and calibration, a column per class and speed;
    each cell the pass probability (bold where it reaches the target), its
    95 % interval, and the 5th percentiles of accuracy and repeatability (%),
    which show how far the devices stay from the thresholds."""
    cols = [(c, v) for c in dict.fromkeys(table.road_class) for v in dict.fromkeys(table.speed_kmh)]
    head = "| sensors | calibrated | " + " | ".join(f"{c} {v:g} km/h" for c, v in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 2)]
    for (name, calibrated), g in table.groupby(["sensors", "calibrated"], sort=False):
        cells = []
        for c, v in cols:
            r = g[(g.road_class == c) & (g.speed_kmh == v)]
            if r.empty:
                cells.append("")
                continue
            r = r.iloc[0]
            p = f"{r.pass_probability:.2f}"
            cells.append(f"{f'**{p}**' if r.pass_probability >= TARGET else p} "
                         f"[{r.pass_probability_low:.2f}, {r.pass_probability_high:.2f}]; "
                         f"{r.accuracy_pct_p5:.1f} / {r.repeatability_pct_p5:.1f}")
        lines.append(f"| {name} | {'yes' if calibrated else 'no'} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--devices", type=int, default=200, help="devices per certification (default 200)")
    p.add_argument("--sets", default=",".join(PRESETS), help=f"sensor sets (default {','.join(PRESETS)})")
    p.add_argument("--classes", default=",".join(CLASSES), help="ISO 8608 classes of the section (default B,C,D)")
    p.add_argument("--threads", type=int, default=0, help="engine threads (0: all cores)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/design_answer")
    p.add_argument("--from-csv", metavar="CSV", help="only render the table of an earlier design_answer.csv")
    p.add_argument("--surface", action="store_true",
                   help="the lasers over a difficult surface (5 %% drop-outs, 20 mm spikes every 10 m)")
    args = p.parse_args(argv)
    if args.from_csv:
        print(verdict_table(pd.read_csv(args.from_csv)))
        return 0
    sets = [s for s in args.sets.split(",") if s]
    unknown = [s for s in sets if s not in PRESETS]
    if unknown:
        p.error(f"--sets: unknown {unknown}; known: {sorted(PRESETS)}")
    classes = [c for c in args.classes.split(",") if c]
    try:
        table = run(sets, classes, args.devices, args.threads, args.seed, args.surface)
    except KeyboardInterrupt:
        print("stopped; nothing written", file=sys.stderr)
        return 130
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_text(out / "design_answer.csv") as fh:
        table.to_csv(fh, index=False)
    md = (f"Pass probability of AASHTO R 56 certification ({args.devices} devices per cell, 5 repeat runs, "
          f"161 m section; bold: at least {TARGET:.2f}; in brackets the 95 % Clopper-Pearson interval; then "
          "the 5th percentiles of accuracy / repeatability, %, against thresholds of 90 / 92)\n\n"
          + verdict_table(table))
    with atomic_text(out / "design_answer.md") as fh:
        fh.write(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
