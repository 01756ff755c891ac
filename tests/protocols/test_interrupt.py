"""Ctrl-C stops the long core calls within a second or two, wherever the
work is: one device of many repeat runs, one calibration of 10^9 samples,
a study's chunk in flight. Each test runs the command in a subprocess,
sends SIGINT once the work is surely inside the Rust core, and bounds the
time to the exit generously (the machine may be busy): before the core
polled for a stop, each of these ran on for minutes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

import rpms

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a subprocess is POSIX")

#: Seconds from the signal to the exit: generous on a busy two-core machine.
BOUND_S = 2.0
#: Seconds to wait, once the work has started, so that it is inside the core.
SETTLE_S = 1.0
#: Seconds to wait for the work to start at all.
START_S = 60.0

PYTHON_DIR = str(Path(rpms.__file__).resolve().parents[1])


class Running:
    """A subprocess whose stdout and stderr are collected as they come."""

    def __init__(self, argv: list[str], cwd: Path):
        env = {**os.environ, "PYTHONPATH": PYTHON_DIR + os.pathsep + os.environ.get("PYTHONPATH", "")}
        self.proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.out, self.err = bytearray(), bytearray()
        self._readers = [threading.Thread(target=self._read, args=(s, b), daemon=True)
                         for s, b in ((self.proc.stdout, self.out), (self.proc.stderr, self.err))]
        for r in self._readers:
            r.start()

    @staticmethod
    def _read(stream, buffer: bytearray) -> None:
        for chunk in iter(lambda: stream.read1(4096), b""):
            buffer.extend(chunk)

    def wait_for(self, ready, what: str) -> None:
        deadline = time.monotonic() + START_S
        while not ready():
            if self.proc.poll() is not None:
                pytest.fail(f"ended (exit {self.proc.returncode}) before {what}:\n{self.text()}")
            if time.monotonic() > deadline:
                self.proc.kill()
                pytest.fail(f"no {what} within {START_S} s:\n{self.text()}")
            time.sleep(0.05)

    def interrupt(self) -> tuple[int, float]:
        """SIGINT, then the exit code and the seconds it took to exit."""
        start = time.monotonic()
        self.proc.send_signal(signal.SIGINT)
        try:
            code = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            pytest.fail(f"still running 60 s after SIGINT:\n{self.text()}")
        took = time.monotonic() - start
        for r in self._readers:
            r.join(timeout=5)
        return code, took

    def text(self) -> str:
        return self.out.decode(errors="replace") + self.err.decode(errors="replace")


def rpms_cli(*args) -> list[str]:
    return [sys.executable, "-m", "rpms.cli", *map(str, args)]


def certify_file(tmp: Path, extra: str = "", repeat_runs: int = 3) -> Path:
    path = tmp / "c.toml"
    path.write_text("[certification]\nsection_length_m = 40.0\nspeeds_kmh = [60.0]\ndevices = 1\n"
                    f"repeat_runs = {repeat_runs}\n[laser]\nscale_error = {{uniform = [-0.03, 0.03]}}\n{extra}")
    return path


def stopped_certify(tmp_path: Path, config: Path) -> None:
    out = tmp_path / "out"
    run = Running(rpms_cli("certify", config, "--out", out, "--threads", "2"), tmp_path)
    run.wait_for(lambda: b"rpms certify" in run.err, "progress bar")
    time.sleep(SETTLE_S)
    code, took = run.interrupt()
    assert code == 130, run.text()
    assert took < BOUND_S, f"took {took:.2f} s to stop:\n{run.text()}"
    assert "Traceback" not in run.text()
    assert "interrupted after 0 of 1 devices" in run.text()
    assert not out.exists()


def test_ctrl_c_stops_one_device_of_2000_repeat_runs(tmp_path):
    # One device is one unit of the parallel loop over devices: its runs
    # (and their two million pairs, minutes of work) are split further.
    stopped_certify(tmp_path, certify_file(tmp_path, repeat_runs=2000))


def test_ctrl_c_stops_a_certifications_flip_of_a_billion_samples(tmp_path):
    stopped_certify(tmp_path, certify_file(tmp_path, "[calibration.accelerometer]\nsamples = 1000000000\n"))


@pytest.mark.parametrize("call", [
    "calibrate(Sensors.paper(), Calibration(accelerometer=FlipCheck(samples=10**9)))",
    "block_test(Sensors.paper(), BlockCheck(readings=10**9))",
    "certification.device_profiles(Certification.single_path(section_length_m=40.0, speeds_kmh=(60.0,), devices=1, "
    "repeat_runs=3, calibration=Calibration(accelerometer=FlipCheck(samples=10**9))), 0)",
], ids=["calibrate", "block_test", "device_profiles"])
def test_ctrl_c_raises_keyboard_interrupt_in_a_long_api_call(tmp_path, call):
    code = textwrap.dedent(f"""
        import sys
        from rpms.protocols import certification
        from rpms.protocols.calibration import BlockCheck, Calibration, FlipCheck, block_test, calibrate
        from rpms.protocols.certification import Certification
        from rpms.sensors.models import Sensors
        # What the calls import lazily, imported first: a signal inside a C
        # extension's initialisation surfaces as its ImportError, and the
        # test is of the work, not of scipy's import.
        import rpms.measuring.system, scipy.optimize, scipy.signal
        print("started", flush=True)
        try:
            {call}
        except KeyboardInterrupt:
            print("KeyboardInterrupt", flush=True)
            sys.exit(130)
        print("finished", flush=True)
    """)
    run = Running([sys.executable, "-c", code], tmp_path)
    run.wait_for(lambda: b"started" in run.out, "start")
    time.sleep(SETTLE_S)
    code, took = run.interrupt()
    assert (code, run.out.decode().split()[-1]) == (130, "KeyboardInterrupt"), run.text()
    assert took < BOUND_S, f"took {took:.2f} s to stop:\n{run.text()}"


def test_ctrl_c_stops_a_study_mid_chunk_and_keeps_the_finished_chunks(tmp_path):
    # Each run calibrates its device with a flip of 2 x 10^7 samples per
    # orientation (about 0.3 s), so a chunk of 16 runs takes seconds.
    study = tmp_path / "s.toml"
    study.write_text("[study]\ndraws = 64\nspeeds_kmh = [40]\nlength_m = 8.0\n[algorithm]\ncutoff_wavelength_m = 8.0\n"
                     "[calibration.accelerometer]\nsamples = 20000000\n")
    out = tmp_path / "out"
    run = Running(rpms_cli("study", study, "--out", out, "--chunk-size", 16, "--threads", "2", "--no-sensitivity"),
                  tmp_path)
    # Looked for anywhere in tmp_path: the study may be computed in a
    # staging folder beside --out until it is complete.
    run.wait_for(lambda: any(tmp_path.rglob("chunk-*.parquet")), "first chunk")
    code, took = run.interrupt()
    assert code == 130, run.text()
    assert took < BOUND_S, f"took {took:.2f} s to stop:\n{run.text()}"
    assert "Traceback" not in run.text()
    kept = sorted(p.name for p in tmp_path.rglob("chunk-*.parquet"))
    assert 1 <= len(kept) < 4, kept
