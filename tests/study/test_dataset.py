"""A study folder as a Parquet dataset: read with no rpms code, read in part
or lazily, summarised and sampled by streaming one case at a time (equal to
the in-memory answers), chunks published at a constant cost, journal torn
by a kill, and cluster workers writing their own chunks."""

import json

import numpy as np
import pandas as pd
import pyarrow.compute as pc
import pytest

import rpms
from rpms.study import Study, load_study, run_study, sensitivity, sobol_indices, summarize
from rpms.study import dataset
from rpms.study.dataset import JOURNAL, RUNS, chunk_name, file_sha256
from rpms.study.storage import recorded

TEN_M = rpms.MeasuringAlgorithm(cutoff_wavelength=10.0)
#: Three cases of 70 runs in chunks of 29: cases straddle chunks, chunks
#: straddle cases.
STUDY = Study(draws=70, speeds_kmh=(30.0, 60.0, 90.0), length=12.0, algorithm=TEN_M)
CHUNK = 29


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("dataset") / "s"
    res = run_study(STUDY, out, chunk_size=CHUNK, progress=False)
    assert res.complete
    return out


@pytest.fixture(scope="module")
def in_memory():
    return run_study(STUDY, progress=False)


def checksums(out):
    return {k: e["sha256"] for k, e in recorded(out).items()}


def test_the_runs_folder_reads_with_pyarrow_and_polars_alone(folder, in_memory):
    import polars as pl
    import pyarrow.dataset as ds

    expected = in_memory.runs
    table = ds.dataset(folder / RUNS, format="parquet").to_table().to_pandas().sort_values("run", ignore_index=True)
    pd.testing.assert_frame_equal(table, expected, check_dtype=False)
    scanned = pl.scan_parquet(folder / RUNS).sort("run").collect()
    assert scanned.columns == list(expected.columns) and scanned.height == len(expected)
    np.testing.assert_array_equal(scanned["rms_error_mm"].to_numpy(), expected.rms_error_mm.to_numpy())
    assert scanned["road"].to_list() == expected.road.tolist()
    assert scanned.filter(pl.col("speed_kmh") == 60.0).height == STUDY.draws_per_case
    assert pd.read_parquet(folder / RUNS).shape == expected.shape


def test_the_folder_loads_whole_in_part_and_lazily(folder, in_memory):
    expected = in_memory.runs
    pd.testing.assert_frame_equal(load_study(folder).runs, expected)
    part = load_study(folder, columns=["run", "speed_kmh", "rms_error_mm"], filters=[("case", "==", 1)]).runs
    pd.testing.assert_frame_equal(part, expected.loc[expected.case == 1, ["run", "speed_kmh", "rms_error_mm"]]
                                  .reset_index(drop=True))
    data = load_study(folder, lazy="arrow", filters=[("speed_kmh", ">", 50.0)], columns=["run", "speed_kmh", "max_error_mm"])
    got = data.to_table().to_pandas()
    assert list(got.columns) == ["run", "speed_kmh", "max_error_mm"] and got.run.tolist() == list(range(70, 210))
    with pytest.raises(ValueError, match="^columns: a lazy dataset's filters may use only the columns it keeps"):
        load_study(folder, lazy="arrow", filters=[("speed_kmh", ">", 50.0)], columns=["run"])
    whole = load_study(folder, lazy="arrow")
    assert whole.count_rows() == 210 and whole.to_table(columns=["run"], filter=pc.field("case") == 0).num_rows == 70
    frame = load_study(folder, lazy="dask", columns=["run", "case"], filters=[("case", ">=", 2)])
    assert frame.compute().run.tolist() == list(range(140, 210))
    with pytest.raises(ValueError, match="^lazy: "):
        load_study(folder, lazy="polars")
    with pytest.raises(ValueError, match="^columns: no column 'nope'"):
        load_study(folder, lazy="arrow", columns=["nope"])


def test_the_streamed_summary_equals_the_in_memory_one_exactly(folder, in_memory, monkeypatch):
    expected = summarize(in_memory.runs)
    streamed = load_study(folder).summary()
    pd.testing.assert_frame_equal(streamed, expected, check_exact=True)
    # One column per pass (as for a case too large to read at once): the same figures.
    monkeypatch.setattr(dataset, "CASE_READ_BYTES", 8)
    pd.testing.assert_frame_equal(load_study(folder).summary(), expected, check_exact=True)
    assert streamed.runs.tolist() == [70, 70, 70]


def test_the_summary_sorts_its_own_copies_never_the_callers_table(in_memory):
    runs = in_memory.runs
    before = runs.copy()
    summarize(runs)
    pd.testing.assert_frame_equal(runs, before, check_exact=True)


def test_a_cases_columns_stream_one_pass_at_a_time(folder, monkeypatch):
    """With room for one column per pass, a case's columns come one by one,
    each released before the next is read."""
    src = load_study(folder).source()
    reads = []
    real = dataset._read
    monkeypatch.setattr(dataset, "_read", lambda path, columns=None: reads.append(tuple(columns)) or real(path, columns))
    monkeypatch.setattr(dataset, "CASE_READ_BYTES", 8)
    names = ["rms_error_mm", "max_error_mm", "draw"]
    key, n, columns = next(src.case_column_stream(names))
    assert n == 70 and reads == []
    for name, x in columns:
        assert len(x) == n and set(reads) == {(name,)}
        reads.clear()
    expected = next(dataset.FrameRuns(load_study(folder).runs).case_columns(names))
    got = next(src.case_columns(names))
    assert got[0] == expected[0] == key
    for name in names:
        np.testing.assert_array_equal(got[1][name], expected[1][name])


def test_the_streamed_sensitivity_sample_is_the_in_memory_one(folder, in_memory):
    runs = in_memory.runs
    src = load_study(folder).source()

    def picks(n):
        return np.random.RandomState(3).choice(n, size=50, replace=False)

    for (key, got), (_, g) in zip(src.case_rows(picks), runs.groupby(["vehicle", "road", "speed_kmh"], sort=False)):
        pd.testing.assert_frame_equal(got, g.sample(n=50, random_state=3).reset_index(drop=True))
    pd.testing.assert_frame_equal(sensitivity(load_study(folder), max_samples=60, seed=3),
                                  sensitivity(runs, max_samples=60, seed=3), check_exact=True)


def test_streamed_sobol_indices_equal_the_in_memory_ones(tmp_path):
    from rpms.sensors.models import LaserSensor, Sensors, Uniform

    sensors = Sensors(laser=LaserSensor(scale_error=Uniform(-0.03, 0.03)))
    study = Study(draws=32, speeds_kmh=(40.0, 80.0), sensors=sensors, length=10.0, algorithm=TEN_M, plan="sobol")
    in_folder = run_study(study, tmp_path / "s", chunk_size=37, progress=False)
    pd.testing.assert_frame_equal(sobol_indices(load_study(tmp_path / "s")), sobol_indices(run_study(study, progress=False)),
                                  check_exact=True)
    assert in_folder.complete


def test_publishing_a_chunk_appends_one_line_and_leaves_the_manifest(tmp_path):
    out = tmp_path / "s"
    run_study(STUDY, out, chunk_size=CHUNK, max_chunks=1, progress=False)
    manifest = (out / "manifest.json").read_bytes()
    stat = (out / "manifest.json").stat()
    run_study(STUDY, out, chunk_size=CHUNK, max_chunks=3, progress=False)
    assert (out / "manifest.json").read_bytes() == manifest
    assert (out / "manifest.json").stat().st_mtime_ns == stat.st_mtime_ns
    lines = (out / JOURNAL).read_text().splitlines()
    assert [json.loads(line)["chunk"] for line in lines] == [0, 1, 2, 3]
    assert sorted(p.name for p in (out / RUNS).iterdir()) == [chunk_name(k) for k in range(4)]
    for line in lines:
        e = json.loads(line)
        assert file_sha256(out / RUNS / chunk_name(e["chunk"])) == e["sha256"]
        assert (out / RUNS / chunk_name(e["chunk"])).stat().st_size == e["bytes"]


def test_a_journal_line_torn_by_a_kill_is_cut_and_its_chunk_computed_again(tmp_path, folder):
    out = tmp_path / "s"
    run_study(STUDY, out, chunk_size=CHUNK, max_chunks=3, progress=False)
    text = (out / JOURNAL).read_text()
    torn = text[:text.rindex("\n", 0, len(text) - 1) + 1] + text.splitlines()[-1][:20]  # the last line cut short
    (out / JOURNAL).write_text(torn)
    assert sorted(recorded(out)) == [0, 1]
    assert (out / JOURNAL).read_text().endswith("\n")  # cut back to whole lines
    assert run_study(STUDY, out, chunk_size=CHUNK, progress=False).complete
    assert checksums(out) == checksums(folder)


def test_a_folder_of_the_earlier_layout_is_refused_until_new(tmp_path, in_memory):
    out = tmp_path / "s"
    run_study(STUDY, out, chunk_size=CHUNK, progress=False)
    m = json.loads((out / "manifest.json").read_text())
    del m["layout"]
    (out / "manifest.json").write_text(json.dumps(m))
    for attempt in (lambda: run_study(STUDY, out, progress=False), lambda: load_study(out)):
        with pytest.raises(ValueError, match="^out: .*earlier folder layout"):
            attempt()
    assert run_study(STUDY, out, progress=False, new=True).complete
    pd.testing.assert_frame_equal(load_study(out).runs, in_memory.runs)


def test_stale_chunks_in_a_folder_without_manifest_do_not_join_the_dataset(tmp_path, folder):
    out = tmp_path / "s"
    (out / RUNS).mkdir(parents=True)
    (out / RUNS / chunk_name(9)).write_bytes((folder / RUNS / chunk_name(1)).read_bytes())
    run_study(STUDY, out, chunk_size=CHUNK, progress=False)
    assert sorted(p.name for p in (out / RUNS).iterdir()) == sorted(p.name for p in (folder / RUNS).iterdir())


def test_a_chunk_a_worker_wrote_where_the_client_cannot_see_it_stops_the_study(tmp_path):
    from rpms.study.storage import _Store

    out = tmp_path / "s"
    run_study(STUDY, out, chunk_size=CHUNK, max_chunks=1, progress=False)
    store = _Store(out, STUDY, json.loads((out / "manifest.json").read_text()))
    with pytest.raises(ValueError, match="^out: chunk 5 was written by a worker but is not in .* share"):
        store.record({"chunk": 5, "rows": CHUNK, "bytes": 1000, "sha256": "0" * 64})
    assert sorted(recorded(out)) == [0]


def test_dask_workers_write_their_own_chunks_bitwise_as_a_local_run(tmp_path, folder, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from rpms.study import engine

    received = []
    real = engine._Store.record
    monkeypatch.setattr(engine._Store, "record", lambda self, entry: (received.append(entry), real(self, entry))[1])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = run_study(STUDY, tmp_path / "d", chunk_size=CHUNK, progress=False, client=client)
    assert res.complete
    # The client received each chunk's entry only (name, rows, bytes, checksum), never its table.
    assert sorted(e["chunk"] for e in received) == list(range(8))
    assert all(set(e) == {"chunk", "rows", "bytes", "sha256"} for e in received)
    assert checksums(tmp_path / "d") == checksums(folder)
    for k in range(8):
        assert (tmp_path / "d" / RUNS / chunk_name(k)).read_bytes() == (folder / RUNS / chunk_name(k)).read_bytes()
