"""The engine side of a study: every case simulated once, then the runs on
the Rust batch engine, locally or as Dask tasks, in chunks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _core
from ..measurement import sensor_truth
from ..sensors import Sensors
from ..simulation import simulate
from .answers import summarize
from .description import METRIC_COLUMNS, Study
from .storage import MANIFEST, _chunk_table, _empty_out, _read_json, _Store
from .toml import _study_dict


def build_batch(study: Study):
    """Simulates every case once (a full car once for both its tracks) and
    hands the cases to the Rust engine."""
    cases = []
    spec = study.sensors._spec()
    for _, vehicle in study.vehicles:
        lead = float(vehicle.wheel_lags.max())
        two = len(vehicle.tracks) == 2
        for rs in study.roads:
            length = study.length + lead + 0.05
            road = rs.build_two_track(length, vehicle.track_front) if two else rs.build(length)
            for v, profile in study._speeds():
                sim = simulate(vehicle, road, study._speed_of(profile, v), method=study.method, distance=study.length)
                for track in vehicle.tracks:
                    truth = sensor_truth(sim, study.sensors, track)
                    ref = study.algorithm.reference(truth.road_under_sensor, truth.time, truth.distance)
                    cases.append((truth.specific_force, truth.laser_distance, truth.time, truth.distance,
                                  ref.distance, ref.elevation))
    plan = study.plan_matrix()
    return _core.Batch(cases, spec, study.algorithm._chain, int(study.draws_per_case), int(study.seed),
                       None if plan is None else np.ascontiguousarray(plan))


@dataclass(frozen=True, eq=False)
class StudyResult:
    study: Study
    runs: pd.DataFrame  #: one row per finished run, in run order, with its case's vehicle, road and speed
    complete: bool
    out: Path | None = None

    def to_pandas(self) -> pd.DataFrame:
        return self.runs

    def summary(self, tolerances_mm=(1.0, 2.0)) -> pd.DataFrame:
        return summarize(self.runs, tolerances_mm)


def _with_cases(study: Study, runs: pd.DataFrame) -> pd.DataFrame:
    cases = study.cases()
    merged = runs.merge(cases, on="case", how="left")
    front = ["run", "case", "vehicle", "road", "speed_kmh", "speed_profile", "draw"]
    return merged[front + [c for c in merged.columns if c not in front]]


_BATCHES: dict[str, object] = {}


def _chunk_task(study_dict: dict, digest: str, start: int, end: int, threads: int) -> pd.DataFrame:
    """One chunk on a Dask worker. Deterministic, so a retried task gives the
    same table; the simulated cases are kept per worker process."""
    if digest not in _BATCHES:
        study = Study.from_dict(study_dict)
        if study.config_hash() != digest:
            raise RuntimeError("study changed in transit to the worker (config hash mismatch)")
        _BATCHES.clear()
        _BATCHES[digest] = (study, build_batch(study))
    study, batch = _BATCHES[digest]
    return _chunk_table(study, batch.run_range(start, end, threads))


def _dask_client(client):
    try:
        from distributed import Client
    except ImportError:
        raise ImportError("client: Dask is not installed; pip install 'rpms[dask]'") from None
    if isinstance(client, str):
        return Client(client), True
    if not isinstance(client, Client):
        raise TypeError(f"client: expected a dask.distributed.Client or a scheduler address, got {type(client).__name__}")
    return client, False


def run_study(
    study: Study,
    out=None,
    *,
    threads: int = 0,
    chunk_size: int = 4096,
    progress: bool = True,
    new: bool = False,
    max_chunks: int | None = None,
    client=None,
) -> StudyResult:
    """Runs ``study`` on ``threads`` threads (0: all cores).

    Without ``out`` the table stays in memory. With it, chunks of
    ``chunk_size`` runs are published to ``out`` as they finish; a folder that
    holds this study already resumes it, one that holds a different study is
    refused unless ``new=True``. Ctrl-C stops after the chunk in flight (keep
    chunks small enough to take well under a second). ``max_chunks`` stops
    after that many new chunks (for tests and partial runs).

    ``client`` (a ``dask.distributed.Client`` or a scheduler address) runs
    the chunks as tasks on a Dask cluster, ``threads`` threads each; results
    are identical to a local run. Without it nothing leaves the process and
    no network listener is opened.
    """
    from tqdm.auto import tqdm

    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
        raise ValueError(f"threads: must be a non-negative integer, got {threads!r}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"chunk_size: must be a positive integer, got {chunk_size!r}")
    store = None if out is None else _Store(Path(out), study, int(chunk_size), new)
    chunk_size = store.chunk_size if store else int(chunk_size)
    n = study.n_runs
    chunks = [(k, k * chunk_size, min(n, (k + 1) * chunk_size)) for k in range(-(-n // chunk_size))]
    todo = [c for c in chunks if store is None or not store.has(c[0])]
    if max_chunks is not None:
        complete = len(todo) <= max_chunks
        todo = todo[:max_chunks]
    else:
        complete = True
    tables: dict[int, pd.DataFrame] = {}

    def keep(k: int, table: pd.DataFrame) -> None:
        if store is None:
            tables[k] = table
        else:
            store.publish(k, table)

    bar = tqdm(total=n, initial=n - sum(e - s for _, s, e in todo), unit="run", disable=not progress,
               desc="rpms study")
    try:
        if client is not None and todo:
            _run_on_dask(study, todo, int(threads), client, keep, bar)
        elif todo:
            batch = build_batch(study)
            for k, start, end in todo:
                keep(k, _chunk_table(study, batch.run_range(start, end, int(threads))))
                bar.update(end - start)
    except KeyboardInterrupt:
        complete = False
    finally:
        bar.close()
    if store is not None:
        runs = store.load()
        complete = complete and len(runs) == n
    else:
        runs = pd.concat([tables[k] for k in sorted(tables)], ignore_index=True) if tables else _chunk_table(
            study, _empty_out())
    return StudyResult(study, _with_cases(study, runs), complete, None if store is None else store.root)


def _run_on_dask(study: Study, todo, threads: int, client, keep, bar) -> None:
    from distributed import as_completed

    client, owned = _dask_client(client)
    digest = study.config_hash()
    spec = _study_dict(study)
    futures = {}
    try:
        for k, start, end in todo:
            f = client.submit(_chunk_task, spec, digest, start, end, threads, key=f"rpms-{digest[:16]}-{k}",
                              pure=False, retries=2)
            futures[f] = (k, start, end)
        for f in as_completed(list(futures)):
            k, start, end = futures[f]
            keep(k, f.result())
            bar.update(end - start)
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        if owned:
            client.close()


def load_study(out) -> StudyResult:
    """The runs recorded in a study folder (finished chunks only)."""
    root = Path(out)
    manifest = _read_json(root / MANIFEST)
    study = Study.from_dict(manifest["study_toml"]) if "study_toml" in manifest else None
    if study is None:
        raise ValueError(f"out: {root} has no study description")
    store = _Store(root, study, manifest["chunk_size"], False)
    runs = store.load()
    return StudyResult(study, _with_cases(study, runs), len(runs) == study.n_runs, root)


