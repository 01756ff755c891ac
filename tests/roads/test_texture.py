"""Pavement macrotexture: the ISO 13473-1 mean profile depth of known
shapes and against a direct implementation, synthetic tiles with an exact
MPD inside their band, and the laser spot's average over a periodic tile."""

import numpy as np
import pytest

from rpms.roads.texture import (
    BASELINE_M,
    Texture,
    macrotexture,
    mean_profile_depth,
    spot_average,
)


def direct_mpd(h, dx_num, dx_den):
    """MPD by the definition, baseline by baseline with numpy.polyfit; sample
    positions in exact integer arithmetic: sample i is at i dx_num / dx_den m."""
    pos = np.arange(h.size) * dx_num  # in units of 1 / dx_den m
    base_len = round(BASELINE_M * dx_den)
    msd = []
    for k in range(h.size * dx_num // base_len):
        inside = (pos >= k * base_len) & (pos < (k + 1) * base_len)
        x, y = pos[inside] / dx_den, h[inside]
        r = y - np.polyval(np.polyfit(x, y, 1), x)
        first = pos[inside] < k * base_len + base_len // 2
        msd.append(0.5 * (r[first].max() + r[~first].max()) - r.mean())
    return float(np.mean(msd))


# ------------------------------------------------------- mean profile depth
def test_symmetric_cosine_has_mpd_equal_to_its_amplitude():
    # 1001 samples per baseline, symmetric about the middle sample, with a
    # crest there and whole periods (91 samples, 9.09 mm) per baseline: the
    # fitted line is exactly 0 and each half peaks at the amplitude.
    dx = BASELINE_M / 1001
    a = 0.8e-3
    i = np.arange(5 * 1001)
    h = a * np.cos(2 * np.pi * (i % 1001 - 500) / 91)
    assert mean_profile_depth(h, dx) == pytest.approx(a, rel=1e-12)
    # Each baseline's own slope and level are removed.
    tilt = np.repeat([0.3, -2.0, 0.05, 1.0, 0.0], 1001) * (i % 1001) * dx + np.repeat([1, 2, 3, 4, 5], 1001)
    assert mean_profile_depth(h + tilt, dx) == pytest.approx(a, rel=1e-10)


def test_sine_from_zero_is_tilted_by_the_slope_suppression():
    # A sine starting at 0 on each baseline (wavelength 10 mm, dividing
    # 50 mm) is not symmetric about the baseline's middle: its least-squares
    # line has the slope s = -6 lam A / (pi L^2) (continuous), so the last
    # crest of each half, at L/2 - 3 lam/4 and L - 3 lam/4, reads
    # A + |s| (x - L/2) and MPD = A (1 + 3 lam (L - 3 lam) / (2 pi L^2)),
    # 3.3 % above A here. A cosine centred on the baseline has no tilt.
    dx, a, lam, length = 0.1e-3, 1.2e-3, 0.01, BASELINE_M
    x = np.arange(20_000) * dx
    expected = a * (1 + 3 * lam * (length - 3 * lam) / (2 * np.pi * length**2))
    assert mean_profile_depth(a * np.sin(2 * np.pi * x / lam), dx) == pytest.approx(expected, rel=1e-3)
    centred = a * np.cos(2 * np.pi * (x - length / 2) / lam)
    assert mean_profile_depth(centred, dx) == pytest.approx(a, rel=2e-3)


def test_mpd_matches_the_definition_baseline_by_baseline():
    # 0.3 mm spacing does not divide 100 mm: baselines of 333 or 334 samples,
    # one sample exactly on the 300 mm boundary.
    rng = np.random.default_rng(4)
    h = np.cumsum(rng.standard_normal(2000)) * 1e-4
    assert mean_profile_depth(h, 3e-4) == pytest.approx(direct_mpd(h, 3, 10_000), rel=1e-12)
    h = rng.standard_normal(1000) * 1e-3
    assert mean_profile_depth(h, 1e-4) == pytest.approx(direct_mpd(h, 1, 10_000), rel=1e-12)


def test_mpd_scales_with_the_amplitude_and_ignores_lines_and_partial_baselines():
    rng = np.random.default_rng(5)
    dx = 0.5e-3
    h = rng.standard_normal(1000) * 1e-3  # 5 baselines
    m = mean_profile_depth(h, dx)
    x = np.arange(h.size) * dx
    assert mean_profile_depth(3.0 * h - 0.02 * x + 7.0, dx) == pytest.approx(3.0 * m, rel=1e-10)
    # A tail shorter than a baseline is not a baseline.
    assert mean_profile_depth(np.r_[h, np.full(150, 1.0)], dx) == pytest.approx(m, rel=1e-12)


# ------------------------------------------------------------ macrotexture
@pytest.mark.parametrize("mpd", [0.3e-3, 1.0e-3, 2.0e-3])
def test_macrotexture_tile_has_the_requested_mpd(mpd):
    t = macrotexture(mpd, seed=3, length_m=2.0)
    assert isinstance(t, Texture)
    assert t.dx == 0.1e-3 and t.heights.size == 20_000 and t.length == pytest.approx(2.0)
    assert t.mpd == pytest.approx(mpd, rel=1e-12)
    assert mean_profile_depth(t.heights, t.dx) == pytest.approx(mpd, rel=1e-12)
    assert abs(t.heights.mean()) < 1e-12
    # A random texture: its height's spread is of the order of its MPD.
    assert 0.2 * mpd < t.heights.std() < 2.0 * mpd


def test_macrotexture_is_band_limited_with_the_documented_spectrum():
    band = (1e-3, 20e-3)
    t = macrotexture(1e-3, seed=1, length_m=1.0, dx_m=0.2e-3, band_m=band, slope=1.5)
    power = np.abs(np.fft.rfft(t.heights)) ** 2
    freq = np.fft.rfftfreq(t.heights.size, t.dx)
    inside = (freq >= 1 / band[1]) & (freq <= 1 / band[0])
    assert power[~inside].sum() < 0.01 * power.sum()
    # The amplitudes are the PSD's (only the phases are random): the
    # periodogram falls as n^-slope exactly.
    fit = np.polyfit(np.log(freq[inside]), np.log(power[inside]), 1)
    assert fit[0] == pytest.approx(-1.5, abs=1e-9)


def test_macrotexture_depends_on_its_seed_alone():
    a = macrotexture(1e-3, seed=7, length_m=1.0)
    np.testing.assert_array_equal(a.heights, macrotexture(1e-3, seed=7, length_m=1.0).heights)
    assert not np.array_equal(a.heights, macrotexture(1e-3, seed=8, length_m=1.0).heights)
    with pytest.raises(ValueError):
        a.heights[0] = 1.0  # read-only
    with pytest.raises(AttributeError):
        a.mpd = 2.0  # frozen


def test_texture_computes_its_own_mpd():
    h = np.random.default_rng(2).standard_normal(2000) * 1e-3
    t = Texture(dx=1e-4, heights=h)
    assert t.mpd == mean_profile_depth(h, 1e-4)
    h[0] = 5.0  # the tile holds its own copy
    assert t.heights[0] != 5.0


# ------------------------------------------------------------ spot average
def quadrature_spot_average(h, dx, w):
    """The box average of the periodic linear interpolant by the trapezoid
    rule on a grid holding every node inside the box: exact for it."""
    n, period = h.size, h.size * dx
    out = np.empty(n)
    for j in range(n):
        a, b = j * dx - w / 2, j * dx + w / 2
        nodes = np.arange(np.ceil(a / dx), np.floor(b / dx) + 1) * dx
        grid = np.unique(np.r_[a, nodes, b])
        out[j] = np.trapezoid(np.interp(grid, np.arange(n) * dx, h, period=period), grid) / w
    return out


def test_spot_average_is_exact_for_the_periodic_linear_interpolant():
    rng = np.random.default_rng(6)
    h, dx = rng.standard_normal(60) * 1e-3 + 0.2, 0.5e-3
    for w in (0.2e-3, 0.5e-3, 3.7e-3, 29.9e-3, 41e-3):  # below a sample, one, many, > the tile
        np.testing.assert_allclose(spot_average(h, dx, w), quadrature_spot_average(h, dx, w), rtol=0, atol=1e-13)


def test_spot_average_attenuates_a_sinusoid_by_the_box_transfer_function():
    # dx = L / 100: the linear interpolant itself loses (pi dx / L)^2 / 3 =
    # 3.3e-4 of the amplitude (2.1e-3 at L / 40).
    wavelength, dx = 10e-3, 0.1e-3
    x = np.arange(500) * dx  # five wavelengths
    h = 0.4e-3 + 1e-3 * np.cos(2 * np.pi * x / wavelength + 0.9)
    for r in np.linspace(0.1, 1.4, 14):
        gain = np.sin(np.pi * r) / (np.pi * r)
        expected = 0.4e-3 + gain * 1e-3 * np.cos(2 * np.pi * x / wavelength + 0.9)
        np.testing.assert_allclose(spot_average(h, dx, r * wavelength), expected, rtol=0, atol=1e-3 * 1e-3)


def test_spot_average_keeps_the_mean_and_zero_is_identity():
    t = macrotexture(1e-3, seed=2, length_m=0.5, dx_m=0.25e-3)
    for w in (0.1e-3, 1e-3, 3.3e-3, 0.7):
        assert spot_average(t.heights, t.dx, w).mean() == pytest.approx(t.heights.mean(), abs=1e-15)
    np.testing.assert_array_equal(spot_average(t.heights, t.dx, 0.0), t.heights)
    # A spot bridges the texture: the spot-averaged tile is smoother.
    assert spot_average(t.heights, t.dx, 3e-3).std() < 0.8 * t.heights.std()


# --------------------------------------------------------------- bad input
GOOD = np.zeros(2000)


@pytest.mark.parametrize(
    ("call", "exc", "start"),
    [
        (lambda: mean_profile_depth(GOOD.reshape(2, -1), 1e-4), ValueError, "heights: expected a 1-D"),
        (lambda: mean_profile_depth(np.r_[GOOD, np.nan], 1e-4), ValueError, "heights: value at index 2000"),
        (lambda: mean_profile_depth(GOOD[:999], 1e-4), ValueError, "heights: needs at least one 100 mm"),
        (lambda: mean_profile_depth(GOOD, 0.0), ValueError, "dx: must be positive"),
        (lambda: mean_profile_depth(GOOD, 0.03), ValueError, "dx: must be at most 25 mm"),
        (lambda: mean_profile_depth(GOOD, "a"), TypeError, "dx: expected a real"),
        (lambda: macrotexture(0.0), ValueError, "mpd_m: must be positive"),
        (lambda: macrotexture(1e-3, seed=-1), ValueError, "seed: must be a non-negative integer"),
        (lambda: macrotexture(1e-3, seed=True), ValueError, "seed: must be a non-negative integer"),
        (lambda: macrotexture(1e-3, length_m=1.05), ValueError, "length_m: must be a whole number of 100 mm"),
        (lambda: macrotexture(1e-3, length_m=0.0), ValueError, "length_m: must be positive"),
        (lambda: macrotexture(1e-3, length_m=1.0, dx_m=0.3e-3), ValueError, "dx_m: must divide length_m"),
        (lambda: macrotexture(1e-3, band_m=(50e-3, 0.5e-3)), ValueError, "band_m: expected (shortest, longest)"),
        (lambda: macrotexture(1e-3, band_m=(1e-3, 2e-3, 3e-3)), ValueError, "band_m: expected (shortest, longest)"),
        (lambda: macrotexture(1e-3, band_m=(0.1e-3, 50e-3)), ValueError, "band_m: must lie between two samples"),
        (lambda: macrotexture(1e-3, length_m=0.1, band_m=(1e-3, 0.2)), ValueError, "band_m: must lie between"),
        (lambda: macrotexture(1e-3, length_m=0.1, band_m=(1.0005e-3, 1.001e-3)), ValueError, "band_m: holds no harmonic"),
        (lambda: macrotexture(1e-3, slope=float("nan")), ValueError, "slope: must be finite"),
        (lambda: spot_average([1.0], 1e-3, 1e-3), ValueError, "heights: needs at least 2"),
        (lambda: spot_average(GOOD, -1e-3, 1e-3), ValueError, "dx: must be positive"),
        (lambda: spot_average(GOOD, 1e-3, -1e-3), ValueError, "spot_m: must not be negative"),
        (lambda: spot_average(GOOD, 1e-3, float("inf")), ValueError, "spot_m: must be finite"),
        (lambda: Texture(dx=0.0, heights=GOOD), ValueError, "dx: must be positive"),
        (lambda: Texture(dx=1e-4, heights=GOOD[:10]), ValueError, "heights: needs at least one 100 mm"),
    ],
)
def test_bad_input_is_named(call, exc, start):
    with pytest.raises(exc) as info:
        call()
    assert str(info.value).startswith(start), str(info.value)
