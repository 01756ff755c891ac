"""Profile files: ProfileSet checks, ERD, CSV and OpenCRG round trips and
errors, atomic writes, suffix dispatch."""

import math
import re

import numpy as np
import pytest
import rpms.io.files

import rpms.io.profiles as profile_io
from rpms.measuring.algorithm import Profile
from rpms.io.profiles import (
    ProfileSet,
    crg_tracks,
    read_crg,
    read_csv,
    read_erd,
    read_profile,
    write_crg,
    write_csv,
    write_erd,
    write_profile,
)


def two_tracks(n=201, dx=0.025, start=12.5):
    d = start + dx * np.arange(n)
    left = 4e-3 * np.sin(2 * np.pi * d / 3.1) + 1e-4 * np.cos(7 * d)
    right = -3e-3 * np.cos(2 * np.pi * d / 2.3) + 2e-5 * d
    return ProfileSet(d, {"left": left, "right": right}, {"DATE": "11/Apr/1997"}, name="run 1")


def one_track(n=101, dx=0.1):
    d = dx * np.arange(n)
    return ProfileSet(d, {"centre": 2e-3 * np.sin(d)}, name="single")


def assert_line_named(excinfo, path, line_no):
    assert f"{path}:{line_no}:" in str(excinfo.value), str(excinfo.value)


def refused_naming_line(path, text, reader, line_no, match):
    """``text`` written to ``path`` is refused by ``reader`` with ``match``,
    naming the file and ``line_no``."""
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as excinfo:
        reader(path)
    assert_line_named(excinfo, path, line_no)


def leftover(tmp_path):
    return sorted(p.name for p in tmp_path.iterdir())


# ================================================================ ProfileSet
def test_profile_set_properties_and_channels():
    ps = two_tracks(n=11, dx=0.5, start=2.0)
    assert ps.n == 11
    assert ps.dx == pytest.approx(0.5)
    assert ps.length == pytest.approx(5.0)
    assert ps.names == ("left", "right")
    prof = ps.channel("right")
    assert isinstance(prof, Profile)
    assert prof.name == "right"
    np.testing.assert_array_equal(prof.elevation, ps.channels["right"])
    np.testing.assert_array_equal(prof.distance, ps.distance)
    with pytest.raises(KeyError, match="centre"):
        ps.channel("centre")
    with pytest.raises(ValueError):
        ps.distance[0] = 1.0  # read-only


def test_profile_set_rejects_nan_naming_the_channel():
    d = np.arange(5.0)
    z = np.array([0.0, 1e-3, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="channel 'right'.*not finite"):
        ProfileSet(d, {"left": np.zeros(5), "right": z})
    with pytest.raises(ValueError, match="channel 'left'.*not finite"):
        ProfileSet(d, {"left": np.full(5, np.inf)})


@pytest.mark.parametrize(
    "distance, match",
    [
        ([0.0, 0.1, 0.2, 0.2, 0.4], "strictly increasing"),
        ([0.0, 0.1, 0.2, 0.15, 0.4], "strictly increasing"),
        ([0.0, 0.1, 0.2, 0.35, 0.4], "uniformly spaced"),
        ([0.0, 0.1, 0.2, 0.3, 0.5, 0.6], "uniformly spaced"),
    ],
)
def test_profile_set_rejects_bad_grids(distance, match):
    with pytest.raises(ValueError, match=f"distance: must be {match}"):
        ProfileSet(distance, {"z": np.zeros(len(distance))})


def test_profile_set_rejects_length_mismatch_and_empty_channels():
    with pytest.raises(ValueError, match="channel 'z': 4 values, but distance has 5"):
        ProfileSet(np.arange(5.0), {"z": np.zeros(4)})
    with pytest.raises(ValueError, match="channels"):
        ProfileSet(np.arange(5.0), {})


def test_from_profiles_builds_channels_and_names_the_bad_argument():
    d = np.arange(0, 2.0, 0.25)
    a, b = Profile(d, 1e-3 * d, name="a"), Profile(d, -1e-3 * d, name="b")
    ps = ProfileSet.from_profiles(a, b)
    assert ps.names == ("a", "b")
    np.testing.assert_array_equal(ps.channels["b"], b.elevation)
    assert ProfileSet.from_profiles(a, b, names=["L", "R"]).names == ("L", "R")
    shifted = Profile(d + 0.01, d, name="c")
    with pytest.raises(ValueError, match=r"profiles\[2\] \('c'\).*grid"):
        ProfileSet.from_profiles(a, b, shifted)
    shorter = Profile(d[:-1], d[:-1], name="short")
    with pytest.raises(ValueError, match=r"profiles\[1\] \('short'\)"):
        ProfileSet.from_profiles(a, shorter)
    with pytest.raises(ValueError, match=r"profiles\[1\].*used twice"):
        ProfileSet.from_profiles(a, a)
    with pytest.raises(ValueError, match="names"):
        ProfileSet.from_profiles(a, b, names=["only one"])


def test_to_pandas_has_distance_and_one_column_per_channel_in_m():
    ps = ProfileSet(np.arange(4.0), {"Left wheel": np.ones(4), "distance": np.zeros(4)})
    df = ps.to_pandas()
    assert list(df.columns) == ["distance_m", "Left_wheel_m", "distance_2_m"]
    np.testing.assert_array_equal(df["Left_wheel_m"], np.ones(4))
    np.testing.assert_array_equal(df["distance_m"], ps.distance)


# ======================================================================= ERD
@pytest.mark.parametrize("units", ["mm", "m"])
@pytest.mark.parametrize("n_channels", [1, 2])
def test_erd_round_trip_keeps_values_grid_and_keywords(tmp_path, units, n_channels):
    full = two_tracks()
    channels = dict(list(full.channels.items())[:n_channels])
    header = {"DATE": "11/Apr/1997", "COMMENT": "first line\nsecond line", "_internal": "not written"}
    ps = ProfileSet(full.distance, channels, header, name="run 1")
    path = tmp_path / "run.erd"
    write_erd(path, ps, units=units, title="LTPP test: run 1")
    text = path.read_text()
    assert text.splitlines()[0] == "ERDFILEV2.00"
    assert re.fullmatch(rf"\s*{n_channels},\s*201,\s*-1,\s*1,\s*5,\s*0\.025,\s*-1,", text.splitlines()[1])
    unitsnam = next(line for line in text.splitlines() if line.startswith("UNITSNAM"))
    assert unitsnam[8:].split() == [units] * n_channels
    assert "_internal" not in text

    back = read_erd(path)
    assert back.names == ps.names
    np.testing.assert_allclose(back.distance, ps.distance, rtol=1e-12)
    for name in ps.names:
        np.testing.assert_allclose(back.channels[name], ps.channels[name], rtol=1e-9, atol=0)
    assert back.header["TITLE"] == "LTPP test: run 1"
    assert back.header["DATE"] == "11/Apr/1997"
    assert back.header["COMMENT"] == "first line\nsecond line"
    assert back.header["_layout"].split(",")[:3] == [str(n_channels), "201", "-1"]


def test_erd_long_channel_names_survive_through_longname(tmp_path):
    d = np.arange(6) * 0.25
    ps = ProfileSet(d, {"left wheel track": d * 1e-3, "right wheel track": -d * 1e-3, "c": d * 0})
    path = tmp_path / "names.erd"
    write_erd(path, ps)
    text = path.read_text()
    shortnam = next(line for line in text.splitlines() if line.startswith("SHORTNAM"))
    assert shortnam[8:16] == "left whe" and shortnam[16:24] == "right wh"
    assert read_erd(path).names == ("left wheel track", "right wheel track", "c")


def test_erd_ltpp_example_reads_in_metres(tmp_path):
    path = tmp_path / "06B410SF.ERD"
    path.write_text(
        "ERDFILEV2.00\n"
        "      3,      6,     -1,      1,      5,       0.0250,     -1,\n"
        "TITLE   LTPP SPS Section 06B410SF: Run 1\n"
        "UNITSNAMmm      mm      mm\n"
        "XUNITS  m\n"
        "DATE    11/Apr/1997\n"
        "\n"
        "END\n"
        " 0.0 0.0 0.0\n"
        " 1.5,-2.25, 3.0\n"
        " 4.0 5.0\n"  # rows may wrap
        " 6.0\n"
        " -7.125, 8.0 9.0 10.0 11.0 12.0\n"
        "\n"
        " 13.0 14.0 15.5e0\n"
    )
    ps = read_erd(path)
    assert ps.names == ("ch1", "ch2", "ch3")
    np.testing.assert_allclose(ps.distance, 0.025 * np.arange(6), rtol=0, atol=1e-15)
    assert ps.dx == pytest.approx(0.025)
    values = np.array([0, 0, 0, 1.5, -2.25, 3, 4, 5, 6, -7.125, 8, 9, 10, 11, 12, 13, 14, 15.5]) / 1000
    np.testing.assert_allclose(np.column_stack([ps.channels[n] for n in ps.names]), values.reshape(6, 3))
    assert ps.header["TITLE"] == "LTPP SPS Section 06B410SF: Run 1"
    assert ps.header["DATE"] == "11/Apr/1997"
    assert ps.header["_layout"] == "3,6,-1,1,5,0.0250,-1"
    assert ps.name == "06B410SF"


def test_erd_units_in_ft_and_xunits_ft_convert_to_metres(tmp_path):
    path = tmp_path / "imperial.erd"
    path.write_text(
        "ERDFILEV2.00\n"
        "2, 4, -1, 1, 5, 0.5, -1,\n"
        "LONGNAMELeft Elevation   Right Elevation\n"  # wider than 8-character fields
        "UNITSNAMin      ft\n"
        "XUNITS  ft\n"
        "XSTART  100\n"
        "END\n"
        "1 1\n2 2\n3 3\n4 4\n"
    )
    ps = read_erd(path)
    assert ps.names == ("Left Elevation", "Right Elevation")
    np.testing.assert_allclose(ps.distance, (100 + 0.5 * np.arange(4)) * 0.3048)
    np.testing.assert_allclose(ps.channels["Left Elevation"], np.arange(1, 5) * 0.0254)
    np.testing.assert_allclose(ps.channels["Right Elevation"], np.arange(1, 5) * 0.3048)


def test_erd_written_in_inches_holds_inches(tmp_path):
    d = np.arange(3) * 0.1
    ps = ProfileSet(d, {"z": np.array([0.0254, -0.0508, 0.127])})
    path = tmp_path / "in.erd"
    write_erd(path, ps, units="in")
    data = path.read_text().split("END\n", 1)[1].split()
    np.testing.assert_allclose([float(x) for x in data], [1.0, -2.0, 5.0])
    np.testing.assert_allclose(read_erd(path).channels["z"], ps.channels["z"], rtol=1e-12)
    with pytest.raises(ValueError, match="units: unknown unit 'furlong'"):
        write_erd(tmp_path / "bad.erd", ps, units="furlong")


GOOD_ERD = [
    "ERDFILEV2.00",
    "      2,      3,     -1,      1,      5,       0.0250,     -1,",
    "TITLE   test",
    "UNITSNAMmm      mm",
    "XUNITS  m",
    "END",
    " 1.0 2.0",
    " 3.0 4.0",
    " 5.0 6.0",
]


def erd_variant(index, replacement):
    lines = list(GOOD_ERD)
    if replacement is None:
        del lines[index]
    else:
        lines[index] = replacement
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "text, line_no, match",
    [
        (erd_variant(0, "ERDFILE"), 1, "ERDFILEV2.00"),
        (erd_variant(1, "2, 3, -1"), 2, "layout line"),
        (erd_variant(1, "2, three, -1, 1, 5, 0.025, -1,"), 2, "layout field 2"),
        (erd_variant(1, "2, 3, 1, 1, 5, 0.025, -1,"), 2, "storing X as a column are not supported"),
        (erd_variant(1, "2, 3, -1, 1, 5, 0, -1,"), 2, "sample interval"),
        (erd_variant(3, "UNITSNAMmm      furlong"), 4, "unknown unit 'furlong'"),
        (erd_variant(3, "UNITSNAMmm"), 4, "UNITSNAM: expected 2 values"),
        (erd_variant(4, "XUNITS  parsec"), 5, "XUNITS: unknown unit"),
        (erd_variant(4, None), 5, "XUNITS"),
        (erd_variant(3, None), 5, "UNITSNAM"),
        (erd_variant(5, None), 8, "END"),
        (erd_variant(7, " 3.0 four"), 8, "expected a number, got 'four'"),
        (erd_variant(7, " 3.0 nan"), 8, "expected a number, got 'nan'"),
        (erd_variant(8, " 5.0"), 9, r"3 samples x 2 channels = 6 values"),
        (erd_variant(8, " 5.0 6.0 7.0"), 9, "found more values"),
    ],
)
def test_malformed_erd_names_file_and_line(tmp_path, text, line_no, match):
    refused_naming_line(tmp_path / "bad.erd", text, read_erd, line_no, match)


def test_erd_writer_refuses_keys_that_are_not_keywords(tmp_path):
    ps = ProfileSet(np.arange(3.0), {"z": np.zeros(3)}, {"operator name": "x"})
    with pytest.raises(ValueError, match="header: key 'operator name'"):
        write_erd(tmp_path / "x.erd", ps)
    assert leftover(tmp_path) == []


# ======================================================================= CSV
def test_csv_round_trip(tmp_path):
    ps = two_tracks()
    path = tmp_path / "run.csv"
    write_csv(path, ps)
    assert path.read_text().splitlines()[0] == "distance_m,left_m,right_m"
    back = read_csv(path)
    assert back.names == ("left", "right")
    np.testing.assert_allclose(back.distance, ps.distance, rtol=1e-12)
    for name in ps.names:
        np.testing.assert_allclose(back.channels[name], ps.channels[name], rtol=1e-9, atol=0)
    assert back.name == "run"


def test_csv_header_units_are_converted_and_text_columns_skipped(tmp_path):
    path = tmp_path / "survey.csv"
    path.write_text(
        "# exported by a survey tool\n"
        "station (ft),left [in],right_mm,note,centre\n"
        "0,1,10,start,1\n"
        "10,2,20,,2\n"
        "20,3,30,end,3\n"
    )
    ps = read_csv(path, units={"centre": "ft"})
    assert ps.names == ("left", "right", "centre")
    np.testing.assert_allclose(ps.distance, [0, 3.048, 6.096])
    np.testing.assert_allclose(ps.channels["left"], np.array([1, 2, 3]) * 0.0254)
    np.testing.assert_allclose(ps.channels["right"], np.array([10, 20, 30]) * 1e-3)
    np.testing.assert_allclose(ps.channels["centre"], np.array([1, 2, 3]) * 0.3048)


def test_csv_named_distance_column_and_km(tmp_path):
    path = tmp_path / "km.csv"
    path.write_text("z_mm,chainage [km]\n1,0.000\n2,0.001\n3,0.002\n")
    ps = read_csv(path, distance_column="chainage")
    np.testing.assert_allclose(ps.distance, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(ps.channels["z"], [1e-3, 2e-3, 3e-3])


@pytest.mark.parametrize(
    "text, line_no, match",
    [
        ("distance_m,z_mm\n0,1\n1,2\n2,x\n", 4, "column 'z_mm': expected a number, got 'x'"),
        ("distance_m,z [furlong]\n0,1\n1,2\n", 1, "column 'z \\[furlong\\]': unknown unit 'furlong'"),
        ("distance_m,z\n0,1\n1,2\n", 1, "column 'z': no unit"),
        ("distance_km,z_km\n0,1\n1,2\n", 1, "column 'z_km': unknown unit 'km'"),
        ("distance_m,z_m\n0,1\n0.1,1\n0.2,1\n0.35,1\n0.4,1\n", 5, "uniformly spaced"),
        ("distance_m,z_m\n0,1\n0.1,1\n0.1,1\n", 4, "strictly increasing"),
        ("distance_m,z_m\n0,1\n0.1,1,7\n", 3, "expected 2 cells"),
        ("elevation_m,z_m\n0,1\n1,1\n", 1, "distance column"),
        ("distance_m,z_m\n0,1\n", 1, "at least two data lines"),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, text, line_no, match):
    refused_naming_line(tmp_path / "bad.csv", text, read_csv, line_no, match)


# =================================================================== OpenCRG
def crg_data_lines(path):
    lines = path.read_text().splitlines()
    return lines[next(i for i, line in enumerate(lines) if line.startswith("$$$$")) + 1 :]


def test_crg_one_channel_is_constant_across_the_width(tmp_path):
    ps = one_track()
    path = tmp_path / "one.crg"
    write_crg(path, ps, width=2.0, dv=0.25)
    u, v, z = read_crg(path)
    np.testing.assert_allclose(u, ps.distance, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, np.linspace(-1.0, 1.0, 9))
    assert z.shape == (ps.n, 9)
    expected = np.round(ps.channels["centre"], 6)
    np.testing.assert_allclose(z, np.repeat(expected[:, None], 9, axis=1), rtol=0, atol=1e-12)
    back = crg_tracks(path)
    assert back.names == ("centre",)
    np.testing.assert_allclose(back.channels["centre"], ps.channels["centre"], rtol=0, atol=5e-7)


def test_crg_file_layout_is_lrfi(tmp_path):
    ps = two_tracks(n=7)
    path = tmp_path / "two.crg"
    write_crg(path, ps, comment="measured run\nsecond comment line")
    text = path.read_text()
    header = text.split("$$$$", 1)[0]
    for line in (
        "$CT",
        "measured run",
        "$ROAD_CRG",
        "REFERENCE_LINE_START_U   = 12.5",
        "REFERENCE_LINE_END_U     = 12.65",
        "REFERENCE_LINE_INCREMENT = 0.025",
        "LONG_SECTION_V_RIGHT     = -1.5",
        "LONG_SECTION_V_LEFT      = 1.5",
        "LONG_SECTION_V_INCREMENT = 0.05",
        "$KD_DEFINITION",
        "#:LRFI",
        "U:reference line u,m,12.5,0.025",
        "D:long section 1,m",
        "D:long section 61,m",
    ):
        assert line in header.splitlines(), line
    assert "D:long section 62,m" not in header
    data = crg_data_lines(path)
    per_record = math.ceil(61 / 8)
    assert len(data) == 7 * per_record
    for i, line in enumerate(data):
        expected_fields = 8 if i % per_record < per_record - 1 else 61 - 8 * (per_record - 1)
        assert len(line) == 10 * expected_fields
        for f in range(expected_fields):
            assert line[10 * f] == " ", line


def test_crg_two_tracks_recovered_and_linear_between(tmp_path):
    ps = two_tracks()
    path = tmp_path / "two.crg"
    write_crg(path, ps)  # tracks at +0.75 (left) and -0.75 m (right), dv = 0.05 m
    u, v, z = read_crg(path)
    np.testing.assert_allclose(u, ps.distance, rtol=1e-12)
    np.testing.assert_allclose(v, np.linspace(-1.5, 1.5, 61), atol=1e-12)
    left, right = ps.channels["left"], ps.channels["right"]
    i_left, i_right = int(np.argmin(abs(v - 0.75))), int(np.argmin(abs(v + 0.75)))
    np.testing.assert_allclose(z[:, i_left], left, rtol=0, atol=5e-7)
    np.testing.assert_allclose(z[:, i_right], right, rtol=0, atol=5e-7)
    # Linear in v between the tracks, constant outside.
    t = np.clip((v + 0.75) / 1.5, 0, 1)
    expected = right[:, None] + t[None, :] * (left - right)[:, None]
    np.testing.assert_allclose(z, expected, rtol=0, atol=5e-7)
    np.testing.assert_allclose(z[:, 30], (left + right) / 2, rtol=0, atol=5e-7)
    assert np.ptp(z[:, : i_right + 1], axis=1).max() == 0
    assert np.ptp(z[:, i_left:], axis=1).max() == 0

    back = crg_tracks(path)
    assert back.names == ("left", "right")
    np.testing.assert_allclose(back.distance, ps.distance, rtol=1e-12)
    np.testing.assert_allclose(back.channels["left"], left, rtol=0, atol=5e-7)
    np.testing.assert_allclose(back.channels["right"], right, rtol=0, atol=5e-7)
    mid = crg_tracks(path, {"mid": 0.0, "quarter": 0.375})
    np.testing.assert_allclose(mid.channels["mid"], (left + right) / 2, rtol=0, atol=1e-6)
    np.testing.assert_allclose(mid.channels["quarter"], right + 0.75 * (left - right), rtol=0, atol=1e-6)
    assert crg_tracks(path, [0.75, -1.5]).names == ("v+0.750", "v-1.500")
    with pytest.raises(ValueError, match="outside the grid"):
        crg_tracks(path, [1.6])


def test_crg_custom_track_positions_and_three_channels(tmp_path):
    d = np.arange(5) * 0.5
    ps = ProfileSet(d, {"a": d * 1e-3, "b": -d * 1e-3, "c": np.full(5, 2e-3)})
    path = tmp_path / "three.crg"
    write_crg(path, ps, width=4.0, dv=0.5, track_positions=(1.0, -1.0, 0.0))
    back = crg_tracks(path)
    for name in ps.names:
        np.testing.assert_allclose(back.channels[name], ps.channels[name], rtol=0, atol=5e-7)
    z = read_crg(path)[2]
    np.testing.assert_allclose(z[:, 0], ps.channels["b"], atol=5e-7)  # constant right of b
    np.testing.assert_allclose(z[:, -1], ps.channels["a"], atol=5e-7)


def test_crg_fields_keep_a_leading_space_for_large_values(tmp_path):
    d = np.arange(4) * 1.0
    ps = ProfileSet(d, {"z": np.array([12.3456789, -123456.789, 0.5, -9.9999999])})
    path = tmp_path / "big.crg"
    write_crg(path, ps, width=1.0, dv=0.5)
    data = crg_data_lines(path)
    assert data == [
        " 12.345679 12.345679 12.345679",
        " -123456.8 -123456.8 -123456.8",
        "  0.500000  0.500000  0.500000",
        " -10.00000 -10.00000 -10.00000",
    ]
    np.testing.assert_allclose(read_crg(path)[2][:, 1], [12.345679, -123456.8, 0.5, -10.0])


def test_crg_refuses_values_beyond_1e6_m_and_leaves_no_file(tmp_path):
    ps = ProfileSet(np.arange(3.0), {"z": np.array([0.0, 1e6, 0.0])})
    with pytest.raises(ValueError, match="channel 'z'.*1e\\+06"):
        write_crg(tmp_path / "huge.crg", ps)
    assert leftover(tmp_path) == []


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"dv": 0.07}, "dv: 0.07 m does not divide"),
        ({"dv": 0.0}, "dv: must be positive"),
        ({"width": -3.0}, "width: must be positive"),
        ({"width": 1.0}, "track_positions: 0.75 m lies outside"),
        ({"track_positions": (0.5, 0.5)}, "distinct"),
        ({"track_positions": (0.5,)}, "1 positions for 2 channels"),
        ({"dv": 0.1}, "0.75 m is not on the lateral grid"),
    ],
)
def test_crg_writer_checks_its_arguments(tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        write_crg(tmp_path / "x.crg", two_tracks(n=5), **kw)
    assert leftover(tmp_path) == []


def test_crg_reader_tolerates_whitespace_lower_case_and_comments(tmp_path):
    path = tmp_path / "hand.crg"
    path.write_text(
        "* written by hand\n"
        "$ct\n"
        "hand written grid\n"
        "$\n"
        "$road_crg\n"
        "* the grid\n"
        "reference_line_increment = 0.5   ! half a metre\n"
        "long_section_v_right = -1.0\n"
        "long_section_v_increment = 1.0\n"
        "$\n"
        "$kd_definition\n"
        "#:LRFI\n"
        "D:reference line phi,rad\n"
        "D:long section 1,m\n"
        "D:long section 2,m\n"
        "D:long section 3,m\n"
        "$\n"
        "$$$$\n"
        "0.0 0.1 0.2 0.3\n"
        "0.0 0.4\n"
        "0.5 0.6\n"
    )
    u, v, z = read_crg(path)
    np.testing.assert_allclose(u, [0.0, 0.5])
    np.testing.assert_allclose(v, [-1.0, 0.0, 1.0])
    np.testing.assert_allclose(z, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    ps = crg_tracks(path, [0.5])
    np.testing.assert_allclose(ps.channels["v+0.500"], [0.25, 0.55])
    assert ps.header["COMMENT"] == "hand written grid"


def test_crg_reader_fixed_fields_positions_and_missing_values(tmp_path):
    path = tmp_path / "fixed.crg"
    path.write_text(
        "$ROAD_CRG\n"
        "REFERENCE_LINE_START_U = 2.0\n"
        "REFERENCE_LINE_INCREMENT = 1.0\n"
        "$\n"
        "$KD_DEFINITION\n"
        "#:LRFI\n"
        "D:long section at v = 1.000,m\n"
        "D:long section at v = -1.000,m\n"
        "$\n"
        "$$$$$$$$\n"
        "  0.100000**********\n"
        "-1.2345678-2.3456789\n"  # fields touching: only fixed columns can split them
    )
    u, v, z = read_crg(path)
    np.testing.assert_allclose(u, [2.0, 3.0])
    np.testing.assert_allclose(v, [-1.0, 1.0])
    assert np.isnan(z[0, 0]) and z[0, 1] == pytest.approx(0.1)
    np.testing.assert_allclose(z[1], [-2.3456789, -1.2345678])
    with pytest.raises(ValueError, match="fixed.crg.*channel 'v-1.000'.*not finite"):
        crg_tracks(path, [-1.0])


def crg_text(tmp_path):
    path = tmp_path / "good.crg"
    # Nine long sections: each record is a line of 8 values and a line of 1.
    write_crg(path, two_tracks(n=4), width=2.0, dv=0.25, track_positions=(0.25, -0.25))
    return path.read_text().splitlines()


def test_malformed_crg_names_file_and_line(tmp_path):
    lines = crg_text(tmp_path)
    path = tmp_path / "bad.crg"
    n_data = len(crg_data_lines(tmp_path / "good.crg"))

    path.write_text("\n".join(lines[:-1]) + "\n")  # the last record loses its line
    with pytest.raises(ValueError, match="incomplete record") as excinfo:
        read_crg(path)
    assert_line_named(excinfo, path, len(lines) - 1)

    path.write_text("\n".join(lines[:-2]) + "\n")  # a whole record gone
    with pytest.raises(ValueError, match="REFERENCE_LINE_END_U") as excinfo:
        read_crg(path)
    end_line = next(i for i, line in enumerate(lines) if line.startswith("REFERENCE_LINE_END_U")) + 1
    assert_line_named(excinfo, path, end_line)

    bad = list(lines)
    bad[-2] = bad[-2][:10] + "  abc.def" + bad[-2][19:]
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(ValueError, match="expected a number") as excinfo:
        read_crg(path)
    assert_line_named(excinfo, path, len(lines) - 1)

    fmt_line = lines.index("#:LRFI")
    bad = list(lines)
    bad[fmt_line] = "#:KRBI"
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(ValueError, match="binary") as excinfo:
        read_crg(path)
    assert_line_named(excinfo, path, fmt_line + 1)

    header_only = [line for line in lines[: len(lines) - n_data] if not line.startswith("$$$$")]
    path.write_text("\n".join(header_only) + "\n")
    with pytest.raises(ValueError, match=r"'\$\$\$\$' line") as excinfo:
        read_crg(path)
    assert_line_named(excinfo, path, len(header_only))

    bad = [line.replace("D:long section 2,m", "D:long section 2,mm") for line in lines]
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(ValueError, match="unit must be m") as excinfo:
        read_crg(path)
    assert_line_named(excinfo, path, lines.index("D:long section 2,m") + 1)


def test_crg_tracks_without_recorded_tracks_asks_for_positions(tmp_path):
    lines = [line for line in crg_text(tmp_path) if not line.startswith("rpms track")]
    path = tmp_path / "plain.crg"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="positions"):
        crg_tracks(path)
    assert crg_tracks(path, [0.0]).n == 4


# ============================================================ atomic writes
WRITERS = [("run.erd", write_erd), ("run.csv", write_csv), ("run.crg", write_crg)]


@pytest.mark.parametrize("name, writer", WRITERS)
def test_failed_sync_leaves_no_file_and_no_temporary(tmp_path, monkeypatch, name, writer):
    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(rpms.io.files.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        writer(tmp_path / name, two_tracks(n=20))
    assert leftover(tmp_path) == []


def test_failure_mid_write_leaves_no_file(tmp_path, monkeypatch):
    calls = []
    real = profile_io._crg_record

    def record_then_fail(values, fast_format):
        calls.append(1)
        if len(calls) > 3:
            raise RuntimeError("interrupted")
        return real(values, fast_format)

    monkeypatch.setattr(profile_io, "_crg_record", record_then_fail)
    with pytest.raises(RuntimeError, match="interrupted"):
        write_crg(tmp_path / "run.crg", two_tracks(n=20))
    assert len(calls) == 4
    assert leftover(tmp_path) == []


def test_failure_keeps_an_existing_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "run.erd"
    write_erd(path, two_tracks(n=10))
    before = path.read_bytes()

    def partial_then_fail(fh, *args, **kwargs):
        fh.write(" 1.0 2.0\n")
        raise RuntimeError("interrupted")

    monkeypatch.setattr(profile_io.np, "savetxt", partial_then_fail)
    with pytest.raises(RuntimeError):
        write_erd(path, two_tracks(n=30))
    assert path.read_bytes() == before
    assert leftover(tmp_path) == ["run.erd"]


@pytest.mark.parametrize("name, writer", WRITERS)
def test_nan_put_into_a_channel_is_refused_before_writing(tmp_path, name, writer):
    ps = two_tracks(n=10)
    bad = ps.channels["left"].copy()
    bad[4] = np.nan
    ps.channels["left"] = bad  # the dict itself stays mutable
    with pytest.raises(ValueError, match="channel 'left'.*not finite"):
        writer(tmp_path / name, ps)
    assert leftover(tmp_path) == []


# ================================================================= dispatch
@pytest.mark.parametrize("name, atol", [("run.ERD", 1e-12), ("run.Csv", 1e-12), ("run.crg", 5e-7)])
def test_read_and_write_profile_pick_the_format_by_suffix(tmp_path, name, atol):
    ps = two_tracks(n=40)
    path = tmp_path / name
    write_profile(path, ps)
    back = read_profile(path)
    assert back.names == ("left", "right")
    np.testing.assert_allclose(back.distance, ps.distance, rtol=1e-12)
    for channel in ps.names:
        np.testing.assert_allclose(back.channels[channel], ps.channels[channel], rtol=0, atol=atol)
    first = path.read_text().splitlines()[0]
    assert first == {".erd": "ERDFILEV2.00", ".csv": "distance_m,left_m,right_m", ".crg": "$CT"}[path.suffix.lower()]


def test_dispatch_passes_options_and_refuses_unknown_suffixes(tmp_path):
    ps = two_tracks(n=10)
    write_profile(tmp_path / "run.erd", ps, units="in")
    assert "UNITSNAMin" in (tmp_path / "run.erd").read_text()
    write_profile(tmp_path / "run.crg", ps, width=2.0, dv=0.25)
    assert crg_tracks(tmp_path / "run.crg").n == 10
    assert read_profile(tmp_path / "run.crg", positions={"mid": 0.0}).names == ("mid",)
    for call in (lambda p: read_profile(p), lambda p: write_profile(p, ps)):
        with pytest.raises(ValueError, match=r"unknown file type '\.txt'.*\.erd, \.csv, \.crg"):
            call(tmp_path / "run.txt")
