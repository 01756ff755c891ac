"""The one PSD (rpms.metrics.spectrum): against a Welch estimate written out
in numpy, against Parseval's theorem on a sine, and the same numbers from
Road.psd, the ISO 8608 classification and the PSD figure of one profile."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

import rpms
from rpms import plotting
from rpms.metrics.spectrum import LOWEST_FREQUENCY, default_nperseg, psd
from rpms.roads.iso8608 import classify


def numpy_welch(z: np.ndarray, dx: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """Welch by hand: periodic Hann window, half-overlapping segments, each
    segment's least-squares line removed, one-sided density (m^3)."""
    k = np.arange(nperseg)
    window = 0.5 - 0.5 * np.cos(2 * np.pi * k / nperseg)
    step = nperseg - nperseg // 2
    x = k * dx
    spectra = []
    for start in range(0, z.size - nperseg + 1, step):
        seg = z[start:start + nperseg]
        seg = seg - np.polyval(np.polyfit(x, seg, 1), x)
        spectra.append(np.abs(np.fft.rfft(window * seg)) ** 2)
    p = np.mean(spectra, axis=0) * dx / np.sum(window**2)
    p[1:-1 if nperseg % 2 == 0 else None] *= 2.0
    return np.fft.rfftfreq(nperseg, d=dx), p


def test_psd_is_welch_with_hann_half_overlap_and_linear_detrend():
    road = rpms.Road.iso8608("C", length=300.0, dx=0.05, seed=3)
    for nperseg in (256, 1024, 4096):
        n, g = psd(road.elevation, 0.05, nperseg=nperseg)
        n_ref, g_ref = numpy_welch(np.asarray(road.elevation), 0.05, nperseg)
        np.testing.assert_allclose(n, n_ref, rtol=1e-14)
        np.testing.assert_allclose(g, g_ref, rtol=1e-9, atol=1e-12 * g_ref.max())


def test_psd_integrates_to_the_variance_of_a_sine():
    # A sine on a bin: the Hann window's power spreads over 3 bins whose sum
    # times the bin width is the sine's variance A^2 / 2 (Parseval), less
    # the little of it each segment's fitted line takes (1e-4 here).
    dx, nperseg, amp = 0.01, 2048, 0.004
    s = np.arange(8 * nperseg) * dx
    n0 = 37 / (nperseg * dx)
    n, g = psd(amp * np.sin(2 * np.pi * n0 * s), dx, nperseg=nperseg)
    assert np.sum(g) * n[1] == pytest.approx(amp**2 / 2, rel=1e-3)
    assert n[np.argmax(g)] == pytest.approx(n0)


def test_default_segment_puts_the_lowest_iso_octave_four_bins_up():
    # 4 / 0.011 cycles/m = 364 m -> 8192 samples of 5 cm; a shorter profile
    # is one segment of the largest power of two it holds.
    assert default_nperseg(20001, 0.05) == 8192
    assert default_nperseg(3000, 0.05) == 2048
    assert default_nperseg(20001, 0.05, LOWEST_FREQUENCY) == default_nperseg(20001, 0.05)
    n, _ = psd(np.random.default_rng(0).normal(size=20001), 0.05)
    assert n[4] <= LOWEST_FREQUENCY < n[5]


def test_road_psd_classification_and_figure_read_the_same_numbers():
    road = rpms.Road.iso8608("D", length=800.0, dx=0.05, seed=7)
    n, g = road.psd()
    result = classify(road)
    np.testing.assert_array_equal(result.n, n)
    np.testing.assert_array_equal(result.psd, g)
    ax = plotting.plot_psd(n, g, g).axes[0]
    drawn = ax.get_lines()[0]
    shown = (n > 0) & (g > 10.0 ** -plotting.CONTENT_DECADES * g.max())
    np.testing.assert_allclose(np.asarray(drawn.get_xdata()), 1.0 / n[shown], rtol=1e-15)
    np.testing.assert_array_equal(np.asarray(drawn.get_ydata()), g[shown])
    plt.close("all")


def test_bad_segments_are_named():
    z = np.zeros(100)
    with pytest.raises(TypeError, match="^nperseg:"):
        psd(z, 0.01, nperseg=64.0)
    with pytest.raises(ValueError, match="^nperseg:"):
        psd(z, 0.01, nperseg=101)
    with pytest.raises(ValueError, match="^dx:"):
        psd(z, 0.0)
