"""The study folder: Parquet chunks of runs and the manifest that lists
them, each published atomically (temporary name, fsync, rename)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..sensors import Sensors
from .._io import publish as _publish
from .description import FORMAT, METRIC_COLUMNS, Study

MANIFEST = "manifest.json"


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"out: cannot read {path}: {exc}") from None


class _Store:
    """A study folder: chunk files plus the manifest that lists them."""

    def __init__(self, root: Path, study: Study, chunk_size: int, new: bool):
        from .. import __version__

        self.root = root
        self.study = study
        root.mkdir(parents=True, exist_ok=True)
        for stale in root.glob(".*.tmp"):
            stale.unlink()
        path = root / MANIFEST
        digest = study.config_hash()
        if path.exists() and not new:
            m = _read_json(path)
            if m.get("config_hash") != digest:
                raise ValueError(
                    f"out: {root} holds a different study (config hash {m.get('config_hash', '?')[:12]}, "
                    f"this one {digest[:12]}); use a new folder or pass new=True (--new) to start over"
                )
            self.manifest = m
        else:
            for old in root.glob("chunk-*.parquet"):
                old.unlink()
            self.manifest = {
                "format": FORMAT,
                "config_hash": digest,
                "config": study.config(),
                "study_toml": study.to_dict(),
                "seed": int(study.seed),
                "rpms_version": __version__,
                "n_runs": study.n_runs,
                "chunk_size": chunk_size,
                "chunks": {},
            }
            self._write_manifest()
        self.chunk_size = int(self.manifest["chunk_size"])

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
        return str(k) in self.manifest["chunks"] and self._read_chunk(k) is not None

    def publish(self, k: int, table: pd.DataFrame) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        _publish(self._file(k), lambda tmp: pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp))
        self.manifest["chunks"][str(k)] = {"file": self._file(k).name, "rows": len(table)}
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


def _chunk_table(study: Study, out: dict) -> pd.DataFrame:
    cols = {"run": out["run"].astype(np.int64), "case": out["case"].astype(np.int32)}
    cols["draw"] = (cols["run"] % study.draws_per_case).astype(np.int32)
    for i, name in enumerate(Sensors.drawn_terms()):
        cols[name] = out["drawn"][:, i]
    for name in METRIC_COLUMNS:
        cols[name] = out[name]
    cols["acc_saturated"] = out["acc_saturated"].astype(np.int32)
    cols["laser_out_of_range"] = out["laser_out_of_range"].astype(np.int32)
    return pd.DataFrame(cols)


def _empty_out() -> dict:
    z = np.zeros(0)
    return {"run": z.astype(np.uint64), "case": z.astype(np.uint32), "drawn": np.zeros((0, 6)),
            **{m: z for m in METRIC_COLUMNS}, "acc_saturated": z.astype(np.uint32),
            "laser_out_of_range": z.astype(np.uint32)}
