"""Pavement macrotexture: mean profile depth, synthetic texture tiles, and
the laser spot's average over them.

:func:`mean_profile_depth` is the MPD of ISO 13473-1:2019. What it follows
(the standard's own text was not available here; this is its procedure as
the public reference implementation ``captif-slp`` of Waka Kotahi's CAPTIF
codes it, citing clause 7.8 for the mean segment depth): the profile is cut
into 100 mm baselines; in each, the least-squares line is removed (slope
suppression); the baseline is split into two 50 mm halves and the highest
point (peak level) of each is found; the baseline's mean segment depth
(MSD) is the mean of the two peak levels minus the baseline's mean level
(0 after the line fit); the MPD is the mean of the MSDs. captif-slp fits
the line for spot measurements and high-pass filters continuous ones
instead; here it is always the line, per baseline. Not done here, as the
profiles this package makes need none of it: drop-out interpolation (7.3),
spike removal (7.5), resampling and the low-pass filter. Not verified: the
clause numbers beyond those captif-slp quotes, and how a record's tail
shorter than a baseline is treated (here only whole baselines count). The
VTI reference implementation (P. Andrén and T. Lundberg, "Mean Profile
Depth - a reference implementation", 2021) was not consulted.

:func:`macrotexture` synthesises a periodic tile of texture with a given
MPD; :func:`spot_average` is the average a laser's uniform spot reads over
such a tile (the independent reference for the Rust core's own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rpms import _validation

#: ISO 13473-1 baseline length, m (its two halves are 50 mm each).
BASELINE_M = 0.1
#: Default texture band, m: the macrotexture wavelengths of ISO 13473-1
#: (0.5 mm to 50 mm).
MACROTEXTURE_BAND_M = (0.5e-3, 50e-3)
#: Default spectral exponent w of the tile's displacement PSD ~ n^-w (n
#: cycles/m). w = 1 gives equal power in every 1/3-octave band (a texture
#: level spectrum flat in 1/3-octave bands, in ISO 13473-4 terms). This is
#: an assumption: measured texture spectra differ from surface to surface
#: (rising or falling with wavelength); ISO 8608 uses w = 2 for unevenness
#: at much longer wavelengths.
TEXTURE_SLOPE = 1.0
#: Relative tolerance for lengths that must be whole multiples (tile length
#: in baselines and in samples), so that decimal inputs such as 10.0 m at
#: 0.1 mm pass.
_WHOLE_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Texture:
    """A periodic tile of surface heights under the laser.

    ``heights[k]`` (m, positive up, towards the sensor) at ``k * dx`` (m),
    repeating every ``len(heights) * dx``. ``mpd`` (m) is its mean profile
    depth (:func:`mean_profile_depth`), computed here, over the tile's whole
    100 mm baselines.
    """

    dx: float
    heights: np.ndarray
    mpd: float = field(init=False)

    def __post_init__(self):
        dx = _validation.positive("dx", self.dx)
        heights = _validation.frozen(_validation.vector("heights", self.heights, min_len=2))
        object.__setattr__(self, "dx", dx)
        object.__setattr__(self, "heights", heights)
        object.__setattr__(self, "mpd", mean_profile_depth(heights, dx))

    @property
    def length(self) -> float:
        """Length of the tile, m."""
        return self.heights.size * self.dx


def mean_profile_depth(heights: object, dx: object) -> float:
    """Mean profile depth (m) of a profile ``heights`` (m) sampled every
    ``dx`` (m), per ISO 13473-1:2019 (see the module documentation).

    Sample k sits at ``k dx`` and belongs to baseline ``floor(k dx / 0.1 m)``
    and, within it, to the first or second 50 mm half; only the baselines
    the record covers whole (``n dx`` long, n samples) count.
    """
    h = _validation.vector("heights", heights, min_len=2)
    step = _validation.positive("dx", dx)
    if step > BASELINE_M / 4:
        raise ValueError(f"dx: must be at most 25 mm (two samples per 50 mm half), got {step}")
    n_base = math.floor(h.size * step / BASELINE_M * (1 + _WHOLE_TOL))
    if n_base < 1:
        raise ValueError(f"heights: needs at least one 100 mm baseline, got {h.size} samples "
                         f"= {h.size * step * 1e3:.6g} mm")
    # Position in baselines; the tolerance puts a sample on a boundary into
    # the baseline (or half) it starts.
    pos = np.arange(h.size) * (step / BASELINE_M) + _WHOLE_TOL
    base = np.floor(pos).astype(np.int64)
    keep = base < n_base
    h, pos, base = h[keep], pos[keep], base[keep]
    residual = h - _line_fits(pos - base - 0.5, h, base, n_base)
    half = 2 * base + (pos - base >= 0.5)
    starts = np.flatnonzero(np.r_[True, half[1:] != half[:-1]])
    peaks = np.maximum.reduceat(residual, starts)  # dx <= 25 mm: every half holds 2 samples or more
    level = np.bincount(base, weights=residual, minlength=n_base) / np.bincount(base, minlength=n_base)
    msd = 0.5 * (peaks[0::2] + peaks[1::2]) - level
    return float(msd.mean())


def _line_fits(u: np.ndarray, h: np.ndarray, group: np.ndarray, n: int) -> np.ndarray:
    """The least-squares line through ``(u, h)`` within each group, evaluated
    at each point. ``u`` is centred on each group's middle, which keeps the
    normal equations well conditioned."""
    def total(w):
        return np.bincount(group, weights=w, minlength=n)

    count, su, suu, sh, suh = np.bincount(group, minlength=n), total(u), total(u * u), total(h), total(u * h)
    det = count * suu - su * su
    slope = (count * suh - su * sh) / det
    offset = (sh - slope * su) / count
    return offset[group] + slope[group] * u


def macrotexture(
    mpd_m: object,
    *,
    seed: object = 0,
    length_m: object = 10.0,
    dx_m: object = 0.1e-3,
    band_m: object = MACROTEXTURE_BAND_M,
    slope: object = TEXTURE_SLOPE,
) -> Texture:
    """A periodic tile of pavement macrotexture whose MPD is ``mpd_m`` (m).

    Spectral synthesis on the tile's harmonics ``k / length_m`` (cycles/m):
    the harmonics with wavelengths inside ``band_m`` (m, (shortest,
    longest)) get the amplitude of a one-sided displacement PSD ~ n^-slope
    (:data:`TEXTURE_SLOPE`) and a random phase from
    ``numpy.random.default_rng(seed)``; every other harmonic is 0. The sum
    (inverse FFT) is scaled so that :func:`mean_profile_depth` of the tile
    is exactly ``mpd_m`` (the MPD scales with the amplitude). ``length_m``
    must be a whole number of 100 mm baselines and of samples ``dx_m``.
    Typical MPD: 0.3 mm (smooth asphalt) to 2 mm (surface dressing).
    """
    target = _validation.positive("mpd_m", mpd_m)
    gen_seed = _validation.count("seed", seed)
    length = _validation.positive("length_m", length_m)
    dx = _validation.positive("dx_m", dx_m)
    w = _validation.finite("slope", slope)
    baselines = length / BASELINE_M
    if abs(baselines - round(baselines)) > _WHOLE_TOL * baselines or round(baselines) < 1:
        raise ValueError(f"length_m: must be a whole number of 100 mm baselines, got {length}")
    n = length / dx
    if abs(n - round(n)) > _WHOLE_TOL * n:
        raise ValueError(f"dx_m: must divide length_m ({length}) into whole samples, got {dx}")
    n = int(round(n))
    band = _validation.vector("band_m", band_m, min_len=2)
    if band.size != 2 or not 0.0 < band[0] < band[1]:
        raise ValueError(f"band_m: expected (shortest, longest) wavelengths with 0 < shortest < longest, "
                         f"got {band.tolist()}")
    if band[0] < 2.0 * dx or band[1] > length:
        raise ValueError(f"band_m: must lie between two samples (2 dx_m = {2.0 * dx}) and the tile "
                         f"(length_m = {length}), got {band.tolist()}")
    k = np.arange(n // 2 + 1)
    freq = k / length
    inside = (freq >= 1.0 / band[1]) & (freq <= 1.0 / band[0])
    if not inside.any():
        raise ValueError(f"band_m: holds no harmonic of the tile, got {band.tolist()}")
    spectrum = np.zeros(k.size, dtype=complex)
    phase = np.random.default_rng(gen_seed).uniform(0.0, 2.0 * np.pi, k.size)
    spectrum[inside] = freq[inside] ** (-w / 2.0) * np.exp(1j * phase[inside])
    heights = np.fft.irfft(spectrum, n)
    heights *= target / mean_profile_depth(heights, dx)
    return Texture(dx=dx, heights=heights)


def spot_average(heights: object, dx: object, spot_m: object) -> np.ndarray:
    """What a uniform laser spot ``spot_m`` (m) wide reads over a PERIODIC
    tile ``heights`` (m, spaced ``dx`` m): at each sample ``x_j = j dx``
    the mean of the tile's periodic piecewise-linear interpolant f over
    ``[x_j - spot_m / 2, x_j + spot_m / 2]``, exactly (the integral of f is
    piecewise quadratic). A spot of 0 returns the heights; the mean of the
    tile is kept.
    """
    h = _validation.vector("heights", heights, min_len=2)
    step = _validation.positive("dx", dx)
    width = _validation.non_negative("spot_m", spot_m)
    if width == 0.0:
        return h
    mean = h.mean()
    z = h - mean  # a zero-mean tile: its integral stays bounded, so no precision is lost
    n = z.size
    ends = np.arange(n) * step
    upper = _periodic_integral(z, step, ends + 0.5 * width)
    lower = _periodic_integral(z, step, ends - 0.5 * width)
    return mean + (upper - lower) / width


def _periodic_integral(z: np.ndarray, dx: float, x: np.ndarray) -> np.ndarray:
    """The integral from 0 to x of the periodic linear interpolant of the
    zero-mean tile z (so a whole period integrates to 0)."""
    n = z.size
    nodes = np.concatenate(([0.0], np.cumsum(0.5 * dx * (z + np.roll(z, -1)))))  # at k dx, k = 0..n
    cells = x / dx
    k = np.floor(cells)
    u = (cells - k) * dx  # offset into the cell, [0, dx)
    i = np.mod(k, n).astype(np.int64)
    left, right = z[i], z[(i + 1) % n]
    return nodes[i] + left * u + (right - left) * u * u / (2.0 * dx)
