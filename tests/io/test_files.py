"""The one output-folder rule (rpms.io.files.Outputs) and the one writer
per folder (rpms.io.lock): refusals that write nothing, a folder replaced
whole or not at all, a live writer refused by name, a dead one's lock
taken over loudly, and nothing left beside the folder."""

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest

from rpms.io import lock
from rpms.io.files import Outputs, staged_folder, sweep_beside
from rpms.io.lock import StaleLockWarning, holding, lock_path

TOOL = Outputs("rpms tool", ("result.csv", "plot-*.png"))


def entries(folder: Path) -> dict[str, bytes | None]:
    """Every entry below ``folder`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))}


# ------------------------------------------------------------ the check
def test_a_new_folder_or_one_of_the_commands_own_files_passes(tmp_path):
    assert TOOL.check(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # the check writes nothing
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.csv").write_text("a\n")
    (out / "plot-1.png").write_bytes(b"png")
    assert TOOL.check(out) == out
    assert TOOL.owns("plot-speed.png") and not TOOL.owns("plot.png") and not TOOL.owns("Result.csv")


def test_a_file_or_a_path_under_a_file_is_refused_naming_it(tmp_path):
    f = tmp_path / "data.csv"
    f.write_text("precious")
    with pytest.raises(ValueError, match=rf"^out: {f} is a file, not a folder; give a new folder or one holding only "
                                         r"rpms tool's outputs"):
        TOOL.check(f)
    with pytest.raises(ValueError, match=rf"^out: {f} is a file, so {f / 'sub'} cannot be a folder"):
        TOOL.check(f / "sub")
    assert f.read_text() == "precious"


def test_foreign_files_are_refused_naming_the_folder_and_a_few_of_them(tmp_path):
    out = tmp_path / "out"
    (out / "notes").mkdir(parents=True)
    for name in ("a.txt", "b.txt", "c.txt", "d.txt", "e.txt", "result.csv"):
        (out / name).write_text(name)
    with pytest.raises(ValueError) as info:
        TOOL.check(out)
    message = str(info.value)
    assert message.startswith(f"out: {out} holds files rpms tool does not write (a.txt, b.txt, c.txt, d.txt, e.txt, "
                              "... (6 in all)); the folder is replaced whole, so choose a new or empty folder")
    (out / "a.txt").unlink()
    for name in ("b.txt", "c.txt", "d.txt", "e.txt"):
        (out / name).unlink()
    with pytest.raises(ValueError, match=r"does not write \(notes/\)"):  # a sub-folder, marked as one
        TOOL.check(out)
    assert TOOL.check(out, foreign=False) == out  # a folder written in place may hold others


def test_the_root_cannot_be_an_output_folder():
    with pytest.raises(ValueError, match="^out: / cannot be an output folder"):
        TOOL.check("/")


# ------------------------------------------------------------ staged, swapped whole
def test_staged_outputs_replace_the_folder_whole_and_leave_nothing_beside(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "plot-old.png").write_bytes(b"earlier run")
    with TOOL.staged(out) as stage:
        assert stage.parent == tmp_path and stage != out
        assert lock.is_held(out) and lock_path(out).exists()
        (stage / "result.csv").write_text("new\n")
    assert entries(out) == {"result.csv": b"new\n"}  # the earlier plot went with the old folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no lock, no staging, no old folder
    assert not lock.is_held(out)


@pytest.mark.parametrize("stop", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_failing_or_interrupted_write_leaves_the_folder_byte_identical(tmp_path, stop):
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.csv").write_text("earlier\n")
    before = entries(tmp_path)
    with pytest.raises(type(stop)):
        with TOOL.staged(out) as stage:
            (stage / "result.csv").write_text("half")
            raise stop
    assert entries(tmp_path) == before


def test_a_refused_folder_is_left_byte_identical_and_nothing_is_made(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    before = entries(tmp_path)
    with pytest.raises(ValueError, match="mine.txt"):
        with TOOL.staged(out):
            pytest.fail("a refused folder was written")
    assert entries(tmp_path) == before


def test_the_lock_makes_the_parent_folders_and_takes_them_away_when_nothing_is_written(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with pytest.raises(RuntimeError):
        with TOOL.claim(out):
            assert lock_path(out).exists()
            raise RuntimeError("the command failed")
    assert list(tmp_path.iterdir()) == []
    with TOOL.staged(out) as stage:
        (stage / "result.csv").write_text("x")
    assert entries(tmp_path) == {"a": None, "a/b": None, "a/b/out": None, "a/b/out/result.csv": b"x"}


def test_claims_of_one_folder_nest_in_one_process(tmp_path):
    out = tmp_path / "out"
    with TOOL.claim(out):
        with TOOL.claim(out), TOOL.staged(out) as stage:  # re-entrant: no lock of its own, no sweep
            (stage / "result.csv").write_text("x")
        assert lock.is_held(out) and (out / "result.csv").exists()
    assert not lock.is_held(out) and not lock_path(out).exists()


def test_through_a_symbolic_link_the_folder_is_replaced_and_the_link_kept(tmp_path):
    real = tmp_path / "disk" / "results"
    real.mkdir(parents=True)
    (real / "result.csv").write_text("earlier")
    link = tmp_path / "out"
    link.symlink_to(real)
    assert lock_path(link) == lock_path(real)  # one folder, one lock
    with TOOL.staged(link) as stage:
        (stage / "result.csv").write_text("new")
    assert link.is_symlink() and (real / "result.csv").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["disk", "out"]
    assert sorted(p.name for p in real.parent.iterdir()) == ["results"]


def test_another_thread_of_the_process_is_a_second_writer(tmp_path):
    import threading

    out, seen = tmp_path / "out", []

    def second():
        try:
            with holding(out, "rpms tool"):
                seen.append("held")
        except ValueError as exc:
            seen.append(str(exc))

    with holding(out, "rpms study"):
        t = threading.Thread(target=second)
        t.start()
        t.join()
    assert len(seen) == 1 and seen[0].startswith(f"out: {out} is being written by rpms study in another thread "
                                                 f"(pid {os.getpid()} on ")


def test_staged_folder_puts_the_earlier_folder_back_when_the_swap_is_interrupted(tmp_path, monkeypatch):
    import rpms.io.files as files

    out = tmp_path / "out"
    out.mkdir()
    (out / "result.csv").write_text("earlier")
    real, moves = files.os.replace, []

    def ctrl_c_on_the_second_rename(src, dst):
        moves.append(dst)
        if len(moves) == 2:
            raise KeyboardInterrupt
        real(src, dst)

    monkeypatch.setattr(files.os, "replace", ctrl_c_on_the_second_rename)
    with pytest.raises(KeyboardInterrupt), staged_folder(out) as stage:
        (stage / "result.csv").write_text("new")
    monkeypatch.undo()
    assert entries(tmp_path) == {"out": None, "out/result.csv": b"earlier"}


# ------------------------------------------------------------ what a dead writer left
def test_a_dead_writers_staging_folders_are_swept_and_its_moved_aside_folder_put_back(tmp_path):
    out = tmp_path / "out"
    (tmp_path / ".out.0123456789ab.staging").mkdir()
    (tmp_path / ".out.0123456789ab.staging" / "result.csv").write_text("half")
    aside = tmp_path / ".out.ba9876543210.old"
    aside.mkdir()
    (aside / "result.csv").write_text("the earlier results")
    (tmp_path / ".out.new-study").mkdir()  # a study's resumable replacement: never swept
    (tmp_path / ".outer.0123456789ab.staging").mkdir()  # another folder's
    sweep_beside(out)
    assert entries(tmp_path) == {".out.new-study": None, ".outer.0123456789ab.staging": None, "out": None,
                                 "out/result.csv": b"the earlier results"}
    (tmp_path / ".out.0123456789ab.old").mkdir()  # out exists: an old folder is only removed
    sweep_beside(out)
    assert not (tmp_path / ".out.0123456789ab.old").exists() and (out / "result.csv").exists()


def write_dead_lock(out: Path, command: str = "rpms study") -> int:
    """A lock file naming a process that has ended (flock free), as a
    writer killed by ``kill -9`` leaves it; returns its pid."""
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True)
    pid = int(proc.stdout)
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"command": command, "pid": pid, "host": socket.gethostname(),
                                "since": "2026-01-01 12:00:00 UTC"}))
    return pid


def test_a_dead_writers_lock_is_taken_over_loudly_and_its_leftovers_swept(tmp_path):
    out = tmp_path / "out"
    pid = write_dead_lock(out)
    (tmp_path / ".out.0123456789ab.staging").mkdir()
    with pytest.warns(StaleLockWarning) as caught:
        with TOOL.staged(out) as stage:
            info = json.loads(lock_path(out).read_text())
            assert info["pid"] == os.getpid() and info["command"] == "rpms tool" and info["host"]
            (stage / "result.csv").write_text("x")
    message = str(caught[0].message)
    assert message.startswith(f"out: {out} was being written by rpms study (pid {pid} on {socket.gethostname()}, "
                              "since 2026-01-01 12:00:00 UTC), which stopped without finishing; taking over its lock")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_empty_or_unreadable_lock_file_is_taken_over(tmp_path):
    out = tmp_path / "out"
    lock_path(out).write_bytes(b"")  # a writer killed between creating and filling it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with holding(out, "rpms tool"):
            pass
    lock_path(out).write_bytes(b"\xff\x00 not json")
    with pytest.warns(StaleLockWarning, match="was being written by an rpms command"), holding(out, "rpms tool"):
        pass
    assert not lock_path(out).exists()


HOLDER = textwrap.dedent("""
    import sys
    from rpms.io.lock import holding
    with holding(sys.argv[1], "rpms study"):
        print("held", flush=True)
        sys.stdin.readline()
""")


def start_holder(out: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_live_writer_in_another_process_is_refused_by_name_until_it_ends(tmp_path):
    out = tmp_path / "out"
    proc = start_holder(out)
    try:
        with pytest.raises(ValueError) as info:
            with TOOL.staged(out):
                pytest.fail("two writers")
        assert str(info.value).startswith(f"out: {out} is being written by rpms study (pid {proc.pid} on "
                                          f"{socket.gethostname()}, since ")
        assert "wait for it to finish or choose another folder" in str(info.value)
        assert not out.exists()
    finally:
        proc.communicate("\n", timeout=30)
    assert proc.returncode == 0 and not lock_path(out).exists()  # released cleanly: removed
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean release is no stale lock
        with TOOL.staged(out) as stage:
            (stage / "result.csv").write_text("x")


def test_the_lock_of_a_killed_writer_is_taken_over(tmp_path):
    out = tmp_path / "out"
    proc = start_holder(out)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert lock_path(out).exists()  # a killed writer cannot remove it
    with pytest.warns(StaleLockWarning, match=rf"rpms study \(pid {proc.pid} on .*stopped without finishing"):
        with holding(out, "rpms tool"):
            pass
    assert not lock_path(out).exists()


def test_a_lock_released_between_open_and_flock_is_opened_again(tmp_path, monkeypatch):
    out = tmp_path / "out"
    real, calls = lock.fcntl.flock, []

    def released_meanwhile(fd, op):
        calls.append(op)
        if len(calls) == 1:  # the holder removes the file we opened: we lock a file no one else sees
            os.unlink(lock_path(out))
        return real(fd, op)

    monkeypatch.setattr(lock.fcntl, "flock", released_meanwhile)
    with holding(out, "rpms tool"):
        assert len(calls) == 2 and json.loads(lock_path(out).read_text())["pid"] == os.getpid()


def test_without_flock_an_existing_lock_is_refused_with_the_hint_to_delete_it(tmp_path, monkeypatch):
    monkeypatch.setattr(lock, "fcntl", None)
    out = tmp_path / "out"
    with holding(out, "rpms tool"):
        assert json.loads(lock_path(out).read_text())["command"] == "rpms tool"
    assert not lock_path(out).exists()
    pid = write_dead_lock(out)
    with pytest.raises(ValueError, match=rf"^out: .*rpms study \(pid {pid} .*if that process is no longer running, "
                                         rf"delete {lock_path(out)}"):
        with holding(out, "rpms tool"):
            pass


def test_a_folder_that_cannot_hold_a_lock_is_named(tmp_path, monkeypatch):
    def read_only(path, flags, mode=0o777):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(lock.os, "open", read_only)  # as in a folder the user may not write
    out = tmp_path / "made" / "out"
    with pytest.raises(ValueError, match=rf"^out: cannot lock {out} \({lock_path(out)}\): Permission denied"):
        with TOOL.claim(out):
            pass
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []  # the parent it made for the lock went again


def test_writers_started_together_never_both_hold(tmp_path):
    out = tmp_path / "out"
    # Each starts at the same instant; the one that holds keeps the lock
    # until the others have been refused, so exactly one holds.
    code = textwrap.dedent("""
        import os, sys, time
        from pathlib import Path
        from rpms.io.lock import holding
        out, start, n = Path(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
        time.sleep(max(0.0, start - time.time()))
        try:
            with holding(out, "rpms study"):
                deadline = time.time() + 60
                while len(list(out.parent.glob("refused-*"))) < n - 1 and time.time() < deadline:
                    time.sleep(0.01)
                print("held", flush=True)
        except ValueError as exc:
            (out.parent / f"refused-{os.getpid()}").write_text(str(exc))
            print("refused", flush=True)
    """)
    n, start = 4, time.time() + 2.0
    procs = [subprocess.Popen([sys.executable, "-c", code, str(out), str(start), str(n)], stdout=subprocess.PIPE,
                              text=True) for _ in range(n)]
    said = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert sorted(said) == ["held"] + ["refused"] * (n - 1)
    for refusal in tmp_path.glob("refused-*"):  # named, or met in the instant before the holder wrote its name
        assert any(who in refusal.read_text() for who in ("is being written by rpms study (pid ",
                                                          "is being written by another rpms process (starting)"))
    assert not lock_path(out).exists()
