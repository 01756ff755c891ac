"""One writer per study folder, across processes: a second study started
on a folder being written is refused naming the first, which completes
with all its runs; a study killed mid-run leaves a lock that the resume
takes over with a warning, keeping the finished chunks."""

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from rpms.cli import main
from rpms.io.lock import StaleLockWarning, lock_path
from rpms.study import Study, load_study, run_study
from rpms.study.storage import recorded

#: 12 runs on an 8 m record, in chunks of 2: six chunks.
STUDY = ("[study]\ndraws = 12\nspeeds_kmh = [40]\nlength_m = {length}\n[algorithm]\ncutoff_wavelength_m = 8.0\n")

#: A writer that stops before publishing its chunk number ``argv[2]`` (0:
#: the first) until the file ``argv[1]`` exists, then runs ``rpms`` with the
#: rest of its arguments: the test decides when it may finish (or kills it).
GATED = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import rpms.study.storage as storage

    gate, at = Path(sys.argv[1]), int(sys.argv[2])
    real, calls = storage._Store.publish, []

    def gated(self, k, table):
        if len(calls) == at:
            deadline = time.time() + 120
            while not gate.exists() and time.time() < deadline:
                time.sleep(0.01)
        calls.append(k)
        real(self, k, table)

    storage._Store.publish = gated
    from rpms.cli import main
    sys.exit(main(sys.argv[3:]))
""")


def study_file(tmp: Path, name: str, length: float = 8.0) -> Path:
    path = tmp / name
    path.write_text(STUDY.format(length=length))
    return path


def start_gated(tmp: Path, study: Path, out: Path, at: int) -> tuple[subprocess.Popen, Path]:
    gate = tmp / f"gate-{study.stem}"
    proc = subprocess.Popen([sys.executable, "-c", GATED, str(gate), str(at), "study", str(study), "--out", str(out),
                             "--chunk-size", "2", "--threads", "1", "--no-progress", "--no-sensitivity"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, gate


def wait_for(condition, proc: subprocess.Popen, what: str, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"the writer ended before {what}: {proc.communicate()}")
        if time.time() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.02)


def holds_lock(out: Path, pid: int):
    def held() -> bool:
        try:
            return json.loads(lock_path(out).read_text())["pid"] == pid
        except (OSError, ValueError, KeyError):
            return False
    return held


def chunks_recorded(out: Path, n: int):
    def done() -> bool:
        return len(recorded(out)) >= n
    return done


def test_a_second_study_on_a_folder_being_written_is_refused_and_the_first_completes(tmp_path):
    out = tmp_path / "out"  # a new folder, as both studies were started on
    first, gate = start_gated(tmp_path, study_file(tmp_path, "first.toml"), out, at=0)
    try:
        wait_for(holds_lock(out, first.pid), first, "the first study took the lock")
        second = study_file(tmp_path, "second.toml", length=9.0)  # a different study
        for study in (second, tmp_path / "first.toml"):  # ... and the first's own resume
            proc = subprocess.run([sys.executable, "-m", "rpms.cli", "study", str(study), "--out", str(out),
                                   "--no-progress"], capture_output=True, text=True, timeout=120)
            assert proc.returncode == 2, proc.stderr
            assert proc.stderr.startswith(f"rpms: error: out: {out} is being written by rpms study (pid {first.pid} on "
                                          f"{socket.gethostname()}, since "), proc.stderr
            assert "Traceback" not in proc.stderr
    finally:
        gate.touch()
        stdout, stderr = first.communicate(timeout=120)
    assert first.returncode == 0, stderr
    assert "12 of 12 runs" in stdout
    done = load_study(out)
    assert done.complete and len(done.runs) == 12
    assert done.study == Study.from_toml(tmp_path / "first.toml")
    assert not lock_path(out).exists()


def test_two_writers_through_the_api_in_two_processes(tmp_path):
    out = tmp_path / "out"
    first, gate = start_gated(tmp_path, study_file(tmp_path, "first.toml"), out, at=1)
    try:
        wait_for(chunks_recorded(out, 1), first, "the first study's first chunk")
        other = Study.from_toml(study_file(tmp_path, "second.toml", length=9.0))
        before = sorted(p.name for p in out.iterdir())
        with pytest.raises(ValueError, match=rf"^out: {out} is being written by rpms study \(pid {first.pid} "):
            run_study(other, out, progress=False, new=True)
        assert sorted(p.name for p in out.iterdir()) == before
    finally:
        gate.touch()
        first.communicate(timeout=120)
    assert first.returncode == 0
    with pytest.raises(ValueError, match="^out: .*holds a different study"):  # and now: the folder's own rule
        run_study(other, out, progress=False)


def test_a_killed_studys_lock_is_taken_over_with_a_warning_and_the_study_resumes(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    study = study_file(tmp_path, "s.toml")
    killed, _ = start_gated(tmp_path, study, out, at=2)  # stops for good after two chunks
    wait_for(chunks_recorded(out, 2), killed, "two chunks")
    os.kill(killed.pid, signal.SIGKILL)
    killed.communicate(timeout=120)
    assert json.loads(lock_path(out).read_text())["pid"] == killed.pid  # left behind by the kill

    import rpms.study.engine as engine

    real, computed = engine.RowLayout.table, []

    def counting(self, out_):
        computed.append(len(out_["run"]))
        return real(self, out_)

    monkeypatch.setattr(engine.RowLayout, "table", counting)
    assert main(["study", str(study), "--out", str(out), "--chunk-size", "2", "--no-progress",
                 "--no-sensitivity"]) == 0
    err = capsys.readouterr().err
    assert (f"rpms: WARNING: out: {out} was being written by rpms study (pid {killed.pid} on {socket.gethostname()}, "
            "since ") in err and "stopped without finishing; taking over its lock" in err
    assert sum(computed) == 8  # the two finished chunks were kept
    monkeypatch.undo()
    pd.testing.assert_frame_equal(load_study(out).runs, run_study(Study.from_toml(study), progress=False).runs)
    assert not lock_path(out).exists()


def test_a_lock_file_naming_a_dead_process_is_taken_over_by_run_study(tmp_path):
    out = tmp_path / "out"
    pid = int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                             check=True).stdout)
    lock_path(out).write_text(json.dumps({"command": "rpms study", "pid": pid, "host": socket.gethostname(),
                                          "since": "2026-01-01 12:00:00 UTC"}))
    with pytest.warns(StaleLockWarning, match=rf"rpms study \(pid {pid} on "):
        res = run_study(Study.from_toml(study_file(tmp_path, "s.toml")), out, progress=False)
    assert res.complete and not lock_path(out).exists()


def test_a_study_whose_first_chunk_fails_leaves_no_folder(tmp_path, monkeypatch):
    import rpms.study.engine as engine

    real = engine.RowLayout.table

    def fails(self, out_):
        if len(out_["run"]):  # the runs of a chunk, not the empty table that sizes a row
            raise ValueError("laser_gain: must be positive")  # as a device's check refuses in the first chunk
        return real(self, out_)

    monkeypatch.setattr(engine.RowLayout, "table", fails)
    study = Study.from_toml(study_file(tmp_path, "s.toml"))
    with pytest.raises(ValueError, match="^laser_gain"):
        run_study(study, tmp_path / "a" / "out", progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
    # In an existing (empty) folder, and as the replacement of another study: nothing of the failed one stays.
    monkeypatch.undo()
    out = tmp_path / "b"
    run_study(study, out, progress=False)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    monkeypatch.setattr(engine.RowLayout, "table", fails)
    with pytest.raises(ValueError, match="^laser_gain"):
        run_study(study.replace(seed=1), out, progress=False, new=True)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b", "s.toml"]
    (tmp_path / "c").mkdir()
    with pytest.raises(ValueError, match="^laser_gain"):
        run_study(study, tmp_path / "c", progress=False)
    assert list((tmp_path / "c").iterdir()) == []


def test_rpms_study_may_start_in_a_folder_holding_only_a_studys_own_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.csv").write_text("an earlier study's, its manifest lost\n")
    (out / "chunk-000000.parquet").write_bytes(b"stale")
    res = run_study(Study.from_toml(study_file(tmp_path, "s.toml")), out, progress=False)
    assert res.complete and len(res.runs) == 12


def test_a_study_whose_calibration_the_core_refuses_leaves_no_folder(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(STUDY.format(length=8.0) + "[calibration.laser]\ntolerance_m = 1.0\n")  # an implausible block tolerance
    out = tmp_path / "deep" / "out"
    assert main(["study", str(f), "--out", str(out), "--no-progress", "--threads", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rpms: error: ") and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
