"""Benchmarks of one half-car run, the Python-side twin of ``benches/simulate.rs``.

The case: the paper's half car (``rpms.HalfCar.paper()``) driven 25 m at
1 cm steps and 60 km/h (2500 steps, dt = 0.01 / (60 / 3.6) s) over an
ISO 8608 class C road (seed 1). Timed are the Rust core (states only, by
RK4 and by the exact map; RK4 with the derived outputs), the whole public
call ``rpms.simulate``, and two plain numpy versions of the same classical
RK4 for comparison: a step-by-step RK4 loop and the precomputed step map
``x = Phi x + G0 y0 + G1 y1`` that the Rust core uses.

Each numpy benchmark also checks that its states equal the Rust core's RK4
states to 1e-10 of each state's largest magnitude, so every benchmark here
is a test as well.

Run from the repository root (``benches/`` is not in the default
``testpaths``, so name it)::

    pytest benches/ --benchmark-only      # full timing table
    pytest benches/ --benchmark-disable   # each benchmark once, as a correctness check (CI does this)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import rpms
import rpms._core
from rpms.vehicles.simulation import wheel_inputs

SPEED_KMH = 60.0
DX = 0.01  # m, one sample per centimetre of travel
DISTANCE = 25.0  # m
DT = DX / (SPEED_KMH / 3.6)  # s
RTOL = 1e-10  # of each state's largest magnitude over the run

bench = pytest.mark.benchmark(group="halfcar-25m-60kmh")


@dataclass(frozen=True)
class Case:
    car: rpms.HalfCar
    road: rpms.Road
    inputs: np.ndarray  # (n, 2) road height under the front and rear wheel, m
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    x0: np.ndarray  # static equilibrium on inputs[0]
    reference: np.ndarray  # (n, 8) Rust RK4 states


@pytest.fixture(scope="module")
def case() -> Case:
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608("C", length=DISTANCE + car.wheelbase + 0.01, seed=1)
    _, _, inputs = wheel_inputs(car, road, SPEED_KMH, DT, DISTANCE)
    assert inputs.shape == (2501, 2)
    A, B, E = car.state_space()
    x0 = np.linalg.solve(A, -B @ inputs[0])
    reference = rpms._core._testing.simulate_states(car._core_model, inputs, DT, "rk4")
    return Case(car, road, inputs, A, B, E, x0, reference)


def assert_states_match(states: np.ndarray, reference: np.ndarray, rtol: float = RTOL) -> None:
    """Every column within ``rtol`` of that column's largest magnitude."""
    assert states.shape == reference.shape
    scale = np.abs(reference).max(axis=0)
    err = np.abs(states - reference).max(axis=0)
    assert np.all(scale > 0)
    assert np.all(err <= rtol * scale), f"relative error per state: {err / scale}"


# --- plain numpy RK4 -------------------------------------------------------


def rk4_step(A, B, E, x, y0, y1, dt):
    """One classical RK4 step of x' = A x + B y + E y', the road linear from
    y0 to y1 over the step (so y' is constant and the midpoint is the mean)."""
    ydot = (y1 - y0) / dt
    ymid = 0.5 * (y0 + y1)

    def f(x, y):
        return A @ x + B @ y + E @ ydot

    k1 = f(x, y0)
    k2 = f(x + 0.5 * dt * k1, ymid)
    k3 = f(x + 0.5 * dt * k2, ymid)
    k4 = f(x + dt * k3, y1)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def numpy_rk4(A, B, E, inputs, dt, x0):
    """States (n, 8) by a Python loop of RK4 steps from ``x0``."""
    states = np.empty((len(inputs), len(x0)))
    states[0] = x = x0
    for k in range(1, len(inputs)):
        x = rk4_step(A, B, E, x, inputs[k - 1], inputs[k], dt)
        states[k] = x
    return states


def rk4_map(A, B, E, dt):
    """(Phi, G0, G1) with one RK4 step = Phi x + G0 y0 + G1 y1: RK4 is linear
    in (x, y0, y1) for a linear model, so stepping unit vectors gives the
    columns exactly."""
    s, u = B.shape
    zx, zu = np.zeros(s), np.zeros(u)
    phi = np.column_stack([rk4_step(A, B, E, e, zu, zu, dt) for e in np.eye(s)])
    g0 = np.column_stack([rk4_step(A, B, E, zx, e, zu, dt) for e in np.eye(u)])
    g1 = np.column_stack([rk4_step(A, B, E, zx, zu, e, dt) for e in np.eye(u)])
    return phi, g0, g1


def numpy_map_loop(phi, g0, g1, inputs, x0):
    """States (n, 8) by a Python loop of the precomputed step map."""
    states = np.empty((len(inputs), len(x0)))
    states[0] = x = x0
    for k in range(1, len(inputs)):
        x = phi @ x + g0 @ inputs[k - 1] + g1 @ inputs[k]
        states[k] = x
    return states


# --- benchmarks ------------------------------------------------------------


@bench
def test_rust_rk4_states(benchmark, case):
    states = benchmark(rpms._core._testing.simulate_states, case.car._core_model, case.inputs, DT, "rk4")
    assert states.shape == (len(case.inputs), 8)
    np.testing.assert_allclose(states[0], case.x0, rtol=1e-12, atol=1e-15)


@bench
def test_rust_exact_states(benchmark, case):
    states = benchmark(rpms._core._testing.simulate_states, case.car._core_model, case.inputs, DT, "exact")
    # Exact is not RK4; at h|lambda|max = 0.03 they differ by about 1e-8 of
    # each state's range.
    assert_states_match(states, case.reference, rtol=1e-6)


@bench
def test_rust_rk4_full(benchmark, case):
    out = benchmark(rpms._core.simulate, case.car._core_model, case.inputs, DT, "rk4")
    np.testing.assert_array_equal(out["states"], case.reference)
    assert out["tyre_forces"].shape == (len(case.inputs), 2)


@bench
def test_python_api_rk4(benchmark, case):
    result = benchmark(rpms.simulate, case.car, case.road, SPEED_KMH, method="rk4", distance=DISTANCE)
    assert result.dt == pytest.approx(DT, rel=1e-15)
    np.testing.assert_array_equal(result.states, case.reference)


@bench
def test_numpy_rk4(benchmark, case):
    states = benchmark.pedantic(
        numpy_rk4, args=(case.A, case.B, case.E, case.inputs, DT, case.x0), rounds=5, iterations=1
    )
    assert_states_match(states, case.reference)


@bench
def test_numpy_rk4_precomputed_map(benchmark, case):
    phi, g0, g1 = rk4_map(case.A, case.B, case.E, DT)  # built once, not timed
    states = benchmark.pedantic(
        numpy_map_loop, args=(phi, g0, g1, case.inputs, case.x0), rounds=5, iterations=1
    )
    assert_states_match(states, case.reference)
