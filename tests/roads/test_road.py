"""Road inputs: ISO 8608 generation against its target PSD, events, files."""

import numpy as np
import pytest
from scipy.signal import welch

import rpms
from rpms import ISO_8608_GD_N0, Road, iso8608_psd


def test_class_values_are_geometric_means_not_upper_limits():
    assert ISO_8608_GD_N0["A"] == 16e-6
    assert ISO_8608_GD_N0["C"] == 256e-6
    assert ISO_8608_GD_N0["H"] == 262144e-6
    classes = list(ISO_8608_GD_N0.values())
    np.testing.assert_allclose(np.array(classes[1:]) / np.array(classes[:-1]), 4.0)


@pytest.mark.parametrize("road_class", ["A", "C", "E", "H"])
def test_generated_psd_matches_iso_8608_target(road_class):
    road = Road.iso8608(road_class, length=2000.0, seed=5)
    n, g = welch(road.elevation, fs=100.0, nperseg=2**15)
    target = iso8608_psd(n[1:], ISO_8608_GD_N0[road_class])
    ratio = g[1:] / target
    # Octave bands across the ISO band, away from the generation band edges.
    for lo in 0.02 * 2.0 ** np.arange(8):  # 0.02 to 5 cycles/m
        band = (n[1:] >= lo) & (n[1:] < 2 * lo)
        assert abs(np.mean(ratio[band]) - 1.0) < 0.1, (lo, np.mean(ratio[band]))
    # Variance equals the integral of the target PSD over the band.
    grid = np.linspace(0.01, 10.0, 200_001)
    var = np.trapezoid(iso8608_psd(grid, ISO_8608_GD_N0[road_class]), grid)
    assert np.var(road.elevation) == pytest.approx(var, rel=0.2)


def test_psd_method_and_waviness():
    road = Road.iso8608(gd_n0=1e-4, waviness=2.5, length=1500.0, seed=2)
    n, g = road.psd(nperseg=2**14)
    band = (n > 0.05) & (n < 5)
    slope = np.polyfit(np.log(n[band]), np.log(g[band]), 1)[0]
    assert slope == pytest.approx(-2.5, abs=0.1)


def test_generation_is_reproducible_and_seeded():
    a = Road.iso8608("C", length=50.0, seed=9)
    b = Road.iso8608("C", length=50.0, seed=9)
    c = Road.iso8608("C", length=50.0, seed=10)
    np.testing.assert_array_equal(a.elevation, b.elevation)
    assert np.abs(a.elevation - c.elevation).max() > 1e-3
    # Class D is class C scaled by sqrt(4) for the same seed.
    d = Road.iso8608("D", length=50.0, seed=9)
    np.testing.assert_allclose(d.elevation, 2.0 * a.elevation, rtol=1e-12, atol=1e-15)


def test_bad_generator_arguments_are_named():
    with pytest.raises(ValueError, match="^road_class:"):
        Road.iso8608("Z")
    with pytest.raises(ValueError, match="^band: .*Nyquist"):
        Road.iso8608("C", dx=0.01, band=(0.01, 80.0))
    with pytest.raises(ValueError, match="^band:"):
        Road.iso8608("C", band=(1.0, 0.5))
    with pytest.raises(ValueError, match="^length:"):
        Road.iso8608("C", length=-5.0)
    with pytest.raises(ValueError, match="^dx:"):
        Road.iso8608("C", dx=float("nan"))
    with pytest.raises(TypeError, match="^seed:"):
        Road.iso8608("C", seed=1.5)
    with pytest.raises(ValueError, match="^waviness:"):
        Road.iso8608("C", waviness=-1)


def test_discrete_events():
    bump = Road.half_sine_bump(0.05, 0.4, position=3.0, length=10.0)
    assert bump.elevation.max() == pytest.approx(0.05)
    assert bump.elevation_at(3.2) == pytest.approx(0.05)
    assert bump.elevation_at(3.1) == pytest.approx(0.05 * np.sin(np.pi / 4))
    assert bump.elevation_at(2.0) == 0.0 and bump.elevation_at(4.0) == 0.0
    step = Road.step(0.02, position=5.0, length=10.0)
    assert step.elevation_at(4.99) == 0.0 and step.elevation_at(5.0) == 0.02
    ramp = Road.ramp(0.1, position=2.0, ramp_length=4.0, length=10.0)
    assert ramp.elevation_at(4.0) == pytest.approx(0.05)
    cleat = Road.rectangular_obstacle(0.015, 0.1, position=4.0, length=10.0)
    assert cleat.elevation_at(4.05) == 0.015 and cleat.elevation_at(4.2) == 0.0
    sine = Road.sine(2.0, 0.01, length=10.0)
    assert sine.elevation_at(0.5) == pytest.approx(0.01)
    assert Road.flat(5.0).elevation.max() == 0.0
    with pytest.raises(ValueError, match="^s:"):
        bump.elevation_at(11.0)


def test_from_arrays_validates():
    with pytest.raises(ValueError, match="^distance_m: must be strictly increasing"):
        Road.from_arrays([0.0, 1.0, 1.0, 2.0], [0, 0, 0, 0])
    with pytest.raises(ValueError, match="^elevation_m: length 3 does not match"):
        Road.from_arrays([0.0, 1.0, 2.0, 3.0], [0, 0, 0])
    with pytest.raises(ValueError, match="^elevation_m: value at index 1 is not finite"):
        Road.from_arrays([0.0, 1.0, 2.0], [0, np.nan, 0])
    with pytest.raises(ValueError, match="^distance_m: expected a 1-D array"):
        Road.from_arrays(np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(TypeError, match="^distance_m:"):
        Road.from_arrays(["a", "b"], [0, 0])
    road = Road.from_arrays([0.0, 0.5, 2.0], [0.0, 0.01, 0.0])
    assert road.length == 2.0 and road.elevation_at(1.25) == pytest.approx(0.005)
    with pytest.raises(ValueError):
        road.elevation[0] = 1.0  # read-only


def test_csv_round_trip_and_units(tmp_path):
    road = Road.iso8608("B", length=12.0, seed=4)
    path = tmp_path / "road.csv"
    road.to_csv(path)
    back = Road.from_csv(path, distance_column="distance_m", elevation_column="elevation_m")
    np.testing.assert_allclose(back.distance, road.distance, rtol=1e-9)
    np.testing.assert_allclose(back.elevation, road.elevation, rtol=1e-8, atol=1e-15)
    mm = tmp_path / "mm.csv"
    mm.write_text("x_ft,z_mm\n0,0\n1,2.5\n2,-1\n")
    r = Road.from_csv(mm, distance_unit="ft", elevation_unit="mm")
    np.testing.assert_allclose(r.distance, [0, 0.3048, 0.6096])
    np.testing.assert_allclose(r.elevation, [0, 0.0025, -0.001])


def test_malformed_csv_names_the_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("distance_m,elevation_m\n0,0\n0.01,oops\n0.02,0\n")
    with pytest.raises(ValueError, match=r"bad\.csv:3: column 'elevation_m': expected a number, got 'oops'"):
        Road.from_csv(bad)
    with pytest.raises(ValueError, match=r"bad\.csv:1: distance_column: no column 'dist'"):
        Road.from_csv(bad, distance_column="dist")
    with pytest.raises(ValueError, match="^elevation_unit:"):
        Road.from_csv(bad, elevation_unit="furlong")


def test_from_csv_reads_the_units_of_the_header(tmp_path):
    path = tmp_path / "mm.csv"
    path.write_text("distance_m,elevation_mm\n0,1\n0.5,-2\n1.5,4\n")
    r = Road.from_csv(path)
    np.testing.assert_array_equal(r.elevation, [1e-3, -2e-3, 4e-3])
    np.testing.assert_array_equal(r.distance, [0.0, 0.5, 1.5])  # not snapped to a uniform grid
    assert Road.from_csv(path, elevation_unit="millimetres").elevation[1] == -2e-3  # agreeing is fine
    with pytest.raises(ValueError, match=r"mm\.csv:1: elevation_unit: 'm' contradicts the header, whose column "
                                         r"'elevation_mm' is in 'mm'"):
        Road.from_csv(path, elevation_unit="m")
    plain = tmp_path / "plain.csv"
    plain.write_text("distance,elevation\n0,1\n1,2\n")
    with pytest.raises(ValueError, match=r"column 'distance': no unit.*pass distance_unit"):
        Road.from_csv(plain)
    np.testing.assert_array_equal(Road.from_csv(plain, distance_unit="ft", elevation_unit="in").elevation,
                                  [0.0254, 0.0508])


def test_from_csv_and_read_profile_give_the_same_example_road():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "logs" / "example_road.csv"
    assert path.read_text().startswith("distance_m,elevation_mm\n")
    road = Road.from_csv(path)
    channel = rpms.read_profile(path).channel("elevation")
    np.testing.assert_array_equal(road.elevation, channel.elevation)
    np.testing.assert_allclose(road.distance, channel.distance, rtol=0, atol=1e-12)
    assert 1e-3 < np.abs(road.elevation).max() < 0.1  # millimetres, not metres


def test_from_csv_reads_units_from_the_one_unit_table(tmp_path):
    from rpms import units
    import rpms.measuring.logs as logs
    from rpms.io import table as profile_io
    from rpms.sensors.models import G

    path = tmp_path / "imperial.csv"
    path.write_text("x_mi,z [in]\n0,0\n0.5,2\n1,-1\n")
    # Miles and inches were unknown to Road.from_csv, known to the other readers.
    r = Road.from_csv(path, distance_unit="mi", elevation_unit="inches")
    np.testing.assert_allclose(r.distance, [0, 804.672, 1609.344])
    np.testing.assert_allclose(r.elevation, [0, 0.0508, -0.0254])
    p = profile_io.read_csv(path)
    np.testing.assert_allclose(p.channel("z").elevation, r.elevation, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="^elevation_unit: unknown unit 'km'; expected one of m, mm, in, ft"):
        Road.from_csv(path, elevation_unit="km")
    # One table: the log columns and gravity come from it, not from copies.
    assert logs.UNITS["laser"] is units.UNITS["elevation"] and logs.UNITS["distance"] is units.UNITS["distance"]
    assert units.UNITS["acceleration"]["g"] == G
    assert logs.LogColumns(acceleration_unit="G", distance_unit="Feet").scale("distance") == 0.3048


def test_user_profile_drives_the_simulation(tmp_path):
    s = np.linspace(0.0, 30.0, 3001)
    z = 0.01 * np.sin(2 * np.pi * s / 3.0)
    path = tmp_path / "user.csv"
    path.write_text("distance_m,elevation_m\n" + "\n".join(f"{a},{b}" for a, b in zip(s, z)))
    res = rpms.simulate(rpms.HalfCar.paper(), Road.from_csv(path), 50)
    assert np.isfinite(res.states).all() and np.abs(res.state("x3")).max() > 1e-3


def test_plot_returns_figure():
    import matplotlib.pyplot as plt

    fig = Road.iso8608("C", length=20.0).plot()
    assert fig.axes[0].get_ylabel() == "elevation (mm)"
    plt.close("all")
