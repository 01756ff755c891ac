"""rpms: design and validation of road profile measuring systems.

Vehicle models (:class:`HalfCar`, :class:`QuarterCar`) driven over roads
(:class:`Road`) by :func:`simulate`, with a Rust numerical core. SI units
throughout (m, s, kg, N, rad) unless a name says otherwise (``speed_kmh``).
"""

from . import _core
from .road import ISO_8608_GD_N0, ISO_8608_N0, Road, iso8608_psd
from .simulation import SimulationResult, simulate
from .vehicles import HalfCar, Modes, QuarterCar, SecondOrderMatrices, StateSpace

__version__ = _core.__version__

__all__ = [
    "HalfCar",
    "ISO_8608_GD_N0",
    "ISO_8608_N0",
    "Modes",
    "QuarterCar",
    "Road",
    "SecondOrderMatrices",
    "SimulationResult",
    "StateSpace",
    "__version__",
    "iso8608_psd",
    "simulate",
]
