"""Study folders: resume rules, nothing deleted or half-replaced by a failing
or interrupted command, sizes checked before allocating, the shares of
runs where the physics leaves the model, the sensitivity analysis opt-in,
reused and quiet, and Ctrl-C in every phase."""

import json
import resource
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.cli import main
from rpms.sensors.models import G, Accelerometer, Sensors
from rpms.study import RANDOM_STREAMS, RoadSpec, Study, load_study, run_study
from rpms.study import engine as study_engine
from rpms.study.dataset import Journal
from rpms.study.storage import staging_folder

#: A cut-off no longer than the 10 m records (a longer one is refused).
TEN_M = rpms.MeasuringAlgorithm(cutoff_wavelength=10.0)
SMALL = Study(draws=12, speeds_kmh=(20.0, 80.0), length=10.0, algorithm=TEN_M)


def _snapshot(folder):
    """Every file of a folder, and of its sub-folders, with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _manifest(out):
    return json.loads((out / "manifest.json").read_text())


def _edit_manifest(out, **changes):
    m = _manifest(out)
    for k, v in changes.items():
        if v is None:
            m.pop(k, None)
        else:
            m[k] = v
    (out / "manifest.json").write_text(json.dumps(m))


# ------------------------------------------------------------ resume rules
def test_resume_with_another_chunk_size_is_refused_and_without_one_keeps_the_folders(tmp_path):
    out = tmp_path / "s"
    part = run_study(SMALL, out, chunk_size=5, max_chunks=2, progress=False)
    assert not part.complete and part.done == 10
    before = _snapshot(out)
    with pytest.raises(ValueError, match="^chunk_size: .*started with chunk_size 5"):
        run_study(SMALL, out, chunk_size=7, progress=False)
    assert _snapshot(out) == before
    resumed = run_study(SMALL, out, progress=False)  # no chunk size: the folder's
    assert resumed.complete and _manifest(out)["chunk_size"] == 5
    assert run_study(SMALL, out, chunk_size=5, progress=False).complete  # the same one is fine
    pd.testing.assert_frame_equal(resumed.runs, run_study(SMALL, progress=False).runs)


def test_resume_by_other_random_streams_is_refused_but_another_version_alone_resumes(tmp_path):
    out = tmp_path / "s"
    run_study(SMALL, out, chunk_size=5, max_chunks=2, progress=False)
    assert _manifest(out)["random_streams"] == RANDOM_STREAMS
    _edit_manifest(out, random_streams=RANDOM_STREAMS - 1)
    with pytest.raises(ValueError, match=f"^out: .*random streams version {RANDOM_STREAMS - 1}.*must not mix"):
        run_study(SMALL, out, progress=False)
    _edit_manifest(out, random_streams=None)
    with pytest.raises(ValueError, match="^out: .*before rpms recorded its random-stream version"):
        run_study(SMALL, out, progress=False)
    _edit_manifest(out, random_streams=RANDOM_STREAMS, rpms_version="0.0.1")
    assert run_study(SMALL, out, progress=False).complete  # same streams, other release: resumes
    _edit_manifest(out, random_streams=RANDOM_STREAMS - 1)
    fresh = run_study(SMALL, out, progress=False, new=True)
    assert fresh.complete and _manifest(out)["random_streams"] == RANDOM_STREAMS
    pd.testing.assert_frame_equal(load_study(out).runs, run_study(SMALL, progress=False).runs)


# --------------------------------------------- nothing lost on failure
def test_a_new_study_that_fails_validation_leaves_the_old_study_untouched(tmp_path):
    out = tmp_path / "s"
    run_study(SMALL, out, chunk_size=5, progress=False)
    before = _snapshot(out)
    typo = SMALL.replace(roads=(RoadSpec("mine", file=str(tmp_path / "mine.cvs")),))
    with pytest.raises(ValueError, match="^roads.mine.file: cannot read"):
        run_study(typo, out, progress=False, new=True)
    assert _snapshot(out) == before
    assert not staging_folder(out).exists()
    assert load_study(out).complete


def test_a_failing_study_writes_no_manifest_so_the_corrected_one_runs(tmp_path, capsys):
    f = tmp_path / "s.toml"
    out = tmp_path / "o"
    road = tmp_path / "r.csv"
    f.write_text(f"[study]\ndraws = 4\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n[[roads]]\nname = 'r'\nfile = '{road}'\n")
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rpms: error: roads.r.file: cannot read")
    assert not (out / "manifest.json").exists()
    x = np.arange(0.0, 12.0, 0.01)
    pd.DataFrame({"distance_m": x, "elevation_m": 0.003 * np.sin(2 * np.pi * x / 3.0)}).to_csv(road, index=False)
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 0


def test_an_interrupted_new_study_keeps_the_old_one_and_resumes_before_swapping_in(tmp_path, monkeypatch):
    out = tmp_path / "s"
    old = run_study(SMALL, out, chunk_size=5, progress=False)
    before = _snapshot(out)
    other = SMALL.replace(seed=1)
    calls = {"n": 0}
    real = study_engine._Store.publish

    def ctrl_c_on_the_third_chunk(self, k, table):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        real(self, k, table)

    monkeypatch.setattr(study_engine._Store, "publish", ctrl_c_on_the_third_chunk)
    stopped = run_study(other, out, chunk_size=5, progress=False, new=True)
    monkeypatch.undo()
    assert not stopped.complete and stopped.done == 10 and stopped.out == staging_folder(out)
    assert _snapshot(out) == before  # the old study is whole until the new one completes
    pd.testing.assert_frame_equal(load_study(out).runs, old.runs)
    with pytest.raises(ValueError, match=r"^out: .*holds a different study.*unfinished --new run of this study"):
        run_study(other, out, chunk_size=5, progress=False)
    done = run_study(other, out, chunk_size=5, progress=False, new=True)  # the same command resumes
    assert done.complete and done.out == out and not staging_folder(out).exists()
    assert _manifest(out)["config_hash"] == other.config_hash()
    pd.testing.assert_frame_equal(load_study(out).runs, run_study(other, progress=False).runs)


def test_outputs_are_replaced_whole_or_not_at_all(tmp_path, monkeypatch, capsys):
    from matplotlib.figure import Figure

    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 6\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")
    out = tmp_path / "o"
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 0
    png = (out / "bands_rms_error_mm.png").read_bytes()

    def disk_full(self, target, **kwargs):
        with open(target, "wb") as fh:
            fh.write(b"half a png")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", disk_full)
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert (out / "bands_rms_error_mm.png").read_bytes() == png
    assert not list(out.glob(".*.tmp"))


# ------------------------------------------------------------------ sizes
def test_a_huge_study_is_refused_before_anything_is_allocated(tmp_path):
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    huge = Study(draws=10**12)
    with pytest.raises(ValueError, match=r"^draws: needs about .* TiB of memory, over the limit of .*GiB"):
        run_study(huge, progress=False)
    with pytest.raises(ValueError, match=r"^draws: .*over the limit of 4 GiB"):
        run_study(huge, progress=False, memory_limit="4GiB")
    with pytest.raises(ValueError, match=r"^draws: the study's chunk files need about .* TiB on disk"):
        run_study(huge.replace(draws=10**11), tmp_path / "h", progress=False, chunk_size=10**6)
    with pytest.raises(ValueError, match=r"^draws: needs about .* of memory"):  # 2.4e8 chunks to list
        run_study(huge, tmp_path / "h", progress=False)
    with pytest.raises(ValueError, match="^draws: needs about"):
        rpms.study.paper.run_paper_study(rpms.PaperStudy(draws=10**12), progress=False)
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - peak
    assert grown_kib < 100 * 1024, f"peak RSS grew {grown_kib / 1024:.0f} MiB before refusing"
    assert not (tmp_path / "h").exists()


def test_the_limit_is_settable_and_the_disk_is_checked(tmp_path, monkeypatch, capsys):
    import shutil

    with pytest.raises(ValueError, match="^draws: .*over the limit of 1 MiB"):
        run_study(SMALL.replace(draws=10_000), progress=False, memory_limit="1MiB")
    est = rpms.study.check_size(SMALL, "1GB", out=tmp_path / "s")
    assert est.disk == SMALL.n_runs * study_engine._row_bytes(SMALL) and est.memory < 1e9
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10**9, 10**9 - 1000, 1000))
    with pytest.raises(ValueError, match="^draws: the study's chunk files need about .* on disk, only 1000 B"):
        run_study(SMALL, tmp_path / "s", progress=False)
    monkeypatch.undo()
    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 100000\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")
    # rpms study holds one chunk in flight, not the table: a limit below that is refused.
    assert main(["study", str(f), "--out", str(tmp_path / "o"), "--memory-limit", "1MB", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rpms: error: draws: needs about") and "1 MB" not in err[0]
    assert main(["study", str(f), "--out", str(tmp_path / "o"), "--memory-limit", "lots"]) == 2
    assert capsys.readouterr().err.startswith("rpms: error: memory_limit: expected a size")


# ----------------------------------------------- physics leaves the model
def test_lift_off_and_saturation_shares_reach_the_summary_and_the_report(tmp_path, capsys):
    truck = rpms.QuarterCar.paper_front()
    sensors = Sensors(accelerometer=Accelerometer(full_scale=1.05 * G))
    study = Study(draws=6, speeds_kmh=(40.0, 100.0), length=10.0, algorithm=TEN_M, roads=(RoadSpec("C", "C"), RoadSpec("E", "E")),
                  vehicles=(("q", truck),), sensors=sensors)
    res = run_study(study, progress=False)
    for case in study.cases().itertuples():
        road = RoadSpec(case.road, case.road).build(study.length + 0.05)
        sim = rpms.simulate(truck, road, case.speed_kmh, distance=study.length)
        lifts = bool(np.any(sim.tyre_forces <= 0.0))
        assert (res.runs[res.runs.case == case.case].lift_off == lifts).all()
    assert res.runs.lift_off.any() and not res.runs.lift_off.all()  # class E at 100 km/h lifts the wheel
    s = res.summary().set_index(["road", "speed_kmh"])
    assert s.loc[("E", 100.0), "share_lift_off"] == 1.0 and s.loc[("C", 40.0), "share_lift_off"] == 0.0
    for (road, speed), row in s.iterrows():
        g = res.runs[(res.runs.road == road) & (res.runs.speed_kmh == speed)]
        assert row.share_acc_saturated == np.mean(g.acc_saturated > 0)
        assert row.share_laser_out_of_range == np.mean(g.laser_out_of_range > 0)
    assert s.share_acc_saturated.max() > 0

    # The folder keeps the flag per case, and the command line warns.
    f = tmp_path / "s.toml"
    params = "\n".join(f"{k} = {float(v)!r}" for k, v in truck.parameters().items())
    f.write_text("[study]\ndraws = 6\nspeeds_kmh = [40, 100]\nlength_m = 10.0\n[algorithm]\ncutoff_wavelength_m = 10.0\n"
                 "[[roads]]\nname = 'C'\nclass = 'C'\n[[roads]]\nname = 'E'\nclass = 'E'\n"
                 f"[vehicles.q]\nmodel = 'quarter'\n{params}\n"
                 f"[accelerometer]\nfull_scale_m_s2 = {1.05 * G!r}\nscale_error = 0.0\nbias_m_s2 = 0.0\n"
                 "noise_sd_m_s2 = 0.0\n[laser]\nscale_error = 0.0\n")
    assert rpms.study.Study.from_toml(f).config_hash() == study.config_hash()
    out = tmp_path / "o"
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 0
    pd.testing.assert_series_equal(load_study(out).runs.lift_off, res.runs.lift_off)
    printed = capsys.readouterr()
    assert "share_lift_off" in printed.out and "rpms: WARNING: share_lift_off: in 25 % of runs" in printed.err
    assert "rpms: WARNING: share_acc_saturated" in printed.err
    report = (out / "report.md").read_text()
    assert "Where the physics leaves the model" in report and "**share_lift_off: in 25 % of runs" in report
    assert pd.read_csv(out / "summary.csv").share_lift_off.tolist() == res.summary().share_lift_off.tolist()


# ------------------------------------------------------------ sensitivity
def test_sensitivity_is_sampled_quiet_and_never_redone_for_a_complete_study(tmp_path, monkeypatch, capfd):
    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 600\nspeeds_kmh = [20, 80]\nlength_m = 10.0\n[algorithm]\ncutoff_wavelength_m = 10.0\n")
    out = tmp_path / "o"
    assert main(["study", str(f), "--out", str(out), "--no-progress", "--no-sensitivity"]) == 0
    assert not (out / "sensitivity.csv").exists()
    capfd.readouterr()
    assert main(["study", str(f), "--out", str(out), "--no-progress", "--sensitivity-samples", "100"]) == 0
    printed = capfd.readouterr()
    assert "Notice" not in printed.out + printed.err  # SALib's notes on 100-run samples are silenced
    table = pd.read_csv(out / "sensitivity.csv")
    assert set(table.term) == {"acc_scale_error", "acc_bias", "laser_scale_error"}
    runs = load_study(out).runs
    pd.testing.assert_frame_equal(table, rpms.study.sensitivity(runs, max_samples=100), check_exact=False, rtol=1e-12)
    assert (out / "sensitivity.png").exists() and "## Sensitivity (S1" in (out / "report.md").read_text()

    def must_not_run(*args, **kwargs):
        raise AssertionError("sensitivity computed again for a complete study")

    monkeypatch.setattr(rpms.study, "sensitivity", must_not_run)
    assert main(["study", str(f), "--out", str(out), "--no-progress", "--sensitivity-samples", "100"]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(out / "sensitivity.csv"), table)
    # Another sample size is another answer: computed (here: refused by the stub).
    with pytest.raises(AssertionError, match="computed again"):
        main(["study", str(f), "--out", str(out), "--no-progress", "--sensitivity-samples", "60"])


def test_sensitivity_runs_blas_on_one_thread_and_puts_the_global_state_back(monkeypatch):
    import warnings

    from SALib.analyze import delta

    from rpms.study.answers import _openblas_thread_controls

    controls = _openblas_thread_controls()
    assert controls  # numpy's and scipy's OpenBLAS on this platform
    real, seen = delta.analyze, []

    def recording(*args, **kwargs):
        seen.append([get() for get, _ in controls])
        return real(*args, **kwargs)

    monkeypatch.setattr(delta, "analyze", recording)
    runs = run_study(SMALL.replace(draws=100), progress=False).runs
    formatter, filters = warnings.formatwarning, list(warnings.filters)
    threads = [get() for get, _ in controls]
    rpms.study.sensitivity(runs)
    assert seen == [[1] * len(controls)] * 2  # one call per case, BLAS on one thread
    assert [get() for get, _ in controls] == threads
    assert warnings.formatwarning is formatter and warnings.filters == filters


# ------------------------------------------------------------------ Ctrl-C
def test_ctrl_c_at_start_up_leaves_no_folder_and_says_one_line(tmp_path, monkeypatch, capsys):
    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 6\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")

    def ctrl_c(study):
        raise KeyboardInterrupt

    monkeypatch.setattr(study_engine, "prepare", ctrl_c)
    assert main(["study", str(f), "--out", str(tmp_path / "o"), "--no-progress"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["rpms: interrupted"]
    assert not (tmp_path / "o").exists()


def test_ctrl_c_while_writing_the_answers_keeps_the_runs(tmp_path, monkeypatch, capsys):
    from rpms import plotting

    f = tmp_path / "s.toml"
    f.write_text("[study]\ndraws = 6\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n")
    out = tmp_path / "o"

    def ctrl_c(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plotting, "plot_study_bands", ctrl_c)
    assert main(["study", str(f), "--out", str(out), "--no-progress"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"rpms: interrupted while writing the answers; all 6 runs are saved in {out}")
    assert load_study(out).complete


def test_ctrl_c_in_any_command_is_one_line_and_exit_130(monkeypatch, capsys):
    from rpms import cli

    def ctrl_c(vehicle):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_modes_table", ctrl_c)
    assert main(["modes"]) == 130
    assert capsys.readouterr().err == "rpms: interrupted\n"


def test_study_command_errors_are_one_line_naming_the_parameter(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\n")
    cases = [
        (["study", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")], "study: cannot read"),
        (["study", str(bad), "--out", str(tmp_path / "o")], "study: "),
        (["study", "examples/study_paper.toml", "--out", str(tmp_path / "o"), "--chunk-size", "0"], "chunk_size: "),
        (["study", "examples/study_paper.toml", "--out", str(tmp_path / "o"), "--threads", "-1"], "threads: "),
        (["study", "examples/study_paper.toml", "--out", str(tmp_path / "o"), "--sensitivity-samples", "10"],
         "sensitivity_samples: "),
    ]
    for argv, start in cases:
        assert main(argv + ["--no-progress"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"rpms: error: {start}"), err
        assert "not valid TOML" in err[0] or argv[1] != str(bad)
    assert not (tmp_path / "o").exists()


def test_sensitivity_is_reproducible_for_seed_0_and_leaves_numpy_global_state_alone():
    runs = run_study(SMALL.replace(draws=200), progress=False).runs
    np.random.seed(1)
    first = rpms.study.sensitivity(runs, max_samples=100)
    after = np.random.get_state()[1].copy()
    np.random.seed(2)
    again = rpms.study.sensitivity(runs, max_samples=100)
    pd.testing.assert_frame_equal(first, again)
    np.random.seed(1)
    assert np.array_equal(np.random.get_state()[1], after)  # the caller's stream was not consumed


def test_ctrl_c_during_the_swap_of_a_new_study_puts_the_old_one_back(tmp_path, monkeypatch):
    import rpms.io.files

    out = tmp_path / "s"
    old = run_study(SMALL, out, chunk_size=5, progress=False)
    before = _snapshot(out)
    other = SMALL.replace(seed=1)
    real, folder_moves = rpms.io.files.os.replace, []

    def ctrl_c_between_the_renames(src, dst):
        if Path(src).is_dir():
            folder_moves.append((src, dst))
            if len(folder_moves) == 2:  # the old study moved aside, the new one not yet in
                raise KeyboardInterrupt
        real(src, dst)

    run_study(other, out, chunk_size=5, progress=False, new=True, max_chunks=4)  # all but the last chunk
    monkeypatch.setattr(rpms.io.files.os, "replace", ctrl_c_between_the_renames)
    with pytest.raises(KeyboardInterrupt):
        run_study(other, out, chunk_size=5, progress=False, new=True)  # the last chunk, then the swap
    monkeypatch.undo()
    assert len(folder_moves) == 3 and folder_moves[2][1] == out  # the third puts the old study back
    assert _snapshot(out) == before
    pd.testing.assert_frame_equal(load_study(out).runs, old.runs)
    assert (staging_folder(out) / "manifest.json").exists()
    done = run_study(other, out, chunk_size=5, progress=False, new=True)
    assert done.complete and not staging_folder(out).exists()
    pd.testing.assert_frame_equal(load_study(out).runs, run_study(other, progress=False).runs)


def test_a_chunk_damaged_after_the_run_is_never_a_silently_short_table(tmp_path):
    out = tmp_path / "s"
    res = run_study(SMALL, out, chunk_size=5, progress=False)  # the table is read on first use
    victim = out / "runs" / "chunk-000001.parquet"
    victim.write_bytes(victim.read_bytes()[:100])
    with pytest.raises(ValueError, match="^out: .* holds 19 readable runs of the 24 recorded"):
        res.runs
    again = run_study(SMALL, out, chunk_size=5, progress=False)
    assert again.complete
    pd.testing.assert_frame_equal(again.runs, run_study(SMALL, progress=False).runs)


def test_sobol_confidence_intervals_are_reproducible_for_seed_0():
    from rpms.sensors.models import LaserSensor, Uniform

    sensors = Sensors(laser=LaserSensor(scale_error=Uniform(-0.03, 0.03)))
    res = run_study(Study(draws=32, speeds_kmh=(60.0,), sensors=sensors, length=10.0, algorithm=TEN_M, plan="sobol"), progress=False)
    np.random.seed(1)
    first = rpms.study.sobol_indices(res)
    np.random.seed(2)
    pd.testing.assert_frame_equal(first, rpms.study.sobol_indices(res))


def test_a_stop_just_after_a_chunk_is_recorded_counts_that_chunk(tmp_path, monkeypatch):
    out = tmp_path / "s"
    real, writes = Journal.append, []

    def ctrl_c_once_written(self, entry):
        real(self, entry)
        writes.append(1)
        if len(writes) == 2:  # chunk 0, chunk 1: stop right after chunk 1's entry
            raise KeyboardInterrupt

    monkeypatch.setattr(Journal, "append", ctrl_c_once_written)
    stopped = run_study(SMALL, out, chunk_size=5, progress=False)
    monkeypatch.undo()
    assert not stopped.complete and stopped.done == 10 == len(load_study(out).runs)
    # A recorded chunk whose file is damaged is not counted, and the resume computes it again.
    (out / "runs" / "chunk-000001.parquet").write_bytes(b"junk")
    monkeypatch.setattr(study_engine._Store, "publish", lambda self, k, table: (_ for _ in ()).throw(KeyboardInterrupt))
    again = run_study(SMALL, out, chunk_size=5, progress=False)
    monkeypatch.undo()
    assert again.done == 5 and load_study(out).done == 5
