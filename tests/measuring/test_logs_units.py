"""Units of real logs: the shipped example with one column rescaled the way
loggers get it wrong (laser in m under ``laser_mm``, distance in ft, speed
in mph) is refused naming the unit to set, and with that unit set gives the
example's IRI; real runs the checks must let through (the smoothest roads,
a laser zeroed at mid-range, a step in the road) pass."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rpms
from rpms.cli import main
from rpms.measuring.logs import LogChecks, SensorLog, check_log, read_log
from rpms.sensors.models import Sensors

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "logs" / "example_run.csv"
#: The example's IRI (m/km) as measured, and the true road's.
EXAMPLE_IRI, TRUE_IRI = 9.168, 9.155


def rescaled(path: Path, column: str, factor: float) -> Path:
    log = pd.read_csv(EXAMPLE)
    log[column] = log[column] * factor
    log.to_csv(path, index=False, float_format="%.8f")
    return path


def measured_iri(capsys, log: Path, out: Path, *extra) -> tuple[int, float | None, str]:
    capsys.readouterr()
    code = main(["measure", str(log), "--out", str(out), *extra])
    captured = capsys.readouterr()
    found = re.search(r"IRI +(\d+\.\d+) m/km overall", captured.out)
    return code, float(found.group(1)) if found else None, captured.err


@pytest.mark.parametrize("column, factor, flag, unit", [
    ("laser_mm", 1e-3, "--laser-unit", "m"),
    ("distance_m", 1 / 0.3048, "--distance-unit", "ft"),
    ("speed_kmh", 1 / 1.609344, "--speed-unit", "mph"),
], ids=["laser-in-m", "distance-in-ft", "speed-in-mph"])
def test_a_column_in_another_unit_is_refused_and_its_flag_gives_the_true_iri(tmp_path, capsys, column, factor,
                                                                             flag, unit):
    log = rescaled(tmp_path / "run.csv", column, factor)
    code, iri, err = measured_iri(capsys, log, tmp_path / "out")
    assert code == 2 and iri is None, err
    assert f"{flag} {unit}" in err and str(log) in err and not (tmp_path / "out").exists()
    code, iri, err = measured_iri(capsys, log, tmp_path / "out", flag, unit)
    assert code == 0 and err == ""
    assert iri == pytest.approx(EXAMPLE_IRI, abs=0.002) and abs(iri / TRUE_IRI - 1) < 0.01


def _simulated_log(gd_n0: float, speed_kmh: float) -> SensorLog:
    car = rpms.HalfCar.paper()
    road = rpms.Road.iso8608(None, gd_n0=gd_n0, length=60.0 + car.wheelbase + 5.0, seed=3)
    m = rpms.simulate_measurement(car, road, speed_kmh, sensors=Sensors.perfect(), seed=1, run=0, distance=60.0)
    r = m.readings
    return SensorLog(r.acceleration, r.laser, r.time, r.distance, None, name="sim")


@pytest.mark.parametrize("speed_kmh", [10.0, 100.0])
def test_the_smoothest_roads_pass_the_laser_spread_floor(speed_kmh):
    # Gd(n0) 1e-6 m^3: a sixteenth of ISO 8608 class A's mean, the floor's own reference run.
    log = _simulated_log(1e-6, speed_kmh)
    lo, hi = np.percentile(log.laser, [1, 99])
    assert hi - lo > 5 * LogChecks().laser_span_m[0]
    check_log(log)


def test_a_laser_zeroed_at_mid_range_and_a_step_in_the_road_pass(tmp_path):
    zeroed = pd.read_csv(EXAMPLE)
    zeroed["laser_mm"] -= 300.0
    zeroed.to_csv(tmp_path / "zeroed.csv", index=False, float_format="%.6f")
    assert check_log(read_log(tmp_path / "zeroed.csv")).warnings == ()
    # A 40 mm kerb-like rise in the road halfway: the laser reads 40 mm less from there (a jump, not a unit).
    step = pd.read_csv(EXAMPLE)
    step.loc[7500:, "laser_mm"] -= 40.0
    step.to_csv(tmp_path / "step.csv", index=False, float_format="%.6f")
    stats = check_log(read_log(tmp_path / "step.csv"))
    assert len(stats.warnings) == 1 and "1 laser jump" in stats.warnings[0]


def test_the_agreement_bound_is_a_check_and_a_speed_within_it_passes(tmp_path):
    # A wheel-speed column reading 5 % high (tyre wear, pressure) is real.
    high = rescaled(tmp_path / "high.csv", "speed_kmh", 1.05)
    check_log(read_log(high))
    with pytest.raises(ValueError, match=r"^speed: .*disagree by more than the 3 %"):
        check_log(read_log(high), LogChecks(speed_agreement=0.03))
    with pytest.raises(ValueError, match=r"^speed_agreement: must be below 1 \(a fraction"):
        LogChecks(speed_agreement=10.0)


def test_a_stop_in_a_time_sampled_log_is_no_unit_switch():
    # 1 kHz: 60 km/h, braking at 3 m/s^2 to 2 s at walking pace (0.05 m/s;
    # the distance must keep increasing), away at 2 m/s^2. Near the stop the
    # distance steps shrink by 3.3 (ft to m) within a block, but the level
    # does not hold.
    dt, cruise, crawl = 1e-3, 60 / 3.6, 0.05
    braking = np.maximum(cruise - 3.0 * dt * np.arange(1, 6000), crawl)[:5540]
    away = np.maximum(np.minimum(2.0 * dt * np.arange(1, 9000), cruise), crawl)[:8334]
    v = np.concatenate([np.full(3000, cruise), braking, np.full(2000, crawl), away, np.full(3000, cruise)])
    t = np.arange(v.size) * dt
    s = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)))
    rng = np.random.default_rng(0)
    log = SensorLog(9.80665 + rng.normal(0.0, 0.5, v.size), 0.3 + rng.normal(0.0, 5e-5, v.size), t, s, v)
    stats = check_log(log)
    assert len(stats.warnings) == 1 and stats.warnings[0].startswith("speed: the per-sample speed")
