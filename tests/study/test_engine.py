"""Monte Carlo studies: invariance to threads and chunking, resuming after
kill -9, refusal of changed or malformed studies, bounded memory."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.io.lock import lock_path
from rpms.study import RoadSpec, Study, load_study, run_study, summarize
from rpms.study.storage import recorded

# Cut-offs no longer than the record: a longer one is refused (cutoff_wavelength).
SHORT_CUTOFF = rpms.MeasuringAlgorithm(cutoff_wavelength=10.0)
SMALL = Study(draws=12, speeds_kmh=(20.0, 80.0), length=10.0, algorithm=SHORT_CUTOFF)


def test_runs_are_identical_for_any_threads_and_chunking():
    base = run_study(SMALL, threads=1, chunk_size=1000, progress=False).runs
    assert len(base) == 24 and base.run.tolist() == list(range(24))
    for threads, chunk in ((2, 7), (4, 1), (2, 1000), (1, 5)):
        other = run_study(SMALL, threads=threads, chunk_size=chunk, progress=False).runs
        pd.testing.assert_frame_equal(base, other)


def test_engine_rows_equal_the_single_run_path():
    runs = run_study(SMALL, progress=False).runs
    row = runs[runs.run == 17].iloc[0]  # case 1 (80 km/h), draw 5
    road = RoadSpec().build(SMALL.length + rpms.HalfCar().wheelbase + 0.05)
    m = rpms.simulate_measurement(rpms.HalfCar(), road, 80.0, sensors=SMALL.sensors, algorithm=SMALL.algorithm,
                                  seed=SMALL.seed, run=17, distance=SMALL.length)
    c = m.compare()
    assert row.speed_kmh == 80.0 and row.draw == 5
    assert row.rms_error_mm == pytest.approx(c.rms_error_mm, rel=1e-12)
    assert row.correlation_pct == pytest.approx(c.correlation_pct, rel=1e-12)
    assert row.acc_bias == m.draws["acc_bias"]


def test_study_folder_round_trip_and_truncated_chunk(tmp_path):
    out = tmp_path / "s"
    full = run_study(SMALL, out, chunk_size=5, progress=False)
    names = [f"chunk-{k:06d}.parquet" for k in range(5)]
    assert full.complete and sorted(p.name for p in (out / "runs").glob("chunk-*.parquet")) == names
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 0 and manifest["n_runs"] == 24 and sorted(recorded(out)) == list(range(5))
    assert manifest["rpms_version"] == rpms.__version__
    # Truncate a published chunk: it is detected and computed again.
    victim = out / "runs" / "chunk-000002.parquet"
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    assert load_study(out).complete is False
    again = run_study(SMALL, out, chunk_size=5, progress=False)
    assert again.complete
    pd.testing.assert_frame_equal(again.runs, full.runs)
    pd.testing.assert_frame_equal(load_study(out).runs, full.runs)


def test_changed_study_is_refused_unless_new(tmp_path):
    out = tmp_path / "s"
    run_study(SMALL, out, progress=False)
    with pytest.raises(ValueError, match="^out: .*holds a different study"):
        run_study(SMALL.replace(seed=1), out, progress=False)
    fresh = run_study(SMALL.replace(seed=1), out, progress=False, new=True)
    assert fresh.complete
    assert not fresh.runs.acc_bias.equals(run_study(SMALL, progress=False).runs.acc_bias)


KILLED_STUDY = textwrap.dedent("""
    import sys
    from rpms import MeasuringAlgorithm
    from rpms.study import Study, run_study
    study = Study(draws=4000, speeds_kmh=(30.0, 60.0, 90.0, 120.0), length=10.0,
                  algorithm=MeasuringAlgorithm(cutoff_wavelength=10.0))
    run_study(study, sys.argv[1], chunk_size=97, threads=2, progress=False)
""")


def test_kill_9_at_random_points_then_resume_gives_the_same_table(tmp_path):
    out = tmp_path / "killed"
    script = tmp_path / "run.py"
    script.write_text(KILLED_STUDY)
    # Each attempt is killed once the manifest shows a (random, growing)
    # number of finished chunks, a random few milliseconds into the next.
    total = -(-16000 // 97)
    rng = np.random.default_rng(0)
    targets = np.sort(rng.integers(5, total - 20, size=4))
    kills = 0
    for target in targets:
        proc = subprocess.Popen([sys.executable, str(script), str(out)])
        deadline = time.time() + 60
        while proc.poll() is None and time.time() < deadline:
            try:
                if len(recorded(out)) >= target:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.002)
        time.sleep(rng.uniform(0.0, 0.02))
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            kills += 1
        proc.wait()
    assert kills >= 3
    assert 0 < len(recorded(out)) < total  # killed part-way
    done = subprocess.run([sys.executable, str(script), str(out)], check=True)
    assert done.returncode == 0
    assert not list(out.rglob(".*.tmp"))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # the killed writers' locks: taken over, gone
    resumed = load_study(out)
    study = Study(draws=4000, speeds_kmh=(30.0, 60.0, 90.0, 120.0), length=10.0, algorithm=SHORT_CUTOFF)
    clean = run_study(study, progress=False, threads=2)
    assert resumed.complete
    pd.testing.assert_frame_equal(resumed.runs, clean.runs)


def test_summary_percentiles_and_tolerance_shares():
    runs = run_study(SMALL, progress=False).runs
    s = summarize(runs, tolerances_mm=(0.2, 2.0))
    assert list(s.speed_kmh) == [20.0, 80.0] and (s.runs == 12).all()
    g = runs[runs.speed_kmh == 20.0]
    assert s.rms_error_mm_p50[0] == pytest.approx(np.median(g.rms_error_mm))
    assert s["share_max_error_within_0.2mm"][0] == pytest.approx(np.mean(g.max_error_mm <= 0.2))
    assert (s["share_max_error_within_2mm"] == 1.0).all()


def test_study_files(tmp_path):
    study = Study.from_toml("examples/study_sensor_trade.toml")
    assert [r.name for r in study.roads] == ["B", "D"] and study.draws == 2000
    paper = Study.from_toml("examples/study_paper.toml")
    assert paper.speeds_kmh[0] == 10 and paper.vehicles[0][0] == "paper"

    def bad(text, match, exc=ValueError):
        f = tmp_path / "bad.toml"
        f.write_text(text)
        with pytest.raises(exc, match=match):
            Study.from_toml(f)

    bad("[study]\ndraw = 10\n", r"^study\.draw: unknown key")
    bad("[study]\ndraws = -3\n", r"^study\.draws:")
    bad('[study]\ndraws = "many"\n', r"^study\.draws: expected an integer", TypeError)
    bad("[[roads]]\nname = 'x'\nclass = 'Q'\n", r"^roads\.x\.class:")
    bad("[[roads]]\nname = 'x'\nsurface = 'C'\n", r"^roads\[0\]\.surface: unknown key")
    bad("[vehicles.v]\nmodel = 'quarter'\nm3 = 5\n", r"^vehicles\.v\.m3: unknown key")
    bad("[vehicles.v]\nms = -5\nmodel = 'quarter'\n", r"^vehicles\.v\.ms:")
    bad("[accelerometer]\nscale_error = {uniform = [0.02, -0.02]}\n", r"^accelerometer\.scale_error: high:")
    bad("[laser]\nscale_error = {normal = [0.1, 0.01], low = 0.2, high = 0.3}\n", r"^laser\.scale_error: low:")
    bad("[turbo]\nx = 1\n", "^turbo: unknown key")


def test_cli_study_runs_and_resumes(tmp_path, capsys):
    from rpms.cli import main

    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 8\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")
    out = tmp_path / "o"
    assert main(["study", str(f), "--out", str(out), "--threads", "2", "--chunk-size", "3", "--no-progress"]) == 0
    assert "8 of 8 runs" in capsys.readouterr().out
    assert (out / "summary.csv").exists()
    f.write_text("[study]\ndraws = 9\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 2
    assert main(["study", str(f), "--out", str(out), "--no-progress", "--new"]) == 0


MEMORY_STUDY = textwrap.dedent("""
    import sys
    from rpms import MeasuringAlgorithm
    from rpms.study import Study, run_study
    study = Study(draws=250_000, speeds_kmh=(30.0, 60.0, 90.0, 120.0), length=1.0,
                  algorithm=MeasuringAlgorithm(cutoff_wavelength=1.0))
    res = run_study(study, sys.argv[1], chunk_size=50_000, threads=2, progress=False)
    assert res.complete and len(res.runs) == 1_000_000
    # This process's own peak: getrusage's also counts the peak of the
    # process that started it, which Linux carries over the exec.
    status = open("/proc/self/status").read()
    print(next(int(line.split()[1]) for line in status.splitlines() if line.startswith("VmHWM:")))
""")


def test_a_million_run_study_stays_under_1_gb(tmp_path):
    script = tmp_path / "mem.py"
    script.write_text(MEMORY_STUDY)
    out = subprocess.run([sys.executable, str(script), str(tmp_path / "m")], check=True, capture_output=True, text=True)
    peak_kib = int(out.stdout.strip().splitlines()[-1])
    assert peak_kib < 1024 * 1024, f"peak RSS {peak_kib / 1024:.0f} MiB"


def test_sensitivity_names_the_dominant_term():
    from rpms.sensors.models import Accelerometer, LaserSensor, Sensors, Uniform
    from rpms.study import sensitivity

    # Laser scale error dominates by construction: +/-3 % against a
    # +/-0.1 % accelerometer scale error and a bias the detrend removes.
    sensors = Sensors(accelerometer=Accelerometer(scale_error=Uniform(-0.001, 0.001), bias=Uniform(-0.5, 0.5)),
                      laser=LaserSensor(scale_error=Uniform(-0.03, 0.03)))
    study = Study(draws=400, speeds_kmh=(60.0,), sensors=sensors, length=15.0, algorithm=SHORT_CUTOFF)
    runs = run_study(study, progress=False).runs
    s = sensitivity(runs, "rms_error_mm").set_index("term")
    assert s.loc["laser_scale_error", "S1"] > 0.8
    assert s.loc["acc_scale_error", "S1"] < 0.1 and s.loc["acc_bias", "S1"] < 0.1
    assert set(s.index) == {"acc_scale_error", "acc_bias", "laser_scale_error"}  # fixed terms left out
    with pytest.raises(ValueError, match="^metric:"):
        sensitivity(runs, "nonsense")


def test_study_plots():
    import matplotlib.pyplot as plt

    from rpms.plotting import plot_sensitivity, plot_study_bands

    runs = run_study(SMALL.replace(draws=60), progress=False).runs
    fig = plot_study_bands(summarize(runs), "rms_error_mm")
    assert fig.axes[0].get_xlabel() == "speed (km/h)"
    from rpms.study import sensitivity

    fig = plot_sensitivity(sensitivity(runs))
    assert len(fig.axes[0].patches) >= 3
    plt.close("all")


def test_study_description_round_trips_exactly():
    from rpms.sensors.models import Accelerometer, LaserSensor, Normal, Sensors, Uniform
    from rpms.study import _study_dict

    s = Study(
        roads=(RoadSpec("A1", "A", seed=4), RoadSpec("g", None, gd_n0=3e-4, waviness=2.2, seed=1)),
        vehicles=(("half", rpms.HalfCar(m3=1400.0)), ("q", rpms.QuarterCar(ms=300.0))),
        speeds_kmh=(15.0, 70.0),
        sensors=Sensors(accelerometer=Accelerometer(scale_error=Normal(0.0, 0.01, -0.03, 0.03), bandwidth_hz=150.0),
                        laser=LaserSensor(scale_error=Uniform(-0.01, 0.02), noise_sd=1e-4), position=0.5),
        algorithm=rpms.MeasuringAlgorithm(cutoff_wavelength=12.0, order=3, lowpass_wavelength=0.2, padlen=300),
        draws=7, seed=9, length=12.0, method="exact",
    )
    back = Study.from_dict(_study_dict(s))
    assert back.config_hash() == s.config_hash()
    assert back.algorithm.padlen == 300 and back.vehicles[1][1] == rpms.QuarterCar(ms=300.0)


def test_dask_cluster_on_loopback_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_study(SMALL, progress=False).runs
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = run_study(SMALL, tmp_path / "d", chunk_size=5, progress=False, client=client)
        assert remote.complete
        pd.testing.assert_frame_equal(remote.runs, local)
        by_address = run_study(SMALL, chunk_size=7, progress=False, client=cluster.scheduler_address)
        pd.testing.assert_frame_equal(by_address.runs, local)


#: What a loaded 2-core machine meets for the stop (the latency itself is
#: measured by benches/ctrl_c_latency.py: one chunk in flight, then exit).
CTRL_C_BOUND_S = 5.0


def test_ctrl_c_stops_promptly_with_one_line_and_keeps_the_chunks(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 20000\nspeeds_kmh = [40, 80]\nlength_m = 25.0\n")
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "rpms.cli", "study", str(f), "--out", str(out), "--no-progress",
                             "--chunk-size", "2048"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until the study is under way
        try:
            if recorded(out):
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.01)
    sent = time.time()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert time.time() - sent < CTRL_C_BOUND_S, "did not stop promptly"
    lines = err.strip().splitlines()
    assert proc.returncode == 130 and len(lines) == 1, err
    done = load_study(out)
    assert 0 < len(done.runs) < 40000 and done.runs.run.tolist() == list(range(len(done.runs)))
    assert lines[0] == (f"rpms: interrupted; {len(done.runs)} of 40000 runs are saved in {out}; "
                        "run the same command to resume")
    assert not (out / "summary.csv").exists()  # the stop writes nothing more
    assert not lock_path(out).exists()  # and releases the folder's lock


def test_sobol_plan_attributes_variance_and_is_reproducible(tmp_path):
    from rpms.sensors.models import Accelerometer, LaserSensor, Sensors, Uniform
    from rpms.study import sobol_indices

    sensors = Sensors(accelerometer=Accelerometer(scale_error=Uniform(-0.001, 0.001), bias=Uniform(-0.5, 0.5),
                                                  noise_sd=0.0196),
                      laser=LaserSensor(scale_error=Uniform(-0.03, 0.03)))
    study = Study(draws=128, speeds_kmh=(60.0,), sensors=sensors, length=15.0, plan="sobol", algorithm=SHORT_CUTOFF)
    assert study.draws_per_case == 128 * 5
    res = run_study(study, tmp_path / "sobol", chunk_size=100, progress=False)
    idx = sobol_indices(res).set_index("term")
    assert idx.loc["laser_scale_error", "ST"] > 0.9 and idx.loc["laser_scale_error", "S1"] > 0.8
    assert idx.loc["acc_bias", "ST"] < 1e-9  # the detrend removes a bias exactly
    assert idx.loc["acc_scale_error", "ST"] < 0.05
    # The plan's rows are what the runs used, whatever the chunking.
    plan = study.plan_matrix()
    np.testing.assert_array_equal(res.runs.laser_scale_error.to_numpy(), plan[:, 3])
    other = run_study(study, chunk_size=7, threads=1, progress=False).runs
    pd.testing.assert_frame_equal(other, res.runs)
    assert Study.from_dict(rpms.study._study_dict(study)).config_hash() == study.config_hash()
    with pytest.raises(ValueError, match="^result:"):
        sobol_indices(run_study(SMALL, progress=False))
    with pytest.raises(ValueError, match="^plan:"):
        Study(plan="latin")
    with pytest.raises(ValueError, match="^plan: a Sobol design needs"):
        Study(plan="sobol", sensors=Sensors.perfect())


def test_full_car_study_measures_both_tracks_as_the_single_run_path():
    study = SMALL.replace(vehicles=(("full", rpms.FullCar.paper()),), draws=6)
    assert study.n_runs == 2 * 2 * 6
    cases = study.cases()
    assert cases.road.tolist() == ["C/left", "C/right", "C/left", "C/right"]
    runs = run_study(study, progress=False).runs
    assert len(runs) == study.n_runs
    # Run 9: case 1 (the right track at 20 km/h), draw 3.
    row = runs[runs.run == 9].iloc[0]
    assert (row.road, row.speed_kmh, row.draw) == ("C/right", 20.0, 3)
    car = rpms.FullCar.paper()
    road = RoadSpec().build_two_track(study.length + car.wheelbase + 0.05, car.track_front)
    sim = rpms.simulate(car, road, 20.0, distance=study.length)
    d = rpms.measure_draws(sim, study.sensors, study.algorithm, seed=study.seed, runs=[9], track="right")
    c = d.comparisons()[0]
    # The engine's fused kernel and the step-by-step chain agree to round-off.
    assert row.rms_error_mm == pytest.approx(c.rms_error_mm, rel=1e-10)
    assert row.correlation_pct == pytest.approx(c.correlation_pct, rel=1e-12)
    left, right = runs[runs.road == "C/left"], runs[runs.road == "C/right"]
    assert not np.allclose(left.rms_error_mm.to_numpy(), right.rms_error_mm.to_numpy())
    # The study file form: model = "full".
    again = Study.from_dict(rpms.study._study_dict(study))
    assert again.vehicles[0][1] == study.vehicles[0][1] and again.n_runs == study.n_runs


def test_speed_profiles_are_study_cases():
    brake = rpms.study.SpeedProfile("brake", (0.0, 10.0), (100.0, 40.0))
    study = SMALL.replace(speeds_kmh=(60.0,), speed_profiles=(brake,), draws=5)
    cases = study.cases()
    assert cases.speed_profile.tolist() == ["", "brake"] and study.n_runs == 10
    assert 40.0 < cases.speed_kmh[1] < 100.0
    res = run_study(study, progress=False)
    assert len(res.runs) == 10 and set(res.runs.speed_profile) == {"", "brake"}
    summary = res.summary()
    assert summary.speed_profile.tolist() == ["", "brake"]
    # The engine's braking run equals the single-run path over the same profile.
    road = RoadSpec().build(study.length + rpms.HalfCar().wheelbase + 0.05)
    sim = rpms.simulate(rpms.HalfCar(), road, brake.arrays(), distance=study.length)
    assert sim.speeds[0] * 3.6 == pytest.approx(100.0) and np.min(sim.longitudinal_acceleration) < -20
    d = rpms.measure_draws(sim, study.sensors, study.algorithm, seed=study.seed, runs=[7])
    row = res.runs[res.runs.run == 7].iloc[0]
    assert row.rms_error_mm == pytest.approx(d.comparisons()[0].rms_error_mm, rel=1e-10)
    again = Study.from_dict(rpms.study._study_dict(study))
    assert again.speed_profiles == study.speed_profiles
    with pytest.raises(ValueError, match="speed_profiles.bad.speed_kmh"):
        rpms.study.SpeedProfile("bad", (0.0, 1.0), (10.0, -1.0))
    with pytest.raises(ValueError, match="gyro"):
        SMALL.replace(sensors=rpms.Sensors(gyro=rpms.Gyro()))
