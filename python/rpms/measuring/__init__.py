"""The measuring algorithm (inertial profile from accelerometer and laser), the simulated measuring system, real logs
and the accuracy limit of any algorithm.
"""

from rpms._lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "algorithm": ('MeasuringAlgorithm', 'Profile', 'measure'),
    "system": ('Measurement', 'TwoTrackMeasurement', 'measure_draws', 'simulate_measurement'),
    "logs": ('LogColumns', 'SensorLog', 'measure_log', 'read_log'),
    "bound": ('AccuracyBound', 'accuracy_bound'),
}, globals())
