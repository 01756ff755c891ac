"""The command line's main job, end to end."""

import subprocess
import sys

import pandas as pd

from rpms.cli import main


def test_simulate_command_writes_summary_plot_and_table(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path), "--length", "10"]) == 0
    out = capsys.readouterr().out
    assert "ISO 8608 C" in out and "0.8074" in out
    assert (tmp_path / "simulation.png").stat().st_size > 10_000
    df = pd.read_csv(tmp_path / "simulation.csv")
    assert len(df) == 1001 and "x3_m" in df.columns


def test_bump_quarter_car_and_modes(tmp_path, capsys):
    assert main(["simulate", "--vehicle", "quarter", "--road", "bump", "--speed", "30",
                 "--length", "8", "--out", str(tmp_path)]) == 0
    assert main(["modes"]) == 0
    assert "7.9533" in capsys.readouterr().out


def test_bad_input_exits_with_message(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "rpms.cli", "simulate", "--speed", "-5", "--out", str(tmp_path)],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "speed_kmh: must be positive" in proc.stderr
