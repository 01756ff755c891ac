"""Plausibility checks of real logs: bad logs made from the
shipped example the way real ones go wrong (acceleration logged in g, time in
ms, a file cut off mid-line, a lost digit in the laser column) are refused
or warned about, naming the unit or option to fix; the good example passes
silently with the same IRI."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rpms.cli import main
from rpms.measuring.logs import LogChecks, LogColumns, LogWarning, check_log, process_log, read_log
from rpms.sensors.models import G

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "logs" / "example_run.csv"
#: What the example gives (README): IRI of the measured profile, m/km.
EXAMPLE_IRI = "9.168 m/km"


def example_lines() -> list[str]:
    return EXAMPLE.read_text().splitlines(keepends=True)


def write(path: Path, lines) -> Path:
    path.write_text("".join(lines))
    return path


def with_column(path: Path, column: str, change) -> Path:
    """The example with one column changed, written as a logger would
    (fixed decimals kept where the change allows)."""
    log = pd.read_csv(EXAMPLE)
    log[column] = change(log[column])
    log.to_csv(path, index=False, float_format="%.8f")
    return path


def lose_digit(lines: list[str], line_no: int) -> list[str]:
    """The laser value of ``line_no`` (1-based) reduced to its first two
    digits: 290.930 -> 29, as a logger losing characters writes it."""
    out = list(lines)
    cells = out[line_no - 1].rstrip("\n").split(",")
    cells[3] = cells[3][:2]
    out[line_no - 1] = ",".join(cells) + "\n"
    return out


def lose_digits(lines: list[str], first: int, count: int = 13) -> list[str]:
    """:func:`lose_digit` on ``count`` lines from ``first``: a fault wider
    than the spike detector's window (11 samples), which it leaves in."""
    for line_no in range(first, first + count):
        lines = lose_digit(lines, line_no)
    return lines


def run(capsys, log: Path, out: Path, *extra) -> tuple[int, str, str]:
    code = main(["measure", str(log), "--out", str(out), *extra])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# ------------------------------------------------------------- good log
def test_the_good_example_passes_silently_and_reports_its_sampling(tmp_path, capsys, recwarn):
    code, printed, err = run(capsys, EXAMPLE, tmp_path / "out")
    assert code == 0 and err == ""
    assert not [w for w in recwarn if issubclass(w.category, LogWarning)]
    summary = (tmp_path / "out" / "summary.txt").read_text()
    assert f"IRI          {EXAMPLE_IRI}" in summary and "WARNING" not in summary
    # 1 cm every 0.6 ms is 60 km/h; the reading averages 1.0106 g (bias and scale error).
    assert "speed        60.00 / 60.00 / 60.00 km/h" in summary
    assert "acceleration mean 9.9102 m/s^2 = 1.0106 g" in summary
    assert "laser        249.54 to 342.65 mm" in summary
    assert summary in printed


def test_check_log_measures_speed_acceleration_and_laser_range():
    stats = check_log(read_log(EXAMPLE))
    log = pd.read_csv(EXAMPLE)
    assert stats.speed_kmh == pytest.approx((60.0, 60.0, 60.0), rel=1e-6)
    assert stats.mean_acceleration == pytest.approx(log.acc_mps2.mean(), rel=1e-12)
    assert stats.laser_range == pytest.approx((log.laser_mm.min() * 1e-3, log.laser_mm.max() * 1e-3))
    assert stats.laser_jumps.size == 0 and stats.warnings == ()


# ------------------------------------------------------ acceleration in g
def test_acceleration_logged_in_g_is_refused_naming_acc_unit(tmp_path, capsys):
    log = with_column(tmp_path / "in_g.csv", "acc_mps2", lambda a: a / G)
    code, printed, err = run(capsys, log, tmp_path / "out")
    assert code == 2 and printed == ""
    assert re.search(r"error: acceleration_unit: \S*in_g\.csv: the mean accelerometer reading \(column 'acc_mps2'\) "
                     r"is 1\.011 m/s\^2 \(0\.103 g\)", err)
    assert "--acc-unit g (1.01 g)" in err
    assert not (tmp_path / "out").exists()
    # Following the advice gives the example's result.
    code, printed, err = run(capsys, log, tmp_path / "out", "--acc-unit", "g")
    assert code == 0 and err == "" and EXAMPLE_IRI in printed


def test_an_accelerometer_upside_down_is_refused_without_a_unit_hint(tmp_path):
    log = with_column(tmp_path / "flipped.csv", "acc_mps2", lambda a: -a)
    with pytest.raises(ValueError, match=r"^acceleration: .*\(-1\.011 g\).*mounted upside down"):
        check_log(read_log(log))


# ------------------------------------------------------------ time in ms
def test_time_logged_in_ms_is_refused_naming_time_unit(tmp_path, capsys):
    log = with_column(tmp_path / "in_ms.csv", "time_s", lambda t: t * 1e3)
    code, printed, err = run(capsys, log, tmp_path / "out")
    assert code == 2 and printed == ""
    assert (f"error: time_unit: {log}: the log implies a mean speed of 0.06 km/h (150 m in 9000 s; columns "
            "'time_s' and 'distance_m')") in err
    assert "pass --time-unit ms (60 km/h)" in err
    code, printed, _ = run(capsys, log, tmp_path / "out", "--time-unit", "ms")
    assert code == 0 and EXAMPLE_IRI in printed


def test_a_speed_column_in_the_wrong_unit_is_refused_naming_speed_unit(tmp_path):
    log = pd.read_csv(EXAMPLE)
    path = tmp_path / "speed.csv"
    # Speed in m/s (16.7) read as the default km/h would be 4.6 m/s: plausible.
    # In mm/s read as km/h it is 16667 km/h.
    log.drop(columns="distance_m").assign(speed_kmh=16666.7).to_csv(path, index=False)
    with pytest.raises(ValueError,
                       match=r"^speed_unit: \S*speed\.csv: the log implies a mean speed of 1\.667e\+04 km/h"):
        check_log(read_log(path))


def test_the_speed_range_is_an_option(tmp_path, capsys):
    log = with_column(tmp_path / "in_ms.csv", "time_s", lambda t: t * 1e3)
    # Without the speed column, which would contradict the time.
    code, printed, err = run(capsys, log, tmp_path / "out", "--speed-range", "0.01,200", "--speed-column", "")
    assert code == 0 and "0.06 / 0.06 / 0.06 km/h" in printed
    with pytest.raises(ValueError, match="^speed_kmh: low 5 must be below high 1 km/h"):
        LogChecks(speed_kmh=(5.0, 1.0))


# ------------------------------------------------------ cut off mid-line
def test_a_log_cut_off_mid_line_drops_the_line_with_a_loud_warning(tmp_path, capsys):
    text = EXAMPLE.read_text()
    assert text.endswith("10.09500,282.960,60.00\n")
    log = tmp_path / "cut.csv"
    log.write_text(text[: -len("2.960,60.00\n")])  # the laser value 282.960 becomes 28
    code, printed, err = run(capsys, log, tmp_path / "out")
    assert code == 0
    assert re.search(r"WARNING: .*cut\.csv:15002: the last line '9\.000000,150\.0000,10\.09500,28' looks cut off "
                     r"\(no line break at the end of the file; 4 of the header's 5 fields\); it is dropped", err)
    summary = (tmp_path / "out" / "summary.txt").read_text()
    assert "WARNING      " in summary and "cut.csv:15002" in summary
    assert "(15000 samples)" in summary and "249.54 to 342.65 mm" in summary
    assert EXAMPLE_IRI in summary


def test_a_cut_line_is_found_by_its_fields_or_decimals_even_with_a_line_break(tmp_path):
    lines = example_lines()
    fewer = write(tmp_path / "fewer.csv", lines[:-1] + ["9.000000,150.0000\n"])
    log = read_log(fewer)
    assert log.n == 15000 and "2 of the header's 5 fields" in log.warnings[0]
    short = write(tmp_path / "short.csv", lines[:-1] + ["9.000000,150.0000,10.09500,28,60.00\n"])
    log = read_log(short)
    assert log.n == 15000 and "'laser_mm' is '28'" in log.warnings[0]
    assert "no line break" not in log.warnings[0]


def test_a_whole_last_line_is_kept_in_any_number_format(tmp_path):
    # pandas writes %g-like numbers: 9.0 after 8.9994 is whole, not cut.
    log = tmp_path / "pandas.csv"
    pd.read_csv(EXAMPLE).to_csv(log, index=False)
    assert log.read_text().splitlines()[-1].startswith("9.0,150.0,")
    read = read_log(log)
    assert read.n == 15001 and read.warnings == ()


# ---------------------------------------------------------- laser jumps
def test_digits_lost_over_13_lines_are_reported_as_two_jumps_with_their_position(tmp_path, capsys):
    lines = example_lines()
    assert lines[112].startswith("0.066600,1.1100,10.32100,290.930")  # line 113, at 1.11 m
    log = write(tmp_path / "digit.csv", lose_digits(lines, 113))
    code, printed, err = run(capsys, log, tmp_path / "out")
    assert code == 0
    assert re.search(r"WARNING: laser: 2 laser jump\(s\) .* \(road slope 1 m/m: laser_max_slope, --laser-max-slope; body 0\.5 m/s\) "
                     r"at 1\.11, 1\.24 m; the largest is 2\d\d\.\d mm", err)
    summary = (tmp_path / "out" / "summary.txt").read_text()
    assert "laser jumps  2" in summary and "WARNING      laser: 2 laser jump(s)" in summary
    assert "laser        29.00 to 342.65 mm" in summary
    stats = check_log(read_log(log))
    np.testing.assert_allclose(stats.laser_jumps, [1.11, 1.24])


def test_many_laser_jumps_are_refused_naming_the_option(tmp_path, capsys):
    lines = example_lines()
    for k in range(20):  # digits lost over 13 lines every 5 m: 40 jumps, 0.27 % of the steps
        lines = lose_digits(lines, 113 + 500 * k)
    log = write(tmp_path / "digits.csv", lines)
    code, printed, err = run(capsys, log, tmp_path / "out")
    assert code == 2 and printed == ""
    assert re.search(r"error: laser: \S*digits\.csv: 40 laser jump\(s\) \(0\.267 % of the steps\).*more than "
                     r"the 0\.001 of "
                     r"the steps allowed \(laser_max_jump_share, --laser-max-jump-share\)", err)
    # The bound is an option: a looser share lets the log through, with the warning.
    code, _, err = run(capsys, log, tmp_path / "out", "--laser-max-jump-share", "0.01")
    assert code == 0 and "WARNING: laser: 40 laser jump(s)" in err


def test_the_laser_slope_bound_is_an_option(tmp_path, capsys):
    log = write(tmp_path / "digit.csv", lose_digits(example_lines(), 113))
    # A 262 mm step in 1 cm is a slope of 26; allowed, the log is quiet.
    code, _, err = run(capsys, log, tmp_path / "out", "--laser-max-slope", "30")
    assert code == 0 and err == ""
    with pytest.raises(ValueError, match="^laser_max_slope: must be positive"):
        LogChecks(laser_max_slope=0.0)


def test_process_log_warns_through_python_warnings_by_default(tmp_path):
    log = write(tmp_path / "digit.csv", lose_digits(example_lines(), 113))
    with pytest.warns(LogWarning, match="laser: 2 laser jump"):
        res = process_log(log, tmp_path / "out")
    assert len(res.warnings) == 1 and res.stats.laser_jumps.size == 2


def test_checks_use_the_columns_units(tmp_path):
    # The same run with every column in other units passes the same checks.
    log = pd.read_csv(EXAMPLE)
    path = tmp_path / "other_units.csv"
    pd.DataFrame({"t": log.time_s * 1e3, "x": log.distance_m / 0.3048, "a": log.acc_mps2 / G,
                  "h": log.laser_mm / 25.4}).to_csv(path, index=False)
    cols = LogColumns(time="t", time_unit="ms", distance="x", distance_unit="ft", acceleration="a",
                      acceleration_unit="g", laser="h", laser_unit="in", speed=None)
    stats = check_log(read_log(path, cols))
    assert stats.speed_kmh[1] == pytest.approx(60.0, rel=1e-9)
    assert stats.mean_acceleration == pytest.approx(log.acc_mps2.mean(), rel=1e-12)
    assert stats.warnings == ()


def test_a_time_glitch_is_warned_of_by_the_per_sample_speed(tmp_path):
    lines = example_lines()
    assert lines[1000].startswith("0.599400,9.9900,")
    lines[1000] = lines[1000].replace("0.599400,", "0.599900,", 1)  # 1.1 ms then 0.1 ms for 1 cm each
    log = read_log(write(tmp_path / "glitch.csv", lines))
    stats = check_log(log)
    assert stats.speed_kmh == pytest.approx((32.727, 60.0, 360.0), rel=1e-3)
    assert stats.warnings == ("speed: the per-sample speed (from time and distance) runs from 32.7 to 360 km/h, "
                              "leaving 1 to 200 km/h at places: a stop, a missed encoder pulse or a time glitch",)
