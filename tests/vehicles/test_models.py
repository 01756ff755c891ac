"""Vehicle models against docs/model.md section 2 and independent linear algebra."""

import numpy as np
import pytest

import rpms
from rpms import _core

# docs/model.md section 2, modal check (4 significant figures).
NATURAL_HZ = [0.8074, 0.9863, 7.953, 8.010]
DAMPING = [0.1912, 0.2497, 0.4591, 0.5196]
DAMPED_HZ = [0.7925, 0.9551, 7.065, 6.844]
UNDAMPED_HZ = [0.7963, 0.9676, 8.098, 8.131]
HALF_DIGIT = 7e-4  # half a unit in the 4th significant figure, relative


def design_matrices(car):
    """M, C, K, Ky, Cy typed in from docs/model.md, independently of the core."""
    a, b = car.a, car.b

    def pattern(f1, r1, f2, r2):
        return np.array(
            [
                [f1 + f2, 0, -f2, -a * f2],
                [0, r1 + r2, -r2, b * r2],
                [-f2, -r2, f2 + r2, a * f2 - b * r2],
                [-a * f2, b * r2, a * f2 - b * r2, a * a * f2 + b * b * r2],
            ]
        )

    M = np.diag([car.m1, car.m2, car.m3, car.i_pitch])
    K = pattern(car.kf1, car.kr1, car.kf2, car.kr2)
    C = pattern(car.cf1, car.cr1, car.cf2, car.cr2)
    Ky = np.array([[car.kf1, 0], [0, car.kr1], [0, 0], [0, 0]])
    Cy = np.array([[car.cf1, 0], [0, car.cr1], [0, 0], [0, 0]])
    return M, C, K, Ky, Cy


def state_space_of(M, C, K, Ky, Cy):
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros_like(Ky), Mi @ Ky])
    E = np.vstack([np.zeros_like(Cy), Mi @ Cy])
    return A, B, E


def test_paper_car_modes_match_design_table():
    modes = rpms.HalfCar.paper().natural_frequencies()
    np.testing.assert_allclose(modes.frequency_hz, NATURAL_HZ, rtol=HALF_DIGIT)
    np.testing.assert_allclose(modes.damping_ratio, DAMPING, rtol=HALF_DIGIT)
    np.testing.assert_allclose(modes.damped_frequency_hz, DAMPED_HZ, rtol=HALF_DIGIT)
    np.testing.assert_allclose(rpms.HalfCar.paper().undamped_frequencies(), UNDAMPED_HZ, rtol=HALF_DIGIT)


def test_core_eigen_solver_agrees_with_numpy():
    car = rpms.HalfCar.paper()
    core = np.array(_core._testing.core_modes(car._core_model))
    modes = car.natural_frequencies()
    np.testing.assert_allclose(core[:, 0], modes.frequency_hz, rtol=1e-10)
    np.testing.assert_allclose(core[:, 1], modes.damping_ratio, rtol=1e-10)
    np.testing.assert_allclose(core[:, 2], modes.damped_frequency_hz, rtol=1e-10)


def test_matrices_are_those_of_design_md():
    car = rpms.HalfCar(m3=1500.0, a=1.1, b=1.4, cr2=2300.0)
    got = car.matrices()
    for name, want in zip("M C K Ky Cy".split(), design_matrices(car)):
        np.testing.assert_allclose(getattr(got, name), want, rtol=1e-15, err_msg=name)
    A, B, E = car.state_space()
    for got_m, want in zip((A, B, E), state_space_of(*design_matrices(car))):
        np.testing.assert_allclose(got_m, want, rtol=1e-14, atol=1e-12)


def test_mode_shapes_are_eigenvectors():
    car = rpms.HalfCar.paper()
    m = car.natural_frequencies()
    M, C, K = car.matrices()[:3]
    lam = -m.damping_ratio * 2 * np.pi * m.frequency_hz + 2j * np.pi * m.damped_frequency_hz
    for i in range(4):
        phi = m.shapes[:, i]
        residual = (lam[i] ** 2 * M + lam[i] * C + K) @ phi
        assert np.abs(residual).max() < 1e-9 * np.abs(K).max()
        assert np.isclose(np.abs(phi).max(), 1.0)
    # The two tyre-hop modes move mostly one axle each; the body modes the body.
    hop = np.abs(m.shapes[:2, 2:])
    assert hop.max(axis=0).min() > 0.9


def test_quarter_car_presets_are_corners_of_the_half_car():
    car = rpms.HalfCar.paper()
    front, rear = rpms.QuarterCar.paper_front(), rpms.QuarterCar.paper_rear()
    assert front.ms + rear.ms == pytest.approx(car.m3)
    assert front.kt == car.kf1 and rear.ks == car.kr2
    # A corner's body mode sits near the half car's bounce/pitch pair.
    f = front.natural_frequencies().frequency_hz
    assert 0.7 < f[0] < 1.3 and 7 < f[1] < 10


def test_quarter_car_frequency_response_is_textbook():
    q = rpms.QuarterCar(ms=300.0, mu=40.0, ks=20000.0, cs=1500.0, kt=180000.0, ct=0.0)
    f = np.array([0.5, 1.3, 9.0, 20.0])
    s = 2j * np.pi * f
    # Closed form of the two-mass chain: body / road transmissibility.
    zs = q.kt * (q.cs * s + q.ks) / (
        (q.ms * s**2 + q.cs * s + q.ks) * (q.mu * s**2 + q.cs * s + q.ks + q.kt) - (q.cs * s + q.ks) ** 2
    )
    h = q.frequency_response(f)[:, 1, 0]
    np.testing.assert_allclose(h, zs, rtol=1e-12)


@pytest.mark.parametrize(
    "name", ["m1", "m2", "m3", "i_pitch", "kf1", "kr1", "kf2", "kr2", "a", "b"]
)
@pytest.mark.parametrize("value", [-1.0, 0.0, float("nan"), float("inf")])
def test_bad_positive_parameter_is_named(name, value):
    with pytest.raises(ValueError, match=f"^{name}:"):
        rpms.HalfCar(**{name: value})


@pytest.mark.parametrize("name", ["cf1", "cr1", "cf2", "cr2"])
def test_negative_damping_is_refused_but_zero_is_allowed(name):
    with pytest.raises(ValueError, match=f"^{name}: must not be negative"):
        rpms.HalfCar(**{name: -10.0})
    assert getattr(rpms.HalfCar(**{name: 0.0}), name) == 0.0


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError, match="^m3:"):
        rpms.HalfCar(m3="heavy")
    with pytest.raises(TypeError, match="^ks:"):
        rpms.QuarterCar(ks=True)
    with pytest.raises(ValueError, match="^mu:"):
        rpms.QuarterCar(mu=-3)
    # The core validates on its own too, for callers that skip Python.
    with pytest.raises(ValueError, match="^ms:"):
        _core.QuarterCar(ms=-1.0, mu=1.0, ks=1.0, cs=0.0, kt=1.0, ct=0.0)


def test_replace_validates_again():
    car = rpms.HalfCar.paper().replace(m3=1500.0)
    assert car.m3 == 1500.0 and car.m1 == 62.2
    with pytest.raises(ValueError, match="^m3:"):
        car.replace(m3=-5.0)


def test_max_stable_step_is_the_rk4_stability_limit():
    car = rpms.HalfCar.paper()
    h = car.max_stable_step()
    lam = np.linalg.eigvals(car.state_space().A)

    def gain(z):
        return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)

    assert gain(lam * h * 0.999).max() <= 1.0
    assert gain(lam * h * 1.001).max() > 1.0
    # About 2.5 to 2.8 over |lambda|max, as the RK4 stability region says.
    assert 2.5 < h * np.abs(lam).max() < 2.85


# ------------------------------------------------- vehicles describe themselves
@pytest.mark.parametrize("kind", sorted(rpms.vehicles.models.MODELS))
def test_each_model_describes_its_wheels_body_and_tracks_consistently_with_the_core(kind):
    car = rpms.vehicles.models.MODELS[kind].paper()
    assert car.model_kind == kind
    assert len(car.wheel_names) == len(car.wheel_lags) == car.n_wheels == len(car.wheel_tracks)
    assert set(car.wheel_tracks) <= set(car.tracks)
    assert car.body_dof in car.dof_names and car.front_axle_dof in car.dof_names
    # The front axle's wheel is the leading one (lag 0).
    assert car.wheel_lags[0] == 0.0
    assert len(car.track_laterals) == len(car.tracks)
    assert car.is_linear and car.nonlinear_effects == ()


def test_sensor_lever_arm_defaults_to_the_front_axle_and_is_zero_without_pitch():
    half, full, quarter = rpms.HalfCar.paper(), rpms.FullCar.paper(), rpms.QuarterCar.paper()
    assert half.sensor_lever_arm() == half.a == half.front_axle_position
    assert full.sensor_lever_arm(0.2) == 0.2
    assert quarter.sensor_lever_arm() == 0.0 and quarter.sensor_lever_arm(0.5) == 0.0
    assert quarter.front_axle_position == 0.0 and not quarter.pitches
    assert rpms.QuarterCar.paper() == rpms.QuarterCar.paper_front()


def test_full_car_track_laterals_follow_its_front_track_width():
    car = rpms.FullCar(track_front=1.6)
    assert car.track_laterals == (0.8, -0.8)
    assert car.tracks == ("left", "right")


@pytest.mark.parametrize("changes, effects", [
    ({}, ()),
    ({"lift_off": True}, ("lift_off",)),
    ({"bump_gap": 0.02}, ()),  # a gap without a stop stiffness changes nothing
    ({"bump_gap": 0.02, "bump_stiffness": 5e4, "damper_quadratic": 0.5}, ("bump_stiffness", "damper_quadratic")),
])
def test_full_car_nonlinear_effects_agree_with_the_core(changes, effects):
    car = rpms.FullCar(**changes)
    assert car.nonlinear_effects == effects
    assert car.is_linear == bool(car._core_model.is_linear) == (effects == ())
    assert car.linear_part().is_linear
