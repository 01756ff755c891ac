"""Command line: ``rpms simulate``, ``paper``, ``study``, ``checks``,
``modes``, and the profile toolkit ``measure``, ``iri``, ``classify``,
``convert``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .road import ISO_8608_GD_N0, Road
from .simulation import METHODS, simulate
from .vehicles import FullCar, HalfCar, QuarterCar

VEHICLES = {"half": HalfCar.paper, "quarter": QuarterCar.paper_front, "full": FullCar.paper}


def _vehicle(name: str):
    return VEHICLES[name]()


def _road(args, lead: float) -> Road:
    length = args.length + lead
    if args.road == "iso8608":
        return Road.iso8608(args.road_class, length=length, dx=args.dx, seed=args.seed)
    if args.road == "bump":
        # The seed's validation case: a half-sine bump met 2 m into the run.
        return Road.half_sine_bump(0.05, 0.5, position=lead + 2.0, length=length, dx=args.dx)
    if args.road == "obstacle":
        return Road.rectangular_obstacle(0.02, 0.1, position=lead + 2.0, length=length, dx=args.dx)
    return Road.from_csv(args.road_file)


def _modes_table(vehicle) -> str:
    m = vehicle.natural_frequencies()
    undamped = vehicle.undamped_frequencies()
    lines = ["mode  natural Hz  damping  damped Hz  undamped Hz"]
    for i in range(len(m.frequency_hz)):
        lines.append(
            f"{i + 1:>4}  {m.frequency_hz[i]:>10.4f}  {m.damping_ratio[i]:>7.4f}  "
            f"{m.damped_frequency_hz[i]:>9.4f}  {undamped[i]:>11.4f}"
        )
    return "\n".join(lines)


def cmd_simulate(args) -> int:
    vehicle = _vehicle(args.vehicle)
    road = _road(args, float(vehicle.wheel_lags.max()))
    t0 = time.perf_counter()
    res = simulate(vehicle, road, args.speed, method=args.method, dx=args.dx)
    elapsed = time.perf_counter() - t0
    body = next(b for b in ("x3", "xs", "zs") if b in vehicle.state_names)
    body_dof = vehicle.dof_names.index(body)
    acc = res.accelerations[:, body_dof]
    print(f"vehicle      {type(vehicle).__name__} (paper preset: {args.vehicle})")
    print(f"road         {road.name}, {road.length:.2f} m, rms {np.std(road.elevation) * 1e3:.2f} mm")
    print(f"run          {res.distance[-1]:.2f} m at {args.speed:g} km/h, {len(res.t)} samples, "
          f"dt = {res.dt * 1e3:.4f} ms, method {args.method}")
    print(f"body         rms displacement {np.std(res.state(body)) * 1e3:.3f} mm, "
          f"rms acceleration {np.sqrt(np.mean(acc**2)):.4f} m/s^2")
    fmin = res.tyre_forces.min(axis=0)
    fmax = res.tyre_forces.max(axis=0)
    for i, label in enumerate(res.wheel_names):
        print(f"{label:<5} tyre   force {fmin[i] / 1e3:.3f} to {fmax[i] / 1e3:.3f} kN")
    if np.any(fmin < 0):
        print("warning      a tyre force goes negative: the wheel would leave the road, "
              "which this linear model does not represent")
    print(f"compute      {elapsed * 1e3:.2f} ms")
    print(_modes_table(vehicle))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from .plotting import plot_response

    fig = plot_response(res)
    fig.savefig(out / "simulation.png", dpi=110)
    res.to_pandas().to_csv(out / "simulation.csv", index=False)
    print(f"wrote        {out / 'simulation.png'}, {out / 'simulation.csv'}")
    return 0


def _paper_study(args):
    from .measuring import MeasuringAlgorithm
    from .paper import PaperStudy

    study = PaperStudy.from_toml(args.config) if args.config else PaperStudy()
    changes = {}
    for opt, key in (("road_class", "road_class"), ("length", "length"), ("draws", "draws"),
                     ("seed", "seed"), ("road_seed", "road_seed"), ("method", "method")):
        if getattr(args, opt) is not None:
            changes[key] = getattr(args, opt)
    if args.speeds:
        try:
            changes["speeds_kmh"] = tuple(float(v) for v in args.speeds.split(","))
        except ValueError:
            raise ValueError(f"speeds: expected comma-separated numbers, got {args.speeds!r}") from None
    if args.cutoff is not None:
        a = study.algorithm
        changes["algorithm"] = MeasuringAlgorithm(cutoff_wavelength=args.cutoff, order=a.order,
                                                  lowpass_wavelength=a.lowpass_wavelength, dx=a.dx)
    return study.replace(**changes) if changes else study


def cmd_paper(args) -> int:
    from .paper import run_paper_study, write_outputs

    study = _paper_study(args)
    result = run_paper_study(study, progress=not args.no_progress, threads=args.threads)
    written = write_outputs(result, args.out)
    cols = ["speed_kmh", "correlation_pct", "rms_error_mm", "max_error_mm", "spectral_error_mm"]
    if not result.summary.empty:
        print(result.summary[cols].to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    print(f"cut-off wavelength {study.algorithm.cutoff_wavelength:g} m, {study.draws} draws per speed")
    print("wrote " + ", ".join(str(p) for p in written))
    if not result.complete:
        print("rpms: interrupted; the finished speeds are written", file=sys.stderr)
        return 130
    return 0


def _read_study(path):
    import tomllib

    from .study import Study

    try:
        return Study.from_toml(path)
    except OSError as exc:
        raise ValueError(f"study: cannot read {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"study: {path} is not valid TOML: {exc}") from None


def _save_figure(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    from ._io import publish

    try:
        publish(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)


def _study_sensitivity(study, result, args):
    """The study's sensitivity indices, what they are called and the index
    to plot, reused from the folder when computed there already; None when
    skipped. A random plan's are estimated on a sample of each case's runs
    (``--sensitivity-samples``, see STUDY_SENSITIVITY_SAMPLES)."""
    from .study import sensitivity, sobol_indices

    metric = "rms_error_mm"
    if not args.sensitivity:
        return None
    if study.plan == "sobol":
        return result.answer("sobol.csv", f"sobol:{metric}", lambda: sobol_indices(result, metric))[0], "sobol", "ST"
    if study.draws_per_case < 50:  # too few runs per case for the given-data estimators
        return None
    samples = args.sensitivity_samples
    try:
        table, _ = result.answer("sensitivity.csv", f"delta:{metric}:{samples}",
                                 lambda: sensitivity(result.runs, metric, max_samples=samples,
                                                     progress=not args.no_progress))
    except ValueError as exc:  # e.g. every term fixed
        print(f"rpms: warning: {exc}", file=sys.stderr)
        return None
    return table, "sensitivity", "S1"


def _study_outputs(study, result, args) -> tuple[list[Path], pd.DataFrame]:
    """summary.csv, the band figures, the sensitivity table and figure, and
    report.md, each published whole."""
    from . import plotting
    from ._io import atomic_text, publish
    from .study.answers import study_report

    out = result.out
    summary = result.summary()
    publish(out / "summary.csv", lambda tmp: summary.to_csv(tmp, index=False))
    written = [out / "summary.csv"]
    for metric, label in (("rms_error_mm", "RMS error (mm)"), ("max_error_mm", "max error (mm)")):
        _save_figure(plotting.plot_study_bands(summary, metric, label=label), out / f"bands_{metric}.png")
        written.append(out / f"bands_{metric}.png")
    found = _study_sensitivity(study, result, args)
    indices = None
    if found is not None:
        indices, name, index = found
        _save_figure(plotting.plot_sensitivity(indices, index=index), out / f"{name}.png")
        written += [out / f"{name}.csv", out / f"{name}.png"]
    with atomic_text(out / "report.md") as fh:
        fh.write(study_report(study, summary, indices))
    written.append(out / "report.md")
    return written, summary


def cmd_study(args) -> int:
    from .study import check_size, run_study
    from .study.answers import physics_warnings

    study = _read_study(args.study)
    if args.sensitivity_samples < 50:  # checked before the run, not after it
        raise ValueError(f"sensitivity_samples: must be 50 or more, got {args.sensitivity_samples}")
    out = Path(args.out)
    # rpms study reads the whole table back for its summary: count it.
    check_size(study, args.memory_limit, out=out, table_in_memory=True)
    result = run_study(study, out, threads=args.threads, chunk_size=args.chunk_size,
                       progress=not args.no_progress, new=args.new, memory_limit=args.memory_limit)
    if not result.complete:
        where = f"{result.out}" if result.out == out else f"{result.out} (the study in {out} stays until it completes)"
        print(f"rpms: interrupted; {result.done} of {study.n_runs} runs are saved in {where}; "
              "run the same command to resume", file=sys.stderr)
        return 130
    try:
        written, summary = _study_outputs(study, result, args)
    except KeyboardInterrupt:
        print(f"rpms: interrupted while writing the answers; all {study.n_runs} runs are saved in {out}; "
              "run the same command to write them", file=sys.stderr)
        return 130
    cols = ["vehicle", "road", "speed_kmh", *(["speed_profile"] if study.speed_profiles else []), "runs",
            "rms_error_mm_p50", "rms_error_mm_p95", "correlation_pct_p50", "share_max_error_within_2mm",
            "share_lift_off", "share_acc_saturated", "share_laser_out_of_range"]
    print(summary[cols].to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    for line in physics_warnings(summary):
        print(f"rpms: WARNING: {line}", file=sys.stderr)
    print(f"{study.n_runs} of {study.n_runs} runs in {out} (manifest.json, chunk-*.parquet); wrote "
          + ", ".join(p.name for p in written))
    return 0


SENSOR_PRESETS = {"perfect": "perfect", "paper": "paper", "limits": "paper_limits"}


def cmd_checks(args) -> int:
    from .checks import block_test, bounce_test
    from .sensors import Sensors

    sensors = getattr(Sensors, SENSOR_PRESETS[args.sensors])()
    b = bounce_test(_vehicle(args.vehicle), sensors, force_n=args.force, speed_kmh=args.speed,
                    seed=args.seed, run=args.run)
    print(f"bounce test ({args.sensors} sensors, {args.force:g} N at 1 Hz, encoder at {args.speed:g} km/h): "
          f"body moved {b.body_motion_mm:.1f} mm peak to peak; profile max |z| {b.max_abs_mm:.4f} mm, "
          f"rms {b.rms_mm:.4f} mm -> {'pass' if b.passed(args.tolerance) else 'FAIL'} at {args.tolerance:g} mm")
    print("block test (laser raised by blocks):")
    print(block_test(sensors, seed=args.seed, run=args.run).to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    return 0


def _log_columns(args):
    from .logs import LogColumns

    changes = {}
    for q in ("time", "distance", "speed", "acceleration", "laser"):
        name, unit = getattr(args, f"{q}_column"), getattr(args, f"{q}_unit")
        if name is not None:
            changes[q] = None if name == "" else name
        if unit is not None:
            changes[f"{q}_unit"] = unit
    return LogColumns().replace(**changes)


def cmd_measure(args) -> int:
    from .logs import IRI_CUTOFF_M, process_log
    from .measuring import MeasuringAlgorithm

    alg = MeasuringAlgorithm(cutoff_wavelength=args.cutoff if args.cutoff is not None else IRI_CUTOFF_M)
    res = process_log(args.log, args.out, columns=_log_columns(args), algorithm=alg,
                      segment=args.segment, crg_width=args.crg_width)
    print((Path(args.out) / "summary.txt").read_text(), end="")
    print("wrote " + ", ".join(str(p) for p in res.written))
    return 0


def _one_channel(path, channel: str | None):
    from .profile_io import read_profile

    profiles = read_profile(path)
    names = list(profiles.channels)
    if channel is None:
        return [(n, profiles.channel(n)) for n in names]
    if channel not in names:
        raise ValueError(f"channel: {channel!r} is not in {path} (channels: {', '.join(names)})")
    return [(channel, profiles.channel(channel))]


def _resampled(profile, dx: float | None):
    """The profile on a grid of ``dx`` m (linear interpolation), or as is."""
    if dx is None:
        return profile
    from . import _checks
    from .measuring import Profile

    step = _checks.positive("dx", dx)
    grid = np.arange(profile.distance[0], profile.distance[-1] + 1e-9 * step, step)
    return Profile(grid, np.interp(grid, profile.distance, profile.elevation), name=profile.name)


def cmd_iri(args) -> int:
    from .iri import iri

    for name, prof in _one_channel(args.file, args.channel):
        r = iri(_resampled(prof, args.dx), segment=args.segment, name=name)
        print(f"{name}: IRI {r.iri:.3f} m/km over {prof.length:.2f} m (sample interval {r.dx:g} m)")
        if args.segment is not None:
            print(r.to_pandas().to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0


def cmd_classify(args) -> int:
    from .iso8608 import classify

    for name, prof in _one_channel(args.file, args.channel):
        c = classify(prof)
        print(f"{name}: ISO 8608 class {c.road_class}, Gd(n0) = {c.gd_n0 * 1e6:.2f}e-6 m^3, "
              f"waviness {c.waviness:.2f} (r^2 {c.r_squared:.3f})")
        if args.plot:
            import matplotlib.pyplot as plt

            target = Path(args.plot)
            if len(_one_channel(args.file, args.channel)) > 1:
                target = target.with_name(f"{target.stem}_{name}{target.suffix}")
            fig = c.plot()
            fig.savefig(target, dpi=110)
            plt.close(fig)
            print(f"wrote {target}")
    return 0


def cmd_convert(args) -> int:
    from .profile_io import read_profile, write_profile

    profiles = read_profile(args.input)
    options = {"width": args.width} if Path(args.output).suffix.lower() == ".crg" else {}
    write_profile(args.output, profiles, **options)
    print(f"wrote {args.output}: {len(profiles.channels)} channel(s), {profiles.n} samples at {profiles.dx:g} m")
    return 0


def cmd_modes(args) -> int:
    print(_modes_table(_vehicle(args.vehicle)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rpms", description="Road profile measuring system simulation.")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("simulate", help="drive the paper's car over a road and save a plot")
    s.add_argument("--vehicle", choices=sorted(VEHICLES), default="half")
    s.add_argument("--road", choices=["iso8608", "bump", "obstacle", "file"], default="iso8608")
    s.add_argument("--road-class", choices=sorted(ISO_8608_GD_N0), default="C")
    s.add_argument("--road-file", help="CSV with distance_m, elevation_m columns (with --road file)")
    s.add_argument("--length", type=float, default=25.0, help="run length, m (default 25)")
    s.add_argument("--speed", type=float, default=60.0, help="speed, km/h (default 60)")
    s.add_argument("--dx", type=float, default=0.01, help="spatial step, m (default 0.01)")
    s.add_argument("--method", choices=METHODS, default="rk4")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", default="out", help="output folder (default ./out)")
    s.set_defaults(func=cmd_simulate)

    pp = sub.add_parser("paper", help="the seed paper's study: speeds x sensor-error draws, report and figures")
    pp.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    pp.add_argument("--config", help="TOML study file (see rpms.paper.PaperStudy.from_toml)")
    pp.add_argument("--road-class", dest="road_class", choices=sorted(ISO_8608_GD_N0))
    pp.add_argument("--length", type=float, help="patch length, m (default 25)")
    pp.add_argument("--speeds", help="comma-separated speeds, km/h (default 10,20,...,100)")
    pp.add_argument("--draws", type=int, help="sensor-error draws per speed (default 100)")
    pp.add_argument("--seed", type=int, help="seed of the sensor draws (default 0)")
    pp.add_argument("--road-seed", dest="road_seed", type=int, help="seed of the road (default 0)")
    pp.add_argument("--cutoff", type=float, help="high-pass cut-off wavelength, m (default 20)")
    pp.add_argument("--method", choices=METHODS)
    pp.add_argument("--threads", type=int, default=0, help="worker threads (default: all cores)")
    pp.add_argument("--no-progress", action="store_true", help="no progress bar")
    pp.set_defaults(func=cmd_paper)

    from .study.answers import STUDY_SENSITIVITY_SAMPLES
    from .study.storage import DEFAULT_CHUNK_SIZE

    st = sub.add_parser("study", help="a Monte Carlo study from a TOML file, resumable")
    st.add_argument("study", help="study file (see examples/study_*.toml)")
    st.add_argument("--out", required=True, help="study folder: chunks, manifest, summary")
    st.add_argument("--threads", type=int, default=0, help="worker threads (default: all cores)")
    st.add_argument("--chunk-size", dest="chunk_size", type=int,
                    help=f"runs per chunk file (default {DEFAULT_CHUNK_SIZE}; a resumed study keeps its own)")
    st.add_argument("--new", action="store_true",
                    help="start over, replacing the study in --out once the new one is complete")
    st.add_argument("--memory-limit", dest="memory_limit",
                    help="refuse studies estimated to need more memory, e.g. 4GB "
                         "(default $RPMS_MEMORY_LIMIT or half the machine's memory)")
    st.add_argument("--no-sensitivity", dest="sensitivity", action="store_false",
                    help="skip the sensitivity indices (sensitivity.csv, or sobol.csv for a Sobol plan)")
    st.add_argument("--sensitivity-samples", dest="sensitivity_samples", type=int,
                    default=STUDY_SENSITIVITY_SAMPLES,
                    help="runs sampled per case for the sensitivity indices of a random plan (default "
                         f"{STUDY_SENSITIVITY_SAMPLES}, about 0.5 s per case; the cost grows as its square)")
    st.add_argument("--no-progress", action="store_true")
    st.set_defaults(func=cmd_study)

    c = sub.add_parser("checks", help="bounce and block tests of a sensor set")
    c.add_argument("--sensors", choices=sorted(SENSOR_PRESETS), default="paper")
    c.add_argument("--vehicle", choices=sorted(VEHICLES), default="half")
    c.add_argument("--force", type=float, default=300.0, help="bounce force amplitude, N (default 300)")
    c.add_argument("--speed", type=float, default=10.0, help="encoder speed, km/h (default 10)")
    c.add_argument("--tolerance", type=float, default=0.1, help="bounce pass limit, mm (default 0.1)")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--run", type=int, default=0)
    c.set_defaults(func=cmd_checks)

    me = sub.add_parser("measure", help="a logged run (CSV) to a profile: ERD, CSV, CRG, IRI, ISO 8608 class, plots")
    me.add_argument("log", help="CSV log with a header row (see rpms.logs.LogColumns for the default columns)")
    me.add_argument("--out", required=True, help="output folder")
    me.add_argument("--cutoff", type=float, help="high-pass cut-off wavelength, m (default 91.44, i.e. 300 ft)")
    me.add_argument("--segment", type=float, default=100.0, help="IRI segment length, m (default 100)")
    me.add_argument("--crg-width", dest="crg_width", type=float, default=3.0, help="width of the CRG road, m")
    from .logs import UNITS

    for q, short in (("time", "time"), ("distance", "distance"), ("speed", "speed"),
                     ("acceleration", "acc"), ("laser", "laser")):
        me.add_argument(f"--{short}-column", dest=f"{q}_column",
                        help=f"{q} column name ('' to ignore it)")
        me.add_argument(f"--{short}-unit", dest=f"{q}_unit", choices=sorted(UNITS[q]), help=f"{q} unit")
    me.set_defaults(func=cmd_measure)

    ir = sub.add_parser("iri", help="IRI (m/km) of a profile file (.erd, .csv, .crg)")
    ir.add_argument("file")
    ir.add_argument("--segment", type=float, help="also report per segment of this length, m")
    ir.add_argument("--dx", type=float, help="resample to this sample interval first, m")
    ir.add_argument("--channel", help="only this channel (default: every channel)")
    ir.set_defaults(func=cmd_iri)

    cl = sub.add_parser("classify", help="ISO 8608 class of a profile file (.erd, .csv, .crg)")
    cl.add_argument("file")
    cl.add_argument("--channel", help="only this channel (default: every channel)")
    cl.add_argument("--plot", help="save the PSD against the class bands to this PNG")
    cl.set_defaults(func=cmd_classify)

    cv = sub.add_parser("convert", help="convert a profile file between .erd, .csv and .crg")
    cv.add_argument("input")
    cv.add_argument("output")
    cv.add_argument("--width", type=float, default=3.0, help="road width for .crg output, m (default 3)")
    cv.set_defaults(func=cmd_convert)

    m = sub.add_parser("modes", help="print natural frequencies and damping ratios")
    m.add_argument("--vehicle", choices=sorted(VEHICLES), default="half")
    m.set_defaults(func=cmd_modes)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if getattr(args, "road", None) == "file" and not args.road_file:
        build_parser().error("--road file needs --road-file PATH")
    try:
        return args.func(args)
    except (ValueError, TypeError, OSError) as exc:
        print(f"rpms: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Every command writes its files atomically, so a stop at any point
        # leaves each either as it was or complete.
        print("rpms: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
