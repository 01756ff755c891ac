"""Simulation against answers no one tuned: the analytic steady-state sine
response, scipy's lsim and solve_ivp, the RK4 convergence order, statics."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import lsim

import rpms

from tests.vehicles.test_models import design_matrices, state_space_of

CAR = rpms.HalfCar.paper()
DESIGN_A, DESIGN_B, DESIGN_E = state_space_of(*design_matrices(CAR))


def sampled_sine_response(A, B, E, omega, h, wheel_delays, n_alias=400):
    """Complex amplitude of each state at the sample instants when every
    wheel meets the samples of sin(omega t - omega delay) joined by straight
    lines (what the simulator feeds the model).

    The piecewise-linear signal through samples of e^{j w t} has components
    at w_m = w + 2 pi m / h with weights sinc^2(w_m h / 2); all of them look
    like e^{j w t} at the sample instants, so the sampled response is
    sum_m H(j w_m) sinc^2(w_m h / 2). H(s) -> E as s -> inf and the weights sum
    to 1 exactly, so E is taken out of the sum and the rest converges as
    1/m^3.
    """
    m = np.arange(-n_alias, n_alias + 1)
    wm = omega + 2 * np.pi * m / h
    weights = np.sinc(wm * h / (2 * np.pi)) ** 2
    lam, V = np.linalg.eig(A)
    Vi = np.linalg.inv(V)
    u = np.exp(-1j * omega * np.asarray(wheel_delays))
    # (jw I - A)^-1 (B + jw E) - E = (jw I - A)^-1 (B + A E), in modal form.
    rhs = Vi @ ((B + A @ E) @ u)
    modal = rhs[None, :] / (1j * wm[:, None] - lam[None, :])
    return E @ u + V @ (weights @ modal)


@pytest.mark.parametrize("speed_kmh", [10, 60, 130])
@pytest.mark.parametrize("wavelength", [0.5, 2.0, 8.0, 30.0])
def test_sine_steady_state_matches_transfer_function(speed_kmh, wavelength):
    v = speed_kmh / 3.6
    h = 0.01 / v
    omega = 2 * np.pi * v / wavelength
    amplitude = 0.01
    settle, window = 40.0, 5.0  # slowest mode decays as exp(-0.97 t)
    road = rpms.Road.sine(wavelength, amplitude, length=v * (settle + window) + CAR.wheelbase + 0.5)
    want_amp = sampled_sine_response(DESIGN_A, DESIGN_B, DESIGN_E, omega, h, [0.0, CAR.wheelbase / v])
    for method, tol in (("exact", 1e-6), ("rk4", 1e-6 if speed_kmh >= 30 else 2e-5)):
        res = rpms.simulate(CAR, road, speed_kmh, method=method)
        keep = res.t > settle
        # Phase reference: the front wheel starts a wheelbase into the road.
        phase = omega * res.t[keep] + 2 * np.pi * CAR.wheelbase / wavelength
        want = amplitude * np.imag(want_amp[None, :] * np.exp(1j * phase)[:, None])
        err = np.abs(res.states[keep] - want).max(axis=0) / (amplitude * np.abs(want_amp))
        assert err.max() < tol, (method, err)


def test_rk4_substeps_reach_the_transfer_function_at_low_speed():
    # RK4's own truncation error at a 3.6 ms step is what the 2e-5 above
    # allows for; four substeps remove it.
    v = 10 / 3.6
    road = rpms.Road.sine(0.5, 0.01, length=v * 45 + CAR.wheelbase + 0.5)
    res = rpms.simulate(CAR, road, 10, method="rk4", substeps=4)
    omega = 2 * np.pi * v / 0.5
    want_amp = sampled_sine_response(DESIGN_A, DESIGN_B, DESIGN_E, omega, 0.01 / v, [0.0, CAR.wheelbase / v])
    keep = res.t > 40
    phase = omega * res.t[keep] + 2 * np.pi * CAR.wheelbase / 0.5
    want = 0.01 * np.imag(want_amp[None, :] * np.exp(1j * phase)[:, None])
    assert (np.abs(res.states[keep] - want).max(axis=0) / (0.01 * np.abs(want_amp))).max() < 1e-6


def random_road(seed=7, length=40.0):
    return rpms.Road.iso8608("C", length=length, seed=seed)


def relative_error(got, want):
    rms = np.sqrt(np.mean(want**2, axis=0))
    return np.abs(got - want).max(axis=0) / rms


@pytest.mark.parametrize("speed_kmh", [10, 60, 130])
def test_exact_method_agrees_with_scipy_lsim(speed_kmh):
    res = rpms.simulate(CAR, random_road(), speed_kmh, method="exact", distance=25.0)
    A, B, E = DESIGN_A, DESIGN_B, DESIGN_E
    y = res.wheel_road
    # lsim takes no input-rate term: with z = x - E y, z' = A z + (A E + B) y.
    x0 = np.linalg.solve(A, -B @ y[0])
    system = (A, A @ E + B, np.eye(8), np.zeros((8, 2)))
    _, z, _ = lsim(system, U=y, T=res.t, X0=x0 - E @ y[0], interp=True)
    x = z + y @ E.T
    assert relative_error(res.states, x).max() < 1e-9


@pytest.mark.parametrize("speed_kmh,substeps,tol", [(10, 1, 1e-4), (10, 4, 1e-6), (60, 1, 1e-6), (130, 1, 1e-6)])
def test_rk4_agrees_with_scipy_dop853(speed_kmh, substeps, tol):
    """RK4 at 1 cm against an adaptive 8th-order solution. At 10 km/h one RK4
    step per centimetre (3.6 ms, h|lambda|max = 0.18) leaves a truncation
    error of about 5e-5 of the axle-velocity RMS (see the convergence test);
    four substeps per sample take it below 1e-6."""
    res = rpms.simulate(CAR, random_road(), speed_kmh, method="rk4", distance=25.0, substeps=substeps)
    A, B, E = DESIGN_A, DESIGN_B, DESIGN_E
    t, y = res.t, res.wheel_road
    G = A @ E + B

    def rhs(tt, z):
        k = min(int(tt / res.dt), len(t) - 2)
        w = (tt - t[k]) / res.dt
        return A @ z + G @ ((1 - w) * y[k] + w * y[k + 1])

    x0 = np.linalg.solve(A, -B @ y[0])
    sol = solve_ivp(
        rhs, (0.0, t[-1]), x0 - E @ y[0], method="DOP853", t_eval=t, rtol=1e-12, atol=1e-15, max_step=res.dt
    )
    assert sol.success
    x = sol.y.T + y @ E.T
    assert relative_error(res.states, x).max() < tol


def test_rk4_observed_order_is_four():
    # Same piecewise-linear input for both methods at each step, so the
    # difference is RK4's truncation alone.
    road = random_road(seed=11)
    errs = []
    steps = [0.004, 0.002, 0.001, 0.0005]
    for dt in steps:
        a = rpms.simulate(CAR, road, 30, method="rk4", dt=dt, distance=20.0)
        b = rpms.simulate(CAR, road, 30, method="exact", dt=dt, distance=20.0)
        errs.append(np.abs(a.states - b.states).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.2), (errs, orders)


def test_free_response_order_against_matrix_exponential():
    from scipy.linalg import expm

    # Initial bounce decaying on a flat road; the front wheel sits on a 0.1 m
    # plateau that ends at once, so the car is released from equilibrium.
    errs = []
    for dt in (0.008, 0.004, 0.002):
        road = rpms.Road.from_arrays([0.0, 1.0, 1.0 + 1e-9, 60.0], [0.0, 0.0, 0.0, 0.0])
        res = rpms.simulate(CAR, road, 36, method="rk4", dt=dt, distance=20.0)
        assert np.all(res.states == 0.0)
        x0 = np.zeros(8)
        x0[2], x0[3] = 0.02, 0.01
        from rpms import _core

        phi = _core._testing.step_map(CAR._core_model, dt, "rk4")[0]
        x = x0.copy()
        n = int(round(1.0 / dt))
        for _ in range(n):
            x = phi @ x
        errs.append(np.abs(x - expm(DESIGN_A * n * dt) @ x0).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.2), orders


def test_flat_road_gives_exactly_zero_motion():
    for vehicle in (CAR, rpms.QuarterCar.paper_front()):
        for method in ("rk4", "exact"):
            res = rpms.simulate(vehicle, rpms.Road.flat(40.0), 50, method=method)
            assert np.all(res.states == 0.0)
            assert np.all(res.accelerations == 0.0)
            assert np.all(res.suspension_deflections == 0.0)


def test_front_step_gives_the_static_position_the_stiffnesses_predict():
    # Creep onto a 40 mm step with the front wheel only (the run stops before
    # the rear wheel reaches it); settled, the state solves K q = Ky y.
    road = rpms.Road.step(0.04, position=CAR.wheelbase + 0.2, length=2 * CAR.wheelbase + 0.5)
    res = rpms.simulate(CAR, road, 0.3, method="exact", dx=0.002, distance=CAR.wheelbase - 0.1)
    assert res.t[-1] > 25  # the slowest mode decays as exp(-0.97 t)
    M, C, K, Ky, Cy = design_matrices(CAR)
    q = np.linalg.solve(K, Ky @ np.array([0.04, 0.0]))
    np.testing.assert_allclose(res.states[-1, :4], q, atol=2e-8)
    np.testing.assert_allclose(res.states[-1, 4:], 0.0, atol=2e-8)
    # Two supports make the car statically determinate: springs unloaded,
    # tyre forces back at their static values.
    np.testing.assert_allclose(res.suspension_deflections[-1], 0.0, atol=2e-8)
    g = 9.80665
    L = CAR.wheelbase
    static = [(CAR.m1 + CAR.m3 * CAR.b / L) * g, (CAR.m2 + CAR.m3 * CAR.a / L) * g]
    np.testing.assert_allclose(res.tyre_forces[-1], static, rtol=1e-8)


def test_quarter_car_step_settles_at_the_step_height():
    q = rpms.QuarterCar.paper_front()
    road = rpms.Road.step(0.03, position=0.5, length=15.0)
    res = rpms.simulate(q, road, 2.0, method="exact")
    np.testing.assert_allclose(res.states[-1], [0.03, 0.03, 0.0, 0.0], atol=1e-8)
    # The whole body history against the textbook transmissibility of the
    # two-mass chain, integrated by scipy for the same (linearly joined) input.
    from scipy.signal import lsim

    ns, ds = [q.cs, q.ks], [q.ms, q.cs, q.ks]
    nt, dt_ = [q.ct, q.kt], [q.mu, q.cs + q.ct, q.ks + q.kt]
    num = np.polymul(ns, nt)
    den = np.polysub(np.polymul(ds, dt_), np.polymul(ns, ns))
    _, body, _ = lsim((num, den), U=res.front_road, T=res.t, interp=True)
    assert np.abs(body - res.state("xs")).max() < 1e-9 * 0.03
    assert res.state("xs").max() > 0.03  # the body overshoots the step


def test_rear_wheel_sees_the_front_road_a_wheelbase_later():
    road = random_road(seed=3)
    res = rpms.simulate(CAR, road, 72, distance=30.0)
    lag_samples = int(round(CAR.wheelbase / 0.01))
    np.testing.assert_allclose(res.rear_road[lag_samples:], res.front_road[:-lag_samples], atol=1e-12)
    # The run starts with the rear wheel on the first sample of the road.
    assert res.rear_road[0] == road.elevation[0]
    np.testing.assert_allclose(res.front_position[0], CAR.wheelbase)


def test_sampling_is_one_centimetre_whatever_the_speed():
    road = random_road()
    for v in (10, 100):
        res = rpms.simulate(CAR, road, v, distance=25.0)
        np.testing.assert_allclose(np.diff(res.distance), 0.01, rtol=1e-9)
        assert res.dt == pytest.approx(0.01 / (v / 3.6))
        assert len(res.t) == 2501
    res = rpms.simulate(CAR, road, 30, dt=0.004, distance=25.0)
    np.testing.assert_allclose(np.diff(res.t), 0.004)


def test_accelerations_and_forces_are_consistent_with_states():
    res = rpms.simulate(CAR, random_road(), 60, distance=25.0)
    A, B, E = DESIGN_A, DESIGN_B, DESIGN_E
    xdot = res.states @ A.T + res.wheel_road @ B.T + res.wheel_road_rate @ E.T
    np.testing.assert_allclose(res.accelerations, xdot[:, 4:], atol=1e-10)
    # Velocity states are the derivative of the positions (central
    # difference, second order in dt).
    v_fd = np.gradient(res.states[:, 2], res.dt)
    assert np.abs(v_fd[1:-1] - res.states[1:-1, 6]).max() < 1e-3 * np.abs(res.states[:, 6]).max()
    # Vertical force balance of the whole car: tyre forces minus weight
    # equal the sum of m * acceleration.
    g = 9.80665
    masses = np.array([CAR.m1, CAR.m2, CAR.m3])
    lhs = res.tyre_forces.sum(axis=1) - masses.sum() * g
    np.testing.assert_allclose(lhs, res.accelerations[:, :3] @ masses, atol=1e-6)


# ---------------------------------------------------------------- bad input
def test_bad_speed_dt_dx_and_method_are_named():
    road = random_road()
    for v in (0.0, -10.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="^speed_kmh:"):
            rpms.simulate(CAR, road, v)
    with pytest.raises(TypeError, match="^speed_kmh:"):
        rpms.simulate(CAR, road, "fast")
    with pytest.raises(ValueError, match="^dt:"):
        rpms.simulate(CAR, road, 60, dt=-0.001)
    with pytest.raises(ValueError, match="^dx:"):
        rpms.simulate(CAR, road, 60, dx=0.0)
    with pytest.raises(ValueError, match="^dt: give either"):
        rpms.simulate(CAR, road, 60, dx=0.01, dt=0.001)
    with pytest.raises(ValueError, match="^method:"):
        rpms.simulate(CAR, road, 60, method="euler")
    with pytest.raises(ValueError, match="^substeps:"):
        rpms.simulate(CAR, road, 60, substeps=0)
    with pytest.raises(ValueError, match="^substeps:"):
        rpms.simulate(CAR, road, 60, method="exact", substeps=3)


def test_unstable_rk4_step_is_refused_with_the_largest_stable_step():
    road = rpms.Road.iso8608("C", length=200.0)
    with pytest.raises(ValueError, match=r"^dt: .*unstable.*largest stable step is 5\.20\d*e-2 s"):
        rpms.simulate(CAR, road, 60, dt=0.06)
    # Creeping at 0.5 km/h with 1 cm samples is a 72 ms step: also unstable.
    with pytest.raises(ValueError, match="^dt:"):
        rpms.simulate(CAR, road, 0.5)
    # The exact method and a split RK4 step both handle it.
    rpms.simulate(CAR, road, 0.5, method="exact", distance=1.0)
    rpms.simulate(CAR, road, 0.5, method="rk4", substeps=2, distance=1.0)


def test_short_road_and_wrong_types():
    short = rpms.Road.flat(2.0)
    with pytest.raises(ValueError, match="^road: .*shorter than the wheelbase"):
        rpms.simulate(CAR, short, 60)
    with pytest.raises(ValueError, match="^road: .*shorter than the wheelbase"):
        rpms.simulate(CAR, rpms.Road.flat(10.0), 60, distance=8.0)
    with pytest.raises(ValueError, match="^distance:"):
        rpms.simulate(CAR, rpms.Road.flat(10.0), 60, distance=-1.0)
    with pytest.raises(TypeError, match="^road:"):
        rpms.simulate(CAR, np.zeros(100), 60)
    with pytest.raises(TypeError, match="^vehicle:"):
        rpms.simulate("car", short, 60)


def test_core_rejects_bad_arrays_and_turns_panics_into_exceptions():
    from rpms import _core

    with pytest.raises(ValueError, match="^inputs:"):
        _core.simulate(CAR._core_model, np.zeros((10, 3)), 0.001, "rk4")
    bad = np.zeros((10, 2))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="^road:"):
        _core.simulate(CAR._core_model, bad, 0.001, "rk4")
    with pytest.raises(TypeError, match="^vehicle:"):
        _core.simulate(object(), np.zeros((10, 2)), 0.001, "rk4")
    with pytest.raises(RuntimeError, match="internal error in rpms core"):
        _core._testing._panic_for_test()


# ---------------------------------------------------------- result object
def test_result_table_and_plots():
    import matplotlib.pyplot as plt

    res = rpms.simulate(CAR, random_road(), 60, distance=10.0)
    df = res.to_pandas()
    assert len(df) == len(res.t) == 1001
    for col in ("t_s", "distance_m", "front_road_m", "rear_road_m", "x3_m", "theta_rad",
                "theta_ddot_rad_s2", "front_tyre_force_N", "rear_suspension_deflection_m"):
        assert col in df.columns
    np.testing.assert_array_equal(df["x3_m"].to_numpy(), res.state("x3"))
    with pytest.raises(KeyError):
        res.state("x9")
    fig = res.plot()
    assert fig.axes and fig.axes[0].get_xlabel().startswith("distance")
    fig2, ax = plt.subplots()
    assert res.plot(ax=ax, x="time") is fig2
    assert ax.get_xlabel() == "time (s)"
    from rpms.plotting import plot_response

    assert len(plot_response(res).axes) >= 3
    plt.close("all")


def test_quarter_car_result_has_no_rear_road():
    res = rpms.simulate(rpms.QuarterCar.paper_front(), random_road(), 40, distance=10.0)
    assert res.rear_road is None
    assert res.states.shape == (1001, 4)
    assert "wheel_tyre_force_N" in res.to_pandas().columns


# ------------------------------------------------- speed profiles as plain numbers
def test_a_constant_speed_function_broadcasts_like_an_array_valued_one():
    road = rpms.Road.iso8608("C", length=20.0, seed=3)
    plain = rpms.simulate(CAR, road, lambda s: 60.0)
    array = rpms.simulate(CAR, road, lambda s: np.full(np.shape(s), 60.0))
    np.testing.assert_array_equal(plain.states, array.states)
    np.testing.assert_allclose(plain.speeds, 60.0 / 3.6)


def test_speed_from_time_takes_a_plain_number():
    distance, speed = rpms.vehicles.simulation.speed_from_time(lambda t: 36.0, 2.0, dt=0.01)
    np.testing.assert_allclose(speed, 36.0)
    assert distance[-1] == pytest.approx(20.0)


def test_a_speed_function_returning_text_names_the_parameter():
    road = rpms.Road.iso8608("C", length=20.0, seed=3)
    with pytest.raises(TypeError, match="^speed_kmh: the profile must return numbers"):
        rpms.simulate(CAR, road, lambda s: "fast")


# ------------------------------------------------- memory refused up front
def test_run_memory_estimate_counts_every_per_sample_array():
    road = rpms.Road.iso8608("C", length=12.0, seed=1)
    res = rpms.simulate(rpms.FullCar.paper(), road, 60.0)
    held = sum(a.nbytes for a in (res.t, res.distance, res.front_position, res.wheel_road, res.wheel_road_rate,
                                  res.states, res.accelerations, res.tyre_forces, res.suspension_deflections,
                                  res.speeds, res.longitudinal_acceleration))
    estimate = rpms.vehicles.simulation.run_memory_bytes(res.vehicle, res.t.size)
    assert held <= estimate <= 1.25 * held


@pytest.mark.parametrize("speed", [60.0, lambda s: 60.0])
def test_simulate_refuses_a_run_over_the_memory_limit_before_running_it(monkeypatch, speed):
    def must_not_run(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(rpms.vehicles.simulation._core, "simulate", must_not_run)
    monkeypatch.setattr(rpms.vehicles.simulation._core, "simulate_time_stepped", must_not_run)
    road = rpms.Road.iso8608("C", length=30.0, seed=1)
    with pytest.raises(ValueError, match=r"^distance: needs about .* over the limit of 1\.95 KiB"):
        rpms.simulate(CAR, road, speed, memory_limit="2000B")
    with pytest.raises(ValueError, match="^memory_limit: expected a size"):
        rpms.simulate(CAR, road, speed, memory_limit="lots")


def test_simulate_memory_limit_defaults_to_the_environment(monkeypatch):
    road = rpms.Road.iso8608("C", length=30.0, seed=1)
    monkeypatch.setenv("RPMS_MEMORY_LIMIT", "100kB")
    with pytest.raises(ValueError, match="^distance: needs about"):
        rpms.simulate(CAR, road, 60.0)
    assert rpms.simulate(CAR, road, 60.0, memory_limit="1GB").t.size > 2000


def test_a_road_generator_refuses_a_length_that_cannot_fit():
    with pytest.raises(ValueError, match=r"^length: needs about 5\.82 TiB"):
        rpms.Road.iso8608("C", length=1e9)
