"""Type stubs of the private extension module (Rust, pyo3), checked
against the compiled module by ``python -m mypy.stubtest rpms._core``."""

from types import ModuleType
from collections.abc import Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

# pyo3 sets __all__ to every name the module adds; stubtest holds this list to it.
__all__ = [
    "Batch",
    "CERTIFY_ACCURACY",
    "CERTIFY_REPEATABILITY",
    "CERTIFY_RUN_BLOCK",
    "CERTIFY_SPEED_STEPS",
    "Certification",
    "Chain",
    "DEFAULT_MAX_LAG_M",
    "FullCar",
    "GOLDEN_CAR_BASE_LENGTH",
    "GOLDEN_CAR_C",
    "GOLDEN_CAR_INIT_LENGTH",
    "GOLDEN_CAR_K1",
    "GOLDEN_CAR_K2",
    "GOLDEN_CAR_MU",
    "GOLDEN_CAR_SPEED",
    "GRAVITY",
    "ENCODER_CEILING",
    "HalfCar",
    "QuarterCar",
    "RN_FILTER_C",
    "RN_FILTER_K1",
    "RN_FILTER_K2",
    "RN_FILTER_MU",
    "SensorSpec",
    "Smoother",
    "StateModel",
    "__version__",
    "_testing",
    "bump_template",
    "calibrate",
    "calibration_check",
    "certify_grid",
    "calibration_defaults",
    "chain_finish",
    "chain_measure",
    "compare",
    "continuous_iri",
    "footprint_grid",
    "iri",
    "iri_filter",
    "layout",
    "encoder_acceleration",
    "linear_system",
    "longitudinal_column",
    "max_stable_step",
    "measure_runs",
    "metric_terms",
    "profilograph_scallops",
    "profilograph_trace",
    "read_sensors",
    "rn_filter",
    "second_order",
    "sensor_terms",
    "sensor_truth_of",
    "simulate",
    "simulate_time_stepped",
    "standard_metrics",
    "straightedge_chord",
    "straightedge_resting",
    "surface_heights",
    "surface_kinds",
    "surface_mpd",
    "surface_raster",
    "validate_calibration",
]

__version__: str
#: Standard gravity, m/s^2 (rpms_core::vehicle::model::GRAVITY).
GRAVITY: float
ENCODER_CEILING: float
#: Default certification thresholds, fractions (rpms_core::protocols::certify: AASHTO R 56 as commonly quoted).
CERTIFY_REPEATABILITY: float
CERTIFY_ACCURACY: float
CERTIFY_RUN_BLOCK: int
CERTIFY_SPEED_STEPS: list[int]
#: Default lag search of the certification correlation, m (rpms_core::metrics::standards).
DEFAULT_MAX_LAG_M: float
#: ASTM E1926's golden quarter car as the core runs it (rpms_core::metrics::iri), per unit
#: sprung mass: tyre stiffness k1 and suspension stiffness k2 (s^-2), damping c (s^-1), mass
#: ratio mu (unsprung / sprung), speed (m/s, 80 km/h), moving-average base length (m) and the
#: length whose mean slope starts the car (m).
GOLDEN_CAR_K1: float
GOLDEN_CAR_K2: float
GOLDEN_CAR_C: float
GOLDEN_CAR_MU: float
GOLDEN_CAR_SPEED: float
GOLDEN_CAR_BASE_LENGTH: float
GOLDEN_CAR_INIT_LENGTH: float
#: Ride Number's profile-index filter (rpms_core::metrics::ride), a quarter car of the golden car's
#: form per unit sprung mass: k1, k2 (s^-2), c (s^-1), mu; not verified against ASTM E1489.
RN_FILTER_K1: float
RN_FILTER_K2: float
RN_FILTER_C: float
RN_FILTER_MU: float

_F64 = npt.NDArray[np.float64]

# ------------------------------------------------------------- vehicles
@final
class HalfCar:
    def __new__(
        cls,
        *,
        m1: float,
        m2: float,
        m3: float,
        i_pitch: float,
        kf1: float,
        cf1: float,
        kr1: float,
        cr1: float,
        kf2: float,
        cf2: float,
        kr2: float,
        cr2: float,
        a: float,
        b: float,
    ) -> HalfCar: ...

@final
class QuarterCar:
    def __new__(cls, *, ms: float, mu: float, ks: float, cs: float, kt: float, ct: float) -> QuarterCar: ...

@final
class FullCar:
    def __new__(
        cls,
        *,
        ms: float,
        i_pitch: float,
        i_roll: float,
        a: float,
        b: float,
        track_front: float,
        track_rear: float,
        mu_front: float,
        mu_rear: float,
        kt_front: float,
        ct_front: float,
        kt_rear: float,
        ct_rear: float,
        ks_front: float,
        cs_front: float,
        ks_rear: float,
        cs_rear: float,
        arb_front: float,
        arb_rear: float,
        lift_off: bool,
        bump_gap: float,
        bump_stiffness: float,
        rebound_gap: float,
        rebound_stiffness: float,
        damper_quadratic: float,
    ) -> FullCar: ...
    @property
    def is_linear(self) -> bool: ...

_Model = HalfCar | QuarterCar | FullCar

def linear_system(vehicle: _Model) -> tuple[_F64, _F64, _F64]: ...
def second_order(vehicle: _Model) -> tuple[_F64, _F64, _F64, _F64, _F64]: ...
def max_stable_step(vehicle: _Model) -> float: ...
def layout(vehicle: _Model) -> tuple[list[float], list[str]]: ...
def simulate(vehicle: _Model, inputs: _F64, dt: float, method: str, substeps: int = 1) -> dict[str, _F64]: ...
def longitudinal_column(vehicle: _Model, cg_height: float) -> _F64: ...
def simulate_time_stepped(
    vehicle: _Model,
    inputs: _F64,
    time: _F64,
    longitudinal: _F64 | None = None,
    cg_height: float = 0.0,
    substeps: int = 1,
) -> dict[str, _F64]: ...

# -------------------------------------------------------------- sensors
_Draw = tuple[str, float] | tuple[str, float, float] | tuple[str, float, float, float, float]

def sensor_terms() -> list[dict[str, Any]]: ...
@final
class SensorSpec:
    def __new__(cls, terms: dict[str, float | _Draw]) -> SensorSpec: ...
    def warnings(self) -> list[tuple[str, str]]: ...

def sensor_truth_of(
    vehicle: _Model,
    states: _F64,
    accelerations: _F64,
    offset: float,
    road_under_sensor: _F64,
    standoff: float,
    gravity: float,
    lateral: float = 0.0,
    longitudinal: _F64 | None = None,
) -> tuple[_F64, _F64, _F64, _F64]: ...

# specific_force, laser_distance, time, distance[, longitudinal_force, lateral_force[, texture_dx, texture]]
_Truth = (
    tuple[_F64, _F64, _F64, _F64]
    | tuple[_F64, _F64, _F64, _F64, _F64, _F64]
    | tuple[_F64, _F64, _F64, _F64, _F64, _F64, float, _F64]
)

def read_sensors(
    truth: _Truth,
    spec: SensorSpec,
    seed: int,
    run: int,
    dx: float = 0.01,
    corrections: dict[str, float] | None = None,
) -> tuple[dict[str, Any], list[float]]: ...

# ---------------------------------------------------------- calibration
def calibration_defaults() -> dict[str, dict[str, Any]]: ...
def validate_calibration(calibration: dict[str, Any]) -> None: ...
def calibrate(
    spec: SensorSpec, calibration: dict[str, Any], seed: int = 0, run: int = 0
) -> tuple[dict[str, Any], dict[str, float], list[float]]: ...
def calibration_check(
    spec: SensorSpec, section: str, check: dict[str, Any], seed: int = 0, run: int = 0
) -> tuple[dict[str, Any], list[float]]: ...

# ------------------------------------------------- measuring and metrics
@final
class Chain:
    def __new__(
        cls,
        *,
        gravity: float,
        dx: float,
        cutoff_wavelength: float,
        detrend_degree: int,
        highpass: _F64,
        lowpass: _F64 | None,
        padlen: int,
        hampel_half_window: int = ...,
        hampel_sigmas: float = ...,
        hampel_floor_m: float = ...,
    ) -> Chain: ...

def measure_runs(truth: _Truth, spec: SensorSpec, chain: Chain, seed: int, runs: list[int]) -> dict[str, Any]: ...
def chain_measure(
    chain: Chain,
    acceleration: _F64,
    laser: _F64,
    time: _F64,
    distance: _F64,
    valid: npt.NDArray[np.bool_] | None = None,
    smoother: Smoother | None = None,
    pitch_rate: _F64 | None = None,
) -> tuple[_F64, _F64, npt.NDArray[np.bool_] | None]: ...
def encoder_acceleration(time: _F64, distance: _F64) -> _F64: ...
def chain_finish(chain: Chain, raw: _F64, time: _F64, distance: _F64) -> tuple[_F64, _F64]: ...
@final
class StateModel:
    """The smoother's continuous-time state model (rpms.measuring.smoother)."""

    def __new__(
        cls,
        *,
        f0: _F64,
        f1: _F64,
        q0: _F64,
        q1: _F64,
        h: _F64,
        r_const: list[float],
        r_density: list[float],
        p0: _F64,
        output: int,
        longitudinal: list[float] | None = None,
        longitudinal_acc: float = 0.0,
        pitch: int | None = None,
        laser_scale: int | None = None,
        acc_scale: int | None = None,
        measured: int = 2,
    ) -> StateModel: ...
    @property
    def states(self) -> int: ...

@final
class Smoother:
    """The smoother's state model and the lags of the wheels behind the laser."""

    def __new__(cls, model: StateModel, lags: list[float] = ...) -> Smoother: ...

def metric_terms() -> list[dict[str, Any]]: ...
def compare(measured: _F64, reference: _F64) -> dict[str, float]: ...

# ------------------------------------------------------------ metrics
def iri(elevation: _F64, dx: float, segment: int | None = None) -> tuple[float, _F64, list[tuple[int, int]], int]: ...

# ------------------------------------------------- standard metrics
def iri_filter(elevation: _F64, dx: float) -> _F64: ...
def continuous_iri(elevation: _F64, dx: float, base: float) -> tuple[_F64, int, int]: ...
def rn_filter(elevation: _F64, dx: float) -> _F64: ...
def standard_metrics(measured: _F64, reference: _F64, dx: float, max_lag_m: float = ...) -> tuple[float, float, float]: ...

# ------------------------------------------ profilograph, straightedges
def profilograph_trace(elevation: _F64, dx: float, wheels: Sequence[float], cutoff: float | None = None) -> tuple[_F64, int]: ...
def profilograph_scallops(
    trace: _F64, segment: int, blanking_band: float, min_height: float, min_length: int
) -> tuple[_F64, list[tuple[int, int, int, int, float, int]]]: ...
def bump_template(trace: _F64, window: int) -> tuple[_F64, _F64]: ...
def straightedge_chord(elevation: _F64, window: int) -> _F64: ...
def straightedge_resting(elevation: _F64, window: int) -> tuple[_F64, list[int]]: ...

# ---------------------------------------------------------- batches
@final
class Batch:
    def __new__(
        cls,
        cases: list[tuple[_Truth, _F64, _F64]],
        spec: SensorSpec,
        chain: Chain,
        draws: int,
        seed: int,
        plan: _F64 | None = None,
        *,
        standard_metrics: bool = False,
        calibration: dict[str, Any] | None = None,
        smoothers: list[Smoother] | None = None,
    ) -> Batch: ...
    @property
    def n_runs(self) -> int: ...
    @property
    def metric_names(self) -> list[str]: ...
    def run_range(self, start: int, end: int, threads: int = 0) -> dict[str, Any]: ...

# -------------------------------------------------------- certification
@final
class Certification:
    def __new__(
        cls,
        cases: list[tuple[_Truth, _F64, _F64]],
        spec: SensorSpec,
        chain: Chain,
        devices: int,
        repeat_runs: int,
        seed: int,
        max_lag_m: float,
        repeatability: float,
        accuracy: float,
        calibration: dict[str, Any] | None = None,
        reference: SensorSpec | None = None,
        surface: dict[str, Any] | None = None,
        variation: dict[str, float] | None = None,
        surface_index: int = 0,
        speed_variants: list[list[tuple[_Truth, _F64, _F64]]] | None = None,
        smoothers: list[Smoother] | None = None,
    ) -> Certification: ...
    @property
    def n_devices(self) -> int: ...
    @property
    def reference_iri(self) -> list[float]: ...
    def reference_profiles(self) -> list[tuple[_F64, _F64]]: ...
    def run_devices(self, start: int, end: int, threads: int = 0) -> dict[str, Any]: ...
    def device_profiles(self, device: int) -> list[list[tuple[_F64, _F64]]]: ...

def certify_grid() -> dict[str, float]: ...

# -------------------------------------------------------------- surface
_F32 = npt.NDArray[np.float32]

def surface_kinds() -> list[dict[str, Any]]:
    """The table of surface kinds (rpms_core::surface::kinds), in index order."""
def surface_heights(kind: str | int, mpd_m: float | None, seed: int, x: _F64, y: _F64) -> _F64: ...
def surface_raster(
    kind: str | int, mpd_m: float | None, seed: int, x0: float, y0: float, step: float, nx: int, ny: int
) -> _F64: ...
def footprint_grid(
    kind: str | int,
    mpd_m: float | None,
    seed: int,
    along_m: float,
    across_m: float,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    dx: float,
    dy: float,
    loss_depth_m: float = 0.0,
) -> tuple[_F32, float, float, float, float]: ...
def surface_mpd(kind: str | int, mpd_m: float | None, seed: int) -> float: ...

# --------------------------------------------------------- test only
class _Testing(ModuleType):
    """The submodule ``rpms._core._testing``."""

    @staticmethod
    def _panic_for_test() -> None:
        """Raises a Rust panic inside the core call path (tests the guard)."""
    @staticmethod
    def core_modes(vehicle: _Model) -> list[tuple[float, float, float]]: ...
    @staticmethod
    def step_map(vehicle: _Model, dt: float, method: str, substeps: int = 1) -> tuple[_F64, _F64, _F64]: ...
    @staticmethod
    def simulate_states(vehicle: _Model, inputs: _F64, dt: float, method: str) -> _F64: ...
    @staticmethod
    def sos_filter(sos: _F64, x: _F64, padlen: int | None = None) -> _F64: ...
    @staticmethod
    def double_integrate(acc: _F64, time: _F64) -> _F64: ...
    @staticmethod
    def detrend(x: _F64, time: _F64, degree: int) -> _F64: ...
    @staticmethod
    def lag_searches(a: Sequence[_F64], b: Sequence[_F64], max_lag: int) -> tuple[_F64, _F64]:
        """Each pair's certification correlation by the bounded and by the full lag search."""
    @staticmethod
    def certification_searches(runs: Sequence[_F64], reference: _F64, max_lag: int) -> tuple[_F64, _F64]:
        """Each run against the reference, then every pair, through the reference and by the full search."""

_testing: _Testing
