"""Output folders: every command that writes a folder (study, paper,
certify, measure, simulate) refuses an ``--out`` that is a file, lies under
one, or holds files it does not write, leaving them byte-identical; a
folder being written by a live writer is refused naming it; a dead
writer's lock is taken over with a named warning."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from rpms.io.lock import StaleLockWarning, lock_path
from rpms.measuring.logs import process_log
from rpms.protocols.certification import CertificationResult, certify
from rpms.study.paper import write_outputs
from rpms.study import Study, run_study
from tests.refusals.harness import Case, CliCase, ids, run_cli_case, table_tests

EXAMPLE_LOG = Path(__file__).resolve().parents[2] / "examples" / "logs" / "example_run.csv"

#: A certification of two devices, two repeat runs, one speed: about 0.5 s.
CERTIFY = ("[certification]\nspeeds_kmh = [60.0]\ndevices = 2\nrepeat_runs = 2\n\n"
           "[laser]\nscale_error = {uniform = [-0.03, 0.03]}\n")
#: A study of four runs on an 8 m record.
STUDY = "[study]\ndraws = 4\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n"


def certify_argv(out: str):
    def argv(tmp: Path) -> list[str]:
        (tmp / "c.toml").write_text(CERTIFY)
        return ["certify", str(tmp / "c.toml"), "--out", str(tmp / out), "--threads", "1"]
    return argv


def study_argv(out: str, *extra: str):
    def argv(tmp: Path) -> list[str]:
        (tmp / "s.toml").write_text(STUDY)
        return ["study", str(tmp / "s.toml"), "--out", str(tmp / out), "--threads", "1", "--no-sensitivity", *extra]
    return argv


def paper_argv(out: str):
    return lambda tmp: ["paper", "--draws", "2", "--speeds", "60", "--threads", "1", "--out", str(tmp / out)]


def measure_argv(out: str):
    return lambda tmp: ["measure", str(EXAMPLE_LOG), "--out", str(tmp / out)]


def simulate_argv(out: str):
    return lambda tmp: ["simulate", "--length", "2", "--out", str(tmp / out)]


COMMANDS = {"certify": certify_argv, "study": study_argv, "paper": paper_argv, "measure": measure_argv,
            "simulate": simulate_argv}


def a_file(tmp: Path) -> None:
    (tmp / "results.csv").write_text("the user's own results\n")


def a_folder_with_other_files(tmp: Path) -> None:
    (tmp / "out" / "raw").mkdir(parents=True)
    (tmp / "out" / "notes.txt").write_text("field notes\n")
    (tmp / "out" / "raw" / "run1.csv").write_text("1,2\n")


def with_manifest_and_notes(tmp: Path) -> None:
    """A study folder (its manifest) into which the user put notes."""
    (tmp / "out").mkdir()
    (tmp / "out" / "manifest.json").write_text("{}")
    (tmp / "out" / "notes.txt").write_text("field notes\n")


#: Fake holders' open lock files: the flock lives as long as the descriptor.
_HOLDERS: list[int] = []


def held_by(command: str, out: str):
    """A setup: ``out``'s lock held (flock taken) by a live writer named
    ``command``, pid 4242 on host bench: what a second writer meets."""
    def setup(tmp: Path) -> None:
        import fcntl

        fd = os.open(lock_path(tmp / out), os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, json.dumps({"command": command, "pid": 4242, "host": "bench",
                                 "since": "2026-01-01 12:00:00 UTC"}).encode())
        _HOLDERS.append(fd)
    return setup


def dead_writer(out: str):
    """A setup: ``out``'s lock file left by a writer that was killed (its
    pid has ended, its flock is gone)."""
    def setup(tmp: Path) -> None:
        pid = int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                                 text=True, check=True).stdout)
        lock_path(tmp / out).write_text(json.dumps({"command": "rpms study", "pid": pid, "host": socket.gethostname(),
                                                    "since": "2026-01-01 12:00:00 UTC"}))
        (tmp / f".{out}.0123456789ab.staging").mkdir()  # what it was writing
    return setup


@pytest.fixture(autouse=True)
def _release_fake_holders():
    yield
    while _HOLDERS:
        os.close(_HOLDERS.pop())


HOLDER = ["out: ", "is being written by rpms study (pid 4242 on bench, since 2026-01-01 12:00:00 UTC)",
          "wait for it to finish or choose another folder"]
TAKEN_OVER = ["rpms: WARNING: out: ", "was being written by rpms study (pid ", "stopped without finishing",
              "taking over its lock"]

CLI = [
    *(CliCase(f"{cmd}-out-is-a-file", argv("results.csv"), ["out: ", "results.csv is a file, not a folder",
                                                           f"rpms {cmd}'s outputs"],
              setup=a_file, untouched=["results.csv"]) for cmd, argv in COMMANDS.items()),
    *(CliCase(f"{cmd}-out-under-a-file", argv("results.csv/sub"), ["out: ", "results.csv is a file, so",
                                                                  "sub cannot be a folder"],
              setup=a_file, untouched=["results.csv"]) for cmd, argv in COMMANDS.items()),
    *(CliCase(f"{cmd}-out-holds-other-files", argv("out"),
              ["out: ", f"holds files rpms {cmd} does not write (notes.txt, raw/)", "choose a new or empty folder"],
              setup=a_folder_with_other_files, untouched=["out"]) for cmd, argv in COMMANDS.items()),
    CliCase("study-new-replaces-a-folder-with-other-files", study_argv("out", "--new"),
            ["out: ", "holds files rpms study does not write (notes.txt)", "(--new) replaces the folder whole"],
            setup=with_manifest_and_notes, untouched=["out"]),
    *(CliCase(f"{cmd}-out-being-written", argv("out"), HOLDER, setup=held_by("rpms study", "out"),
              untouched=["out"]) for cmd, argv in COMMANDS.items()),
    *(CliCase(f"{cmd}-lock-of-a-dead-writer", COMMANDS[cmd]("out"), TAKEN_OVER, code=0, setup=dead_writer("out"))
      for cmd in ("certify", "study", "simulate")),
]


def _run_study(tmp: Path, *, new: bool = False):
    (tmp / "s.toml").write_text(STUDY)
    return run_study(Study.from_toml(tmp / "s.toml"), tmp / "out", progress=False, threads=1, new=new)


def _process_log(tmp: Path):
    return process_log(EXAMPLE_LOG, tmp / "out")


def _certify(tmp: Path):
    (tmp / "c.toml").write_text(CERTIFY)
    return certify(tmp / "c.toml", out=tmp / "out", progress=False, threads=1)


def _write_paper(out: str):
    """``write_outputs`` of a (speed-less) paper result into ``out``: the
    folder is judged before any of the result is."""
    def call(tmp: Path):
        empty = pd.DataFrame()
        return write_outputs(SimpleNamespace(summary=empty, runs=empty, budget=empty, sweep=empty), tmp / out)
    return call


def _write_certification(out: str):
    """``CertificationResult.write`` of a complete result into ``out``."""
    def call(tmp: Path):
        result = CertificationResult.__new__(CertificationResult)
        result.complete = True
        return result.write(tmp / out)
    return call


CASES = [
    Case("write_outputs-out-is-a-file", _write_paper("results.csv"), ["out: ", "results.csv is a file, not a folder"],
         setup=a_file, untouched=["results.csv"]),
    Case("write_outputs-out-holds-other-files", _write_paper("out"),
         ["out: ", "holds files rpms paper does not write (notes.txt, raw/)"], setup=a_folder_with_other_files,
         untouched=["out"]),
    Case("write_outputs-being-written", _write_paper("out"), HOLDER, setup=held_by("rpms study", "out"),
         untouched=["out"]),
    Case("CertificationResult.write-out-is-a-file", _write_certification("results.csv"),
         ["out: ", "results.csv is a file, not a folder"], setup=a_file, untouched=["results.csv"]),
    Case("CertificationResult.write-out-holds-other-files", _write_certification("out"),
         ["out: ", "holds files rpms certify does not write (notes.txt, raw/)"], setup=a_folder_with_other_files,
         untouched=["out"]),
    Case("CertificationResult.write-being-written", _write_certification("out"),
         ["out: ", "is being written by rpms certify (pid 4242 on bench"], setup=held_by("rpms certify", "out"),
         untouched=["out"]),
    Case("run_study-out-holds-other-files", _run_study,
         ["out: ", "holds files rpms study does not write (notes.txt, raw/)", "a study writes into a folder of its own"],
         setup=a_folder_with_other_files, untouched=["out"]),
    Case("run_study-new-replaces-other-files", lambda tmp: _run_study(tmp, new=True),
         ["out: ", "holds files rpms study does not write (notes.txt)", "new=True (--new) replaces the folder whole"],
         setup=with_manifest_and_notes, untouched=["out"]),
    Case("run_study-being-written", _run_study, HOLDER, setup=held_by("rpms study", "out"), untouched=["out"]),
    Case("run_study-lock-of-a-dead-writer", _run_study, TAKEN_OVER[1:], error=None, warning=StaleLockWarning,
         setup=dead_writer("out")),
    Case("process_log-out-is-a-file", lambda tmp: process_log(EXAMPLE_LOG, tmp / "results.csv"),
         ["out: ", "results.csv is a file, not a folder"], setup=a_file, untouched=["results.csv"]),
    Case("process_log-out-holds-other-files", _process_log,
         ["out: ", "holds files rpms measure does not write (notes.txt, raw/)"], setup=a_folder_with_other_files,
         untouched=["out"]),
    Case("process_log-being-written", _process_log, HOLDER, setup=held_by("rpms study", "out"), untouched=["out"]),
    Case("certify-out-holds-other-files", _certify, ["out: ", "holds files rpms certify does not write (notes.txt"],
         setup=a_folder_with_other_files, untouched=["out"]),
]


test_api = table_tests(CASES, CLI)[0]


@pytest.mark.parametrize("case", CLI, ids=ids(CLI))
def test_cli(case, tmp_path, capsys, monkeypatch):
    run_cli_case(case, tmp_path, capsys, monkeypatch)
    if case.code == 0:  # taken over: the dead writer's leftovers and the lock are gone
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
