"""Prints the verification figures quoted in the README.

Run from the repository root: ``python benches/accuracy.py``. Each figure is
the worst case over the states, as a fraction of the reference: the same
comparisons the tests assert, reported as numbers.
"""

import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.signal import lsim

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rpms  # noqa: E402
from tests.vehicles.test_simulation import DESIGN_A, DESIGN_B, DESIGN_E, sampled_sine_response  # noqa: E402

CAR = rpms.HalfCar.paper()


def modal_table():
    m = CAR.natural_frequencies()
    print("modes (Hz, damping ratio):", np.round(m.frequency_hz, 4), np.round(m.damping_ratio, 4))
    print("undamped (Hz):", np.round(CAR.undamped_frequencies(), 4))


def sine_errors():
    print("sine steady state vs analytic (max over states, relative to amplitude):")
    for v_kmh in (10, 60, 130):
        v = v_kmh / 3.6
        row = []
        for method, sub in (("exact", 1), ("rk4", 1), ("rk4", 4)):
            worst = 0.0
            for lam in (0.5, 2.0, 8.0, 30.0):
                w = 2 * np.pi * v / lam
                road = rpms.Road.sine(lam, 0.01, length=v * 45 + CAR.wheelbase + 0.5)
                res = rpms.simulate(CAR, road, v_kmh, method=method, substeps=sub)
                amp = sampled_sine_response(DESIGN_A, DESIGN_B, DESIGN_E, w, res.dt, [0, CAR.wheelbase / v])
                k = res.t > 40
                ph = w * res.t[k] + 2 * np.pi * CAR.wheelbase / lam
                want = 0.01 * np.imag(amp[None, :] * np.exp(1j * ph)[:, None])
                worst = max(worst, (np.abs(res.states[k] - want).max(0) / (0.01 * np.abs(amp))).max())
            row.append(f"{method}{'' if sub == 1 else f' x{sub}'} {worst:.1e}")
        print(f"  {v_kmh:>3} km/h: " + ", ".join(row))


def rel(got, want):
    return (np.abs(got - want).max(0) / np.sqrt(np.mean(want**2, 0))).max()


def scipy_errors():
    road = rpms.Road.iso8608("C", length=40.0, seed=7)
    A, B, E = DESIGN_A, DESIGN_B, DESIGN_E
    print("random road, error / response RMS (worst state):")
    for v_kmh in (10, 60, 130):
        ex = rpms.simulate(CAR, road, v_kmh, method="exact", distance=25.0)
        y = ex.wheel_road
        x0 = np.linalg.solve(A, -B @ y[0])
        _, z, _ = lsim((A, A @ E + B, np.eye(8), np.zeros((8, 2))), U=y, T=ex.t, X0=x0 - E @ y[0])
        G = A @ E + B

        def rhs(tt, zz, t=ex.t, dt=ex.dt):
            k = min(int(tt / dt), len(t) - 2)
            w = (tt - t[k]) / dt
            return A @ zz + G @ ((1 - w) * y[k] + w * y[k + 1])

        sol = solve_ivp(rhs, (0, ex.t[-1]), x0 - E @ y[0], method="DOP853", t_eval=ex.t,
                        rtol=1e-12, atol=1e-15, max_step=ex.dt)
        ref = sol.y.T + y @ E.T
        rk = rpms.simulate(CAR, road, v_kmh, method="rk4", distance=25.0)
        rk4s = rpms.simulate(CAR, road, v_kmh, method="rk4", distance=25.0, substeps=4)
        print(f"  {v_kmh:>3} km/h: exact vs lsim {rel(ex.states, z + y @ E.T):.1e}, "
              f"rk4 vs DOP853 {rel(rk.states, ref):.1e}, rk4 x4 vs DOP853 {rel(rk4s.states, ref):.1e}")


def rk4_order():
    road = rpms.Road.iso8608("C", length=40.0, seed=11)
    errs = []
    for dt in (0.004, 0.002, 0.001, 0.0005):
        a = rpms.simulate(CAR, road, 30, method="rk4", dt=dt, distance=20.0)
        b = rpms.simulate(CAR, road, 30, method="exact", dt=dt, distance=20.0)
        errs.append(np.abs(a.states - b.states).max())
    print("rk4 observed order:", np.round(np.log2(np.array(errs[:-1]) / np.array(errs[1:])), 3))


if __name__ == "__main__":
    modal_table()
    sine_errors()
    scipy_errors()
    rk4_order()
