"""Allan deviation of a sampled rate signal (an accelerometer at rest, say).

:func:`allan_deviation` is the overlapping Allan deviation (IEEE Std
1139-2008; IEEE Std 952-1997, Annex C): for an averaging time
``tau = m / fs`` (m whole samples),

    sigma^2(tau) = 1 / (2 (N - 2m + 1)) sum_k (ybar_{k+m} - ybar_k)^2,

where ``ybar_k`` is the mean of ``x[k : k+m]`` and the sum runs over every
start k (overlapping windows). With the cumulative sum S of x,
``m ybar_k = S[k+m] - S[k]``, so each tau costs O(N).

The noise terms read off it, in the datasheet conventions rpms uses
(:mod:`rpms.sensors.models`; IEEE Std 952-1997 Annex C, IEEE Std 1139-2008 and
El-Sheimy, Hou and Niu, IEEE Trans. Instrum. Meas. 57(1), 2008, Table I,
give the same laws):

- white noise of ONE-SIDED density ``n`` (datasheet ``ug/sqrt(Hz)``; the
  power spectral density is ``n^2`` for f > 0): ``sigma = n / sqrt(2 tau)``.
  IEEE 952 writes ``sigma = N / sqrt(tau)`` for a two-sided rate PSD
  ``N^2`` (its sigma^2 = 4 int_0^inf S(f) sin^4(pi f tau) / (pi f tau)^2 df),
  so ``N = n / sqrt(2)``; IEEE 1139 writes ``sigma^2 = h0 / (2
  tau)`` with the one-sided ``h0 = n^2``. Sampled at fs, such noise has the
  per-sample standard deviation ``n sqrt(fs / 2)`` (the density up to
  Nyquist).
- bias instability: the flat floor of sigma (datasheets quote the floor);
- rate random walk K (increments of variance ``K^2 dt``):
  ``sigma = K sqrt(tau / 3)``;
- a ramp of slope R: ``sigma = R tau / sqrt(2)``.
"""

from __future__ import annotations

import numpy as np

from rpms import _validation

#: Default averaging times per decade.
TAUS_PER_DECADE = 10


def allan_deviation(x: object, fs: object, taus: object = None) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping Allan deviation of ``x`` sampled at ``fs`` (Hz).

    ``taus`` (s) are rounded to whole numbers of samples, each from 1 to
    N/2 samples; by default about 10 per decade from ``1/fs`` to
    ``N / (3 fs)``. Returns ``(tau_s, adev)``: the averaging times actually
    used (s) and the Allan deviation at each, in the units of ``x``.
    """
    y = _validation.vector("x", x, min_len=3)
    rate = _validation.positive("fs", fs)
    n = y.size
    m = _default_windows(n) if taus is None else _windows(taus, rate, n)
    # A constant leaves the Allan deviation unchanged; removing the mean
    # keeps the cumulative sum small, so differences of it stay accurate.
    s = np.concatenate(([0.0], np.cumsum(y - y.mean())))
    adev = np.empty(m.size)
    for i, w in enumerate(m):
        d = s[2 * w:] - 2.0 * s[w:n + 1 - w] + s[:n + 1 - 2 * w]
        adev[i] = np.sqrt(np.dot(d, d) / (2.0 * float(w) ** 2 * d.size))
    return m / rate, adev


def _default_windows(n: int) -> np.ndarray:
    """Whole numbers of samples, about TAUS_PER_DECADE per decade, from 1 to n // 3."""
    top = n // 3
    count = max(1, int(np.ceil(TAUS_PER_DECADE * np.log10(top))) + 1)
    return np.unique(np.round(np.logspace(0.0, np.log10(top), count)).astype(np.int64))


def _windows(taus: object, rate: float, n: int) -> np.ndarray:
    t = _validation.vector("taus", taus)
    if np.any(t <= 0.0):
        raise ValueError(f"taus: must be positive, got {t[t <= 0.0][0]}")
    m = np.round(t * rate)  # float first: a huge tau must not wrap round as an integer
    if np.any(m < 1):
        raise ValueError(f"taus: {t[m < 1][0]} s is shorter than one sample (1/fs = {1.0 / rate} s)")
    if np.any(2 * m > n):
        raise ValueError(f"taus: {t[2 * m > n][0]} s is longer than half the record ({n // 2} samples "
                         f"= {(n // 2) / rate} s)")
    return m.astype(np.int64)
