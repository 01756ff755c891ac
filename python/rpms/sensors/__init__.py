"""Sensor models (accelerometer, laser, gyro, distance encoder), datasheet presets and the Allan deviation.
"""

from rpms._lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "models": ('Accelerometer', 'DistanceEncoder', 'Gyro', 'LaserSensor', 'Normal', 'PlausibilityWarning', 'Sensors', 'Uniform',
               'TERMS', 'user_name'),
    "datasheets": ('PRESETS', 'preset'),
    "allan": ('allan_deviation',),
}, globals())
