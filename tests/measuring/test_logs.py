"""Real logs and the profile toolkit's command line: ``rpms measure`` on the
shipped example log, ``rpms iri``, ``rpms classify``, ``rpms convert``."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.cli import main
from rpms.measuring.logs import LogColumns, measure_log, read_log

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "logs"


def true_road_iri() -> float:
    road = pd.read_csv(EXAMPLE / "example_road.csv")
    return rpms.iri((road.distance_m.to_numpy(), road.elevation_mm.to_numpy() * 1e-3)).iri


def test_measure_on_the_example_log_gives_the_roads_iri(tmp_path, capsys):
    out = tmp_path / "log"
    assert main(["measure", str(EXAMPLE / "example_run.csv"), "--out", str(out)]) == 0
    for name in ("profile.erd", "profile.csv", "profile.crg", "iri.csv", "summary.txt",
                 "profile.png", "iri.png", "iso8608.png"):
        assert (out / name).stat().st_size > 0, name
    from rpms.io.profiles import read_profile

    measured = read_profile(out / "profile.erd")
    r = rpms.iri(measured.channel("measured"))
    truth = true_road_iri()
    assert truth > 2.0
    assert abs(r.iri / truth - 1) < 0.02, (r.iri, truth)
    # The same profile through CSV.
    again = read_profile(out / "profile.csv")
    np.testing.assert_allclose(again.channel("measured").elevation, measured.channel("measured").elevation,
                               rtol=0, atol=1e-9)
    printed = capsys.readouterr().out
    assert "IRI" in printed and "ISO 8608 class" in printed
    segments = pd.read_csv(out / "iri.csv")
    assert len(segments) == 2 and segments.start_m.tolist() == [0.0, 100.0]


def test_speed_and_time_give_the_distance_sampled_profile(tmp_path):
    log = pd.read_csv(EXAMPLE / "example_run.csv")
    t = log.time_s.to_numpy()
    # Constant-speed run: speed from the encoder.
    speed = np.gradient(log.distance_m.to_numpy(), t) * 3.6
    alt = tmp_path / "speed.csv"
    log.drop(columns="distance_m").assign(speed_kmh=speed).to_csv(alt, index=False)
    a = measure_log(read_log(EXAMPLE / "example_run.csv"))
    b = measure_log(read_log(alt))
    n = min(a.elevation.size, b.elevation.size)
    assert n > 0.99 * a.elevation.size
    assert np.sqrt(np.mean((a.elevation[:n] - b.elevation[:n]) ** 2)) < 1e-5


def test_log_columns_and_units_are_settable(tmp_path):
    log = pd.read_csv(EXAMPLE / "example_run.csv")
    renamed = tmp_path / "renamed.csv"
    pd.DataFrame({"t_ms": log.time_s * 1e3, "x": log.distance_m, "az_g": log.acc_mps2 / 9.80665,
                  "h": log.laser_mm * 1e-3}).to_csv(renamed, index=False)
    cols = LogColumns(time="t_ms", time_unit="ms", distance="x", acceleration="az_g", acceleration_unit="g",
                      laser="h", laser_unit="m", speed=None)
    a = measure_log(read_log(EXAMPLE / "example_run.csv"))
    b = measure_log(read_log(renamed, cols))
    np.testing.assert_allclose(b.elevation, a.elevation, rtol=0, atol=1e-7)
    out = tmp_path / "cli"
    assert main(["measure", str(renamed), "--out", str(out), "--time-column", "t_ms", "--time-unit", "ms",
                 "--distance-column", "x", "--acc-column", "az_g", "--acc-unit", "g",
                 "--laser-column", "h", "--laser-unit", "m"]) == 0


def test_bad_logs_are_refused_with_the_line_or_column(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,distance_m,acc_mps2,laser_mm\n0,0,9.8,300\n0.001,0.01,oops,300\n0.002,0.02,9.8,300\n")
    with pytest.raises(ValueError, match=r"bad.csv:3: expected a number in column 'acc_mps2'"):
        read_log(bad)
    missing = tmp_path / "missing.csv"
    missing.write_text("time_s,acc_mps2,laser_mm\n0,9.8,300\n0.001,9.8,300\n0.002,9.8,300\n")
    with pytest.raises(ValueError, match="two of the time"):
        read_log(missing)
    with pytest.raises(ValueError, match="laser column 'height'"):
        read_log(EXAMPLE / "example_run.csv", LogColumns(laser="height"))
    with pytest.raises(ValueError, match="laser_unit"):
        LogColumns(laser_unit="furlong")
    assert main(["measure", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "bad.csv:3" in capsys.readouterr().err


def test_iri_classify_and_convert_commands(tmp_path, capsys):
    road = rpms.Road.iso8608("D", length=300.0, dx=0.05, seed=4)
    from rpms.io.profile_set import ProfileSet
    from rpms.io.profiles import read_profile, write_profile

    ps = ProfileSet.from_profiles(rpms.Profile(road.distance, road.elevation, name="left"), names=["left"])
    src = tmp_path / "road.csv"
    write_profile(src, ps)
    assert main(["iri", str(src), "--segment", "100"]) == 0
    out = capsys.readouterr().out
    expected = rpms.iri(road).iri
    assert f"IRI {expected:.3f} m/km" in out and "iri_m_per_km" in out
    assert main(["iri", str(src), "--dx", "0.1"]) == 0
    assert "sample interval 0.1 m" in capsys.readouterr().out
    assert main(["classify", str(src), "--plot", str(tmp_path / "c.png")]) == 0
    assert "ISO 8608 class D" in capsys.readouterr().out and (tmp_path / "c.png").exists()
    erd = tmp_path / "road.erd"
    assert main(["convert", str(src), str(erd)]) == 0
    back = read_profile(erd)
    np.testing.assert_allclose(back.channel("left").elevation, road.elevation, rtol=1e-9, atol=1e-12)
    assert main(["convert", str(erd), str(tmp_path / "road.crg"), "--width", "2.0"]) == 0
    assert main(["iri", str(src), "--channel", "right"]) == 2
    assert "channel" in capsys.readouterr().err


# ------------------------------------------- a failing run keeps the last one
def folder_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def no_staging_left(folder: Path) -> bool:
    return not [p for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}.")]


@pytest.fixture
def first_run(tmp_path, capsys):
    out = tmp_path / "log"
    assert main(["measure", str(EXAMPLE / "example_run.csv"), "--out", str(out)]) == 0
    capsys.readouterr()
    return out, folder_bytes(out)


def test_a_failing_measure_leaves_the_earlier_run_byte_identical(first_run, tmp_path, capsys):
    out, before = first_run
    from rpms.measuring.logs import OUTPUTS

    assert set(before) == set(OUTPUTS) == {"profile.erd", "profile.csv", "profile.crg", "iri.csv",
                                           "summary.txt", "profile.png", "iri.png", "iso8608.png"}
    failing = [
        ["--laser-column", "height"],                   # no such column
        ["--acc-unit", "g"],                            # refused by the checks
        ["--crg-width", "0"],                           # used to fail after the ERD and CSV were replaced
        ["--segment", "-5"],
    ]
    for extra in failing:
        assert main(["measure", str(EXAMPLE / "example_run.csv"), "--out", str(out), *extra]) == 2, extra
        assert capsys.readouterr().err.startswith("rpms: error: "), extra
        assert folder_bytes(out) == before, extra
        assert no_staging_left(out)


def test_a_failure_mid_write_leaves_the_earlier_run_byte_identical(first_run, monkeypatch, capsys):
    out, before = first_run
    import rpms.io.crg as profile_io

    def disk_full(path, *args, **kw):
        Path(path).write_text("half a CRG")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(profile_io, "write_crg", disk_full)
    assert main(["measure", str(EXAMPLE / "example_run.csv"), "--out", str(out), "--segment", "50"]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert folder_bytes(out) == before
    assert no_staging_left(out)


def test_a_new_run_replaces_the_folder_whole(first_run, monkeypatch):
    out, before = first_run
    import rpms.roads.iso8608 as iso8608

    def too_short(profile, **kw):
        raise ValueError("profile: too short or too coarse for the band")

    # A run that cannot be classified writes no iso8608.png ...
    monkeypatch.setattr(iso8608, "classify", too_short)
    assert main(["measure", str(EXAMPLE / "example_run.csv"), "--out", str(out), "--segment", "50"]) == 0
    after = folder_bytes(out)
    # ... and the earlier run's plot does not outlive it beside the new results.
    assert set(before) - set(after) == {"iso8608.png"}
    assert b"not classified: profile: too short" in after["summary.txt"]
    assert len(pd.read_csv(out / "iri.csv")) == 3
    assert no_staging_left(out)


def test_measure_refuses_a_folder_holding_other_files(tmp_path, capsys):
    out = tmp_path / "data"
    out.mkdir()
    (out / "run.csv").write_bytes((EXAMPLE / "example_run.csv").read_bytes())
    assert main(["measure", str(out / "run.csv"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "out: " in err and "holds files rpms measure does not write (run.csv)" in err
    assert sorted(p.name for p in out.iterdir()) == ["run.csv"]


# ------------------------------------------------- no NaN from the toolkit
@pytest.fixture
def profile_file(tmp_path):
    from rpms.io.profile_set import ProfileSet
    from rpms.io.profiles import write_profile

    road = rpms.Road.iso8608("C", length=150.0, dx=0.01, seed=3)
    path = tmp_path / "road.csv"
    write_profile(path, ProfileSet.from_profiles(rpms.Profile(road.distance, road.elevation), names=["left"]))
    return path


@pytest.mark.parametrize(("args", "message"), [
    (["--dx", "100"], "dx: a sample interval of 100 m is too coarse for IRI"),
    (["--dx", "20"], "dx: a sample interval of 20 m is too coarse for IRI"),
    (["--dx", "1000"], "dx: 1000 m leaves 1 sample of the 150 m profile"),
])
def test_iri_refuses_a_resampling_that_leaves_no_iri(profile_file, capsys, args, message):
    assert main(["iri", str(profile_file), *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and f"rpms: error: {message}" in captured.err
    assert "nan" not in (captured.out + captured.err).lower()


def test_iri_refuses_a_profile_shorter_than_its_initialisation(tmp_path, capsys):
    from rpms.io.profile_set import ProfileSet
    from rpms.io.profiles import write_profile

    road = rpms.Road.iso8608("C", length=8.0, dx=0.01, seed=3)
    path = tmp_path / "short.erd"
    write_profile(path, ProfileSet.from_profiles(rpms.Profile(road.distance, road.elevation), names=["left"]))
    assert main(["iri", str(path)]) == 2
    assert "IRI needs more than 11 m of profile" in capsys.readouterr().err


def test_classify_refuses_a_flat_profile(tmp_path, capsys):
    from rpms.io.profile_set import ProfileSet
    from rpms.io.profiles import write_profile

    d = np.arange(0.0, 300.0, 0.05)
    path = tmp_path / "level.csv"
    write_profile(path, ProfileSet(d, {"left": np.full(d.size, 0.3), "right": 0.02 * d}))
    assert main(["classify", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "rpms: error: profile: flat" in captured.err
