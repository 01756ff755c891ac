"""Measure rpms against answers nobody tuned and write the tables of
``docs/validation.md``.

Run from the repository root::

    python benches/validation.py                 # measure, rewrite docs/validation.md
    python benches/validation.py --print         # measure, print the tables only
    python benches/validation.py --only iri,iso  # some sections (names below)

Every check goes through the public API (``rpms.*``, ``rpms.study``) and
compares it with something computed independently: closed forms, scipy's
integrators, the golden car typed from ASTM E1926, the class values of
ISO 8608. Each section's table replaces what lies between its two markers
in ``docs/validation.md``::

    <!-- validation:NAME -->
    ...
    <!-- /validation:NAME -->

and the ``run`` section records the machine and the time taken. The whole
run takes under a minute on a 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

import rpms
from rpms.study import RoadSpec, Study, run_study

# The independent answers are the tests' own (scipy and analytic oracles).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.metrics.test_roughness import V as V_IRI, golden_car_ss, zoh_iri  # noqa: E402
from tests.vehicles.test_simulation import sampled_sine_response  # noqa: E402

DOC = Path(__file__).resolve().parents[1] / "docs" / "validation.md"
G = 9.80665  #: standard gravity, m/s^2
CAR = rpms.HalfCar.paper()


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


# ------------------------------------------------------------------ modes
#: The paper's car (its Table 3) must give these (the modal check of docs/model.md).
PAPER_MODES_HZ = ("0.8074", "0.9863", "7.953", "8.010")
PAPER_DAMPING = ("0.1912", "0.2497", "0.4591", "0.5196")


def modes() -> str:
    m = CAR.natural_frequencies()
    undamped = CAR.undamped_frequencies()
    rows = [[i + 1, PAPER_MODES_HZ[i], f"{m.frequency_hz[i]:.4f}", PAPER_DAMPING[i],
             f"{m.damping_ratio[i]:.4f}", f"{undamped[i]:.4f}"] for i in range(4)]
    return table(["mode", "expected Hz", "rpms Hz", "expected damping", "rpms damping", "rpms undamped Hz"], rows)


# ---------------------------------------------------------------- solvers
def sine_worst(v_kmh: float, method: str, substeps: int) -> float:
    """Worst steady-state error over 0.5 to 30 m wavelengths and the states,
    relative to each state's amplitude."""
    ss = CAR.state_space()
    v = v_kmh / 3.6
    worst = 0.0
    for lam in (0.5, 2.0, 8.0, 30.0):
        w = 2 * np.pi * v / lam
        road = rpms.Road.sine(lam, 0.01, length=v * 45 + CAR.wheelbase + 0.5)
        res = rpms.simulate(CAR, road, v_kmh, method=method, substeps=substeps)
        amp = sampled_sine_response(ss.A, ss.B, ss.E, w, res.dt, [0, CAR.wheelbase / v])
        k = res.t > 40
        phase = w * res.t[k] + 2 * np.pi * CAR.wheelbase / lam
        want = 0.01 * np.imag(amp[None, :] * np.exp(1j * phase)[:, None])
        worst = max(worst, (np.abs(res.states[k] - want).max(0) / (0.01 * np.abs(amp))).max())
    return worst


def rel(got, want) -> float:
    return float((np.abs(got - want).max(0) / np.sqrt(np.mean(want**2, 0))).max())


def random_road_errors(v_kmh: float) -> tuple[float, float, float]:
    """exact against scipy lsim, rk4 and rk4 x4 against DOP853 at rtol 1e-12,
    class C road, worst state, error over the response's RMS."""
    ss = CAR.state_space()
    A, B, E = ss.A, ss.B, ss.E
    road = rpms.Road.iso8608("C", length=40.0, seed=7)
    ex = rpms.simulate(CAR, road, v_kmh, method="exact", distance=25.0)
    y = ex.wheel_road
    # States x = z + E y, with z' = A z + (A E + B) y for the piecewise-linear y.
    x0 = np.linalg.solve(A, -B @ y[0])
    Gm = A @ E + B
    _, z, _ = signal.lsim((A, Gm, np.eye(8), np.zeros((8, 2))), U=y, T=ex.t, X0=x0 - E @ y[0])

    def rhs(tt, zz, t=ex.t, dt=ex.dt):
        k = min(int(tt / dt), len(t) - 2)
        f = (tt - t[k]) / dt
        return A @ zz + Gm @ ((1 - f) * y[k] + f * y[k + 1])

    sol = solve_ivp(rhs, (0, ex.t[-1]), x0 - E @ y[0], method="DOP853", t_eval=ex.t, rtol=1e-12, atol=1e-15,
                    max_step=ex.dt)
    ref = sol.y.T + y @ E.T
    rk = rpms.simulate(CAR, road, v_kmh, method="rk4", distance=25.0)
    rk4 = rpms.simulate(CAR, road, v_kmh, method="rk4", distance=25.0, substeps=4)
    return rel(ex.states, z + y @ E.T), rel(rk.states, ref), rel(rk4.states, ref)


def rk4_order() -> np.ndarray:
    road = rpms.Road.iso8608("C", length=40.0, seed=11)
    errs = []
    for dt in (0.004, 0.002, 0.001, 0.0005):
        a = rpms.simulate(CAR, road, 30, method="rk4", dt=dt, distance=20.0)
        b = rpms.simulate(CAR, road, 30, method="exact", dt=dt, distance=20.0)
        errs.append(np.abs(a.states - b.states).max())
    return np.log2(np.array(errs[:-1]) / np.array(errs[1:]))


def solvers() -> str:
    rows = []
    for v in (10, 60, 130):
        sines = [sine_worst(v, "exact", 1), sine_worst(v, "rk4", 1), sine_worst(v, "rk4", 4)]
        rand = random_road_errors(v)
        rows.append([v] + [f"{e:.1e}" for e in sines] + [f"{e:.1e}" for e in rand])
    order = ", ".join(f"{o:.2f}" for o in rk4_order())
    return (table(["km/h", "sine: exact", "sine: rk4", "sine: rk4, 4 substeps", "class C: exact vs lsim",
                   "class C: rk4 vs DOP853", "class C: rk4, 4 substeps, vs DOP853"], rows)
            + f"\n\nRK4's observed order of convergence (30 km/h, steps 4 to 0.5 ms): {order}.")


# -------------------------------------------------------------------- IRI
def iri_sines() -> tuple[float, int]:
    """Worst relative error of the steady-state IRI of sines against the
    golden car's frequency response (with the moving average's sinc)."""
    worst, n = 0.0, 0
    for dx in (0.01, 0.025, 0.1, 0.3):
        for lam in (0.5, 1.0, 2.0, 5.0, 12.0, 30.0):
            if lam < 40 * dx:
                continue
            seg = max(1, int(round(60.0 / lam))) * lam
            road = rpms.Road.sine(lam, 0.004, length=6 * seg + 20, dx=dx)
            r = rpms.iri(road, segment=seg)
            base = max(1, round(0.25 / dx)) * dx
            with warnings.catch_warnings():  # scipy's ss -> tf conversion of the golden car
                warnings.simplefilter("ignore", signal.BadCoefficients)
                _, h = signal.freqresp(golden_car_ss(), [2 * np.pi * V_IRI / lam])
            want = 1000 * 2 / np.pi * abs(h[0]) * 2 * np.pi * 0.004 / lam * abs(np.sinc(base / lam))
            worst = max(worst, float(np.max(np.abs(r.segment_iri[2:5] / want - 1))))
            n += 1
    return worst, n


def iri_zoh() -> float:
    """IRI of a class D road against the same procedure written out with
    scipy's zero-order-hold discretisation of the golden car."""
    road = rpms.Road.iso8608("D", length=300.0, dx=0.05, seed=8)
    return abs(rpms.iri(road).iri / zoh_iri(road.elevation, 0.05) - 1)


def iri() -> str:
    sines, n = iri_sines()
    zoh = iri_zoh()
    return table(["check", "result"], [
        [f"IRI of 4 mm sines ({n} cases: 0.5 to 30 m, dx 1 to 30 cm, at least 40 samples per wavelength) "
         "against the golden car's frequency response", f"worst {100 * sines:.2f} %"],
        ["IRI of 300 m of a class D road against a scipy zero-order-hold simulation of the golden car",
         f"{zoh:.1e} relative"],
    ])


# -------------------------------------------------------------- ISO 8608
def iso() -> str:
    wrong, worst = 0, 0.0
    for letter, gd in rpms.ISO_8608_GD_N0.items():
        for seed in range(10):
            c = rpms.classify(rpms.Road.iso8608(letter, seed=seed, length=1000.0, dx=0.05))
            wrong += c.road_class != letter
            worst = max(worst, abs(c.gd_n0 / gd - 1))
    errs, wrong_c = [], 0
    gd_c = rpms.ISO_8608_GD_N0["C"]
    for seed in range(30):
        c = rpms.classify(rpms.Road.iso8608("C", seed=seed, length=1000.0, dx=0.05))
        errs.append(c.gd_n0 / gd_c - 1)
        wrong_c += c.road_class != "C"
    errs = np.abs(errs)
    return table(["roads (1 km at 5 cm)", "misclassified", "Gd(n0) error"], [
        [f"classes A to H, seeds 0 to 9 ({8 * 10} roads)", f"{wrong} of 80", f"worst {100 * worst:.1f} %"],
        ["class C, seeds 0 to 29", f"{wrong_c} of 30",
         f"RMS {100 * np.sqrt(np.mean(errs**2)):.1f} %, worst {100 * errs.max():.1f} % "
         f"({int(np.sum(errs <= 0.2))} of 30 within 20 %)"],
    ])


# ------------------------------------------------------------------ chain
def chain() -> str:
    """Perfect sensors: the measured profile against the filtered true one."""
    rows = []
    for cutoff in (10.0, 20.0):
        alg = rpms.MeasuringAlgorithm(cutoff_wavelength=cutoff)
        row = [f"{cutoff:g} m"]
        for v in (10, 30, 60, 100, 130):
            worst = 0.0
            for seed in (4, 9):
                road = rpms.Road.iso8608("C", length=25.0 + CAR.wheelbase + 0.05, seed=seed)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", rpms.PhysicsWarning)
                    m = rpms.simulate_measurement(CAR, road, v, sensors=rpms.Sensors.perfect(), algorithm=alg)
                worst = max(worst, m.compare().rms_error_mm)
            row.append(f"{worst:.4f}")
        rows.append(row)
    return table(["cut-off", "10 km/h", "30 km/h", "60 km/h", "100 km/h", "130 km/h"], rows)


def pitch() -> str:
    """Braking 100 -> 20 km/h over 100 m with perfect sensors, against the
    same road measured at a constant 60 km/h, without and with a gyro."""
    length = 100.0
    road = rpms.Road.iso8608("C", length=length + CAR.wheelbase + 0.05, seed=2)
    v0, v1 = 100.0, 20.0

    def braking(s):
        return np.sqrt(v0**2 + (v1**2 - v0**2) * np.clip(s / length, 0, 1))

    alg = rpms.MeasuringAlgorithm(cutoff_wavelength=20.0)
    rows = []
    for label, sensors in (("perfect accelerometer and laser", rpms.Sensors.perfect()),
                           ("the same with a pitch-rate gyro", rpms.Sensors(gyro=rpms.Gyro()))):
        kw = dict(sensors=sensors, algorithm=alg, distance=length)
        b = rpms.simulate_measurement(CAR, road, braking, **kw).measured.elevation
        s = rpms.simulate_measurement(CAR, road, 60.0, **kw).measured.elevation
        n = min(b.size, s.size)
        rows.append([label, f"{1e3 * np.sqrt(np.mean((b[:n] - s[:n]) ** 2)):.3f}"])
    sim = rpms.simulate(CAR, road, braking, distance=length)
    peak = -float(np.min(sim.longitudinal_acceleration)) / G
    return (table(["sensors", "RMS difference, mm"], rows)
            + f"\n\nThe braking run decelerates at up to {peak:.2f} g.")


# -------------------------------------------------------------- standards
def standards() -> str:
    road = rpms.Road.iso8608("C", length=200.0, seed=1, dx=0.05)
    z, dx = road.elevation, 0.05
    rng = np.random.default_rng(0)
    lag = int(round(0.10 / dx))
    rows = [
        ["identical profiles", f"{rpms.certification_correlation(z, z, dx):.4f} %"],
        ["0.7 times the profile", f"{rpms.certification_correlation(0.7 * z, z, dx):.4f} %"],
        ["the profile shifted by 10 cm", f"{rpms.certification_correlation(z[lag:], z[:-lag], dx):.4f} %"],
        ["white noise of the profile's RMS", f"{rpms.certification_correlation(rng.normal(0, z.std(), z.size), z, dx):.2f} %"],
    ]
    return table(["200 m of class C at 5 cm, against itself", "certification correlation"], rows)


# ---------------------------------------------------------- paper study
def paper() -> str:
    res = rpms.run_paper_study(rpms.PaperStudy(), progress=False)
    s = res.summary.set_index("speed_kmh")
    rows = []
    for v in s.index:
        r = s.loc[v]
        rows.append([f"{v:g}", f"{r.rms_error_mm:.3f} [{r.rms_error_mm_p5:.3f}, {r.rms_error_mm_p95:.3f}]",
                     f"{r.max_error_mm:.3f}", f"{r.correlation_pct:.3f} [{r.correlation_pct_p5:.3f}, "
                     f"{r.correlation_pct_p95:.3f}]"])
    return table(["km/h", "RMS error mm", "max error mm", "correlation %"], rows)


# ----------------------------------------------------------- white noise
def noise() -> str:
    """White accelerometer noise through the whole chain against the integral
    of its density over the chain's transfer function."""
    density = 100e-6 * G  # 100 ug/sqrt(Hz)
    fs, speed, draws = 1000.0, 60.0 / 3.6, 500

    def study(d, n):
        acc = rpms.Accelerometer(noise_density=d, sample_rate_hz=fs, full_scale=8 * G)
        return Study(draws=n, speeds_kmh=(60.0,), length=1000.0, seed=5, roads=(RoadSpec("B"),),
                     sensors=rpms.Sensors(accelerometer=acc, laser=rpms.LaserSensor(),
                                          encoder=rpms.DistanceEncoder()))

    noisy = run_study(study(density, draws), progress=False).runs.rms_error_mm.to_numpy()
    clean = run_study(study(0.0, 1), progress=False).runs.rms_error_mm.iloc[0]
    measured = np.sqrt(np.mean(noisy**2) - clean**2)
    alg = rpms.MeasuringAlgorithm()
    f = np.geomspace(1e-3, fs / 2, 400_000)
    _, h = signal.sosfreqz(alg.highpass_sos, worN=f / speed, fs=1.0 / alg.dx)
    power = density**2 * np.abs(h) ** 4 * np.sinc(f * alg.dx / speed) ** 2 / (2 * np.pi * f) ** 4
    predicted = 1e3 * np.sqrt(np.trapezoid(power, f))
    return table(["check", "measured", "predicted", "ratio"], [[
        f"white acceleration noise of 100 µg/√Hz at 1 kHz, 60 km/h, 1 km, {draws} draws, against "
        "integral n² \\|H(f)\\|² df (double integration, 1 cm mean, zero-phase high-pass)",
        f"{measured:.5f} mm", f"{predicted:.5f} mm", f"{measured / predicted:.3f}"]])


SECTIONS = {"modes": modes, "solvers": solvers, "iri": iri, "iso": iso, "chain": chain, "pitch": pitch,
            "standards": standards, "paper": paper, "noise": noise}


def replace(text: str, name: str, body: str) -> str:
    """``text`` with what lies between the markers of section ``name``
    replaced by ``body``, set off by blank lines (so that a table ends
    before the closing marker)."""
    pattern = re.compile(rf"(<!-- validation:{name} -->\n).*?(<!-- /validation:{name} -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"{DOC}: no markers for section {name!r}")
    return pattern.sub(lambda m: m.group(1) + "\n" + body + "\n\n" + m.group(2), text)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--print", action="store_true", help="print the tables; leave docs/validation.md alone")
    p.add_argument("--only", default=",".join(SECTIONS), help="comma-separated sections: " + ", ".join(SECTIONS))
    args = p.parse_args(argv)
    names = [n for n in args.only.split(",") if n]
    unknown = set(names) - set(SECTIONS)
    if unknown:
        p.error(f"unknown sections: {', '.join(sorted(unknown))}")
    t_all = time.perf_counter()
    out = {}
    for name in names:
        t0 = time.perf_counter()
        out[name] = SECTIONS[name]()
        print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        if args.print:
            print(f"\n## {name}\n\n{out[name]}")
    total = time.perf_counter() - t_all
    if args.print:
        return
    text = DOC.read_text()
    for name, body in out.items():
        text = replace(text, name, body)
    if len(names) == len(SECTIONS):
        text = replace(text, "run", f"Measured with rpms {rpms.__version__} on Python {platform.python_version()}, "
                                    f"{os.cpu_count()} CPUs ({platform.machine()}); "
                                    f"`python benches/validation.py` took {total:.0f} s.")
    DOC.write_text(text)
    print(f"wrote {DOC} ({total:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
