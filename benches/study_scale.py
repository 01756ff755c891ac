"""Studies at scale: memory, rate and resume of ``rpms study`` on the paper
case (10 speeds, 10 to 100 km/h, 25 m at 1 cm, standard metrics on) as the
number of runs grows.

Each size runs in a process of its own, so that its peak resident memory
is its own:

- ``engine``: the batch engine alone (``_core.Batch.run_range`` over the
  study's chunks, results dropped), then, in the same process, the study
  itself (``run_study`` into a fresh folder: chunks written, journalled and
  released) and its streamed summary; the ratio of the two rates is the
  study's share of the engine's rate;
- the peak memory of each size, and their ratio to the first size's;
- ``--kill``: ``rpms study`` on the largest size killed (SIGKILL) once 60 %
  of its chunks are recorded, then resumed; its dataset is compared file by
  file (SHA-256) with the uninterrupted run's;
- ``--dask``: the same study on a local Dask cluster (2 worker processes, 1
  thread each) writing into the shared folder; the client's peak memory at
  each size, and the dataset compared with the local run's.

Run from the repository root::

    python benches/study_scale.py out/scale                      # 10^6 and 5 x 10^6 runs
    python benches/study_scale.py out/scale --sizes 1e6 1e7 --kill
    python benches/study_scale.py out/scale --sizes 1e6 4e6 --dask
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

SPEEDS = tuple(float(v) for v in range(10, 101, 10))
THREADS = 2
#: Pairs of (engine alone, study) timed one after the other on the first size.
PAIRS = 3


def study_of(runs: int):
    from rpms.study import Study

    return Study(draws=runs // len(SPEEDS), speeds_kmh=SPEEDS)


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child(runs: int, out: str, engine: bool) -> dict:
    """One size, in this process: the study and its streamed summary; with
    ``engine``, :data:`PAIRS` pairs of the engine alone and the study, one
    after the other (the machine's speed drifts within a minute, so only
    runs side by side compare)."""
    from rpms.study import build_batch, run_study
    from rpms.study.defaults import DEFAULT_CHUNK_SIZE

    study = study_of(runs)
    n = study.n_runs
    got: dict = {"runs": n, "pairs": []}
    batch = build_batch(study) if engine else None
    for _ in range(PAIRS if engine else 1):
        pair = {}
        if engine:
            t0 = time.perf_counter()
            for s in range(0, n, DEFAULT_CHUNK_SIZE):
                batch.run_range(s, min(n, s + DEFAULT_CHUNK_SIZE), THREADS)
            pair["engine"] = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        res = run_study(study, out, threads=THREADS, progress=False, new=True)
        pair["study"] = n / (time.perf_counter() - t0)
        got["pairs"].append(pair)
    got["study_rate"] = float(np.median([p["study"] for p in got["pairs"]]))
    got["study_peak_mib"] = peak_mib()
    t0 = time.perf_counter()
    res.summary()
    got["summary_s"] = time.perf_counter() - t0
    got["peak_mib"] = peak_mib()
    return got


def dask_child(runs: int, out: str) -> dict:
    import distributed

    from rpms.study import run_study

    study = study_of(runs)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        t0 = time.perf_counter()
        res = run_study(study, out, threads=1, progress=False, new=True, client=client)
        rate = study.n_runs / (time.perf_counter() - t0)
    return {"runs": study.n_runs, "complete": res.complete, "rate": rate, "client_peak_mib": peak_mib()}


def in_process(*args: str) -> dict:
    line = subprocess.run([sys.executable, __file__, *args], check=True, stdout=subprocess.PIPE, text=True).stdout
    return json.loads(line.strip().splitlines()[-1])


def checksums(out: Path) -> dict[int, str]:
    from rpms.study.storage import recorded

    return {k: e["sha256"] for k, e in recorded(out).items()}


def verify(out: Path) -> None:
    """Every recorded chunk's file has the SHA-256 its journal entry says."""
    from rpms.study.dataset import RUNS, chunk_name, file_sha256

    for k, digest in checksums(out).items():
        if file_sha256(out / RUNS / chunk_name(k)) != digest:
            raise SystemExit(f"{out}: chunk {k} does not match its journal entry")


def kill_and_resume(runs: int, out: Path, reference: Path) -> None:
    from rpms.study.defaults import DEFAULT_CHUNK_SIZE
    from rpms.study.storage import recorded

    study = study_of(runs)
    toml = out.with_suffix(".toml")
    study.to_toml(toml)
    total = -(-study.n_runs // DEFAULT_CHUNK_SIZE)
    cmd = [sys.executable, "-m", "rpms.cli", "study", str(toml), "--out", str(out), "--threads", str(THREADS),
           "--no-progress", "--no-sensitivity", "--new"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    while proc.poll() is None and len(recorded(out) if (out / "manifest.json").exists() else {}) < 0.6 * total:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    at = len(recorded(out))
    t0 = time.perf_counter()
    subprocess.run(cmd[:-1], check=True, stdout=subprocess.DEVNULL)
    print(f"kill -9 at {at} of {total} chunks ({100 * at / total:.0f} %), resumed in {time.perf_counter() - t0:.0f} s")
    verify(out)
    same = checksums(out) == checksums(reference)
    print(f"resumed dataset {'identical to' if same else 'DIFFERS from'} the uninterrupted run's "
          f"({len(checksums(out))} chunks, SHA-256 each)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e6, 5e6])
    ap.add_argument("--kill", action="store_true")
    ap.add_argument("--dask", action="store_true")
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--dask-child", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--engine", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    out = Path(args.out)
    if args.child:
        print(json.dumps(child(int(args.child), args.out, args.engine)))
        return
    if args.dask_child:
        print(json.dumps(dask_child(int(args.dask_child), args.out)))
        return
    out.mkdir(parents=True, exist_ok=True)
    print(f"paper case, {len(SPEEDS)} speeds, 25 m, standard metrics on, {THREADS} threads, {os.cpu_count()} cores")
    first = None
    for i, size in enumerate(args.sizes):
        r = in_process(str(out / f"local-{int(size)}"), "--child", str(size), *(["--engine"] if i == 0 else []))
        first = first or r
        print(f"{r['runs']:>11,} runs: study {r['study_rate']:,.0f} runs/s, peak {r['peak_mib']:.0f} MiB "
              f"({r['peak_mib'] / first['peak_mib']:.2f} x the first size's; {r['study_peak_mib']:.0f} MiB before "
              f"the summary), summary {r['summary_s']:.1f} s; rate {100 * r['study_rate'] / first['study_rate']:.0f} "
              "% of the first size's", flush=True)
        for p in r["pairs"]:
            if "engine" in p:
                print(f"    side by side: engine alone {p['engine']:,.0f} runs/s, study {p['study']:,.0f} runs/s "
                      f"= {100 * p['study'] / p['engine']:.0f} %", flush=True)
        if "engine" in r["pairs"][0]:
            share = np.median([p["study"] / p["engine"] for p in r["pairs"]])
            print(f"    the study makes {100 * share:.0f} % of the engine's rate (median of {len(r['pairs'])} pairs)",
                  flush=True)
    largest = int(args.sizes[-1])
    verify(out / f"local-{largest}")
    if args.kill:
        kill_and_resume(largest, out / f"killed-{largest}", out / f"local-{largest}")
    if args.dask:
        for size in args.sizes:
            r = in_process(str(out / f"dask-{int(size)}"), "--dask-child", str(size))
            same = checksums(out / f"dask-{int(size)}") == checksums(out / f"local-{int(size)}")
            print(f"{r['runs']:>11,} runs on Dask (2 workers): {r['rate']:,.0f} runs/s, client peak "
                  f"{r['client_peak_mib']:.0f} MiB, dataset {'identical to' if same else 'DIFFERS from'} the local "
                  "run's", flush=True)


if __name__ == "__main__":
    main()
