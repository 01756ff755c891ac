"""How long ``rpms study`` takes to stop after Ctrl-C (SIGINT) part-way
through a study: the time from the signal to the process's exit, over
several attempts at random moments. The chunk in flight stops within a
block of runs (the binding looks at Python's signals every 20 ms while the
core works, and the core polls its stop flag between blocks), then the
command prints one line and exits 130, without reading the chunks back or
writing the answers.

Run: ``python benches/ctrl_c_latency.py [attempts] [chunk_size]``
"""

import json
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

STUDY = "[study]\ndraws = 100000\nspeeds_kmh = [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]\nlength_m = 25.0\n"


def one_stop(folder: Path, chunk_size: int, wait_s: float) -> float:
    """Seconds from SIGINT to exit, the signal sent ``wait_s`` after the
    first chunk is recorded."""
    f = folder / "s.toml"
    f.write_text(STUDY)
    out = folder / "o"
    proc = subprocess.Popen([sys.executable, "-m", "rpms.cli", "study", str(f), "--out", str(out), "--no-progress",
                             "--chunk-size", str(chunk_size)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        try:
            if json.loads((out / "manifest.json").read_text())["chunks"]:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.005)
    time.sleep(wait_s)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    took = time.perf_counter() - sent
    if proc.returncode != 130 or len(err.strip().splitlines()) != 1:
        raise SystemExit(f"unexpected stop (exit {proc.returncode}): {err}")
    return took


if __name__ == "__main__":
    attempts = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    chunk_size = int(sys.argv[2]) if len(sys.argv) > 2 else 4096
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        times = []
        for i in range(attempts):
            (Path(tmp) / str(i)).mkdir()
            times.append(one_stop(Path(tmp) / str(i), chunk_size, float(rng.uniform(0.0, 3.0))))
    print(f"Ctrl-C to exit, chunk size {chunk_size}, {attempts} attempts: median {statistics.median(times):.2f} s, "
          f"max {max(times):.2f} s ({', '.join(f'{t:.2f}' for t in times)})")
