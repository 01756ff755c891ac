"""The study folder: the manifest that names the study, and its runs as a
Parquet dataset in ``runs/`` with the journal of its chunks
(:mod:`rpms.study.dataset`), each file published atomically (temporary
name, fsync, rename).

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
from rpms.study.dataset import JOURNAL, RUNS, FolderRuns, Journal, RowLayout, empty_out, intact, write_chunk
from rpms.study.defaults import DEFAULT_CHUNK_SIZE
from rpms.study.description import FORMAT, Study

MANIFEST = "manifest.json"
#: The layout of a study folder: 2, the runs as a dataset in ``runs/`` with
#: the journal ``chunks.jsonl`` (:mod:`rpms.study.dataset`); folders of
#: layout 1 (chunks listed in the manifest) are not resumed.
LAYOUT = 2
#: The study folder's rule (rpms.io.files.Outputs): the manifest, the
#: dataset and its journal, the answers :meth:`_Store.cached_table` and
#: ``rpms study`` write, the temporary files of an interrupted write (swept
#: on resume), and the chunks of layout 1 (so that ``new=True`` replaces
#: such a folder).
FOLDER = Outputs("rpms study", (MANIFEST, RUNS, JOURNAL, "chunk-*.parquet", "summary.csv", "bands_*.png",
                                "sensitivity.csv", "sensitivity.png", "sobol.csv", "sobol.png", "report.md", ".*.tmp"))


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"out: cannot read {path}: {exc}") from None


def staging_folder(root: Path) -> Path:
    """Where ``new=True`` computes a study that is to replace ``root``'s."""
    return root.with_name(f".{root.name}.new-study")


def recorded(root) -> dict[int, dict]:
    """The chunks a study folder's journal records, by number (the last
    entry of each), whether or not their files are intact."""
    return Journal(Path(root)).entries


class _Store:
    """A study folder: its manifest (the study, written once, and the
    answers' keys), its dataset and the journal of the chunks in it. Built
    by :func:`open_folder` (reads only) and :meth:`create` (writes)."""

    def __init__(self, root: Path, study: Study, manifest: dict):
        self.root = root
        self.study = study
        self.manifest = manifest
        self.chunk_size = int(manifest["chunk_size"])
        self.reread()

    @classmethod
    def create(cls, root: Path, study: Study, chunk_size: int, streams: int, lift_off) -> _Store:
        """A fresh manifest in ``root``; chunk files and a journal already
        there (left by a study whose manifest is gone) are removed, so that
        the dataset holds this study's runs only. Call only once the study
        is validated."""
        from rpms import __version__

        root.mkdir(parents=True, exist_ok=True)
        manifest = {
            "format": FORMAT,
            "layout": LAYOUT,
            "config_hash": study.config_hash(),
            "config": study.config(),
            "study_toml": study.to_dict(),
            "seed": int(study.seed),
            "rpms_version": __version__,
            "random_streams": int(streams),
            "n_runs": study.n_runs,
            "chunk_size": int(chunk_size),
            "lift_off": [bool(v) for v in lift_off],
        }
        Journal(root).clear()
        for stale in (root / RUNS).glob("chunk-*.parquet"):
            stale.unlink()
        store = cls(root, study, manifest)
        store.sweep()
        store._write_manifest()
        return store

    def saved_runs(self) -> int:
        """Runs of the chunks in place."""
        return sum(int(e["rows"]) for e in self.chunks.values())

    def reread(self) -> int:
        """Reads the journal on disk (again) and returns the runs saved: what
        is saved even when a stop came between a chunk's entry and its
        caller."""
        self.journal = Journal(self.root)
        #: the recorded chunks whose files are in place, by number
        self.chunks = {k: e for k, e in self.journal.entries.items() if intact(self.root, e)}
        return self.saved_runs()

    def sweep(self) -> None:
        """Removes temporary files a killed writer left behind."""
        for folder in (self.root, self.root / RUNS):
            for stale in folder.glob(".*.tmp"):
                stale.unlink(missing_ok=True)

    def has(self, k: int) -> bool:
        """Whether chunk ``k`` is recorded and its file is in place (see
        :func:`rpms.study.dataset.intact`)."""
        return k in self.chunks

    @property
    def lift_off(self) -> np.ndarray:
        """Per case: whether a tyre force went to zero or below."""
        return np.asarray(self.manifest["lift_off"], dtype=bool)

    def publish(self, k: int, table) -> None:
        """Writes chunk ``k`` (a ``pyarrow.Table``, :class:`RowLayout`) and
        records it."""
        self.record(write_chunk(self.root, k, table))

    def record(self, entry: dict) -> None:
        """Records a chunk written into the folder (here, or by a cluster
        worker: a file that is not here with its size means the worker
        wrote into a folder the client does not see)."""
        if not intact(self.root, entry):
            raise ValueError(f"out: chunk {entry['chunk']} was written by a worker but is not in "
                             f"{self.root / RUNS} with its {entry['bytes']} bytes; a study on a cluster needs an out "
                             "that the client and every worker share (a network file system mounted at the same path)")
        self.journal.append(entry)
        self.chunks[int(entry["chunk"])] = entry

    def _write_manifest(self) -> None:
        text = json.dumps(self.manifest, indent=1, sort_keys=True)
        _publish(self.root / MANIFEST, lambda tmp: tmp.write_text(text))

    def runs(self) -> FolderRuns:
        """The chunks in place, to be read by case, by column or whole."""
        return FolderRuns(self.root, self.study, dict(self.chunks), self.chunk_size)

    def load(self, columns=None, filters=None) -> pd.DataFrame:
        if not self.chunks:
            table = RowLayout(self.study, self.lift_off).table(empty_out())
            if columns is not None:
                table = table.select(list(columns))
            return table.to_pandas()
        return self.runs().table(columns=columns, filters=filters).to_pandas()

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
        if self.store is None or self.store.chunks:
            return
        (self.work / MANIFEST).unlink(missing_ok=True)
        self.store.journal.clear()
        self.store.sweep()
        try:
            (self.work / RUNS).rmdir()
        except OSError:
            pass
        remove_empty(self.made)


def _refusal(root: Path, m: dict, study: Study, chunk_size: int | None, streams: int) -> str | None:
    """Why the study in manifest ``m`` cannot be resumed as ``study``, or
    None when it can."""
    digest = study.config_hash()
    if m.get("layout") != LAYOUT and m.get("config_hash") == digest:
        return (f"out: {root} was written by rpms {m.get('rpms_version', '?')} in an earlier folder layout (chunks "
                f"listed in the manifest, layout {m.get('layout', 1)}; this rpms writes layout {LAYOUT}, a dataset in "
                f"{RUNS}/); pass new=True (--new) to compute it again in the new layout")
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

    def put(self, k: int, table) -> None:
        self.wait()
        self._pending = self._pool.submit(self._store.publish, k, table)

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
