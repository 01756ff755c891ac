"""The smoother's state model: the vehicle, the road under its wheels and the
accelerometer's slow errors, as one linear system that a Kalman filter with a
Rauch-Tung-Striebel backward pass runs over (``docs/model.md`` section 7.2;
the passes run in the Rust core, ``rpms_core::chain::smoother``).

States, continuous in time (SI units):

- the vehicle's ``xi = x - E y`` (``x`` its states, ``y`` the road under its
  wheels, ``E`` the road-rate input of ``x' = A x + B y + E y'``), so that
  ``xi' = A xi + (A E + B) y`` needs no road rate;
- the road under the laser, and one road per wheel that does not ride under
  the laser (the rear wheel of a half car), each a first-order process in
  distance, ``r' = -alpha r + w`` per metre with ``E[w w] = q`` per metre:
  ISO 8608's ``Gd(n0) (n / n0)^-2`` flattened below
  :data:`rpms.roads.road.ROAD_FLAT_BELOW` has ``alpha = 2 pi n_l``
  and ``q = 2 pi^2 Gd(n0) n0^2``. At ``v`` m/s it moves by ``-alpha v r``
  per second with intensity ``q v``, so a standstill freezes it;
- the accelerometer's bias (a random walk of the datasheet's rate random
  walk, plus its bias instability as a random walk of the same variance
  after :data:`FLICKER_HORIZON_S`), its drift rate if the sensor has one,
  and the laser's mounting offset;
- with a pitch-rate gyro (:class:`rpms.Gyro`), its bias, a constant;
- on a record whose speed varies, for a vehicle the braking pitches, the
  laser's and the accelerometer's scale errors, constants read through
  what the braking drives (the body's dive, and its acceleration), which
  the encoder's acceleration gives, so their coefficients depend on the
  sampling alone;
- with a ``tolerance``, one acceleration error per degree of freedom (below).

Measurements: the accelerometer with gravity removed, ``c (A xi + (A E + B)
y)_rates + b``, and the laser, ``c xi_positions - r_laser + offset``, with
``c`` the body point over the sensors, and a gyro's, the body's pitch rate
plus its bias. A wheel behind the laser meets road
the laser saw before, which a filter cannot look back at: its road gets a
pseudo-measurement, the measuring chain's raw profile (the accelerometer
integrated twice less the laser, detrended) at the wheel, wherever the
laser has been there. That profile's errors are long waves, to which the
body over the laser's axle is blind (at long wavelengths it follows that
axle's road alone); without it, the rear road unknown adds a term of the
same order as the laser's view of the body's lag, and the model gains little.

A vehicle known only within a relative ``tolerance`` of its parameters gets,
per degree of freedom, an acceleration error: a first-order Gauss-Markov
process with the degree's own undamped frequency as bandwidth and
``tolerance`` times the degree's RMS acceleration on the road as RMS value.
This is an engineering approximation, not the exact (coloured,
multiplicative) effect of wrong parameters; it makes the smoother lean on
the accelerometer where the model is unsure.

References
----------
.. [1] H. E. Rauch, F. Tung, C. T. Striebel, "Maximum likelihood estimates
   of linear dynamic systems", AIAA J. 3(8), 1965.
.. [2] D. Simon, *Optimal State Estimation*, Wiley, 2006, ch. 9.
.. [3] C. F. Van Loan, "Computing integrals involving the matrix
   exponential", IEEE Trans. Autom. Control 23(3), 1978.
.. [4] ISO 8608:2016, road profile displacement spectra.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from rpms import _core, _validation
from rpms.roads.road import ISO_8608_N0, ROAD_FLAT_BELOW, road_spectrum
from rpms.sensors.noise import FLICKER_FLOOR, acc_white_terms, laser_sample_var, mean_square as _mean_square

#: Horizon (s) over which a random walk stands in for the accelerometer's
#: flicker (bias instability) with the same variance: about a long record.
FLICKER_HORIZON_S = 100.0
#: Least laser noise the filter assumes, m (0.1 um): a noiseless laser (the
#: seed paper's) would make the filter's innovation singular.
LASER_FLOOR_M = 1e-7
#: Least accelerometer noise the filter assumes for an accelerometer
#: without any, m/s^2 per sample (1e-6 m/s^2, 0.1 ug), so that its
#: innovation is regular; with both sensors at their floors the covariance
#: recursions lose their precision (a warning says so).
ACC_FLOOR = 1e-6
#: Prior standard deviation of the laser's offset after its mean reading is
#: taken out, m.
OFFSET_PRIOR_M = 0.05
#: Standard deviation of the chain's raw profile as a measurement of the
#: road under a wheel behind the laser, m (the results do not change from
#: 0.01 to 1 mm).
PSEUDO_SD_M = 1e-4
#: Prior standard deviation of an accelerometer bias the datasheet leaves
#: unspecified, m/s^2.
BIAS_PRIOR = 0.5
#: Prior standard deviation of a gyro's bias beyond the one it is given,
#: rad/s (0.01 rad/s, 0.6 deg/s: an assumed order for an uncalibrated MEMS
#: rate gyro, not a datasheet figure).
GYRO_BIAS_PRIOR = 0.01
#: Least gyro noise the filter assumes, rad/s per sample (about the best
#: real per-sample noise at 1 cm): an ideal gyro makes the innovation
#: singular, and one far below this the covariance recursions imprecise
#: under braking (1e-6 rad/s gave 4 mm where 1e-4 gives 0.8 mm).
GYRO_FLOOR = 1e-4


def _sensor_noise(sensors):
    """``(r_const, r_density)`` of the accelerometer (gravity removed) and
    the laser: per-sample variances, and densities a sample averages over
    its step (variance ``r_density / dt``)."""
    acc, laser = sensors.accelerometer, sensors.laser
    per_sample, density = acc_white_terms(acc)
    if acc.sample_rate_hz is None:  # triggered: each reported sample is one reading
        acc_r = (per_sample, density / 2.0)
    else:  # sampled in time and averaged over each reported step
        acc_r = (0.0, per_sample / acc.sample_rate_hz + density / 2.0)
    if acc_r == (0.0, 0.0):
        warnings.warn("accelerometer: has no noise; the smoother assumes 1e-6 m/s^2 (ACC_FLOOR), where its "
                      "filter is ill-conditioned (errors of millimetres under braking): give the accelerometer's "
                      "noise", _validation.PlausibilityWarning, stacklevel=4)
        acc_r = (ACC_FLOOR**2, 0.0)
    laser_sample = laser_sample_var(laser)
    if laser.sample_rate_hz is None:
        laser_r = (max(laser_sample, LASER_FLOOR_M**2), 0.0)
    else:
        laser_r = (LASER_FLOOR_M**2, laser_sample / laser.sample_rate_hz)
    return (acc_r[0], laser_r[0]), (acc_r[1], laser_r[1])


def _wheel_roads(vehicle, lag_s: float) -> list[int]:
    """Per wheel, its road's state: 0 for the laser's road, ``k > 0`` for a
    road of its own."""
    road_of = []
    for lag in vehicle.wheel_lags:
        road_of.append(0 if abs(lag - lag_s) < 1e-9 else 1 + sum(1 for r in road_of if r))
    return road_of


def _longitudinal(vehicle, sensors, c: np.ndarray, n: int) -> dict:
    """How a varying speed's longitudinal acceleration acts on the model's
    ``n`` states (vehicle's first) and on the accelerometer at the body
    point ``c``: the keywords of :class:`rpms._core.StateModel`. None for a
    vehicle it does not pitch (a quarter car, or a CG at road height), and
    none for time-sampled sensors, whose intervals' mean times are too
    coarse to take the encoder's acceleration from (the core's
    ``encoder_acceleration``)."""
    if sensors.accelerometer.sample_rate_hz is not None:
        return {}
    cg = getattr(vehicle, "cg_height", 0.0)
    col = _core.longitudinal_column(vehicle._core_model, cg)
    if not np.any(col):
        return {}
    dof = col.size // 2
    g = np.zeros(n)
    g[:col.size] = col
    return dict(longitudinal=list(g), longitudinal_acc=float(c @ col[dof:]),
                pitch=vehicle.dof_names.index("theta"))


def _state_model(vehicle, sensors, v: float, gd: float, tol: float, position,
                 varying_speed: bool = False) -> tuple[dict, list]:
    """The model as arrays (without pseudo-measurement rows), and per wheel
    behind the laser, ``(its road's state, its lag behind the laser in m)``."""
    from scipy.linalg import solve_continuous_lyapunov

    A, B, E = vehicle.state_space()
    n_x, n_u = B.shape
    dof = n_x // 2
    c, lag_s = vehicle.sensor_point(position)
    if np.any(E[:dof]) or np.any(c @ E[dof:]):
        raise ValueError("vehicle: the body point over the sensors must not take the road's rate directly")
    road_of = _wheel_roads(vehicle, lag_s)
    n_r = 1 + max(road_of)
    S = np.zeros((n_u, n_r))
    S[np.arange(n_u), road_of] = 1.0
    acc = sensors.accelerometer
    bias_ms = _mean_square("bias", acc.bias) or BIAS_PRIOR**2
    drift_ms = _mean_square("bias_drift_rate", acc.bias_drift_rate)
    n_e = dof if tol > 0 else 0
    gyro = sensors.gyro
    n_base = n_x + n_r + n_e + 2 + (drift_ms > 0)
    longitudinal = _longitudinal(vehicle, sensors, c, n_base)
    scales = {}
    if varying_speed and longitudinal:
        for key, sensor in (("acc_scale", acc), ("laser_scale", sensors.laser)):
            ms = _mean_square("scale_error", sensor.scale_error)
            if ms > 0:
                scales[key] = ms
    i_scale = n_base + (gyro is not None)
    n = i_scale + len(scales)
    i_road, i_err = n_x, n_x + n_r
    i_bias, i_offset, i_drift = i_err + n_e, i_err + n_e + 1, n_base - 1
    alpha = 2.0 * math.pi * ROAD_FLAT_BELOW
    q_road = 2.0 * math.pi**2 * gd * ISO_8608_N0**2
    f0 = np.zeros((n, n))
    f1 = np.zeros((n, n))
    f0[:n_x, :n_x] = A
    f0[:n_x, i_road:i_road + n_r] = (A @ E + B) @ S
    f1[i_road:i_road + n_r, i_road:i_road + n_r] = -alpha * np.eye(n_r)
    if drift_ms > 0:
        f0[i_bias, i_drift] = 1.0
    q0 = np.zeros((n, n))
    q1 = np.zeros((n, n))
    q1[i_road:i_road + n_r, i_road:i_road + n_r] = q_road * np.eye(n_r)
    flicker = math.sqrt(_mean_square("bias_instability", acc.bias_instability)) / FLICKER_FLOOR
    q0[i_bias, i_bias] = _mean_square("rate_random_walk", acc.rate_random_walk) + flicker**2 / FLICKER_HORIZON_S
    rates = np.arange(dof, n_x)
    errs = np.arange(i_err, i_err + n_e)
    if n_e:
        # Each degree of freedom's acceleration errs by a Gauss-Markov
        # process of tol times its RMS value, as wide as the degree's own
        # undamped frequency (its noise is set below, once that RMS is known).
        m = vehicle.matrices()
        beta = np.sqrt(np.diag(m.K) / np.diag(m.M))
        f0[rates, errs] = 1.0
        f0[errs, errs] = -beta
    dyn = slice(0, n_x + n_r + n_e)
    fv = f0[dyn, dyn] + v * f1[dyn, dyn]
    p = solve_continuous_lyapunov(fv, -(q0[dyn, dyn] + v * q1[dyn, dyn]))
    if n_e:
        acc_var = np.einsum("ij,jk,ik->i", fv[rates], p, fv[rates])
        q0[errs, errs] = 2.0 * beta * tol**2 * acc_var
        p = solve_continuous_lyapunov(fv, -(q0[dyn, dyn] + v * q1[dyn, dyn]))
    h = np.zeros((2 if gyro is None else 3, n))
    h[0, :n_x + n_r + n_e] = c @ f0[dof:n_x, :n_x + n_r + n_e]
    h[0, i_bias] = 1.0
    h[1, :dof] = c
    h[1, i_road] = -1.0
    h[1, i_offset] = 1.0
    if gyro is not None:
        # The pitch rate of x = xi + E y, and the gyro's bias.
        if not vehicle.pitches:
            raise ValueError(f"gyro: a {type(vehicle).__name__} does not pitch")
        i_rate = dof + vehicle.dof_names.index("theta")
        h[2, i_rate] = 1.0
        h[2, i_road:i_road + n_r] = E[i_rate] @ S
        h[2, n_base] = 1.0
    p0 = np.zeros((n, n))
    p0[dyn, dyn] = 0.5 * (p + p.T)
    p0[i_bias, i_bias] = bias_ms
    p0[i_offset, i_offset] = OFFSET_PRIOR_M**2
    if drift_ms > 0:
        p0[i_drift, i_drift] = drift_ms
    r_const, r_density = _sensor_noise(sensors)
    if gyro is not None:
        p0[n_base, n_base] = gyro.bias**2 + GYRO_BIAS_PRIOR**2
        r_const, r_density = r_const + (max(gyro.noise_sd, GYRO_FLOOR)**2,), r_density + (0.0,)
    if longitudinal:
        longitudinal["longitudinal"] = longitudinal["longitudinal"] + [0.0] * (n - n_base)
    for i, (key, ms) in enumerate(scales.items(), start=i_scale):
        p0[i, i] = ms
        longitudinal[key] = i
    model = dict(f0=f0, f1=f1, q0=q0, q1=q1, h=h, r_const=list(r_const), r_density=list(r_density), p0=p0,
                 output=i_road, measured=h.shape[0], **longitudinal)
    behind = {}
    for lag, r in zip(vehicle.wheel_lags, road_of):
        if r and lag > lag_s:
            behind.setdefault(i_road + r, float(lag - lag_s))
    return model, sorted(behind.items())


def smoother(vehicle, sensors, speed_mps: float, *, road="C", tolerance: float = 0.0,
             position: float | None = None, varying_speed: bool = False) -> _core.Smoother:
    """The smoother (module docstring) for ``vehicle`` carrying ``sensors``
    at a typical speed ``speed_mps`` (m/s, which sets the prior covariance
    and the model noise, not the dynamics of each step). ``road``: the road
    spectrum assumed, an ISO 8608 class letter or Gd(n0) in m^3 (waviness
    2). ``tolerance``: relative uncertainty of the vehicle's parameters (0:
    known exactly). ``position``: the sensors' lever arm ahead of the CG, m
    (default above the front axle). ``varying_speed``: whether the records
    it measures change speed (their encoder gives an acceleration), which
    gives the laser's scale error a state (module docstring).

    Each wheel behind the laser has its road measured by the measuring
    chain's raw profile at the wheel (module docstring), with
    :data:`PSEUDO_SD_M`, wherever the laser has been there; with a pitch-rate
    gyro (``sensors.gyro``) the gyro measures the body's pitch instead, and
    the rear road is a state the pitch alone reveals.
    """
    if vehicle.model_kind not in ("half", "quarter"):
        raise TypeError(f"vehicle: the smoother models the planar vehicles (HalfCar, QuarterCar), got "
                        f"{type(vehicle).__name__}")
    if not vehicle.is_linear:
        raise ValueError("vehicle: the smoother needs a linear vehicle model")
    v = _validation.positive("speed_mps", speed_mps)
    tol = _validation.non_negative("tolerance", tolerance)
    if tol >= 1.0:
        raise ValueError(f"tolerance: must be below 1 (a relative uncertainty), got {tol}")
    gd, waviness = road_spectrum(road)
    if waviness != 2.0:
        raise ValueError(f"road: the smoother's road model has waviness 2, got {waviness}")
    model, behind = _state_model(vehicle, sensors, v, gd, tol, position, varying_speed)
    if sensors.gyro is not None:
        # The gyro reads the pitch through which the rear road acts on the
        # body, at a precision that sees the raw profile's long-wave errors
        # (of some mm, a pitch rate of 1e-4 rad/s at 10 km/h): measured by
        # both, the road takes the profile's errors (docs/model.md 7.2).
        behind = []
    n = model["f0"].shape[0]
    rows = np.zeros((len(behind), n))
    rows[np.arange(len(behind)), [s for s, _ in behind]] = 1.0
    model = dict(model, h=np.vstack([model["h"], rows]),
                 r_const=model["r_const"] + [PSEUDO_SD_M**2] * len(behind),
                 r_density=model["r_density"] + [0.0] * len(behind))
    return _core.Smoother(_core.StateModel(**model), [lag for _, lag in behind])


def for_algorithm(algorithm, vehicle, sensors, speed_mps: float, varying_speed: bool = False) -> _core.Smoother:
    """The smoother of a ``MeasuringAlgorithm(method="smoother")`` (its
    ``smoother_road`` and ``vehicle_tolerance``) for ``vehicle`` carrying
    ``sensors`` at a typical ``speed_mps`` (m/s), for records that change
    speed if ``varying_speed``."""
    if algorithm.method != "smoother":
        raise ValueError("method: this algorithm is the chain, not the smoother")
    return smoother(vehicle, sensors, speed_mps, road="C" if algorithm.smoother_road is None else algorithm.smoother_road,
                    tolerance=algorithm.vehicle_tolerance or 0.0, varying_speed=varying_speed)
