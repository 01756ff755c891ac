"""The power spectral density of a road profile: one estimator for every
PSD rpms reports (:meth:`rpms.Road.psd`, the ISO 8608 classification, the
transfer function of a measurement and the PSD figures), so a plotted
spectrum and a classification of the same profile read the same numbers.

The estimator is Welch's method as ISO 8608 practice applies it to road
profiles: Hann window, 50 % overlap, each segment's least-squares line
removed (a profile's grade and offset would otherwise leak into the lowest
bins), one-sided density scaling. Spatial frequency ``n`` is in cycles/m
and the displacement PSD ``Gd(n)`` in m^2/(cycles/m) = m^3, so that
``sum(Gd) * dn`` is the variance of the (detrended) profile, m^2.

The default segment is long enough that the lowest ISO 8608 octave-band
centre, :data:`LOWEST_FREQUENCY` (0.011 cycles/m), lies
:data:`SEGMENT_CYCLES` bins up (a 364 m segment), capped at the profile:
a profile shorter than that is one segment as long as it allows (a
periodogram, whose bins scatter as chi-square with 2 degrees of freedom;
:func:`rpms.classify` corrects its fit for that).

References
----------
ISO 8608:2016, Mechanical vibration - Road surface profiles - Reporting
of measured data, Annex C (PSD estimation: detrending, windowing,
averaging). Welch, P. D. (1967), The use of fast Fourier transform for the
estimation of power spectra, IEEE Transactions on Audio and
Electroacoustics 15 (2), 70-73.
"""

from __future__ import annotations

import math

import numpy as np

from rpms import _validation

#: Window of every Welch segment.
WINDOW = "hann"
#: What is removed from each segment before its transform.
DETREND = "linear"
#: The lowest ISO 8608 octave-band centre, ``2^(-7 + 1/2)`` cycles/m as the
#: standard prints it (and the low end of :func:`rpms.classify`'s default
#: band): the lowest frequency the default segment resolves.
LOWEST_FREQUENCY = 0.011
#: The default segment spans at least this many cycles of the lowest
#: frequency, so that frequency is that many bins up: below the 4th bin a
#: w = 2 road reads 10 to 30 % high from the window's leakage, and the 1st
#: bin half low from the detrend.
SEGMENT_CYCLES = 4
#: Shortest segment accepted, samples.
MIN_NPERSEG = 8


def default_nperseg(samples: int, dx: float, lowest_frequency: float = LOWEST_FREQUENCY) -> int:
    """The default Welch segment length.

    Parameters
    ----------
    samples : int
        Samples in the profile.
    dx : float
        Sample interval, m.
    lowest_frequency : float
        The lowest spatial frequency to resolve, cycles/m.

    Returns
    -------
    int
        The smallest power of two spanning ``SEGMENT_CYCLES / lowest_frequency``
        metres, but no more than the largest power of two not above
        ``samples``: a short profile gets one segment as long as it allows,
        a long one several, averaged.
    """
    largest = 1 << (int(samples).bit_length() - 1)
    wanted = 1 << max(0, math.ceil(math.log2(SEGMENT_CYCLES / lowest_frequency / dx)))
    return max(min(wanted, largest), 1)


def checked_nperseg(nperseg, samples: int) -> int:
    """``nperseg`` as an int if it is an integer from :data:`MIN_NPERSEG` to
    ``samples``; else TypeError or ValueError naming ``nperseg``."""
    if isinstance(nperseg, bool) or not isinstance(nperseg, (int, np.integer)):
        raise TypeError(f"nperseg: expected an integer, got {type(nperseg).__name__}")
    if not MIN_NPERSEG <= nperseg <= samples:
        raise ValueError(
            f"nperseg: must lie from {MIN_NPERSEG} to the {samples} samples of the profile, got {nperseg}"
        )
    return int(nperseg)


def uniform_step(distance) -> float:
    """The sample interval (m) of strictly increasing, uniformly spaced
    ``distance`` (m, within 1e-6 of the mean step); ValueError naming
    ``distance`` otherwise."""
    d = _validation.vector("distance", distance, min_len=2)
    steps = np.diff(d)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(f"distance: must be strictly increasing (sample {k + 1} does not follow sample {k})")
    dx = float(np.mean(steps))
    if not np.allclose(steps, dx, rtol=1e-6, atol=0.0):
        raise ValueError(
            f"distance: samples must be uniformly spaced for the PSD; steps range from "
            f"{steps.min():.6g} to {steps.max():.6g} m (resample onto a uniform grid first)"
        )
    return dx


def welch_options(nperseg: int) -> dict:
    """The keywords of ``scipy.signal.welch``, ``csd`` and ``coherence``
    that make them this module's estimator, for segments of ``nperseg``
    samples."""
    return {"window": WINDOW, "nperseg": nperseg, "noverlap": nperseg // 2, "detrend": DETREND}


def psd(elevation, dx: float, *, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided displacement PSD of a profile by Welch's method.

    Parameters
    ----------
    elevation : array_like
        Elevation, m, on a uniform grid.
    dx : float
        Sample interval, m.
    nperseg : int, optional
        Samples per segment, from 8 to ``len(elevation)``; by default
        :func:`default_nperseg` of the profile.

    Returns
    -------
    n : numpy.ndarray
        Spatial frequency, cycles/m, from 0 to ``0.5 / dx`` in steps of
        ``1 / (nperseg dx)``.
    gd : numpy.ndarray
        Displacement PSD, m^2/(cycles/m) = m^3.

    References
    ----------
    ISO 8608:2016, Annex C; Welch (1967). See the module docstring.
    """
    from scipy.signal import welch

    z = _validation.vector("elevation", elevation, min_len=2)
    step = _validation.positive("dx", dx)
    seg = default_nperseg(z.size, step) if nperseg is None else checked_nperseg(nperseg, z.size)
    return welch(z, fs=1.0 / step, scaling="density", **welch_options(seg))
