"""Work too large to run is refused before anything is built, naming the
parameter that sets its size, with the estimate and the limit: repeat runs
and devices of a certification, calibration sample counts (a check of more
samples than a day records), bounce records larger than memory, in
certifications, studies and the calibration API alike.

Memory refusals are judged against a fixed limit (``RPMS_MEMORY_LIMIT``,
set for every case here), so they hold on any machine."""

from __future__ import annotations

import time

import pytest

from rpms import _core
from rpms.protocols.calibration import (BlockCheck, BounceCheck, Calibration, FlipCheck, block_test, bounce_test,
                                        calibrate)
from rpms.protocols.certification import Certification, certify, device_profiles
from rpms.sensors.models import Sensors
from rpms.study import Study, check_size, run_study
from tests.refusals.harness import Case, CliCase, run_case, run_cli_case, table_tests

#: The memory limit every case is judged against.
LIMIT = "8GB"
#: A flip or block count no check takes (more than a day at 40 kHz).
HUGE_SAMPLES = 10**12
#: A bounce record of 2 x 10^10 samples: terabytes.
HUGE_BOUNCE_M = 1e9


def small(**changes) -> Certification:
    """One speed over 40 m, few devices: quick to build if a check let it through."""
    return Certification(**{"section_length_m": 40.0, "speeds_kmh": (60.0,), "devices": 2, "repeat_runs": 3,
                            **changes})


def _certify(**changes):
    return lambda tmp: certify(small(**changes), progress=False)


def _study(calibration: Calibration):
    return Study(draws=2, speeds_kmh=(40.0,), length=8.0, calibration=calibration)


CASES = [
    # 10^5 runs of 161 m keep 12.9 GB of filtered profiles.
    Case("certify-repeat-runs", _certify(repeat_runs=100_000, section_length_m=161.0),
         ["repeat_runs: needs about", "over the limit"]),
    Case("certify-repeat-runs-default-section",
         lambda tmp: certify(Certification(repeat_runs=100_000), progress=False), ["repeat_runs: needs about"]),
    Case("certify-devices", _certify(devices=10**8), ["devices: needs about"]),
    Case("device-profiles-repeat-runs", lambda tmp: device_profiles(small(repeat_runs=10**6), 0),
         ["repeat_runs: needs about"]),
    Case("certify-bounce-length", _certify(calibration=Calibration(bounce=BounceCheck(length_m=HUGE_BOUNCE_M))),
         ["calibration.bounce.length_m: needs about"]),
    Case("flip-samples", lambda tmp: Calibration(accelerometer=FlipCheck(samples=HUGE_SAMPLES)),
         ["accelerometer.samples: 1000000000000 is more than a static check records in a day", "use at most"]),
    Case("block-readings", lambda tmp: Calibration(laser=BlockCheck(readings=HUGE_SAMPLES)),
         ["laser.readings: 1000000000000 is more than"]),
    Case("certify-flip-samples-from-a-file",
         lambda tmp: Certification.from_dict({"calibration": {"accelerometer": {"samples": HUGE_SAMPLES}}}),
         ["accelerometer.samples:"]),
    Case("block-test-readings", lambda tmp: block_test(check=BlockCheck(readings=HUGE_SAMPLES)),
         ["laser.readings:"]),
    Case("core-calibrate-samples",
         lambda tmp: _core.calibrate(Sensors.paper()._spec(), {"accelerometer": {"samples": HUGE_SAMPLES}}),
         ["accelerometer.samples:"]),
    Case("bounce-test-length", lambda tmp: bounce_test(check=BounceCheck(length_m=HUGE_BOUNCE_M)),
         ["check.length_m: needs about"]),
    Case("calibrate-bounce-length",
         lambda tmp: calibrate(Sensors.paper(), Calibration(bounce=BounceCheck(length_m=HUGE_BOUNCE_M))),
         ["calibration.bounce.length_m: needs about"]),
    Case("study-bounce-length", lambda tmp: check_size(_study(Calibration(bounce=BounceCheck(length_m=HUGE_BOUNCE_M)))),
         ["calibration.bounce.length_m: needs about"]),
    Case("study-run-bounce-length",
         lambda tmp: run_study(_study(Calibration(bounce=BounceCheck(length_m=HUGE_BOUNCE_M))), tmp / "s",
                               progress=False),
         ["calibration.bounce.length_m: needs about"], untouched=["s"]),
]


def _certify_file(tmp, extra: str = "", repeat_runs: int = 3, length: float = 40.0) -> str:
    path = tmp / "c.toml"
    path.write_text(f"[certification]\nsection_length_m = {length}\nspeeds_kmh = [60.0]\ndevices = 2\n"
                    f"repeat_runs = {repeat_runs}\n{extra}")
    return str(path)


def _study_file(tmp, extra: str) -> str:
    path = tmp / "s.toml"
    path.write_text(f"[study]\ndraws = 2\nspeeds_kmh = [40]\nlength_m = 8.0\n{extra}")
    return str(path)


CLI = [
    CliCase("certify-memory-limit-flag",
            lambda tmp: ["certify", _certify_file(tmp, repeat_runs=2000, length=161.0), "--out", str(tmp / "out"),
                         "--memory-limit", "200MB"],
            ["repeat_runs: needs about", "over the limit of 191 MiB"], untouched=["out"]),
    CliCase("certify-repeat-runs",
            lambda tmp: ["certify", _certify_file(tmp, repeat_runs=100_000, length=161.0), "--out", str(tmp / "out")],
            ["repeat_runs: needs about", "over the limit"], untouched=["out"]),
    CliCase("certify-flip-samples",
            lambda tmp: ["certify", _certify_file(tmp, extra=f"[calibration.accelerometer]\nsamples = {HUGE_SAMPLES}\n"),
                         "--out", str(tmp / "out")],
            ["accelerometer.samples: 1000000000000 is more than"], untouched=["out"]),
    CliCase("certify-block-readings",
            lambda tmp: ["certify", _certify_file(tmp, extra=f"[calibration.laser]\nreadings = {HUGE_SAMPLES}\n"),
                         "--out", str(tmp / "out")],
            ["laser.readings:"], untouched=["out"]),
    CliCase("certify-bounce-length",
            lambda tmp: ["certify", _certify_file(tmp, extra=f"[calibration.bounce]\nlength_m = {HUGE_BOUNCE_M}\n"),
                         "--out", str(tmp / "out")],
            ["calibration.bounce.length_m: needs about"], untouched=["out"]),
    CliCase("study-flip-samples",
            lambda tmp: ["study", _study_file(tmp, f"[calibration.accelerometer]\nsamples = {HUGE_SAMPLES}\n"),
                         "--out", str(tmp / "out")],
            ["accelerometer.samples:"], untouched=["out"]),
    CliCase("study-bounce-length",
            lambda tmp: ["study", _study_file(tmp, f"[calibration.bounce]\nlength_m = {HUGE_BOUNCE_M}\n"),
                         "--out", str(tmp / "out")],
            ["calibration.bounce.length_m: needs about"], untouched=["out"]),
]


@pytest.fixture(autouse=True)
def _limit(monkeypatch):
    monkeypatch.setenv("RPMS_MEMORY_LIMIT", LIMIT)


test_api, test_cli = table_tests(CASES, CLI)


@pytest.mark.parametrize("case", [c for c in CASES if c.id in ("certify-repeat-runs-default-section", "flip-samples")]
                         + [c for c in CLI if c.id in ("certify-repeat-runs", "certify-flip-samples")],
                         ids=lambda c: f"{type(c).__name__}-{c.id}")
def test_the_largest_inputs_are_refused_within_a_second(case, tmp_path, capsys, monkeypatch):
    start = time.perf_counter()
    if isinstance(case, Case):
        run_case(case, tmp_path)
    else:
        run_cli_case(case, tmp_path, capsys, monkeypatch)
    # Generous on a busy machine: a refusal looks at sizes alone.
    assert time.perf_counter() - start < 1.0
