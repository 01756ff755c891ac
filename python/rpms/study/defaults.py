"""Defaults of study runs that the command line shows in its help (kept
apart from the engine so that reading them loads nothing heavy)."""

#: Runs per chunk file when neither the caller nor the folder says.
DEFAULT_CHUNK_SIZE = 4096

#: Runs per case that ``rpms study`` samples for
#: :func:`rpms.study.sensitivity`: on the 10^6-run paper study (10 cases)
#: they cost 2.4 s beside the engine's 16.1 s on 2 threads
#: (``python benches/million_runs.py out/million``, this 2-core machine idle).
STUDY_SENSITIVITY_SAMPLES = 500
