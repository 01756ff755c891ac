"""Monte Carlo studies of sensor errors at scale, reproducible and resumable.

A study is a grid of cases (vehicles x roads x speeds), each simulated once,
times ``draws`` sensor-error draws. Run ``r`` measures case ``r // draws``
with the sensors and noise of generator ``(seed, r)``, so every per-run row
is bitwise identical for any thread count and any chunking.

With an output folder, runs are computed in chunks; each chunk is written
as a Parquet file of the dataset ``runs/`` under a temporary name, flushed
to disk and renamed, and then recorded by a line appended to
``chunks.jsonl``. An interrupted study (Ctrl-C, kill -9, full disk)
resumes from its manifest and journal: chunks whose files are missing or
cut short are computed again, and the final dataset equals, file by file,
the one an uninterrupted run gives.

The package is split by concern:

- :mod:`.description`: what a study is (:class:`Study`, :class:`RoadSpec`,
  :class:`SpeedProfile`) and its sampling plans;
- :mod:`.toml`: the study file, read and written;
- :mod:`.engine`: simulating the cases and running them on the Rust engine;
- :mod:`.storage`: the study folder (manifest, resume rules);
- :mod:`.dataset`: the runs as a Parquet dataset (row layout, chunk files,
  journal) and reading it by case and column;
- :mod:`.answers`: percentiles, tolerance shares and sensitivity indices.
"""

from rpms._lazy import lazy_exports
from rpms.study.defaults import DEFAULT_CHUNK_SIZE, STUDY_SENSITIVITY_SAMPLES

#: The public names by the module that defines them, imported on first use
#: (:mod:`rpms._lazy`): the command line reads the defaults above without
#: loading the engine, pandas and scipy.
_EXPORTS: dict[str, tuple[str, ...]] = {
    "answers": ("sensitivity", "sobol_indices", "summarize"),
    "engine": ("RANDOM_STREAMS", "SizeEstimate", "StudyResult", "build_batch", "check_size", "estimate_size",
               "load_study", "run_study"),
    "storage": ("FORMAT", "MANIFEST"),
    "description": ("METRIC_COLUMNS", "RoadSpec", "SpeedProfile", "Study", "sobol_problem", "_study_dict"),
}
_names, __getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
__all__ = ["DEFAULT_CHUNK_SIZE", "STUDY_SENSITIVITY_SAMPLES"] + [n for n in _names if not n.startswith("_")]
