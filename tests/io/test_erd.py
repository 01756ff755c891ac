"""ERD files: round trips, LTPP layouts, units, and malformed files refused naming the line."""

import re

import numpy as np
import pytest

from rpms.io.erd import read_erd, write_erd
from rpms.io.profile_set import ProfileSet
from tests.io.test_profiles import leftover, refused_naming_line, two_tracks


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
