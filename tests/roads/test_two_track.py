"""Two-track roads: the isotropic coherence against numerical integration of
the 2-D spectrum, generation against the ISO 8608 target and the coherence
model, constructors and argument checks."""

import matplotlib.figure
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch
from scipy.special import k1

from rpms.roads.road import ISO_8608_GD_N0, Road, iso8608_psd
from rpms.roads.two_track import TwoTrackRoad, isotropic_coherence

GD_C = ISO_8608_GD_N0["C"]


# ------------------------------------------------------------ the formula
def _coherence_by_quadrature(n, track_width, waviness):
    """rho(n) straight from the isotropic 2-D PSD S(n, m) = C k^-(w+1):
    cross-spectrum of two lines track_width apart over the PSD of one line,
    both integrated over the lateral frequency m by quad. S is scaled by its
    value at m = 0 (a constant for fixed n) to keep the integrals O(n)."""
    def s(m):
        return (1.0 + (m / n) ** 2) ** (-(waviness + 1.0) / 2.0)

    # QAWF (weight="cos" on [0, inf)) for the oscillatory cross-spectrum.
    cross, _ = quad(s, 0.0, np.inf, weight="cos", wvar=2.0 * np.pi * track_width, limlst=200)
    auto, _ = quad(s, 0.0, np.inf, epsabs=1e-13, epsrel=1e-12)
    return cross / auto


@pytest.mark.parametrize("waviness", [1.5, 2.0, 2.5, 3.0])
@pytest.mark.parametrize("track_width", [0.3, 1.45, 2.0])
def test_closed_form_matches_numerical_integration_of_the_2d_spectrum(waviness, track_width):
    for n in (0.01, 0.05, 0.1, 0.3, 1.0):
        expected = _coherence_by_quadrature(n, track_width, waviness)
        got = isotropic_coherence(n, track_width, waviness)
        assert got == pytest.approx(expected, abs=1e-6), (n, got, expected)


def test_the_2d_spectrum_gives_the_iso_slope_along_the_track():
    # The premise of the model: integrating S = C k^-(w+1) over the lateral
    # frequency leaves a longitudinal PSD proportional to n^-w.
    for w in (2.0, 2.5):
        def g(n):
            return quad(lambda m: (n * n + m * m) ** (-(w + 1.0) / 2.0), 0.0, np.inf, epsrel=1e-12)[0]

        assert g(0.4) / g(0.1) == pytest.approx(4.0**-w, rel=1e-8)


def test_waviness_two_is_x_k1_x():
    x = np.linspace(1e-3, 20.0, 500)
    b = 1.3
    np.testing.assert_allclose(isotropic_coherence(x / (2 * np.pi * b), b), x * k1(x), rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("waviness", [0.5, 2.0, 2.5, 4.5])
def test_coherence_limits_and_monotone_decrease(waviness):
    assert isotropic_coherence(0.0, 1.45, waviness) == 1.0
    assert isotropic_coherence(5.0, 0.0, waviness) == 1.0  # zero separation
    n = np.geomspace(1e-6, 1e4, 2000)
    rho = isotropic_coherence(n, 1.45, waviness)
    assert np.all(np.isfinite(rho))
    assert np.all((rho >= 0.0) & (rho <= 1.0))
    assert np.all(np.diff(rho) <= 1e-15)
    assert rho[0] > 0.9 and rho[-1] == 0.0
    # Wavelengths a tenth of the track width are effectively independent.
    assert isotropic_coherence(10.0 / 1.45, 1.45, waviness) < 1e-10
    # No overflow or NaN at extreme arguments.
    extreme = isotropic_coherence([1e-320, 1e-200, 1e8, 1e300], 1.45, waviness)
    np.testing.assert_array_equal(extreme, [1.0, 1.0, 0.0, 0.0])


def test_coherence_shapes_and_argument_checks():
    assert isinstance(isotropic_coherence(0.1, 1.45), float)
    assert isotropic_coherence(np.zeros((2, 3)), 1.45).shape == (2, 3)
    with pytest.raises(ValueError, match="^n:"):
        isotropic_coherence([0.1, -0.1], 1.45)
    with pytest.raises(ValueError, match="^n:"):
        isotropic_coherence([0.1, np.nan], 1.45)
    with pytest.raises(TypeError, match="^n:"):
        isotropic_coherence("abc", 1.45)
    with pytest.raises(ValueError, match="^track_width:"):
        isotropic_coherence(0.1, -1.0)
    with pytest.raises(ValueError, match="^waviness:"):
        isotropic_coherence(0.1, 1.45, 0.0)


# ------------------------------------------------------------ generation
@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"length": 250.0, "dx": 0.05, "seed": 7},
        {"gd_n0": 3e-5, "waviness": 2.5, "band": (0.05, 4.0), "seed": 3},
    ],
)
def test_left_track_is_road_iso8608_with_the_same_seed(kwargs):
    road = Road.iso8608("B", **kwargs)
    for coherence in ("isotropic", 0.0, 0.3, 1.0):
        pair = TwoTrackRoad.iso8608("B", coherence=coherence, **kwargs)
        np.testing.assert_array_equal(pair.left.elevation, road.elevation)
        np.testing.assert_array_equal(pair.distance, road.distance)
        assert pair.right.elevation.shape == road.elevation.shape


def test_reproducible_from_seed():
    a = TwoTrackRoad.iso8608(seed=4, length=50.0)
    b = TwoTrackRoad.iso8608(seed=4, length=50.0)
    c = TwoTrackRoad.iso8608(seed=5, length=50.0)
    np.testing.assert_array_equal(a.right.elevation, b.right.elevation)
    assert not np.allclose(a.right.elevation, c.right.elevation)
    assert not np.allclose(a.left.elevation, a.right.elevation)


@pytest.mark.parametrize("seed", [0, 1])
def test_each_track_psd_matches_the_iso_8608_target(seed):
    pair = TwoTrackRoad.iso8608("C", length=2000.0, dx=0.05, band=(0.02, 5.0), seed=seed)
    grid = np.linspace(0.02, 5.0, 200_001)
    variance = np.trapezoid(iso8608_psd(grid, GD_C), grid)
    for track in (pair.left, pair.right):
        n, g = welch(track.elevation, fs=1.0 / pair.dx, nperseg=2**13)
        ratio = g[1:] / iso8608_psd(n[1:], GD_C)
        # Octave bands inside the generation band, clear of its edges.
        for lo in 0.04 * 2.0 ** np.arange(6):  # 0.04 to 2.56 cycles/m
            band = (n[1:] >= lo) & (n[1:] < 2 * lo)
            assert abs(np.mean(ratio[band]) - 1.0) < 0.2, (track.name, lo, np.mean(ratio[band]))
        assert np.var(track.elevation) == pytest.approx(variance, rel=0.2)


def test_estimated_coherence_follows_the_isotropic_model():
    n_check = np.array([0.03, 0.05, 0.08, 0.12, 0.2, 0.3])
    msc = []
    for seed in range(4):
        pair = TwoTrackRoad.iso8608("C", length=4000.0, dx=0.05, seed=seed)
        n, c = pair.coherence_estimate(nperseg=2**11)
        msc.append(np.interp(n_check, n, c))
    target = isotropic_coherence(n_check, 1.45) ** 2  # about 0.86 down to 0.02
    np.testing.assert_allclose(np.mean(msc, axis=0), target, atol=0.06)


def test_track_width_sets_the_isotropic_coherence():
    # The wider pair decorrelates at longer wavelengths.
    n_check = np.array([0.05, 0.1, 0.15])
    est = {}
    for width in (0.5, 3.0):
        msc = []
        for seed in range(3):
            pair = TwoTrackRoad.iso8608(track_width=width, length=4000.0, dx=0.05, seed=seed)
            n, c = pair.coherence_estimate(nperseg=2**11)
            msc.append(np.interp(n_check, n, c))
        est[width] = np.mean(msc, axis=0)
        np.testing.assert_allclose(est[width], isotropic_coherence(n_check, width) ** 2, atol=0.06)
    assert np.all(est[0.5] > est[3.0] + 0.3)


def test_isotropic_equals_the_same_model_given_as_a_callable():
    kwargs = dict(track_width=1.2, waviness=2.5, length=80.0, seed=9)
    a = TwoTrackRoad.iso8608(coherence="isotropic", **kwargs)
    b = TwoTrackRoad.iso8608(coherence=lambda n: isotropic_coherence(n, 1.2, 2.5), **kwargs)
    np.testing.assert_array_equal(a.right.elevation, b.right.elevation)
    c = TwoTrackRoad.iso8608(coherence=lambda n: 0.4, **kwargs)  # scalar result broadcasts
    d = TwoTrackRoad.iso8608(coherence=0.4, **kwargs)
    np.testing.assert_array_equal(c.right.elevation, d.right.elevation)


def test_constant_coherence_one_gives_identical_tracks():
    pair = TwoTrackRoad.iso8608("D", coherence=1.0, length=200.0, seed=2)
    np.testing.assert_array_equal(pair.left.elevation, pair.right.elevation)


def test_constant_coherence_zero_gives_uncorrelated_tracks():
    # A band starting at 0.2 cycles/m gives enough independent components
    # over 2 km for the sample correlation to sit near zero.
    kwargs = dict(length=2000.0, dx=0.05, band=(0.2, 5.0), seed=1)
    pair = TwoTrackRoad.iso8608(coherence=0.0, **kwargs)
    assert abs(np.corrcoef(pair.left.elevation, pair.right.elevation)[0, 1]) < 0.1
    n, c = pair.coherence_estimate()
    in_band = (n > 0.2) & (n < 5.0)
    assert np.mean(c[in_band]) < 0.1  # only the estimator's bias
    half = TwoTrackRoad.iso8608(coherence=0.5, **kwargs)
    n, c = half.coherence_estimate()
    assert np.mean(c[in_band]) == pytest.approx(0.25, abs=0.05)
    assert np.corrcoef(half.left.elevation, half.right.elevation)[0, 1] == pytest.approx(0.5, abs=0.1)


# ---------------------------------------------------------- constructors
def test_same_and_from_roads():
    road = Road.iso8608("A", length=30.0, seed=1)
    pair = TwoTrackRoad.same(road, track_width=1.6)
    assert pair.left is road and pair.right is road
    assert pair.track_width == 1.6 and pair.name == road.name
    np.testing.assert_array_equal(pair.distance, road.distance)
    assert pair.dx == pytest.approx(0.01)
    assert pair.length == pytest.approx(road.length)
    n, c = pair.coherence_estimate()
    np.testing.assert_allclose(c[1:], 1.0, rtol=1e-9)

    other = Road.sine(2.0, 0.01, length=30.0)
    both = TwoTrackRoad.from_roads(road, other, 1.5)
    assert both.left is road and both.right is other and both.track_width == 1.5
    assert TwoTrackRoad.from_roads(road, other, 1.5, name="pair").name == "pair"
    with pytest.raises(Exception):
        both.track_width = 2.0  # frozen


def test_grid_mismatch_and_bad_arguments():
    road = Road.iso8608(length=30.0)
    with pytest.raises(ValueError, match="^right:"):
        TwoTrackRoad.from_roads(road, Road.iso8608(length=31.0), 1.45)
    with pytest.raises(ValueError, match="^right:"):
        TwoTrackRoad.from_roads(road, Road.iso8608(length=30.0, dx=0.02), 1.45)
    shifted = Road(road.distance + 0.005, road.elevation)
    with pytest.raises(ValueError, match="^right:"):
        TwoTrackRoad.from_roads(road, shifted, 1.45)
    with pytest.raises(TypeError, match="^left:"):
        TwoTrackRoad.from_roads(road.elevation, road, 1.45)
    with pytest.raises(TypeError, match="^road:"):
        TwoTrackRoad.same("road")
    with pytest.raises(ValueError, match="^track_width:"):
        TwoTrackRoad.same(road, track_width=0.0)
    with pytest.raises(ValueError, match="^track_width:"):
        TwoTrackRoad.iso8608(track_width=-1.0)

    with pytest.raises(ValueError, match="^road_class:"):
        TwoTrackRoad.iso8608("Z")
    with pytest.raises(ValueError, match="^band:"):
        TwoTrackRoad.iso8608(dx=0.1, band=(0.01, 6.0))
    with pytest.raises(ValueError, match="^waviness:"):
        TwoTrackRoad.iso8608(waviness=5.0)
    with pytest.raises(TypeError, match="^seed:"):
        TwoTrackRoad.iso8608(seed=-1)
    with pytest.raises(ValueError, match="^coherence:"):
        TwoTrackRoad.iso8608(coherence="anisotropic")
    for bad in (1.5, -0.1, float("nan")):
        with pytest.raises(ValueError, match="^coherence:"):
            TwoTrackRoad.iso8608(coherence=bad)
    with pytest.raises(TypeError, match="^coherence:"):
        TwoTrackRoad.iso8608(coherence=True)
    with pytest.raises(TypeError, match="^coherence:"):
        TwoTrackRoad.iso8608(coherence=[0.5])
    with pytest.raises(ValueError, match="^coherence:"):
        TwoTrackRoad.iso8608(coherence=lambda n: 2.0 * np.ones_like(n))
    with pytest.raises(ValueError, match="^coherence:"):
        TwoTrackRoad.iso8608(coherence=lambda n: np.ones(3))

    pair = TwoTrackRoad.same(road)
    with pytest.raises(ValueError, match="^nperseg:"):
        pair.coherence_estimate(nperseg=10**6)
    with pytest.raises(TypeError, match="^nperseg:"):
        pair.coherence_estimate(nperseg=256.0)
    uneven = Road([0.0, 1.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="^dx:"):
        TwoTrackRoad.same(uneven).coherence_estimate()


def test_plot_returns_a_figure():
    import matplotlib.pyplot as plt

    pair = TwoTrackRoad.iso8608(length=20.0)
    fig = pair.plot()
    assert isinstance(fig, matplotlib.figure.Figure)
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.lines] == ["left track", "right track"]
    np.testing.assert_allclose(ax.lines[1].get_ydata(), pair.right.elevation * 1e3)
    assert "mm" in ax.get_ylabel() and "(m)" in ax.get_xlabel()
    plt.close(fig)
    fig2, ax2 = plt.subplots()
    assert pair.plot(ax=ax2) is fig2
    plt.close(fig2)
