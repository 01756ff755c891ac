"""Driving a vehicle over a road at constant speed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _checks, _core
from .road import Road
from .vehicles import HalfCar, QuarterCar

METHODS = ("rk4", "exact")


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One run. Arrays have one row per sample (``n`` rows, every ``dt`` s).

    All SI: s, m, m/s, m/s^2, rad, N.
    """

    vehicle: HalfCar | QuarterCar
    road: Road
    speed_kmh: float
    method: str
    dt: float  #: time step, s
    t: np.ndarray  #: time, s, from 0
    distance: np.ndarray  #: distance travelled, m, from 0
    front_position: np.ndarray  #: road coordinate under the leading wheel, m
    wheel_road: np.ndarray  #: (n, wheels) road elevation under each wheel, m
    wheel_road_rate: np.ndarray  #: (n, wheels) its time rate, m/s (central difference)
    states: np.ndarray  #: (n, states), ordered as ``state_names``
    accelerations: np.ndarray  #: (n, dof) second derivative of each position state
    tyre_forces: np.ndarray  #: (n, wheels) contact force, N, static load included
    suspension_deflections: np.ndarray  #: (n, wheels) extension from static, m

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.vehicle.state_names

    @property
    def speed(self) -> float:
        """Speed, m/s."""
        return self.speed_kmh / 3.6

    @property
    def front_road(self) -> np.ndarray:
        """Road elevation under the front (leading) wheel, m."""
        return self.wheel_road[:, 0]

    @property
    def rear_road(self) -> np.ndarray | None:
        """Road elevation under the rear wheel, m (None for a quarter car)."""
        return self.wheel_road[:, -1] if self.wheel_road.shape[1] > 1 else None

    def state(self, name: str) -> np.ndarray:
        """One state by name (e.g. ``"x3"``, ``"theta_dot"``)."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"name: no state {name!r}; states are {self.state_names}") from None

    def to_pandas(self):
        """All arrays as a DataFrame, one column per quantity, units in the
        column names."""
        import pandas as pd

        wheels = ("front", "rear") if self.wheel_road.shape[1] == 2 else ("wheel",)
        cols: dict[str, np.ndarray] = {
            "t_s": self.t,
            "distance_m": self.distance,
            "front_position_m": self.front_position,
        }
        for i, w in enumerate(wheels):
            cols[f"{w}_road_m"] = self.wheel_road[:, i]
        units = {"theta": "rad", "theta_dot": "rad_s"}
        for i, name in enumerate(self.state_names):
            cols[f"{name}_{units.get(name, 'm_s' if name.endswith('_dot') else 'm')}"] = self.states[:, i]
        for i, name in enumerate(self.vehicle.dof_names):
            cols[f"{name}_ddot_{'rad_s2' if name == 'theta' else 'm_s2'}"] = self.accelerations[:, i]
        for i, w in enumerate(wheels):
            cols[f"{w}_tyre_force_N"] = self.tyre_forces[:, i]
            cols[f"{w}_suspension_deflection_m"] = self.suspension_deflections[:, i]
        return pd.DataFrame(cols)

    def plot(self, ax=None, *, x: str = "distance"):
        """Road under the front wheel and the body's response (mm) over
        distance (m) or time (``x="time"``). Returns the figure."""
        from .plotting import plot_simulation

        return plot_simulation(self, ax=ax, x=x)


def _check_vehicle(vehicle) -> None:
    if not isinstance(vehicle, (HalfCar, QuarterCar)):
        raise TypeError(f"vehicle: expected HalfCar or QuarterCar, got {type(vehicle).__name__}")


def _time_step(speed: float, dx, dt) -> float:
    if dx is not None and dt is not None:
        raise ValueError("dt: give either dx (spatial step) or dt (time step), not both")
    if dt is not None:
        return _checks.positive("dt", dt)
    return _checks.positive("dx", 0.01 if dx is None else dx) / speed


def wheel_inputs(vehicle, road: Road, speed_kmh: float, dt: float, distance: float | None = None):
    """Sample times (s), distance travelled (m) and the road under each
    wheel (n, wheels), m, for a run starting with the rearmost wheel on the
    road's first sample."""
    speed = _checks.positive("speed_kmh", speed_kmh) / 3.6
    lags = vehicle.wheel_lags
    lead = float(lags.max())
    available = road.length - lead
    if distance is None:
        run = available
    else:
        run = _checks.positive("distance", distance)
    if available <= 0 or run > available * (1 + 1e-12):
        raise ValueError(
            f"road: {road.length:.4g} m is shorter than the wheelbase ({lead:.4g} m) "
            f"plus the run ({run:.4g} m)"
        )
    step = speed * dt
    n = int(np.floor(run / step + 1e-9))
    if n < 1:
        raise ValueError(f"distance: the run ({run:.4g} m) is shorter than one step ({step:.4g} m)")
    travelled = np.arange(n + 1) * step
    positions = road.start + lead - lags[None, :] + travelled[:, None]
    # Column by column: np.interp is fast on ascending queries.
    inputs = np.column_stack([np.interp(p, road.distance, road.elevation) for p in positions.T])
    return np.arange(n + 1) * dt, travelled, inputs


def simulate(
    vehicle: HalfCar | QuarterCar,
    road: Road,
    speed_kmh: float,
    *,
    method: str = "rk4",
    dx: float | None = None,
    dt: float | None = None,
    distance: float | None = None,
    substeps: int = 1,
) -> SimulationResult:
    """Drive ``vehicle`` over ``road`` at constant ``speed_kmh``.

    The time step is ``dx / v`` (``dx`` in m, 1 cm by default, so one sample
    per centimetre of travel whatever the speed) or ``dt`` (s) directly. The
    run starts with the rearmost wheel on the road's first sample, the car in
    static equilibrium on the heights under its wheels, and lasts
    ``distance`` m (default: until the front wheel reaches the road's end).
    ``method`` is ``"rk4"`` (classical fixed-step RK4, the seed's ode4) or
    ``"exact"`` (matrix exponential with first-order hold, exact for the
    piecewise-linear road the wheels see). ``substeps`` (rk4 only) splits
    each step into that many RK4 steps, folded into one precomputed map so it
    costs nothing per run; RK4's error falls as ``substeps**-4``. At 1 cm
    and low speed (10 km/h: dt = 3.6 ms, h|lambda|max = 0.18) one RK4 step
    errs by about 5e-5 of the axle-velocity RMS; ``substeps=4`` brings that
    below 1e-6.
    """
    _check_vehicle(vehicle)
    if not isinstance(road, Road):
        raise TypeError(f"road: expected rpms.Road, got {type(road).__name__}")
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    speed_kmh = _checks.positive("speed_kmh", speed_kmh)
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)):
        raise TypeError(f"substeps: expected an integer, got {type(substeps).__name__}")
    if substeps < 1:
        raise ValueError(f"substeps: must be at least 1, got {substeps}")
    step = _time_step(speed_kmh / 3.6, dx, dt)
    t, travelled, inputs = wheel_inputs(vehicle, road, speed_kmh, step, distance)
    out = _core.simulate(vehicle._core_model, inputs, step, method, int(substeps))
    lead = float(vehicle.wheel_lags.max())
    return SimulationResult(
        vehicle=vehicle,
        road=road,
        speed_kmh=speed_kmh,
        method=method,
        dt=step,
        t=t,
        distance=travelled,
        front_position=road.start + lead + travelled,
        wheel_road=inputs,
        wheel_road_rate=out["road_rates"],
        states=out["states"],
        accelerations=out["accelerations"],
        tyre_forces=out["tyre_forces"],
        suspension_deflections=out["suspension_deflections"],
    )
