"""A study's runs as one Parquet dataset: the row layout of a chunk, the
chunk files in the folder ``runs/`` of the study folder, the journal that
records them, and reading a study back by case, by column or in part.

- **Layout.** Every chunk file holds whole rows, with the case's columns
  (vehicle, road, speed, profile, lift-off) beside the run's, so the
  folder reads as one table with no rpms code: ``pyarrow.dataset.dataset``,
  ``polars.scan_parquet``, ``pandas.read_parquet`` and
  ``dask.dataframe.read_parquet`` take ``runs/`` as it is. The files are
  not partitioned by case: runs are in run order and a case is a run range
  (run ``r`` is of case ``r // draws``), so each file's row-group
  statistics already let a reader that filters on ``case`` skip the files
  of other cases, and partitioning would split every chunk that straddles
  two cases into two files.
- **Journal.** ``chunks.jsonl`` gets one line per published chunk (its
  number, rows, bytes and SHA-256), appended and synced after the file is
  in place: publishing costs the same for the first chunk and the
  millionth (no manifest is rewritten). A line torn by a kill is cut off
  when the journal is opened; a chunk whose file is gone or has another
  size than recorded is computed again.
- **Reading by case.** The summary streams over the chunks of one case
  and one column at a time, the sensitivity reads only its sampled rows,
  so their memory is bounded by one column of one case, never by the
  study.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from rpms.io.files import fsync_folder
from rpms.io.files import publish as _publish
from rpms.sensors.models import Sensors
from rpms.study.description import METRIC_COLUMNS, Study

#: The dataset's folder inside a study folder.
RUNS = "runs"
#: The journal of published chunks, beside ``runs/``.
JOURNAL = "chunks.jsonl"
#: The per-run flags of the engine (counts of saturated / out-of-range
#: samples); their shares go into the summary.
FLAG_COLUMNS = ("acc_saturated", "laser_out_of_range")
#: The columns of each case that every row carries, in the table's order.
CASE_COLUMNS = ("vehicle", "road", "speed_kmh", "speed_profile")
#: Strings repeated down a chunk: stored dictionary-encoded (the measured
#: and drawn values are almost all distinct, so a dictionary there would
#: be built only to be dropped, at four times the writing time).
_DICTIONARY_COLUMNS = ["vehicle", "road", "speed_profile"]
#: Memory one pass over a case may hold of its columns, bytes: the case's
#: columns are read together while they fit, else a few at a time (at
#: least one: an exact percentile needs a case's whole column).
CASE_READ_BYTES = 16 * 2**20


def chunk_name(k: int) -> str:
    return f"chunk-{k:06d}.parquet"


class RowLayout:
    """The runs table's layout for one study, its case columns made once:
    :meth:`table` turns what the engine returns for a run range into a
    chunk's rows. The one home of the runs table's columns and order:
    run, case, the case's vehicle, road, speed and profile, draw, the drawn
    sensor terms, the metrics the batch computes, the flags and the case's
    ``lift_off``."""

    def __init__(self, study: Study, lift_off):
        import pyarrow as pa

        cases = study.cases()
        self.draws = study.draws_per_case
        self.lift_off = np.asarray(lift_off, dtype=bool)
        self.speed = cases["speed_kmh"].to_numpy(dtype=float)
        self.names = {n: pa.array(cases[n].to_numpy().astype(str)) for n in ("vehicle", "road", "speed_profile")}

    def table(self, out: dict):
        import pyarrow as pa

        run = np.asarray(out["run"]).astype(np.int64)
        case = np.asarray(out["case"]).astype(np.int32)
        at = pa.array(case)

        def named(n: str):
            # Indices into the case's names, decoded in Arrow: no Python
            # string per row.
            return pa.DictionaryArray.from_arrays(at, self.names[n]).dictionary_decode()

        cols: dict[str, object] = {"run": run, "case": case, "vehicle": named("vehicle"), "road": named("road"),
                                   "speed_kmh": self.speed[case], "speed_profile": named("speed_profile"),
                                   "draw": (run % self.draws).astype(np.int32)}
        drawn = np.asarray(out["drawn"])
        for i, name in enumerate(Sensors.drawn_terms()):
            cols[name] = np.ascontiguousarray(drawn[:, i])
        for name in METRIC_COLUMNS:
            if name in out:  # the standard metrics only where the batch computes them
                cols[name] = np.asarray(out[name])
        for name in FLAG_COLUMNS:
            cols[name] = np.asarray(out[name]).astype(np.int32)
        cols["lift_off"] = self.lift_off[case]
        return pa.table(cols)


def empty_out() -> dict:
    """What the engine returns for no runs."""
    z = np.zeros(0)
    return {"run": z.astype(np.uint64), "case": z.astype(np.uint32), "drawn": np.zeros((0, len(Sensors.drawn_terms()))),
            **{m: z for m in METRIC_COLUMNS}, **{f: z.astype(np.uint32) for f in FLAG_COLUMNS}}


def write_chunk(root: Path, k: int, table) -> dict:
    """Publishes chunk ``k`` (a ``pyarrow.Table``) as ``runs/chunk-k.parquet``
    under ``root`` (temporary name, fsync, rename); returns its journal
    entry. Run by the client, or by a cluster worker on a folder it shares
    with the client."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, use_dictionary=[c for c in _DICTIONARY_COLUMNS if c in table.column_names])
    data = sink.getvalue()
    folder = Path(root) / RUNS
    folder.mkdir(exist_ok=True)
    _publish(folder / chunk_name(k), lambda tmp: tmp.write_bytes(data))
    return {"chunk": int(k), "rows": int(table.num_rows), "bytes": int(data.size),
            "sha256": hashlib.sha256(data).hexdigest()}


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class Journal:
    """``chunks.jsonl`` of a study folder: the chunks published, the last
    entry of a chunk winning (a chunk computed again is appended anew)."""

    def __init__(self, root: Path):
        self.path = Path(root) / JOURNAL
        self.entries: dict[int, dict] = {}
        if self.path.exists():
            self._read()

    def _read(self) -> None:
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            # A line torn by a kill: cut off, so that the next entry starts
            # a line of its own.
            with open(self.path, "rb+") as fh:
                fh.truncate(end)
                os.fsync(fh.fileno())
        for line in data[:end].splitlines():
            try:
                e = json.loads(line)
                self.entries[int(e["chunk"])] = e
            except (ValueError, KeyError, TypeError):
                continue  # a damaged line records nothing; its chunk is computed again

    def append(self, entry: dict) -> None:
        new = not self.path.exists()
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(entry, sort_keys=True) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        if new:
            fsync_folder(self.path.parent)
        self.entries[int(entry["chunk"])] = entry

    def clear(self) -> None:
        self.path.unlink(missing_ok=True)
        self.entries = {}


def intact(root: Path, entry: dict) -> bool:
    """Whether the chunk of ``entry`` is in place with its recorded size: a
    stat, no read (a file cut short, replaced or removed fails)."""
    try:
        return (Path(root) / RUNS / chunk_name(entry["chunk"])).stat().st_size == int(entry["bytes"])
    except (OSError, KeyError, TypeError, ValueError):
        return False


def _gathered(stream) -> Iterator[tuple[tuple, dict[str, np.ndarray]]]:
    """Per case its key and every column of a column stream at once."""
    for key, _, columns in stream:
        yield key, dict(columns)


# ------------------------------------------------------------ reading
class FrameRuns:
    """Runs held in a DataFrame, read by case: ``case_columns(names)`` gives
    per case its key ``(vehicle, road, speed_kmh, speed_profile)`` and the
    columns ``names`` as arrays, ``case_column_stream(names)`` its key, its
    number of runs and those columns one ``(name, array)`` at a time (each
    array the reader's own), ``case_rows(picks)`` its key and the rows
    at the positions ``picks(n)`` gives for a case of ``n`` runs (None:
    every row), as :class:`FolderRuns` does from a folder."""

    def __init__(self, runs: pd.DataFrame):
        if "speed_profile" not in runs.columns:
            runs = runs.assign(speed_profile="")
        self.frame = runs
        self.columns = list(runs.columns)

    def _groups(self):
        return self.frame.groupby(list(CASE_COLUMNS), sort=False)

    def case_column_stream(self, names: Iterable[str]) -> Iterator[tuple[tuple, int, Iterator]]:
        names = list(names)
        for key, g in self._groups():
            # Copies: a reader may sort the arrays in place.
            yield key, len(g), ((n, g[n].to_numpy(copy=True)) for n in names)

    def case_columns(self, names: Iterable[str]) -> Iterator[tuple[tuple, dict[str, np.ndarray]]]:
        return _gathered(self.case_column_stream(names))

    def case_rows(self, picks) -> Iterator[tuple[tuple, pd.DataFrame]]:
        for key, g in self._groups():
            at = picks(len(g))
            yield key, g if at is None else g.iloc[at]


class FolderRuns:
    """The recorded chunks of a study folder, read by case and column as
    :class:`FrameRuns` reads a table: a case's runs are a run range, so
    only the chunks that hold it are opened, and only the columns asked
    for are read (:data:`CASE_READ_BYTES` at a time)."""

    def __init__(self, root: Path, study: Study, entries: dict[int, dict], chunk_size: int):
        self.root = Path(root)
        self.study = study
        self.entries = entries
        self.chunk_size = int(chunk_size)
        self.columns = self.schema().names if entries else []

    def files(self) -> list[Path]:
        """The recorded chunk files, in run order."""
        return [self.root / RUNS / chunk_name(k) for k in sorted(self.entries)]

    def schema(self):
        import pyarrow.parquet as pq

        return pq.read_schema(self.files()[0])

    def _spans(self) -> Iterator[tuple[int, tuple, list[tuple[Path, int, int]]]]:
        """Per case with recorded runs: its number, key and the (file, first
        row, end row) slices of the chunks that hold it."""
        draws, size = self.study.draws_per_case, self.chunk_size
        cases = self.study.cases()
        keys = list(cases[list(CASE_COLUMNS)].itertuples(index=False, name=None))
        for c, key in enumerate(keys):
            lo, hi = c * draws, (c + 1) * draws
            slices = []
            for k in range(lo // size, (hi - 1) // size + 1):
                if k in self.entries:
                    start = k * size
                    slices.append((self.root / RUNS / chunk_name(k), max(lo, start) - start,
                                   min(hi, start + int(self.entries[k]["rows"])) - start))
            if slices:
                yield c, key, slices

    def case_column_stream(self, names: Iterable[str]) -> Iterator[tuple[tuple, int, Iterator]]:
        names = list(names)
        for _, key, slices in self._spans():
            n = sum(b - a for _, a, b in slices)
            yield key, n, self._columns_of(slices, n, names)

    def _columns_of(self, slices, n: int, names: list[str]) -> Iterator[tuple[str, np.ndarray]]:
        """A case's columns one by one, read :data:`CASE_READ_BYTES` at a time
        (whole columns; one at least), so no more than one pass is held."""
        per_pass = max(1, CASE_READ_BYTES // max(1, 8 * n))
        for i in range(0, len(names), per_pass):
            part = names[i:i + per_pass]
            got: dict[str, np.ndarray] = {}
            at = 0
            for f, a, b in slices:
                piece = _read(f, part)
                for name in part:
                    values = piece.column(name).to_numpy()[a:b]
                    if name not in got:
                        got[name] = np.empty(n, dtype=values.dtype)
                    got[name][at:at + b - a] = values
                at += b - a
            for name in part:
                yield name, got.pop(name)

    def case_columns(self, names: Iterable[str]) -> Iterator[tuple[tuple, dict[str, np.ndarray]]]:
        return _gathered(self.case_column_stream(names))

    def case_rows(self, picks) -> Iterator[tuple[tuple, pd.DataFrame]]:
        for _, key, slices in self._spans():
            n = sum(b - a for _, a, b in slices)
            at = picks(n)
            if at is None:
                yield key, pd.concat([_read(f).slice(a, b - a).to_pandas() for f, a, b in slices], ignore_index=True)
                continue
            found, parts, first = [], [], 0
            for f, a, b in slices:
                mine = at[(at >= first) & (at < first + b - a)]
                if len(mine):
                    found.append(mine)
                    parts.append(_read(f).slice(a, b - a).take(mine - first).to_pandas())
                first += b - a
            pos = np.concatenate(found)
            by_pos = np.argsort(pos)
            # The rows in the order of the picks, as DataFrame.iloc gives them.
            order = by_pos[np.searchsorted(pos[by_pos], at)]
            yield key, pd.concat(parts, ignore_index=True).iloc[order].reset_index(drop=True)

    def table(self, columns=None, filters=None):
        """The recorded runs as one ``pyarrow.Table``, ``columns`` and the rows
        ``filters`` keeps (pyarrow's DNF list or an expression) only."""
        return self.dataset(filters=filters).to_table(columns=columns)

    def dataset(self, filters=None):
        """The recorded chunks as a ``pyarrow.dataset.Dataset`` (nothing read
        yet), filtered by ``filters`` when given."""
        import pyarrow.dataset as ds

        data = ds.dataset([str(f) for f in self.files()], format="parquet")
        return data if filters is None else data.filter(_expression(filters))


def _expression(filters):
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    if isinstance(filters, pc.Expression):
        return filters
    try:
        return pq.filters_to_expression(filters)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"filters: {exc}") from None


def _read(path: Path, columns=None):
    import pyarrow.parquet as pq

    return pq.ParquetFile(path).read(columns=columns, use_threads=False)
