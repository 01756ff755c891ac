"""The seed paper's sensors against each datasheet sensor set: an `rpms paper`-style
comparison at 10 to 130 km/h.

For every sensor set of ``rpms.sensors.datasheets.PRESETS`` and every speed, the
paper's half car drives the same ISO 8608 class C road; each of ``--draws``
sensor draws is measured and judged against the true profile through the
same chain. Reported per speed and sensor set (Markdown, to stdout or
``--out``):

- RMS error (mm): median and 95th percentile over the draws;
- maximum error (mm): median and 95th percentile of each draw's largest;
- correlation (%): median;
- IRI error (%): 100 (IRI(measured) - IRI(reference)) / IRI(reference),
  median and 95th percentile of its absolute value (IRI after ASTM E1926,
  ``rpms.iri``, of the measured and reference profiles, both through the
  chain's high-pass);
- valid share (%): median share of the profile with a valid laser reading.

Then a per-term budget: for each sensor set, the median RMS error (mm) that
each of its error terms causes alone, all others off. "Off" keeps the
acquisition frame (rates, anti-alias filter, ranges, stand-off, tyre
radius: :data:`FRAME`), so the first row, "sampling alone", is what the
frame itself costs, and each term's row is that frame plus the one term.

Draw ``i`` is run ``i`` of ``--seed`` at every speed (one study per speed),
so the engine's metrics and the IRI of a draw come from the same sensors.

Run:  python examples/compare_presets.py [--quick] [--out FILE]
(default: 200 m, 50 draws, 10/30/60/100/130 km/h, about 5 minutes on 2
cores; --quick: 100 m, 10 draws, 10/60/130 km/h, about a minute). Add
``--surface`` to put every laser over a difficult surface (5 %
drop-outs, 20 mm spikes at 1 per 10 m: ``rpms.sensors.datasheets.on_surface``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

import rpms
import rpms.sensors.datasheets as datasheets
from rpms.sensors.models import TERMS, Sensors
from rpms.study import RoadSpec, Study, run_study

#: Terms that define how the sensors sample rather than what error they
#: add: kept in every budget run, so a term's row is its cost alone.
FRAME = frozenset({"acc_full_scale", "acc_sample_rate_hz", "acc_antialias_order", "acc_antialias_hz",
                   "laser_standoff", "laser_range_min", "laser_range_max", "laser_sample_rate_hz",
                   "encoder_tyre_radius_m"})

#: Terms that only act together, switched on together in the budget (a
#: drop-out length means nothing without drop-outs, nor a spike width
#: without spikes).
TOGETHER = {"laser drop-outs": ("laser_dropout_probability", "laser_dropout_length_m"),
            "laser spikes": ("laser_spike_rate_per_m", "laser_spike_depth_m", "laser_spike_width_m")}

DEFAULTS = {"length": 200.0, "draws": 50, "speeds": (10.0, 30.0, 60.0, 100.0, 130.0), "budget_draws": 10}
QUICK = {"length": 100.0, "draws": 10, "speeds": (10.0, 60.0, 130.0), "budget_draws": 3}
CUTOFF_M = 20.0  #: the paper study's high-pass cut-off wavelength, m


# ------------------------------------------------------------ sensor terms
def _off(info: dict):
    """A term's "off" value as its sensor field takes it."""
    return None if info["optional"] and info["default"] == 0.0 else info["default"]


def with_term(sensors: Sensors, info: dict, value) -> Sensors:
    """``sensors`` with the term ``info`` (a row of ``rpms.sensors.models.TERMS``) set to ``value``."""
    part = getattr(sensors, info["group"])
    if info["element"] is not None:
        pair = list(getattr(part, info["field"]))
        pair[info["element"]] = value
        value = tuple(pair)
    return dataclasses.replace(sensors, **{info["group"]: dataclasses.replace(part, **{info["field"]: value})})


def error_terms(sensors: Sensors) -> list[dict]:
    """The terms of ``sensors`` that add an error (on, and not part of the frame), in table order."""
    return [t for t in TERMS if t["name"] not in FRAME and sensors.term(t["name"]) != _off(t)]


def budget_sets(sensors: Sensors) -> dict[str, Sensors]:
    """"sampling alone" (the frame, every error term off), then each error
    term alone (the terms of a :data:`TOGETHER` group together)."""
    terms = error_terms(sensors)
    frame = sensors
    for t in terms:
        frame = with_term(frame, t, _off(t))
    groups: dict[str, list[dict]] = {}
    for t in terms:
        label = next((g for g, names in TOGETHER.items() if t["name"] in names), t["name"])
        groups.setdefault(label, []).append(t)
    out = {"sampling alone": frame}
    for label, members in groups.items():
        alone = frame
        for t in members:
            alone = with_term(alone, t, sensors.term(t["name"]))
        out[label] = alone
    return out


# -------------------------------------------------------------------- runs
def speed_study(sensors: Sensors, speed: float, args, draws: int) -> Study:
    return Study(roads=(RoadSpec("C", seed=args.road_seed),), vehicles=(("paper", rpms.HalfCar.paper()),),
                 speeds_kmh=(speed,), sensors=sensors, draws=draws, seed=args.seed, length=args.length,
                 algorithm=rpms.MeasuringAlgorithm(cutoff_wavelength=CUTOFF_M))


def engine_runs(study: Study, threads: int):
    res = run_study(study, threads=threads, progress=False)
    if not res.complete:
        raise KeyboardInterrupt
    return res.runs


def case_draws(study: Study):
    """The measured profiles of the study's draws (``rpms.measure_draws``
    over its one case), run ``i`` for draw ``i`` as in the engine."""
    car = study.vehicles[0][1]
    # The case's road: the measured length plus the lead the rear wheel needs, as the study engine builds it.
    road = study.roads[0].build(study.length + float(car.wheel_lags.max()) + 0.05)
    sim = rpms.simulate(car, road, study.speeds_kmh[0], method=study.method, distance=study.length)
    return rpms.measure_draws(sim, study.sensors, study.algorithm, seed=study.seed, runs=range(study.draws))


def iri_errors_pct(study: Study) -> tuple[float, np.ndarray]:
    """The reference's IRI (m/km) and each draw's IRI error (%)."""
    drawn = case_draws(study)
    ref = rpms.iri(drawn.reference).iri
    measured = np.array([rpms.iri(m).iri for m in drawn.measured])
    return ref, 100.0 * (measured - ref) / ref


def summary_row(name: str, speed: float, runs, iri_ref: float, iri_err: np.ndarray) -> dict:
    rms, mx = runs.rms_error_mm.to_numpy(), runs.max_error_mm.to_numpy()
    return {"sensors": name, "speed_kmh": speed, "rms_med": np.median(rms), "rms_p95": np.percentile(rms, 95),
            "max_med": np.median(mx), "max_p95": np.percentile(mx, 95),
            "corr_med": np.median(runs.correlation_pct), "iri_ref": iri_ref,
            "iri_med": np.median(iri_err), "iri_abs_p95": np.percentile(np.abs(iri_err), 95),
            "valid_med": np.median(runs.valid_pct)}


def compare(args, log=lambda msg: None) -> tuple[list[dict], dict[str, dict[str, dict[float, float]]]]:
    """The summary rows and, per sensor set, ``{term: {speed: median RMS mm}}``."""
    rows, budgets = [], {}
    for name in args.presets:
        sensors = datasheets.preset(name)
        if args.surface:
            sensors = sensors.replace(laser=datasheets.on_surface(sensors.laser))
        budgets[name] = {}
        for v in args.speeds:
            t0 = time.perf_counter()
            study = speed_study(sensors, v, args, args.draws)
            runs = engine_runs(study, args.threads)
            rows.append(summary_row(name, v, runs, *iri_errors_pct(study)))
            if args.budget_draws:
                for label, alone in budget_sets(sensors).items():
                    one = engine_runs(speed_study(alone, v, args, args.budget_draws), args.threads)
                    budgets[name].setdefault(label, {})[v] = float(np.median(one.rms_error_mm))
            log(f"{name} at {v:g} km/h: {time.perf_counter() - t0:.1f} s")
    return rows, budgets


# ------------------------------------------------------------------ report
def markdown(args, rows: list[dict], budgets: dict) -> str:
    lines = [
        "# Datasheet sensor sets against the seed paper's sensors",
        "",
        f"The paper's half car on an ISO 8608 class C road (road seed {args.road_seed}), {args.length:g} m measured "
        f"at each speed; {args.draws} sensor draws per speed and sensor set (seed {args.seed}; draw i is run i at "
        f"every speed); chain: quadratic detrend, 1 cm grid, zero-phase Butterworth high-pass at {CUTOFF_M:g} m, "
        "the same on the true profile. Sensor sets: `rpms.sensors.datasheets.PRESETS` (figures and their sources in "
        "`python/rpms/sensors/datasheets.py`)"
        + ("; every laser over a difficult surface (`rpms.sensors.datasheets.on_surface`)." if args.surface
           else "."),
        "",
        "## Accuracy by speed",
        "",
        "RMS and maximum error of measured minus reference profile: median [95th percentile] over the draws. "
        "IRI error: 100 (IRI measured - IRI reference) / IRI reference, median [95th percentile of its absolute "
        "value]. Valid: median share of the profile with a valid laser reading.",
        "",
        "| sensors | speed km/h | RMS error mm | max error mm | correlation % | IRI ref m/km | IRI error % | valid % |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['sensors']} | {r['speed_kmh']:g} | {r['rms_med']:.3f} [{r['rms_p95']:.3f}] "
                     f"| {r['max_med']:.3f} [{r['max_p95']:.3f}] | {r['corr_med']:.3f} | {r['iri_ref']:.3f} "
                     f"| {r['iri_med']:+.2f} [{r['iri_abs_p95']:.2f}] | {r['valid_med']:.1f} |")
    if args.budget_draws:
        speeds = list(args.speeds)
        lines += ["", f"## Error budget: median RMS error (mm) of each term alone ({args.budget_draws} draws)", "",
                  "Each row keeps the acquisition frame (rates, anti-alias filter, ranges) and switches on one "
                  "error term as the preset gives it; \"sampling alone\" is the frame with every error term off.", ""]
        for name, table in budgets.items():
            lines += [f"### {name}", "", "| term | " + " | ".join(f"{v:g} km/h" for v in speeds) + " |",
                      "|---|" + "---|" * len(speeds)]
            for label, by_speed in table.items():
                lines.append(f"| {label} | " + " | ".join(f"{by_speed[v]:.4f}" for v in speeds) + " |")
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


# --------------------------------------------------------------------- CLI
def _speeds(text: str) -> tuple[float, ...]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"speeds: expected comma-separated km/h, got {text!r}") from None
    if not v or not all(np.isfinite(x) and x > 0 for x in v):
        raise argparse.ArgumentTypeError(f"speeds: every speed must be a positive number of km/h, got {text!r}")
    return v


def _presets(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in datasheets.PRESETS]
    if not names or unknown:
        raise argparse.ArgumentTypeError(f"presets: unknown {unknown or text!r}; "
                                         f"known: {', '.join(datasheets.PRESETS)}")
    return names


def _count(low: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = low - 1
        if v < low:
            raise argparse.ArgumentTypeError(f"expected a whole number of at least {low}, got {text!r}")
        return v
    return parse


def _length(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (np.isfinite(v) and v > 11.0):
        raise argparse.ArgumentTypeError(f"length: must be a number of metres above 11 (the IRI's start-up), "
                                         f"got {text!r}")
    return v


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="100 m, 10 draws, 10/60/130 km/h, 3 budget draws")
    p.add_argument("--presets", type=_presets, default=tuple(datasheets.PRESETS), help="comma-separated names")
    p.add_argument("--speeds", type=_speeds, default=None, help="comma-separated km/h")
    p.add_argument("--draws", type=_count(1), default=None, help="sensor draws per speed and set")
    p.add_argument("--budget-draws", type=_count(0), default=None, help="draws per budget row (0: no budget)")
    p.add_argument("--length", type=_length, default=None, help="measured length per speed, m")
    p.add_argument("--seed", type=_count(0), default=0, help="seeds the sensor draws")
    p.add_argument("--road-seed", type=_count(0), default=0, help="seeds the road")
    p.add_argument("--threads", type=_count(0), default=2, help="engine threads (0: all cores)")
    p.add_argument("--surface", action="store_true", help="every laser over a difficult surface")
    p.add_argument("--out", default=None, help="write the Markdown here (atomically) instead of stdout")
    args = p.parse_args(argv)
    base = QUICK if args.quick else DEFAULTS
    for key in ("length", "draws", "speeds", "budget_draws"):
        if getattr(args, key) is None:
            setattr(args, key, base[key])
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    rows, budgets = compare(args, log=lambda msg: print(msg, file=sys.stderr))
    text = markdown(args, rows, budgets)
    if args.out is None:
        sys.stdout.write(text)
    else:
        from rpms.io.files import atomic_text

        with atomic_text(args.out) as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
