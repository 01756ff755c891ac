"""The robust measuring chain on real logs: laser
drop-outs (empty cells, NaN, a sensor's out-of-range code) are filled,
spikes at cracks are removed by the Hampel detector, the summary says what
was filled, and a log whose laser is mostly missing is refused."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.cli import main
from rpms.io.config import algorithm_from, algorithm_to_dict
from rpms.measuring.logs import (MAX_LASER_INVALID_SHARE, IRI_CUTOFF_M, LogColumns, laser_fill, measure_log,
                       measure_log_valid, process_log, read_log)
from rpms.measuring.algorithm import MeasuringAlgorithm, measure, measure_valid

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "logs" / "example_run.csv"
SPIKE_EVERY = 1000  # samples: 10 m at the example's 1 cm


def dropout_bursts(n: int, share: float, seed: int, longest: int = 5) -> np.ndarray:
    """Per sample, True where dropped: bursts of 1 to ``longest`` samples
    (1 to 5 cm at 1 cm) at random places until ``share`` of the samples."""
    rng = np.random.default_rng(seed)
    dropped = np.zeros(n, dtype=bool)
    while dropped.mean() < share:
        start = int(rng.integers(0, n))
        dropped[start:start + int(rng.integers(1, longest + 1))] = True
    return dropped


def spike_samples(n: int) -> np.ndarray:
    """Per sample, True under a crack: every 10 m, 1 to 3 cm wide."""
    out = np.zeros(n, dtype=bool)
    for j, k in enumerate(range(SPIKE_EVERY // 2, n, SPIKE_EVERY)):
        out[k:k + 1 + j % 3] = True
    return out


def spoilt_log(path: Path, *, share: float = 0.05, code: str = "", seed: int = 1) -> tuple[Path, np.ndarray, np.ndarray]:
    """The example log with ``share`` of its laser readings dropped in
    bursts (cells holding ``code``, empty by default) and 20 mm spikes every
    10 m (the laser reads 20 mm more over a crack: it is further away).
    Returns the file, the dropped and the spiked samples."""
    log = pd.read_csv(EXAMPLE, dtype={"laser_mm": str})
    n = len(log)
    dropped = dropout_bursts(n, share, seed)
    spiked = spike_samples(n) & ~dropped
    laser = log.laser_mm.astype(float).to_numpy(copy=True)
    laser[spiked] += 20.0
    cells = np.array([f"{v:.3f}" for v in laser], dtype=object)
    cells[dropped] = code
    log["laser_mm"] = cells
    log.to_csv(path, index=False)
    return path, dropped, spiked


def test_drop_outs_and_spikes_leave_the_iri_within_1_percent_and_no_nan(tmp_path):
    clean = measure_log(read_log(EXAMPLE))
    path, dropped, spiked = spoilt_log(tmp_path / "spoilt.csv")
    log = read_log(path)
    assert np.array_equal(~log.laser_valid, dropped)
    profile, used = measure_log_valid(log)
    assert np.all(np.isfinite(profile.elevation))
    np.testing.assert_array_equal(profile.distance, clean.distance)
    # Every spike is found; the detector flags almost nothing else.
    assert not used[spiked].any()
    extra = ~used & ~dropped & ~spiked
    assert extra.sum() < 0.001 * log.n, np.flatnonzero(extra)
    iri_clean, iri = rpms.iri(clean).iri, rpms.iri(profile).iri
    assert abs(iri / iri_clean - 1) < 0.01, (iri, iri_clean)
    # The detector is what removes the spikes: without it they stay in as bumps.
    raw, _ = measure_log_valid(log, MeasuringAlgorithm(cutoff_wavelength=IRI_CUTOFF_M, hampel_sigmas=0.0))
    spike_error = np.sqrt(np.mean((raw.elevation - clean.elevation) ** 2))
    fill_error = np.sqrt(np.mean((profile.elevation - clean.elevation) ** 2))
    assert spike_error > 3 * fill_error, (spike_error, fill_error)


def test_the_summary_says_how_much_was_filled_and_where(tmp_path, capsys):
    path, dropped, spiked = spoilt_log(tmp_path / "spoilt.csv")
    assert main(["measure", str(path), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    summary = (tmp_path / "out" / "summary.txt").read_text()
    n = dropped.size
    filled = int(dropped.sum() + spiked.sum())
    line = next(x for x in summary.splitlines() if x.startswith("laser filled"))
    assert line.startswith(f"laser filled {filled} of {n} samples ({100 * filled / n:.2f} %): "
                           f"{dropped.sum()} without a reading, {spiked.sum()} spikes; largest gap ")
    assert line in printed
    # The longest run of filled samples, bridged from the valid reading before it to the one after.
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], (dropped | spiked).astype(int), [0])))))[::2]
    assert f"largest gap {(runs.max() + 1) * 0.01:.3f} m" in line
    assert "WARNING" not in summary
    for name in ("profile.csv", "iri.csv"):
        table = pd.read_csv(tmp_path / "out" / name)
        assert np.isfinite(table.select_dtypes("number").to_numpy()).all(), name


def test_an_out_of_range_code_marks_a_drop_out_like_an_empty_cell(tmp_path, capsys):
    empty, dropped, _ = spoilt_log(tmp_path / "empty.csv")
    coded, _, _ = spoilt_log(tmp_path / "coded.csv", code="-9999")
    a = measure_log(read_log(empty))
    b_log = read_log(coded, LogColumns(laser_invalid=-9999))
    assert np.array_equal(~b_log.laser_valid, dropped)
    np.testing.assert_array_equal(measure_log(b_log).elevation, a.elevation)
    # Without the option the code is a reading of -10 m: the checks refuse it.
    assert main(["measure", str(coded), "--out", str(tmp_path / "x")]) == 2
    assert main(["measure", str(coded), "--out", str(tmp_path / "y"), "--laser-invalid", "-9999"]) == 0
    assert "laser filled" in capsys.readouterr().out
    with pytest.raises(ValueError, match="^laser_invalid: must be finite"):
        LogColumns(laser_invalid=float("nan"))


def test_a_log_whose_laser_is_more_than_20_percent_invalid_is_refused_naming_the_column(tmp_path):
    assert MAX_LASER_INVALID_SHARE == 0.2
    path, _, _ = spoilt_log(tmp_path / "mostly.csv", share=0.25)
    with pytest.raises(ValueError, match=r"^laser: 2\d\.\d % of the readings in column 'laser_mm' are without a "
                                         r"reading, more than the 20 % the chain may fill"):
        measure_log(read_log(path))
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.txt").write_text("earlier run\n")
    with pytest.raises(ValueError, match="^laser: "):
        process_log(path, out)
    assert (out / "summary.txt").read_text() == "earlier run\n"  # nothing replaced
    # A laser that never read refuses the same way.
    log = pd.read_csv(EXAMPLE)
    log["laser_mm"] = np.nan
    log.to_csv(tmp_path / "blind.csv", index=False)
    with pytest.raises(ValueError, match=r"^laser: 100\.0 % of the readings in column 'laser_mm'"):
        measure_log(read_log(tmp_path / "blind.csv"))


def test_text_in_the_laser_column_is_still_refused_with_its_line(tmp_path):
    lines = EXAMPLE.read_text().splitlines(keepends=True)
    cells = lines[5].split(",")
    lines[5] = ",".join(cells[:3] + ["oops"] + cells[4:])
    (tmp_path / "bad.csv").write_text("".join(lines))
    with pytest.raises(ValueError, match=r"bad\.csv:6: expected a number in column 'laser_mm', got 'oops'"):
        read_log(tmp_path / "bad.csv")


def test_a_single_lost_digit_is_removed_as_a_spike(tmp_path):
    lines = EXAMPLE.read_text().splitlines(keepends=True)
    cells = lines[112].rstrip("\n").split(",")  # line 113, at 1.11 m: 290.930 -> 29
    cells[3] = cells[3][:2]
    lines[112] = ",".join(cells) + "\n"
    (tmp_path / "digit.csv").write_text("".join(lines))
    res = process_log(tmp_path / "digit.csv", tmp_path / "out")
    assert (res.fill.dropped, res.fill.spikes) == (0, 1)
    assert res.fill.largest_gap_at_m == pytest.approx(1.11) and res.fill.largest_gap_m == pytest.approx(0.02)
    assert res.warnings == ()  # the jump it made is gone with it
    clean = measure_log(read_log(EXAMPLE))
    assert np.max(np.abs(res.profile.elevation - clean.elevation)) < 1e-3


def test_a_clean_log_measures_bitwise_as_before_and_reports_nothing_filled(tmp_path):
    log = read_log(EXAMPLE)
    alg = MeasuringAlgorithm(cutoff_wavelength=IRI_CUTOFF_M)
    plain = measure(log.acceleration, log.laser, time=log.time, distance=log.distance, algorithm=alg)
    robust, used = measure_log_valid(log, alg)
    assert used.all()
    assert plain.elevation.tobytes() == robust.elevation.tobytes()
    fill = laser_fill(log, used)
    assert fill.summary_line() == f"laser filled 0 of {log.n} samples (0.00 %): 0 without a reading, 0 spikes"


def test_measure_valid_takes_a_mask_and_refuses_a_bad_one():
    log = read_log(EXAMPLE)
    mask = np.ones(log.n, dtype=bool)
    mask[100:103] = False
    kwargs = dict(time=log.time, distance=log.distance)
    a, used_a = measure_valid(log.acceleration, log.laser, mask, **kwargs)
    h = log.laser.copy()
    h[100:103] = np.nan
    b, used_b = measure_valid(log.acceleration, h, **kwargs)
    np.testing.assert_array_equal(a.elevation, b.elevation)
    assert not used_a[100:103].any() and np.array_equal(used_a, used_b)
    with pytest.raises(ValueError, match="^laser_valid: expected"):
        measure_valid(log.acceleration, log.laser, mask[:-1], **kwargs)
    with pytest.raises(ValueError, match="^laser_valid: expected"):
        measure_valid(log.acceleration, log.laser, mask.astype(int), **kwargs)
    # The plain chain still refuses a NaN: it has no robust step.
    with pytest.raises(ValueError, match="^laser_height: value at index 100 is not finite"):
        measure(log.acceleration, h, **kwargs)


@pytest.mark.parametrize("field, value, message", [
    ("hampel_half_window", 0, "^hampel_half_window: must be"),
    ("hampel_half_window", 2.5, "^hampel_half_window: must be"),
    ("hampel_sigmas", -1.0, "^hampel_sigmas: must not be negative"),
    ("hampel_floor_m", float("inf"), "^hampel_floor_m: must be finite"),
])
def test_the_detector_settings_are_checked_by_name(field, value, message):
    with pytest.raises(ValueError, match=message):
        MeasuringAlgorithm(**{field: value})


def test_the_detector_settings_round_trip_through_the_study_file():
    alg = MeasuringAlgorithm(hampel_half_window=8, hampel_sigmas=4.0, hampel_floor_m=0.005)
    table = algorithm_to_dict(alg)
    assert {k: table[k] for k in ("hampel_half_window", "hampel_sigmas", "hampel_floor_m")} == {
        "hampel_half_window": 8, "hampel_sigmas": 4.0, "hampel_floor_m": 0.005}
    assert algorithm_from(table) == alg
