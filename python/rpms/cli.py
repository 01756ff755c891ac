"""Command line: ``rpms simulate`` and ``rpms modes``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .road import ISO_8608_GD_N0, Road
from .simulation import METHODS, simulate
from .vehicles import HalfCar, QuarterCar

VEHICLES = {"half": HalfCar.paper, "quarter": QuarterCar.paper_front}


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
    body = "x3" if "x3" in vehicle.state_names else "xs"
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
    for i in range(res.tyre_forces.shape[1]):
        label = ("front", "rear")[i] if res.tyre_forces.shape[1] == 2 else "wheel"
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


if __name__ == "__main__":
    sys.exit(main())
