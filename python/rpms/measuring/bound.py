"""The accuracy limit of an inertial profiler: the least mean-square error
any linear estimator of the profile can reach in the reported waveband,
given the vehicle, the speed, the road's spectrum and the sensors' noise
spectra (``docs/model.md`` section 7.1).

At constant speed ``v`` everything is stationary, and per frequency ``f``
(Hz) the sensors see the road ``r`` under the leading wheel through known
transfer functions: the accelerometer ``g_a = (j 2 pi f)^2 Z`` and the laser
``g_l = Z - D``, with ``Z`` the body's vertical motion at the sensors per
unit road (the vehicle's frequency response) and ``D`` the delay from the
leading wheel to the sensors. With one-sided noise densities ``N_a`` and
``N_l`` and the road's density ``S_r``, the non-causal Wiener estimator
(the steady-state Kalman smoother) leaves per frequency

    P(f) = 1 / (1 / S_r + |g_a|^2 / N_a + |g_l|^2 / N_l),

and the bound is ``integral |W|^2 P df`` with ``W`` the algorithm's
zero-phase band filter (Kailath, Sayed and Hassibi, *Linear Estimation*,
2000, ch. 7). Two readings of it:

- ``bound``: the estimator knows the vehicle exactly. It is an oracle:
  with a noiseless laser (the seed paper's) the laser and the model alone
  give the profile, and the bound is 0.
- ``model_free``: the estimator knows nothing of the vehicle, so the body's
  motion comes from the accelerometer alone, as in the measuring chain:
  ``P = 1 / (1 / S_r + 1 / (N_a / ((2 pi f)^4 |L_a|^2) + N_l))``. A vehicle
  known within tolerances lies between the two.
- ``tolerant``: the estimator knows the vehicle's dynamics only within a
  tolerance, the vehicle drawn per run. Its gains ``g = (g_a, g_l)`` are
  then random: the best linear estimator sees the mean gain, and the
  model's spread ``(E[g g^H] - E[g] E[g]^H) S_r`` as one more noise, so
  ``P = 1 / (1 / S_r + E[g]^H C^-1 E[g])`` with ``C`` that spread plus the
  sensors' noise. It lies between ``bound`` and ``model_free`` (the chain's
  estimator does not depend on the vehicle at all).

Scale errors are not noise: a unit's scale factor is fixed, so it is given
apart as ``scale_floor``, the RMS error that scale factors drawn from the
sensors' distributions leave when nothing corrects them.

Counted: the accelerometer's per-sample noise (the seed's), noise density,
bias instability (flicker), rate random walk, resolution and ADC step
(uniform quantisation, ``q^2 / 12`` per sample), its first-order bandwidth;
the laser's per-sample noise and resolution. Not counted: a constant bias
(the detrend takes it out exactly), a bias ramp (deterministic), the
non-linearity, misalignments and cross-axis terms (nil at constant speed),
drop-outs, spikes, texture and footprints, latency, encoder errors,
saturation and range limits. A term drawn per run counts with its mean
square.

References
----------
.. [1] T. Kailath, A. H. Sayed, B. Hassibi, *Linear Estimation*, Prentice
   Hall, 2000 (Wiener smoothing, ch. 7; the steady-state Rauch-Tung-Striebel
   smoother, ch. 10).
.. [2] IEEE Std 1293-2018 and El-Sheimy, Hou, Niu, "Analysis and modeling
   of inertial sensors using Allan variance", IEEE Trans. Instrum. Meas.
   57(1), 2008 (noise densities of the Allan terms).
.. [3] ISO 8608:2016, road profile displacement spectra.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from rpms import _validation
from rpms.roads.road import ISO_8608_N0, ROAD_FLAT_BELOW, road_spectrum
from rpms.sensors.models import Sensors
from rpms.sensors.noise import FLICKER_FLOOR, acc_white_terms, laser_sample_var, mean_square as _mean_square
from rpms.units import KMH_PER_MPS

#: Points of the log-spaced frequency grid of the integrals.
GRID_POINTS = 4000


@dataclass(frozen=True)
class AccuracyBound:
    """The accuracy limit at each speed (:func:`accuracy_bound`). RMS values
    in mm over the reported waveband; ``bands`` gives them per octave of
    wavelength. Spectra are one-sided, m^2/Hz, on ``frequency_hz`` per
    speed."""

    #: speeds, km/h
    speed_kmh: np.ndarray
    #: the bound with the vehicle known exactly, mm RMS
    bound_mm: np.ndarray
    #: the bound with nothing known of the vehicle, mm RMS
    model_free_mm: np.ndarray
    #: the bound with the vehicle's dynamics known only within
    #: ``vehicle_tolerance`` (drawn per run), mm RMS; NaN without a tolerance
    tolerant_mm: np.ndarray
    #: the RMS error of the scale factors left uncorrected, mm
    scale_floor_mm: np.ndarray
    #: the reference profile's RMS in the waveband, mm
    reference_mm: np.ndarray
    #: per speed and octave of wavelength: ``speed_kmh``, ``from_m``,
    #: ``to_m``, ``bound_mm``, ``model_free_mm``, ``tolerant_mm``,
    #: ``scale_floor_mm``, ``reference_mm``
    bands: pd.DataFrame
    #: per speed: the frequency grid (Hz) and the error spectra of the two
    #: bounds in the waveband (m^2/Hz), rows in the order of ``speed_kmh``
    frequency_hz: np.ndarray
    bound_psd: np.ndarray
    model_free_psd: np.ndarray

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed (``tolerant_mm`` only when a tolerance was given)."""
        frame = pd.DataFrame({"speed_kmh": self.speed_kmh, "bound_mm": self.bound_mm,
                             "model_free_mm": self.model_free_mm, "tolerant_mm": self.tolerant_mm,
                             "scale_floor_mm": self.scale_floor_mm, "reference_mm": self.reference_mm})
        return frame.dropna(axis="columns", how="all")


def road_density(road, v: float, f: np.ndarray) -> np.ndarray:
    """One-sided temporal density (m^2/Hz) at ``f`` (Hz) of the road seen at
    ``v`` (m/s): ISO 8608's ``Gd(n0) (n / n0)^-w`` with ``n = f / v``,
    flattened below :data:`ROAD_FLAT_BELOW` as ``Gd(n0) (sqrt(n^2 + n_l^2) /
    n0)^-w``, divided by ``v``. ``road``: a class letter, ``Gd(n0)``
    (m^3) or ``(Gd(n0), w)``."""
    gd, w = road_spectrum(road)
    n = f / v
    return gd * (np.hypot(n, ROAD_FLAT_BELOW) / ISO_8608_N0) ** (-w) / v


class _Noise:
    """The sensors' noise at one speed: white densities (one-sided, per Hz)
    and the accelerometer's coloured terms."""

    def __init__(self, sensors: Sensors, v: float, dx: float):
        acc, laser = sensors.accelerometer, sensors.laser
        interval = dx / v  # s between encoder samples
        acc_dt = interval if acc.sample_rate_hz is None else 1.0 / acc.sample_rate_hz
        laser_dt = acc_dt if laser.sample_rate_hz is None else 1.0 / laser.sample_rate_hz
        per_sample, density = acc_white_terms(acc)
        #: accelerometer white density, (m/s^2)^2/Hz
        self.acc_white = density + 2.0 * per_sample * acc_dt
        #: IEEE's flicker coefficient B, m/s^2 (the field is the Allan floor)
        self.flicker = math.sqrt(_mean_square("bias_instability", acc.bias_instability)) / FLICKER_FLOOR
        #: rate random walk K, m/s^2/sqrt(s)
        self.rrw = math.sqrt(_mean_square("rate_random_walk", acc.rate_random_walk))
        self.bandwidth_hz = acc.bandwidth_hz
        #: laser white density, m^2/Hz
        self.laser_white = 2.0 * laser_sample_var(laser) * laser_dt
        self.acc_scale = _mean_square("scale_error", acc.scale_error)
        self.laser_scale = _mean_square("scale_error", laser.scale_error)

    def acc_density(self, f: np.ndarray) -> np.ndarray:
        """The accelerometer's noise density at ``f``, (m/s^2)^2/Hz."""
        return (self.acc_white + self.flicker**2 / (math.pi * f)
                + self.rrw**2 / (2.0 * math.pi**2 * f**2))

    def acc_filter(self, f: np.ndarray) -> np.ndarray:
        if self.bandwidth_hz is None:
            return np.ones_like(f, dtype=complex)
        return 1.0 / (1.0 + 1j * f / self.bandwidth_hz)


def _body_point(vehicle, position) -> tuple[np.ndarray, float]:
    """The body's height at the sensors as a row over all the states
    (positions, then rates), and the sensors' lag behind the leading wheel, m."""
    row, lag = vehicle.sensor_point(position)
    return np.concatenate([row, np.zeros_like(row)]), lag


def _band_filter(algorithm, f_over_v: np.ndarray) -> np.ndarray:
    """``|W|^2`` at spatial frequencies ``n`` (cycles/m): the algorithm's
    high-pass (and low-pass) run forwards and backwards at its ``dx``."""
    from scipy.signal import butter, sosfreqz

    fs = 1.0 / algorithm.dx
    w = np.abs(sosfreqz(algorithm.highpass_sos, worN=f_over_v, fs=fs)[1]) ** 4
    if algorithm.lowpass_wavelength is not None:
        lp = butter(algorithm.order, 1.0 / algorithm.lowpass_wavelength, btype="lowpass", fs=fs, output="sos")
        w = w * np.abs(sosfreqz(lp, worN=f_over_v, fs=fs)[1]) ** 4
    return w


def _gains(vehicle, v: float, f: np.ndarray, noise: _Noise, position) -> tuple[np.ndarray, np.ndarray]:
    """The body's motion at the sensors and the laser's gain per unit road
    under the leading wheel, at ``f``."""
    row, lag = _body_point(vehicle, position)
    z = vehicle.frequency_response(f, v * KMH_PER_MPS) @ row
    return z, z - np.exp(-2j * np.pi * f * lag / v)


def dynamics_draws(vehicle, tolerance: float, draws: int, seed: int) -> list:
    """``draws`` copies of ``vehicle`` with each parameter of its dynamics
    (every one not in its ``geometry``) scaled by a factor drawn uniformly
    within ``1 +- tolerance``."""
    rng = np.random.default_rng(seed)
    names = [k for k, val in vehicle.parameters().items()
             if k not in vehicle.geometry and not isinstance(val, (bool, np.bool_)) and val > 0]
    return [vehicle.replace(**{k: getattr(vehicle, k) * u for k, u in
                               zip(names, rng.uniform(1.0 - tolerance, 1.0 + tolerance, len(names)))})
            for _ in range(draws)]


def _tolerant(vehicles: list, v: float, f: np.ndarray, s_r: np.ndarray, noise: _Noise, position) -> np.ndarray:
    """The error density of the best linear estimator when the vehicle is
    one of ``vehicles`` at random (its gains ``g`` random per run): the
    data ``y = g r + n`` have the mean gain ``E[g]`` and, besides the noise,
    the model's spread ``(E[g g^H] - E[g] E[g]^H) S_r`` as a further noise,
    so ``P = 1 / (1 / S_r + E[g]^H C^-1 E[g])`` per frequency."""
    jw = 2j * np.pi * f
    g = []
    for veh in vehicles:
        z, laser = _gains(veh, v, f, noise, position)
        g.append(np.stack([jw**2 * z * noise.acc_filter(f), laser], axis=-1))
    g = np.array(g)  # draws x frequencies x 2
    mean = g.mean(axis=0)
    spread = np.einsum("dfi,dfj->fij", g, g.conj()) / len(g) - np.einsum("fi,fj->fij", mean, mean.conj())
    c = spread * s_r[:, None, None]
    c[:, 0, 0] += noise.acc_density(f)
    c[:, 1, 1] += noise.laser_white
    info = np.einsum("fi,fij,fj->f", mean.conj(), np.linalg.inv(c), mean).real
    return 1.0 / (1.0 / s_r + info)


def _one_speed(vehicle, v: float, road, noise: _Noise, algorithm, position, vehicles):
    dx = algorithm.dx
    f_cut = v / algorithm.cutoff_wavelength
    f = np.geomspace(f_cut / 20.0, v / (2.0 * dx), GRID_POINTS)
    z, g_laser = _gains(vehicle, v, f, noise, position)
    jw = 2j * np.pi * f
    g_acc = jw**2 * z * noise.acc_filter(f)
    s_r = road_density(road, v, f)
    n_a = noise.acc_density(f)
    w = _band_filter(algorithm, f / v)
    with np.errstate(divide="ignore"):
        info = 1.0 / s_r + np.abs(g_acc) ** 2 / n_a
        info = info + (np.abs(g_laser) ** 2 / noise.laser_white if noise.laser_white > 0 else np.inf)
        body = n_a / np.abs(jw**2 * noise.acc_filter(f)) ** 2  # body motion from the accelerometer alone
        free = 1.0 / s_r + 1.0 / (body + noise.laser_white)
    bound = w / info
    model_free = w / free
    if vehicles is None:
        tolerant = np.full_like(f, np.nan)
    elif not vehicles:  # a tolerance of 0: the vehicle known
        tolerant = bound
    else:
        tolerant = w * _tolerant(vehicles, v, f, s_r, noise, position)
    scale = w * s_r * (noise.acc_scale * np.abs(z) ** 2 + noise.laser_scale * np.abs(g_laser) ** 2)
    return f, (bound, model_free, tolerant, scale, w * s_r)


def _integral(f: np.ndarray, psd: np.ndarray, lo: float = 0.0, hi: float = math.inf) -> float:
    """``integral psd df`` over ``[lo, hi]`` Hz on the log grid (trapezoids in
    ln f)."""
    keep = (f >= lo) & (f <= hi)
    if keep.sum() < 2:
        return 0.0
    return float(np.trapezoid(psd[keep] * f[keep], np.log(f[keep])))


def octaves(algorithm) -> list[tuple[float, float]]:
    """Octaves of wavelength (m), longest first: one beyond the cut-off (its
    roll-off), then halvings down to two samples."""
    top = algorithm.cutoff_wavelength
    edges = [20.0 * top, top]
    while edges[-1] / 2.0 > 2.0 * algorithm.dx * 1.0001:
        edges.append(edges[-1] / 2.0)
    edges.append(2.0 * algorithm.dx)
    return list(zip(edges[:-1], edges[1:]))


#: Vehicles drawn for the bound with a tolerance, and their seed.
TOLERANCE_DRAWS = 200
TOLERANCE_SEED = 0
#: The columns of a bound, in the order of :class:`AccuracyBound`.
COLUMNS = ("bound_mm", "model_free_mm", "tolerant_mm", "scale_floor_mm", "reference_mm")


def accuracy_bound(vehicle=None, speed_kmh=60.0, *, road="C", sensors: Sensors | None = None, algorithm=None,
                   position: float | None = None, vehicle_tolerance: float | None = None,
                   method: str = "frequency") -> AccuracyBound:
    """The least RMS error (mm) of any linear estimator of the profile in
    the algorithm's waveband, at each speed (see the module docstring).

    Parameters
    ----------
    vehicle : HalfCar or QuarterCar, optional
        The measuring vehicle (default: the seed paper's half car).
    speed_kmh : float or sequence of float
        Constant speeds, km/h.
    road : str, float or (float, float)
        ISO 8608 class letter, ``Gd(n0)`` in m^3, or ``(Gd(n0), waviness)``.
    sensors : Sensors, optional
        The sensors (default: the seed paper's).
    algorithm : MeasuringAlgorithm, optional
        Sets the waveband (its high-pass, and low-pass if any) and ``dx``.
    position : float, optional
        The sensors' position ahead of the CG, m (default: as
        :meth:`Sensors.position` does, above the front axle).
    vehicle_tolerance : float, optional
        A fraction (0.2: 20 %): the estimator knows the vehicle's masses,
        inertias, stiffnesses and damping only within ``1 +- tolerance``,
        each drawn uniformly per run (:data:`TOLERANCE_DRAWS` vehicles, seed
        :data:`TOLERANCE_SEED`), its geometry exactly; gives ``tolerant_mm``.
    method : {"frequency", "riccati"}
        ``"frequency"``: the integral of the Wiener smoother's error
        spectrum. ``"riccati"``: the steady-state Kalman (Rauch-Tung-
        Striebel) smoother of a state model sampled every ``dx``, for the
        known-vehicle bound only (its ``model_free_mm`` and ``bands`` are
        those of the frequency method); it needs a road of waviness 2 and
        no flicker noise or sensor bandwidth, which have no finite state
        model here.

    Returns
    -------
    AccuracyBound
    """
    from rpms.measuring.algorithm import MeasuringAlgorithm
    from rpms.vehicles.models import HalfCar

    vehicle = HalfCar.paper() if vehicle is None else vehicle
    sensors = Sensors.paper() if sensors is None else sensors
    algorithm = MeasuringAlgorithm() if algorithm is None else algorithm
    if not isinstance(sensors, Sensors):
        raise TypeError(f"sensors: expected rpms.Sensors, got {type(sensors).__name__}")
    if not isinstance(algorithm, MeasuringAlgorithm):
        raise TypeError(f"algorithm: expected rpms.MeasuringAlgorithm, got {type(algorithm).__name__}")
    if method not in ("frequency", "riccati"):
        raise ValueError(f"method: expected 'frequency' or 'riccati', got {method!r}")
    if not hasattr(vehicle, "model_kind"):
        raise TypeError(f"vehicle: expected rpms.HalfCar or rpms.QuarterCar, got {type(vehicle).__name__}")
    road_spectrum(road)
    vehicles = None
    if vehicle_tolerance is not None:
        tol = _validation.non_negative("vehicle_tolerance", vehicle_tolerance)
        if tol >= 1.0:
            raise ValueError(f"vehicle_tolerance: a fraction below 1 (0.2: 20 %), got {vehicle_tolerance!r}")
        vehicles = dynamics_draws(vehicle, tol, TOLERANCE_DRAWS, TOLERANCE_SEED) if tol > 0 else []
    position = sensors.position if position is None else _validation.finite("position", position)
    speeds = _validation.vector("speed_kmh", np.atleast_1d(np.asarray(speed_kmh, dtype=float)))
    if np.any(speeds <= 0):
        raise ValueError(f"speed_kmh: must be positive, got {speeds[speeds <= 0][0]}")
    totals, rows, grids, bounds, frees = [], [], [], [], []
    for kmh in speeds:
        v = float(kmh) / KMH_PER_MPS
        noise = _Noise(sensors, v, algorithm.dx)
        f, spectra = _one_speed(vehicle, v, road, noise, algorithm, position, vehicles)
        total = [_integral(f, p) for p in spectra]
        if method == "riccati":
            total[0] = riccati_bound(vehicle, v, road, noise, algorithm, position)
        totals.append(total)
        for long, short in octaves(algorithm):
            band = [_integral(f, p, v / long, v / short) for p in spectra]
            rows.append({"speed_kmh": float(kmh), "from_m": long, "to_m": short,
                         **{k: 1e3 * math.sqrt(b) for k, b in zip(COLUMNS, band)}})
        grids.append(f)
        bounds.append(spectra[0])
        frees.append(spectra[1])
    t = 1e3 * np.sqrt(np.array(totals))
    return AccuracyBound(speed_kmh=speeds, **{k: t[:, i] for i, k in enumerate(COLUMNS)}, bands=pd.DataFrame(rows),
                         frequency_hz=np.array(grids), bound_psd=np.array(bounds), model_free_psd=np.array(frees))


# ------------------------------------------------------------ the Riccati way
def _first_order_hold(A: np.ndarray, Bx: np.ndarray, dt: float):
    """``x' = A x + Bx u`` over one step with ``u`` linear between samples:
    ``x_{k+1} = Phi x_k + M0 u_k + M1 u_{k+1}`` (Franklin, Powell and
    Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998, sec. 6.3)."""
    from scipy.linalg import expm

    n, m = Bx.shape
    F = np.zeros((n + 2 * m, n + 2 * m))
    F[:n, :n] = A
    F[:n, n:n + m] = Bx
    F[n:n + m, n + m:] = np.eye(m)
    E = expm(F * dt)
    phi, ga, gb = E[:n, :n], E[:n, n:n + m], E[:n, n + m:] / dt
    return phi, ga - gb, gb


def _filter_states(sos: np.ndarray):
    """A cascade of second-order sections as one state model
    ``x' = A x + B u``, ``y = C x + D u``, two states per section (kept
    section by section: the cascade's polynomial would lose the poles near 1
    of a long-wavelength high-pass)."""
    from scipy.signal import tf2ss

    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.ones((1, 1))
    for sec in sos:
        a, b, c, d = tf2ss(sec[:3], sec[3:])
        # Series: this section's input is the cascade so far's output.
        n0 = A.shape[0]
        A2 = np.zeros((n0 + 2, n0 + 2))
        A2[:n0, :n0] = A
        A2[n0:, :n0] = b @ C
        A2[n0:, n0:] = a
        B2 = np.vstack([B, b @ D])
        C2 = np.hstack([d @ C, c])
        D2 = d @ D
        A, B, C, D = A2, B2, C2, D2
    return A, B, C, D


def riccati_bound(vehicle, v: float, road, noise: _Noise, algorithm, position) -> float:
    """The known-vehicle bound (m^2, in the waveband) from the steady-state
    Rauch-Tung-Striebel smoother of the sampled model: the road as a
    first-order process in distance (the flattened ISO 8608 spectrum of
    waviness 2 exactly), a delay line of one state per ``dx`` from the
    leading point to the last, the vehicle held first-order between
    samples, the zero-phase band filter as its two causal passes in series
    (the same ``|W|^2``), the rate random walk as a state; white
    measurement noise per sample."""
    from scipy.linalg import solve, solve_discrete_are, solve_discrete_lyapunov

    gd, w = road_spectrum(road)
    if w != 2.0:
        raise ValueError("method: 'riccati' needs a road of waviness 2 (a first-order process)")
    if noise.flicker > 0 or noise.bandwidth_hz is not None:
        raise ValueError("method: 'riccati' has no state model of flicker noise or a sensor bandwidth; "
                         "use method='frequency'")
    if noise.laser_white <= 0 and noise.acc_white <= 0:
        raise ValueError("method: 'riccati' needs some white noise on a sensor")
    dx = algorithm.dx
    dt = dx / v
    row, lag = _body_point(vehicle, position)
    lags = np.append(vehicle.wheel_lags, lag)
    lags = lags - min(0.0, lags.min())
    steps = np.rint(lags / dx).astype(int)
    wheels, sensor = steps[:-1], int(steps[-1])
    n_line = int(steps.max()) + 1
    # Road: dr/ds = -alpha r + xi, two-sided density c = 2 pi^2 Gd n0^2.
    alpha = 2.0 * math.pi * ROAD_FLAT_BELOW
    c = 2.0 * math.pi**2 * gd * ISO_8608_N0**2
    phi_r = math.exp(-alpha * dx)
    q_r = c * (1.0 - phi_r**2) / (2.0 * alpha)
    A, B, E = vehicle.state_space()
    n_v = A.shape[0]
    # With xi = x - E y the road's rate drops out: xi' = A xi + (A E + B) y.
    phi_v, m0, m1 = _first_order_hold(A, A @ E + B, dt)
    sos = np.vstack([algorithm.highpass_sos] * 2)
    if algorithm.lowpass_wavelength is not None:
        from scipy.signal import butter

        lp = butter(algorithm.order, 1.0 / algorithm.lowpass_wavelength, btype="lowpass", fs=1.0 / dx, output="sos")
        sos = np.vstack([sos, lp, lp])
    a_f, b_f, c_f, d_f = _filter_states(sos)
    n_f = a_f.shape[0]
    n_b = 1 if noise.rrw > 0 else 0
    i_v, i_f, i_b = n_line, n_line + n_v, n_line + n_v + n_f
    n = i_b + n_b
    F = np.zeros((n, n))
    G = np.zeros((n, 1 + n_b))  # noise inputs: the road's, the bias walk's
    F[0, 0] = phi_r
    G[0, 0] = 1.0
    for j in range(1, n_line):
        F[j, j - 1] = 1.0
    F[i_v:i_f, i_v:i_f] = phi_v
    for i, k in enumerate(wheels):
        F[i_v:i_f, k] += m0[:, i]
        # The wheel's next sample: the line's next entry, or the new road.
        if k == 0:
            F[i_v:i_f, 0] += m1[:, i] * phi_r
            G[i_v:i_f, 0] += m1[:, i]
        else:
            F[i_v:i_f, k - 1] += m1[:, i]
    F[i_f:i_b, i_f:i_b] = a_f
    F[i_f:i_b, sensor] = b_f[:, 0]
    if n_b:
        F[i_b, i_b] = 1.0
        G[i_b, 1] = 1.0
    Q = G @ np.diag([q_r] + ([noise.rrw**2 * dt] if n_b else [])) @ G.T
    # Measurements: body acceleration (+ bias walk), laser height.
    x_of = np.zeros((n_v, n))  # x = xi + E y
    x_of[:, i_v:i_f] = np.eye(n_v)
    for i, k in enumerate(wheels):
        x_of[:, k] += E[:, i]
    y_of = np.zeros((len(wheels), n))
    for i, k in enumerate(wheels):
        y_of[i, k] = 1.0
    dof = n_v // 2
    vel_row = np.zeros(n_v)
    vel_row[dof:] = row[:dof]
    H_acc = vel_row @ (A @ x_of + B @ y_of)
    if n_b:
        H_acc[i_b] += 1.0
    H_laser = row @ x_of
    H_laser[sensor] -= 1.0
    H, R = [], []
    for h, density in ((H_acc, noise.acc_white), (H_laser, noise.laser_white)):
        if density > 0:
            H.append(h)
            R.append(density / (2.0 * dt))
    H = np.array(H)
    R = np.diag(R)
    prior = solve_discrete_are(F.T, H.T, Q, R)
    # The smoother in the Bryson-Frazier form, P_s = P - P L P, whose adjoint
    # L solves a Lyapunov equation of the stable closed loop F - K H; the
    # RTS form would invert P, which the delay line makes near singular.
    innovation = H @ prior @ H.T + R
    gain = F @ solve(innovation, H @ prior, assume_a="pos").T
    closed = F - gain @ H
    adjoint = solve_discrete_lyapunov(closed.T, H.T @ solve(innovation, H, assume_a="pos"))
    smoothed = prior - prior @ adjoint @ prior
    target = np.zeros(n)
    target[i_f:i_b] = c_f[0]
    target[sensor] += d_f[0, 0]
    return float(target @ smoothed @ target)
