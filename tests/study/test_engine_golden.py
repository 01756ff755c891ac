"""The batch kernel's results, bit for bit, against a golden file.

Speed work on the kernel (fused passes, more lanes per block, other
instruction sets) must not change a single bit of any run's metrics: Rust
never contracts ``a * b + c`` into a fused multiply-add, so reordering
independent lanes or fusing passes keeps every per-lane operation sequence,
and this test holds the kernel to that.

``tests/data/kernel_golden.npz`` was written by the kernel as of commit
7107912, with

    PYTHONPATH=python python -m tests.study.test_engine_golden --write

which runs :func:`outcomes` and saves one array per (case, column), on a
host with AVX-512; on a host without, the runs' inputs differ in their last
bits (:mod:`tests.golden`) and the figures must agree to its tolerances
instead. Only
regenerate it for a change that is meant to alter results, and say so in the
commit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import rpms
import rpms.study
from rpms.sensors.models import G, Normal, Uniform
from rpms.study import Study
from tests.golden import OTHER_HOST_ATOL, OTHER_HOST_RTOL, SAME_KERNELS_AS_WRITER

GOLDEN = Path(__file__).parent.parent / "data" / "kernel_golden.npz"

#: Every per-run output of the engine that the kernel decides.
COLUMNS = ("rms_error_mm", "max_error_mm", "correlation_pct", "reference_rms_mm", "acc_saturated",
           "laser_out_of_range", "drawn")

_PAPER = rpms.Sensors.paper()


def _studies() -> dict[str, Study]:
    """Studies covering the kernel's paths: several speeds (sample grid =
    distance grid, runs side by side), an encoder error drawn per run (one
    grid per run, resampled), a fixed encoder error (one resampled grid
    shared by the lanes), quantised and saturating readings with laser noise
    and range limits, a low-pass, a cubic detrend and no padding, and a
    Sobol plan (common noise per case)."""
    acc, laser = _PAPER.accelerometer, _PAPER.laser
    return {
        "paper_3_speeds": Study(draws=300, speeds_kmh=(10.0, 60.0, 100.0)),
        "encoder_drawn": Study(draws=150, speeds_kmh=(60.0,),
                               sensors=_PAPER.replace(encoder=rpms.sensors.models.DistanceEncoder(Uniform(-0.01, 0.01)))),
        "encoder_fixed": Study(draws=150, speeds_kmh=(60.0,),
                               sensors=_PAPER.replace(encoder=rpms.sensors.models.DistanceEncoder(0.004))),
        "quantised_saturating": Study(
            draws=300, speeds_kmh=(100.0,),
            sensors=_PAPER.replace(
                accelerometer=acc.__class__(scale_error=acc.scale_error, bias=acc.bias, noise_sd=acc.noise_sd,
                                            full_scale=1.05 * G, resolution=0.005),
                laser=laser.__class__(scale_error=laser.scale_error, noise_sd=Normal(2e-4, 1e-4, low=0.0),
                                      resolution=1e-4, range=(0.10, 0.305)))),
        "lowpass_cubic_unpadded": Study(
            draws=150, speeds_kmh=(40.0,),
            algorithm=rpms.MeasuringAlgorithm(order=3, lowpass_wavelength=0.5, detrend_degree=3, padlen=0)),
        "lowpass_padded": Study(draws=150, speeds_kmh=(80.0,),
                                algorithm=rpms.MeasuringAlgorithm(lowpass_wavelength=0.3, padlen=700)),
        "sobol": Study(draws=16, speeds_kmh=(30.0, 90.0), plan="sobol"),
    }


def outcomes() -> dict[str, np.ndarray]:
    """Every study's per-run outputs, keyed ``<study>/<column>``."""
    out = {}
    for name, study in _studies().items():
        batch = rpms.study.build_batch(study)
        runs = batch.run_range(0, batch.n_runs, 2)
        for col in COLUMNS:
            out[f"{name}/{col}"] = np.asarray(runs[col])
    return out


def _bits(a: np.ndarray) -> np.ndarray:
    """The array's bytes as unsigned integers: NaNs and signed zeros compare
    by their bits."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint64) if a.dtype.itemsize == 8 else a.view(f"u{a.dtype.itemsize}")


@pytest.fixture(scope="module")
def golden() -> dict[str, np.ndarray]:
    with np.load(GOLDEN) as z:
        return dict(z)


@pytest.fixture(scope="module")
def now() -> dict[str, np.ndarray]:
    return outcomes()


def test_golden_covers_every_study_and_column(golden, now):
    assert sorted(golden) == sorted(now)
    # The paths the golden file is meant to hold are really taken.
    assert golden["quantised_saturating/acc_saturated"].max() > 0
    assert golden["quantised_saturating/laser_out_of_range"].max() > 0
    assert np.unique(golden["encoder_drawn/rms_error_mm"]).size == golden["encoder_drawn/rms_error_mm"].size


@pytest.mark.parametrize("name", list(_studies()))
def test_kernel_results_are_bitwise_the_golden_ones(golden, now, name):
    for col in COLUMNS:
        key = f"{name}/{col}"
        old, new = golden[key], now[key]
        if col == "drawn" and new.ndim == 2 and new.shape[1] > old.shape[1]:
            # Terms appended to the table after the golden file was written
            # are off in these studies; the golden file's terms come first.
            assert not new[:, old.shape[1]:].any(), key
            new = new[:, :old.shape[1]]
        assert old.dtype == new.dtype and old.shape == new.shape, key
        if SAME_KERNELS_AS_WRITER or old.dtype.kind != "f":
            unequal = _bits(old) != _bits(new)
        else:
            unequal = ~np.isclose(new, old, rtol=OTHER_HOST_RTOL, atol=OTHER_HOST_ATOL, equal_nan=True)
        differ = np.flatnonzero(unequal.reshape(len(old), -1).any(axis=1))
        assert differ.size == 0, f"{key}: {differ.size} runs differ, first run {differ[:5]}: {old[differ[:3]]} != {new[differ[:3]]}"


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_kernel_bitwise.py --write   (regenerates the golden file)")
    GOLDEN.parent.mkdir(exist_ok=True)
    np.savez_compressed(GOLDEN, **outcomes())
    print(f"wrote {GOLDEN}")
