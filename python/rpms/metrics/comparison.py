"""Comparing a measured profile with its reference.

All metrics are computed on the samples the two profiles share (same grid
start and step; the shorter length). Definitions:

- ``rms_error_mm``: root mean square of ``measured - reference``, mm.
- ``max_error_mm``: largest ``|measured - reference|``, mm.
- ``correlation_pct``: Pearson correlation coefficient of the two, in %
  (0 for a measured profile that is exactly constant, as in the core;
  a constant reference is refused, since nothing correlates with it).
- ``waveband_correlation_pct``: in the manner of profiler certification
  (Karamihas and Gillespie, UMTRI 2002; ASTM E950-22): both profiles are
  band-pass filtered to a waveband (zero-phase Butterworth, default 1 to
  10 m), and the normalised cross-correlation ``sum(m r) / sqrt(sum(m^2)
  sum(r^2))`` is maximised over shifts up to ``max_lag_m``, in %.
- ``spectral_error_mm``: the frequency-domain error: the RMS (by
  Parseval's theorem, in mm) of the difference of the two amplitude
  spectra ``|FFT|``, i.e. the error that remains when phase is ignored.
  It is never larger than ``rms_error_mm``.

``rms_error_mm``, ``max_error_mm``, ``correlation_pct`` and
``reference_rms_mm`` are the batch engine's metrics (``rpms._core.compare``,
the study's ``METRIC_COLUMNS``); a test holds the two to 1e-12.
- ``spectral_correlation_pct``: Pearson correlation of the two amplitude
  spectra over the bins between the waveband limits, in %.
- ``certification_pct``: the certification cross-correlation of AASHTO R 56
  / ASTM E950 (Karamihas 2004): both profiles IRI-filtered (the golden car
  of ASTM E1926), the largest amplitude-penalised correlation ``S_ab /
  max(S_aa, S_bb)`` over shifts up to ``max_lag_m``, in %; a profile 0.7
  times the reference scores 70 (Pearson: 100). Definition and sources:
  :mod:`rpms.metrics.correlation`.
- ``iri_error_pct``: ``100 (IRI_measured - IRI_reference) / IRI_reference``.

The two standard metrics need more than the IRI's 11 m initialisation
(:data:`rpms.metrics.correlation.MIN_LENGTH_M`); on a shorter record they are None.
The batch engine computes them too (a study's ``certification_pct`` and
``iri_error_pct`` columns); a test holds the two to 1e-9.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from rpms.metrics import correlation
from rpms.metrics.correlation import DEFAULT_MAX_LAG_M


@dataclass(frozen=True)
class Comparison:
    rms_error_mm: float
    max_error_mm: float
    correlation_pct: float
    waveband_correlation_pct: float
    spectral_error_mm: float
    spectral_correlation_pct: float
    length_m: float  #: compared length
    reference_rms_mm: float  #: RMS of the reference (the signal the errors are set against)
    valid_pct: float = 100.0  #: share of the measured profile with a valid laser reading, %
    #: certification cross-correlation of the IRI-filtered profiles, %; None below MIN_LENGTH_M
    certification_pct: float | None = None
    #: IRI error of measured against reference, %; None below MIN_LENGTH_M
    iri_error_pct: float | None = None

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def common(measured, reference):
    """The shared samples ``(distance, m, r)`` of two profiles on one grid."""
    n = min(measured.elevation.size, reference.elevation.size)
    if n < 8:
        raise ValueError(f"measured: the profiles share only {n} samples")
    if not np.isclose(measured.distance[0], reference.distance[0], atol=1e-9) or not np.isclose(
        measured.dx, reference.dx, rtol=1e-9
    ):
        raise ValueError("measured: profiles must share the grid start and step")
    return reference.distance[:n], measured.elevation[:n], reference.elevation[:n]


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of ``a`` with ``b`` (``b`` not constant): 0 when
    ``a`` is exactly constant, which follows nothing of ``b``."""
    if not np.any(a - a.mean()):
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def bandpass(x: np.ndarray, dx: float, band: tuple[float, float], order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth band-pass between wavelengths ``band`` (m)."""
    short, long = band
    if not 2 * dx < short < long:
        raise ValueError(f"band: wavelengths must satisfy 2 dx < short < long, got {band}")
    sos = signal.butter(order, [1.0 / long, 1.0 / short], btype="bandpass", fs=1.0 / dx, output="sos")
    return signal.sosfiltfilt(sos, x)


def waveband_correlation(m, r, dx: float, band=(1.0, 10.0), max_lag_m: float = DEFAULT_MAX_LAG_M) -> float:
    """Maximum normalised cross-correlation (%) of the band-passed profiles
    over shifts of up to ``max_lag_m``."""
    mb, rb = bandpass(m, dx, band), bandpass(r, dx, band)
    max_lag = int(round(max_lag_m / dx))
    best = -np.inf
    for lag in range(-max_lag, max_lag + 1):
        a = mb[max(lag, 0): mb.size + min(lag, 0)]
        b = rb[max(-lag, 0): rb.size + min(-lag, 0)]
        norm = np.sqrt(np.dot(a, a) * np.dot(b, b))
        # A band-passed profile that is exactly zero follows nothing: 0, not 0/0.
        best = max(best, float(np.dot(a, b) / norm) if norm > 0 else 0.0)
    return 100.0 * best


def compare(measured, reference, *, band=(1.0, 10.0), max_lag_m: float = DEFAULT_MAX_LAG_M) -> Comparison:
    """Distance-, frequency-domain and certification metrics of a measured
    profile against its reference (see the module docstring); ``max_lag_m``
    (m) bounds the shift search of both cross-correlations."""
    s, m, r = common(measured, reference)
    if np.all(r == r[0]):
        raise ValueError("reference: is constant, so no correlation with it is defined; use a longer or rougher road")
    dx = float(s[1] - s[0])
    err = m - r
    n = m.size
    am, ar = np.abs(np.fft.rfft(m)), np.abs(np.fft.rfft(r))
    # Parseval: sum |x|^2 = (|X0|^2 + 2 sum_k |Xk|^2 (+ Nyquist)) / n.
    w = np.full(am.size, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    spectral = np.sqrt(np.sum(w * (am - ar) ** 2) / n**2)
    freqs = np.fft.rfftfreq(n, d=dx)
    inband = (freqs >= 1.0 / band[1]) & (freqs <= 1.0 / band[0])
    if np.count_nonzero(inband) < 2:
        raise ValueError(f"band: a record of {n * dx:.3g} m has {np.count_nonzero(inband)} spectral line(s) between "
                         f"{band[0]} and {band[1]} m wavelength; compare a longer record or a wider band")
    return Comparison(
        rms_error_mm=1e3 * float(np.sqrt(np.mean(err**2))),
        max_error_mm=1e3 * float(np.max(np.abs(err))),
        correlation_pct=100.0 * _pearson(m, r),
        waveband_correlation_pct=waveband_correlation(m, r, dx, band, max_lag_m),
        spectral_error_mm=1e3 * float(spectral),
        spectral_correlation_pct=100.0 * _pearson(am[inband], ar[inband]) if np.ptp(ar[inband]) > 0 else 0.0,
        length_m=float(s[-1] - s[0]),
        reference_rms_mm=1e3 * float(np.sqrt(np.mean(r**2))),
        valid_pct=_valid_pct(measured, n),
        **_standard_metrics(m, r, dx, max_lag_m),
    )


def _standard_metrics(m: np.ndarray, r: np.ndarray, dx: float, max_lag_m: float) -> dict[str, float | None]:
    """``certification_pct`` and ``iri_error_pct`` of the shared samples, or
    None for both on a record shorter than :data:`rpms.metrics.correlation.MIN_LENGTH_M`."""
    if (m.size - 1) * dx < correlation.MIN_LENGTH_M:
        return {"certification_pct": None, "iri_error_pct": None}
    certification_pct, iri_error_pct = correlation.standard_metrics(m, r, dx, max_lag_m=max_lag_m)
    return {"certification_pct": certification_pct, "iri_error_pct": iri_error_pct}


def _valid_pct(measured, n: int) -> float:
    """Share (%) of the first ``n`` samples of ``measured`` with a valid laser
    reading (its ``valid`` mask; a profile without one is all valid)."""
    valid = getattr(measured, "valid", None)
    return 100.0 if valid is None else 100.0 * float(np.mean(np.asarray(valid, dtype=bool)[:n]))


#: Default Welch segment of :func:`transfer_function`, samples: 5.12 m at
#: 1 cm, so a 25 m record averages 8 half-overlapping segments.
TRANSFER_NPERSEG = 512


@dataclass(frozen=True)
class TransferFunction:
    """Measured over reference, against spatial frequency."""

    frequency: np.ndarray  #: cycles/m
    gain: np.ndarray  #: |H|
    phase_deg: np.ndarray
    coherence: np.ndarray
    reference_psd: np.ndarray  #: m^3, to tell where the estimate means something

    @property
    def wavelength(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 1.0 / self.frequency


def transfer_function(measured, reference, *, nperseg: int | None = None) -> TransferFunction:
    """Transfer function of measured over reference profile, by Welch.

    Parameters
    ----------
    measured, reference : Profile
        Profiles on one grid (their shared samples are used, see :func:`common`).
    nperseg : int, optional
        Samples per Welch segment; by default :data:`TRANSFER_NPERSEG` or the
        record, if shorter. The segments are those of
        :func:`rpms.metrics.spectrum.psd` (Hann, 50 % overlap, linear
        detrend), but shorter than its default: a coherence needs several
        segments averaged (over one it is 1 whatever the profiles).

    Returns
    -------
    TransferFunction
        ``H = P_rm / P_rr`` (the cross-spectrum of reference and measured
        over the reference's PSD), its gain and phase, the magnitude-squared
        coherence, and the reference's PSD (m^3), against spatial frequency
        (cycles/m).
    """
    from rpms.metrics.spectrum import checked_nperseg, psd, welch_options

    s, m, r = common(measured, reference)
    dx = float(s[1] - s[0])
    n = min(m.size, TRANSFER_NPERSEG) if nperseg is None else checked_nperseg(nperseg, m.size)
    f, p_rr = psd(r, dx, nperseg=n)
    _, p_rm = signal.csd(r, m, fs=1.0 / dx, **welch_options(n))
    _, coh = signal.coherence(r, m, fs=1.0 / dx, **welch_options(n))
    with np.errstate(divide="ignore", invalid="ignore"):
        h = p_rm / p_rr
    return TransferFunction(f, np.abs(h), np.degrees(np.angle(h)), coh, p_rr)
