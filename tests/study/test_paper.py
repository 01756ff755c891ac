"""The paper study as a study file plus a [paper] table, the --cutoff
override, and the sensor-limit and tyre-contact shares of its summary."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.cli import _paper_study, build_parser, main
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.study.paper import PaperStudy, limits_text, run_paper_study
from rpms.sensors.models import LaserSensor, Normal
from rpms.study import RoadSpec, Study


def test_cutoff_option_changes_only_the_cut_off(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[algorithm]\ncutoff_wavelength_m = 20.0\norder = 3\ndetrend_degree = 1\npadlen = 500\n"
                   "lowpass_wavelength_m = 0.25\ngravity_m_s2 = 9.81\n")
    args = build_parser().parse_args(["paper", "--config", str(cfg), "--cutoff", "30"])
    algorithm = _paper_study(args).algorithm
    assert algorithm == MeasuringAlgorithm(cutoff_wavelength=30.0, order=3, detrend_degree=1, padlen=500,
                                           lowpass_wavelength=0.25, gravity=9.81)


def test_the_paper_file_is_a_study_file_read_by_the_one_reader():
    import tomllib

    with open("examples/paper_study.toml", "rb") as fh:
        data = tomllib.load(fh)
    paper = PaperStudy.from_toml("examples/paper_study.toml")
    assert paper == PaperStudy().replace(sensors=paper.sensors)  # the file spells out the defaults
    assert paper.to_study() == Study.from_dict({k: v for k, v in data.items() if k != "paper"})
    # rpms study's example reads as a paper study too (its 1000 draws per speed).
    both = PaperStudy.from_toml("examples/study_paper.toml")
    assert both.to_study() == Study.from_toml("examples/study_paper.toml") and both.draws == 1000


def test_a_paper_study_round_trips_through_its_file(tmp_path):
    study = PaperStudy(road_class="D", length=18.0, speeds_kmh=(25.0, 75.0), draws=9, seed=3, road_seed=11,
                       vehicle=rpms.HalfCar(m3=1350.0, kf2=31_000.0),
                       sensors=rpms.Sensors.paper().replace(laser=LaserSensor(scale_error=Normal(0.0, 0.01, -0.03, 0.03))),
                       algorithm=MeasuringAlgorithm(cutoff_wavelength=15.0, padlen=400), method="exact",
                       cutoff_sweep=(8.0, 30.0))
    path = tmp_path / "paper.toml"
    study.to_toml(path)
    assert "[paper]\ncutoff_sweep_m = [8.0, 30.0]" in path.read_text()
    assert PaperStudy.from_toml(path) == study
    # Without its [paper] table the file is the study rpms study runs.
    text = path.read_text().split("[paper]")[0]
    other = tmp_path / "study.toml"
    other.write_text(text)
    assert Study.from_toml(other) == study.to_study()


def test_a_file_leaving_keys_out_takes_the_paper_defaults(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[paper]\ncutoff_sweep_m = [15.0]\n[study]\ndraws = 7\n")
    assert PaperStudy.from_toml(cfg) == PaperStudy(cutoff_sweep=(15.0,), draws=7)
    cfg.write_text("[[roads]]\nclass = 'B'\nseed = 5\n")
    assert PaperStudy.from_toml(cfg) == PaperStudy(road_class="B", road_seed=5)


@pytest.mark.parametrize("text, match", [
    ("[study]\nroad_class = 'D'\n", r"^study\.road_class: the paper study file is a study file now; give this as \[\[roads\]\] class"),
    ("[study]\ncutoff_sweep_m = [10.0]\n", r"^study\.cutoff_sweep_m: .*\[paper\] cutoff_sweep_m"),
    ("[vehicle]\nm3 = 1300.0\n", r"^vehicle: .*\[vehicles\.paper\]"),
    ("[paper]\nsweep = [1.0]\n", r"^paper\.sweep: unknown key"),
    ("[paper]\ndraws = 4\n", r"^paper\.draws: unknown key"),
    ("[[roads]]\nclass = 'B'\n[[roads]]\nclass = 'C'\n", "^roads: rpms paper runs one road and one vehicle"),
    ("[[roads]]\nname = 'g'\ngd_n0 = 1e-4\n", r"^roads\.g: rpms paper needs an ISO 8608 class road"),
    ("[vehicles.q]\nmodel = 'quarter'\n", r'^vehicles\.q\.model: rpms paper drives the half car, got "quarter"'),
    ("[[speed_profiles]]\nname = 'b'\ndistance_m = [0.0, 25.0]\nspeed_kmh = [80.0, 60.0]\n", "^speed_profiles:"),
])
def test_files_rpms_paper_cannot_run_are_refused_naming_the_key(tmp_path, text, match):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(ValueError, match=match):
        PaperStudy.from_toml(cfg)
    assert main(["paper", "--config", str(cfg), "--out", str(tmp_path / "x"), "--no-progress"]) == 2


def test_summary_reports_sensor_limits_and_tyre_lift_off(tmp_path, capsys):
    """A class D road with a +/-1.2 g accelerometer and a narrow laser: runs
    saturate, the laser leaves its range, and at 100 km/h a tyre force of
    the linear car goes below zero."""
    base = rpms.Sensors.paper()
    sensors = base.replace(accelerometer=dataclasses.replace(base.accelerometer, full_scale=12.0),
                           laser=dataclasses.replace(base.laser, range=(0.27, 0.33)))
    study = PaperStudy(road_class="D", speeds_kmh=(30.0, 100.0), draws=8, sensors=sensors, cutoff_sweep=())
    result = run_paper_study(study, progress=False, threads=1)
    s, runs = result.summary, result.runs
    for v, row in zip(study.speeds_kmh, s.itertuples()):
        mine = runs[runs.speed_kmh == v]
        assert row.acc_saturated_share == np.mean(mine.acc_saturated != 0)
        assert row.laser_out_of_range_share == np.mean(mine.laser_out_of_range != 0)
        sim = rpms.simulate(study.vehicle, study.road(), v, method=study.method, distance=study.length)
        assert row.min_tyre_force_N == sim.tyre_forces.min()
    assert 0 < s.acc_saturated_share.max() <= 1 and 0 < s.laser_out_of_range_share.max() <= 1
    assert s.tyre_lift_off.tolist() == [False, True]
    text = limits_text(s)
    assert "below zero (lift-off, not modelled) at 100 km/h" in text and "accelerometer saturated in up to" in text
    rpms.study.paper.write_outputs(result, tmp_path)
    report = (tmp_path / "report.md").read_text()
    assert "## Sensor limits and tyre contact" in report and "| 100 | " in report and "| yes |" in report
    written = pd.read_csv(tmp_path / "summary.csv")
    assert {"acc_saturated_share", "laser_out_of_range_share", "min_tyre_force_N", "tyre_lift_off"} <= set(written)


def test_the_paper_runs_are_the_study_engine_runs_of_its_study():
    """One reader, one road: the paper's speed study is its study at one speed."""
    study = PaperStudy(speeds_kmh=(40.0,), draws=5)
    res = rpms.study.run_study(study.to_study(), progress=False)
    paper = run_paper_study(study.replace(cutoff_sweep=()), progress=False, threads=1)
    assert paper.runs.rms_error_mm.tolist() == res.runs.rms_error_mm.tolist()
    assert study.road().elevation.tolist() == RoadSpec("C").build(25.0 + study.vehicle.wheelbase + 0.05).elevation.tolist()
