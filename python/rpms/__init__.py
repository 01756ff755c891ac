"""rpms: design and validation of road profile measuring systems.

Vehicle models (:class:`HalfCar`, :class:`QuarterCar`, :class:`FullCar`)
driven over roads (:class:`Road`, :class:`TwoTrackRoad`) by :func:`simulate`; sensors (:class:`Sensors`) and the
measuring algorithm (:func:`measure`, :class:`MeasuringAlgorithm`) turn the
motion into a measured profile, judged by :func:`compare`; a run that
leaves the models' range (a tyre that would pull, a saturated sensor) warns
with :class:`PhysicsWarning`. Rust numerical core. SI units throughout (m,
s, kg, N, rad) unless a name says otherwise (``speed_kmh``). The model
equations are in ``docs/model.md``.
"""

from . import _core
from .analysis import Comparison, compare, transfer_function
from .checks import block_test, bounce_test
from .iri import IriResult, MriResult, iri, mri
from .iso8608 import Classification, classify
from .logs import LogColumns, SensorLog, measure_log, read_log
from .profile_io import ProfileSet, read_profile, write_profile
from .measurement import Measurement, TwoTrackMeasurement, measure_draws, simulate_measurement
from .measuring import MeasuringAlgorithm, Profile, measure
from .paper import PaperStudy, run_paper_study
from .road import ISO_8608_GD_N0, ISO_8608_N0, Road, iso8608_psd
from .sensors import Accelerometer, DistanceEncoder, Gyro, LaserSensor, Normal, Sensors, Uniform
from .simulation import PhysicsWarning, SimulationResult, simulate
from .two_track import TwoTrackRoad
from .vehicles import FullCar, HalfCar, Modes, QuarterCar, SecondOrderMatrices, StateSpace

__version__ = _core.__version__

__all__ = [
    "Accelerometer",
    "Classification",
    "Comparison",
    "IriResult",
    "MriResult",
    "DistanceEncoder",
    "LaserSensor",
    "LogColumns",
    "Measurement",
    "MeasuringAlgorithm",
    "Normal",
    "PaperStudy",
    "PhysicsWarning",
    "Profile",
    "ProfileSet",
    "SensorLog",
    "Sensors",
    "Uniform",
    "block_test",
    "bounce_test",
    "classify",
    "compare",
    "iri",
    "mri",
    "measure",
    "measure_draws",
    "measure_log",
    "read_log",
    "read_profile",
    "write_profile",
    "run_paper_study",
    "simulate_measurement",
    "transfer_function",
    "FullCar",
    "Gyro",
    "HalfCar",
    "ISO_8608_GD_N0",
    "ISO_8608_N0",
    "Modes",
    "QuarterCar",
    "Road",
    "SecondOrderMatrices",
    "SimulationResult",
    "StateSpace",
    "TwoTrackMeasurement",
    "TwoTrackRoad",
    "__version__",
    "iso8608_psd",
    "simulate",
]
