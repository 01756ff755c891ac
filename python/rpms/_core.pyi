"""Type stubs of the private extension module (Rust, pyo3)."""

from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

_F64 = npt.NDArray[np.float64]

class HalfCar:
    def __init__(
        self,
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
    ) -> None: ...

class QuarterCar:
    def __init__(self, *, ms: float, mu: float, ks: float, cs: float, kt: float, ct: float) -> None: ...

_Model = HalfCar | QuarterCar

def linear_system(vehicle: _Model) -> tuple[_F64, _F64, _F64]: ...
def second_order(vehicle: _Model) -> tuple[_F64, _F64, _F64, _F64, _F64]: ...
def core_modes(vehicle: _Model) -> list[tuple[float, float, float]]: ...
def max_stable_step(vehicle: _Model) -> float: ...
def layout(vehicle: _Model) -> tuple[list[float], list[str]]: ...
def step_map(vehicle: _Model, dt: float, method: str, substeps: int = 1) -> tuple[_F64, _F64, _F64]: ...
def simulate(
    vehicle: _Model, inputs: _F64, dt: float, method: str, substeps: int = 1
) -> dict[str, _F64]: ...
def simulate_states(vehicle: _Model, inputs: _F64, dt: float, method: str) -> _F64: ...
def _panic_for_test() -> Any: ...
