"""The study folder: Parquet chunks of runs and the manifest that lists
them, each published atomically (temporary name, fsync, rename).

Rules of a folder (checked by :func:`open_folder` before anything is
written):

- it resumes only the study it holds (same config hash), with the chunk
  size it was started with (another one given explicitly is refused), and
  only when its chunks come from this engine's random streams and per-run
  results (``random_streams`` in the manifest); chunks of two generators
  must never mix. The rpms version that wrote it is recorded but a
  different version alone does not refuse: releases that change a run's
  row bump the engine's stream version;
- ``new=True`` on a folder that holds a study computes the new one in a
  sibling ``.<name>.new-study`` folder and swaps it in whole only when it is
  complete: a typo, a failure or Ctrl-C leaves the old study as it was, and
  the same command resumes the unfinished replacement;
- a folder without a manifest must be new, empty or hold only a study's
  own files (:data:`FOLDER`): a study writes into a folder of its own. A
  folder that ``new=True`` replaces must hold only those too, or they
  would be lost with the old study. Resuming in place adds files beside
  whatever is there and removes nothing;
- one writer at a time: :func:`rpms.study.run_study` holds the folder's
  lock (:mod:`rpms.io.lock`, beside the folder) from before it reads the
  folder until it returns, and the command line until the answers are
  written; a study whose first chunk fails leaves no manifest (and no
  folder it made) behind.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from rpms.io.files import Outputs, make_folders, remove_empty, replace_folder
from rpms.io.files import publish as _publish
from rpms.sensors.models import Sensors
from rpms.study.defaults import DEFAULT_CHUNK_SIZE
from rpms.study.description import FORMAT, METRIC_COLUMNS, Study

MANIFEST = "manifest.json"
#: The study folder's rule (rpms.io.files.Outputs): the manifest, the chunks,
#: the answers :meth:`_Store.cached_table` and ``rpms study`` write, and the
#: temporary files of an interrupted write (swept on resume).
FOLDER = Outputs("rpms study", (MANIFEST, "chunk-*.parquet", "summary.csv", "bands_*.png", "sensitivity.csv",
                                "sensitivity.png", "sobol.csv", "sobol.png", "report.md", ".*.tmp"))
#: The per-run flags of the engine (counts of saturated / out-of-range
#: samples); their shares go into the summary.
FLAG_COLUMNS = ("acc_saturated", "laser_out_of_range")


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"out: cannot read {path}: {exc}") from None


def staging_folder(root: Path) -> Path:
    """Where ``new=True`` computes a study that is to replace ``root``'s."""
    return root.with_name(f".{root.name}.new-study")


class _Store:
    """A study folder: chunk files plus the manifest that lists them. Built
    by :func:`open_folder` (reads only) and :meth:`create` (writes)."""

    def __init__(self, root: Path, study: Study, manifest: dict):
        self.root = root
        self.study = study
        self.manifest = manifest
        self.chunk_size = int(manifest["chunk_size"])

    @classmethod
    def create(cls, root: Path, study: Study, chunk_size: int, streams: int, lift_off) -> _Store:
        """A fresh manifest in ``root`` (chunk files not listed in it are
        ignored and overwritten); call only once the study is validated."""
        from rpms import __version__

        root.mkdir(parents=True, exist_ok=True)
        manifest = {
            "format": FORMAT,
            "config_hash": study.config_hash(),
            "config": study.config(),
            "study_toml": study.to_dict(),
            "seed": int(study.seed),
            "rpms_version": __version__,
            "random_streams": int(streams),
            "n_runs": study.n_runs,
            "chunk_size": int(chunk_size),
            "lift_off": [bool(v) for v in lift_off],
            "chunks": {},
        }
        store = cls(root, study, manifest)
        store.sweep()
        store._write_manifest()
        return store

    def forget(self, keys) -> None:
        """Drops recorded chunks that are to be computed again (their files
        failed the check), so that the manifest lists only good chunks."""
        gone = [str(k) for k in keys if str(k) in self.manifest["chunks"]]
        if gone:
            for k in gone:
                del self.manifest["chunks"][k]
            self._write_manifest()

    def saved_runs(self) -> int:
        """Runs of the chunks the manifest on disk lists: what is saved, even
        when a stop came between a chunk's manifest entry and its caller."""
        self.manifest = _read_json(self.root / MANIFEST)
        return sum(int(c["rows"]) for c in self.manifest["chunks"].values())

    def sweep(self) -> None:
        """Removes temporary files a killed writer left behind."""
        for stale in self.root.glob(".*.tmp"):
            stale.unlink(missing_ok=True)

    def _file(self, k: int) -> Path:
        return self.root / f"chunk-{k:06d}.parquet"

    def _expected(self, k: int) -> tuple[int, int]:
        start = k * self.chunk_size
        return start, min(self.study.n_runs, start + self.chunk_size)

    def _read_chunk(self, k: int) -> pd.DataFrame | None:
        """The chunk's table, or None when its file is missing or wrong."""
        import pyarrow.parquet as pq

        start, end = self._expected(k)
        try:
            table = pq.read_table(self._file(k)).to_pandas()
        except Exception:  # missing, truncated or corrupt: recompute
            return None
        runs = table.get("run")
        if runs is None or len(table) != end - start or not np.array_equal(runs.to_numpy(), np.arange(start, end)):
            return None
        return table

    def has(self, k: int) -> bool:
        """Whether chunk ``k`` is recorded and its file reads whole, with its
        runs."""
        return str(k) in self.manifest["chunks"] and self._read_chunk(k) is not None

    @property
    def lift_off(self) -> np.ndarray:
        """Per case: whether a tyre force went to zero or below."""
        return np.asarray(self.manifest["lift_off"], dtype=bool)

    def publish(self, k: int, table: pd.DataFrame | dict) -> None:
        """Writes chunk ``k``, a table or its columns (name: array, as
        :func:`_chunk_columns` gives them), and records it."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        at = pa.table(table) if isinstance(table, dict) else pa.Table.from_pandas(table, preserve_index=False)
        # No dictionary pages: the measured and drawn values are almost all
        # distinct, so parquet would build each dictionary only to drop it
        # (four times the writing time, and larger files).
        _publish(self._file(k), lambda tmp: pq.write_table(at, tmp, use_dictionary=False))
        self.manifest["chunks"][str(k)] = {"file": self._file(k).name, "rows": at.num_rows}
        self._write_manifest()

    def _write_manifest(self) -> None:
        text = json.dumps(self.manifest, indent=1, sort_keys=True)
        _publish(self.root / MANIFEST, lambda tmp: tmp.write_text(text))

    def load(self) -> pd.DataFrame:
        parts = []
        for key in sorted(self.manifest["chunks"], key=int):
            t = self._read_chunk(int(key))
            if t is not None:
                parts.append(t)
        if not parts:
            return _chunk_table(self.study, _empty_out())
        return pd.concat(parts, ignore_index=True)

    # ------------------------------------------------------- answers
    def cached_table(self, name: str, key: str, compute) -> tuple[pd.DataFrame, bool]:
        """The table ``name`` (a CSV in the folder) computed for ``key``:
        read back when the manifest records it for that key, else
        ``compute()``-d, published and recorded. Returns it and whether it
        was reused."""
        answers = self.manifest.get("answers", {})
        path = self.root / name
        if answers.get(name) == key and path.exists():
            try:
                return pd.read_csv(path), True
            except (OSError, ValueError):
                pass  # damaged: compute it again
        table = compute()
        _publish(path, lambda tmp: table.to_csv(tmp, index=False))
        self.manifest.setdefault("answers", {})[name] = key
        self._write_manifest()
        return table, False


@dataclass(frozen=True)
class Folder:
    """Where a study's chunks go and what is there already."""

    root: Path  #: the folder the user named
    work: Path  #: where chunks are written: ``root``, or its staging folder under ``new=True``
    store: _Store | None  #: the folder's study, when it is resumed; None to start afresh
    chunk_size: int
    made: tuple[Path, ...] = ()  #: the folders :func:`start` created for ``work``, deepest first

    @property
    def staged(self) -> bool:
        return self.work != self.root

    def finish(self) -> None:
        """Swaps a complete staged study in for the old one."""
        if self.staged:
            replace_folder(self.work, self.root)
            if self.store is not None:
                self.store.root = self.root

    def discard(self) -> None:
        """Undoes :func:`start` when no chunk was recorded (the first one
        failed): the manifest goes, and the folders it made."""
        if self.store is None or self.store.manifest["chunks"]:
            return
        (self.work / MANIFEST).unlink(missing_ok=True)
        self.store.sweep()
        remove_empty(self.made)


def _refusal(root: Path, m: dict, study: Study, chunk_size: int | None, streams: int) -> str | None:
    """Why the study in manifest ``m`` cannot be resumed as ``study``, or
    None when it can."""
    digest = study.config_hash()
    if m.get("config_hash") != digest:
        return (f"out: {root} holds a different study (config hash {str(m.get('config_hash', '?'))[:12]}, "
                f"this one {digest[:12]}); use a new folder or pass new=True (--new) to start over")
    if m.get("random_streams") != streams:
        written = m.get("rpms_version", "an unknown version")
        was = m.get("random_streams")
        why = ("before rpms recorded its random-stream version" if was is None
               else f"with random streams version {was}")
        return (f"out: {root} was written by rpms {written} {why}; this rpms has version {streams}, so its "
                f"runs would differ from the saved ones and the two must not mix; pass new=True (--new) to "
                f"start over")
    if chunk_size is not None and int(m.get("chunk_size", -1)) != chunk_size:
        return (f"chunk_size: {root} was started with chunk_size {m.get('chunk_size')}; resume with that "
                f"(or leave chunk_size out), or pass new=True (--new) to start over with {chunk_size}")
    return None


def _resumable(work: Path, study: Study, chunk_size: int | None, streams: int) -> _Store | None:
    m = _read_json(work / MANIFEST)
    reason = _refusal(work, m, study, chunk_size, streams)
    if reason is not None:
        raise ValueError(reason)
    return _Store(work, study, m)


def _holds_this(folder: Path, study: Study) -> bool:
    try:
        return _read_json(folder / MANIFEST).get("config_hash") == study.config_hash()
    except ValueError:
        return False


def open_folder(root, study: Study, chunk_size: int | None, new: bool, streams: int) -> Folder:
    """Reads what ``root`` holds and decides where the study goes, writing
    nothing (see the module docstring). ``chunk_size`` None: the folder's,
    or :data:`DEFAULT_CHUNK_SIZE` for a new study."""
    root = Path(root)
    FOLDER.check(root, foreign=False)
    holds = (root / MANIFEST).exists()
    if not holds:
        FOLDER.check(root, why="a study writes into a folder of its own")
    elif new:
        FOLDER.check(root, why="new=True (--new) replaces the folder whole once the new study completes")
    stage = staging_folder(root)
    if holds and not new:
        try:
            store = _resumable(root, study, chunk_size, streams)
        except ValueError as exc:
            if _holds_this(stage, study):
                raise ValueError(f"{exc} (the unfinished --new run of this study in {stage} resumes with new=True, "
                                 "--new)") from None
            raise
        return Folder(root, root, store, store.chunk_size)
    if not holds:
        return Folder(root, root, None, chunk_size or DEFAULT_CHUNK_SIZE)
    if (stage / MANIFEST).exists():
        # An earlier --new of this study, interrupted: resume it. Anything
        # else there is an unfinished replacement that --new discards.
        try:
            store = _resumable(stage, study, chunk_size, streams)
        except ValueError:
            store = None
        if store is not None:
            return Folder(root, stage, store, store.chunk_size)
    return Folder(root, stage, None, chunk_size or DEFAULT_CHUNK_SIZE)


def start(folder: Folder, study: Study, streams: int, lift_off) -> Folder:
    """The folder with a fresh manifest (for a study being started), once
    the study is validated: a discarded staging folder is cleared first."""
    if folder.staged and folder.work.exists():
        shutil.rmtree(folder.work)
    made = make_folders(folder.work)
    store = _Store.create(folder.work, study, folder.chunk_size, streams, lift_off)
    return Folder(folder.root, folder.work, store, folder.chunk_size, made)


def _chunk_table(study: Study, out: dict) -> pd.DataFrame:
    return pd.DataFrame(_chunk_columns(study, out))


def _chunk_columns(study: Study, out: dict) -> dict[str, np.ndarray]:
    """A chunk's columns (name: array) from what the engine returns."""
    cols = {"run": out["run"].astype(np.int64), "case": out["case"].astype(np.int32)}
    cols["draw"] = (cols["run"] % study.draws_per_case).astype(np.int32)
    for i, name in enumerate(Sensors.drawn_terms()):
        cols[name] = out["drawn"][:, i]
    for name in METRIC_COLUMNS:
        if name in out:  # the standard metrics only where the batch computes them
            cols[name] = out[name]
    for name in FLAG_COLUMNS:
        cols[name] = out[name].astype(np.int32)
    return cols


class Publisher:
    """Publishes a store's chunks from a thread of its own, one chunk in
    flight, so that the engine computes the next chunk while the last is
    written: :meth:`put` first waits for the chunk before it (and raises
    its error), :meth:`wait` for the last."""

    def __init__(self, store: _Store):
        from concurrent.futures import ThreadPoolExecutor

        self._store = store
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rpms-publish")
        self._pending = None

    def put(self, k: int, columns: dict) -> None:
        self.wait()
        self._pending = self._pool.submit(self._store.publish, k, columns)

    def wait(self) -> None:
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def close(self) -> None:
        """Waits for the chunk in flight, whatever happens to it, and
        stops the thread (an error of the chunk is raised)."""
        try:
            self.wait()
        finally:
            self._pool.shutdown(wait=True)


def _empty_out() -> dict:
    z = np.zeros(0)
    return {"run": z.astype(np.uint64), "case": z.astype(np.uint32), "drawn": np.zeros((0, len(Sensors.drawn_terms()))),
            **{m: z for m in METRIC_COLUMNS}, **{f: z.astype(np.uint32) for f in FLAG_COLUMNS}}
