"""The sensors' noise as the estimators and the accuracy limit count it:
the mean square of a term drawn per run, the white noise of an
accelerometer's and a laser's samples, and the Allan floor of flicker
(``docs/model.md`` sections 6.2, 6.3 and 7.1)."""

from __future__ import annotations

import math

from rpms import _validation
from rpms.sensors.models import Normal, Uniform

#: Allan-deviation floor of flicker noise per unit of IEEE's coefficient B,
#: sqrt(2 ln 2 / pi) (IEEE Std 1293-2018).
FLICKER_FLOOR = math.sqrt(2 * math.log(2) / math.pi)


def mean_square(name: str, term) -> float:
    """E[x^2] of a sensor term: a number, or a distribution drawn per run."""
    if isinstance(term, Uniform):
        a, b = term.low, term.high
        return (a * a + a * b + b * b) / 3.0
    if isinstance(term, Normal):
        if math.isinf(term.low) and math.isinf(term.high):
            return term.mean**2 + term.sd**2
        from scipy.stats import truncnorm

        if term.sd == 0:
            return term.mean**2
        a, b = (term.low - term.mean) / term.sd, (term.high - term.mean) / term.sd
        return float(truncnorm(a, b, loc=term.mean, scale=term.sd).moment(2))
    return _validation.finite(name, term) ** 2


def acc_white_terms(acc) -> tuple[float, float]:
    """The accelerometer's white noise: the variance of each of its samples,
    (m/s^2)^2 (per-sample noise, resolution and ADC step as ``q^2 / 12``),
    and a one-sided density the samples see, (m/s^2)^2/Hz. Triggered with a
    bandwidth, the density folds into each sample (``n^2 pi f_c / 2``)."""
    step = acc.resolution
    if acc.adc_bits is not None:
        step = math.hypot(step, 2.0 * acc.full_scale / 2**acc.adc_bits)
    density = mean_square("noise_density", acc.noise_density)
    per_sample = mean_square("noise_sd", acc.noise_sd) + step * step / 12.0
    if acc.sample_rate_hz is None and acc.bandwidth_hz is not None:
        return per_sample + density * math.pi * acc.bandwidth_hz / 2.0, 0.0
    return per_sample, density


def laser_sample_var(laser) -> float:
    """The laser's white noise per sample, m^2 (noise and resolution)."""
    return mean_square("noise_sd", laser.noise_sd) + laser.resolution**2 / 12.0
