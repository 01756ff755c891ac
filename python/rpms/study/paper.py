"""The seed paper's study, reproduced and extended: ``rpms paper``.

The paper's car with the paper's sensor errors over a 25 m ISO 8608 patch
(the same road at every speed), at every 10 km/h from 10 to 100, with a
Monte Carlo sample of sensor-error draws at each speed. Draw ``i`` uses run
index ``i`` at every speed (the same sensor unit driven at each speed).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rpms import _validation
from rpms.metrics import correlation
from rpms.io.config import fields_from, refuse_unknown, table_of
from rpms.io.files import Outputs
from rpms.measuring.system import measure_draws, simulate_measurement
from rpms.measuring.algorithm import MeasuringAlgorithm
from rpms.roads.road import ISO_8608_GD_N0, Road
from rpms.sensors.models import Sensors
from rpms.vehicles.simulation import METHODS, simulate
from rpms.study import RoadSpec, Study, run_study
from rpms.vehicles.models import HalfCar

#: The seed's Table 4 (distance domain) and Table 5 (frequency domain).
PAPER_TABLE_4 = {30: (0.9012, 97.175), 60: (0.9443, 97.039), 100: (0.9484, 97.027)}
PAPER_TABLE_5 = {30: (0.3684, 97.18), 60: (0.3891, 97.05), 100: (0.3923, 97.03)}
#: The seed's agreement at 10 km/h (its Figure 13).
PAPER_AGREEMENT_10KMH = 97.8
METRICS = ("correlation_pct", "rms_error_mm", "max_error_mm", "spectral_error_mm",
           "spectral_correlation_pct", "waveband_correlation_pct", "certification_pct", "iri_error_pct")


#: The PaperStudy fields that only the paper report needs: the ``[paper]``
#: table of a study file, with its TOML key names.
PAPER_KEYS = {"cutoff_sweep": "cutoff_sweep_m"}
#: Keys of the former paper-only layout, and where they live now.
_MOVED = {"study.road_class": "[[roads]] class", "study.road_seed": "[[roads]] seed",
          "study.cutoff_sweep_m": "[paper] cutoff_sweep_m", "vehicle": '[vehicles.paper] with model = "half"'}


@dataclass(frozen=True)
class PaperStudy:
    """Settings of the study; every field has the paper's default.

    On file it is a study file (:mod:`rpms.study.description`: one ``[[roads]]``
    class road, one half car in ``[vehicles.NAME]``, no speed profiles)
    plus a ``[paper]`` table for what only the report needs
    (``cutoff_sweep_m``). Keys a file leaves out take the paper's defaults.
    """

    road_class: str = "C"
    length: float = 25.0  #: measured patch, m
    speeds_kmh: tuple[float, ...] = tuple(range(10, 101, 10))
    draws: int = 100  #: sensor-error draws per speed
    seed: int = 0  #: seeds the sensor draws
    road_seed: int = 0  #: seeds the random road
    vehicle: HalfCar = field(default_factory=HalfCar.paper)
    sensors: Sensors = field(default_factory=Sensors.paper)
    algorithm: MeasuringAlgorithm = field(default_factory=lambda: MeasuringAlgorithm(cutoff_wavelength=20.0))
    method: str = "rk4"
    cutoff_sweep: tuple[float, ...] = (10.0, 20.0)  #: extra cut-offs reported, m (none longer than the record)

    def __post_init__(self):
        if self.road_class not in ISO_8608_GD_N0:
            raise ValueError(f"road_class: expected one of {''.join(ISO_8608_GD_N0)}, got {self.road_class!r}")
        _validation.positive("length", self.length)
        if not self.speeds_kmh:
            raise ValueError("speeds_kmh: needs at least one speed")
        for v in self.speeds_kmh:
            _validation.positive("speeds_kmh", v)
        _validation.count("draws", self.draws, 1)
        for nm in ("seed", "road_seed"):
            _validation.count(nm, getattr(self, nm))
        if self.method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {self.method!r}")
        if not isinstance(self.vehicle, HalfCar):
            raise TypeError(f"vehicle: rpms paper drives a HalfCar, got {type(self.vehicle).__name__}")
        if not isinstance(self.cutoff_sweep, (tuple, list)):
            raise TypeError(f"cutoff_sweep: expected a tuple of wavelengths (m), got {self.cutoff_sweep!r}")
        object.__setattr__(self, "cutoff_sweep", tuple(_validation.positive("cutoff_sweep", c) for c in self.cutoff_sweep))
        object.__setattr__(self, "speeds_kmh", tuple(self.speeds_kmh))

    def road(self) -> Road:
        """The road of every speed: the study's road with a lead for the wheelbase."""
        return self.to_study().roads[0].build(self.length + self.vehicle.wheelbase + 0.05)

    def replace(self, **changes) -> PaperStudy:
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------- as a study file
    def to_study(self) -> Study:
        """The study part: one class road, the half car, every speed."""
        return Study(roads=(RoadSpec(road_class=self.road_class, seed=self.road_seed),),
                     vehicles=(("paper", self.vehicle),), speeds_kmh=self.speeds_kmh, sensors=self.sensors,
                     algorithm=self.algorithm, draws=self.draws, seed=self.seed, length=self.length,
                     method=self.method)

    @classmethod
    def from_study(cls, study: Study, **paper) -> PaperStudy:
        """The paper study of ``study`` (one class road of waviness 2, one
        half car, constant speeds, random draws) and the ``paper`` fields."""
        if len(study.roads) != 1 or len(study.vehicles) != 1:
            raise ValueError("roads: rpms paper runs one road and one vehicle "
                             f"(got {len(study.roads)} and {len(study.vehicles)}); use rpms study for more")
        road, (name, car) = study.roads[0], study.vehicles[0]
        if road.road_class is None or road.waviness != 2.0:
            raise ValueError(f"roads.{road.name}: rpms paper needs an ISO 8608 class road of waviness 2")
        if not isinstance(car, HalfCar):
            raise ValueError(f'vehicles.{name}.model: rpms paper drives the half car, got "{car.model_kind}"')
        if study.speed_profiles or study.plan != "random":
            raise ValueError("speed_profiles: rpms paper runs constant speeds with random draws; use rpms study")
        return cls(road_class=road.road_class, length=study.length, speeds_kmh=study.speeds_kmh, draws=study.draws,
                   seed=study.seed, road_seed=road.seed, vehicle=car, sensors=study.sensors,
                   algorithm=study.algorithm, method=study.method, **paper)

    def to_dict(self) -> dict:
        """The study file as a TOML-shaped dict: the study's sections plus [paper]."""
        return {**self.to_study().to_dict(), "paper": table_of(self, PAPER_KEYS, skip=_study_fields())}

    def to_toml(self, path) -> None:
        """Writes the study file that :meth:`from_toml` reads back as this study."""
        from rpms.io.files import publish
        from rpms.io.toml import dumps

        text = dumps(self.to_dict())
        publish(path, lambda tmp: tmp.write_text(text))

    @classmethod
    def from_toml(cls, path) -> PaperStudy:
        """Reads a study file (see the class docstring and
        ``examples/paper_study.toml``); unknown keys are refused by name."""
        from rpms.io.toml import load

        return cls.from_dict(load(path))

    @classmethod
    def from_dict(cls, data: dict) -> PaperStudy:
        from rpms.study.description import SENSOR_SECTIONS, study_from_dict

        refuse_unknown("", data, {"study", "roads", "speed_profiles", "vehicles", "algorithm", "paper",
                                  *SENSOR_SECTIONS, "vehicle"})
        table = data.get("study", {})
        refuse_unknown("study.", table, set(table))  # a table, or TypeError naming it
        for path, where in _MOVED.items():
            section, _, key = path.partition(".")
            if section in data and (not key or key in data[section]):
                raise ValueError(f"{path}: the paper study file is a study file now; give this as {where} "
                                 "(see examples/paper_study.toml)")
        paper = fields_from("paper.", data.get("paper", {}), cls, PAPER_KEYS, skip=_study_fields())
        defaults = cls().to_dict()
        merged = {k: v for k, v in data.items() if k != "paper"}
        merged["study"] = {**defaults["study"], **table}
        for key in ("roads", "vehicles"):
            merged.setdefault(key, defaults[key])
        return cls.from_study(study_from_dict(merged), **paper)


def _study_fields() -> tuple[str, ...]:
    """The PaperStudy fields that live in the study file's sections."""
    return tuple(f.name for f in dataclasses.fields(PaperStudy) if f.name not in PAPER_KEYS)


# ------------------------------------------------------------------ run
@dataclass(frozen=True, eq=False)
class PaperResult:
    study: PaperStudy
    summary: pd.DataFrame  #: one row per speed
    runs: pd.DataFrame  #: one row per (speed, draw): drawn terms and metrics
    budget: pd.DataFrame  #: RMS error (mm) per speed with one error term alone at its limit
    sweep: pd.DataFrame  #: medians at other cut-off wavelengths
    examples: dict  #: speed -> Measurement (draw 0), for figures
    complete: bool = True  #: False when interrupted


def _percentiles(values: np.ndarray, name: str) -> dict[str, float]:
    return {name: float(np.median(values)), f"{name}_p5": float(np.percentile(values, 5)),
            f"{name}_p95": float(np.percentile(values, 95))}


def _limit_columns(runs: pd.DataFrame, sim) -> dict:
    """Shares of a speed's runs whose accelerometer saturated or whose laser
    left its range, and the least tyre force of the case (N, static load
    included): below zero the linear car pulls the road, i.e. a tyre would
    have lifted off, which the model does not represent."""
    least = float(sim.tyre_forces.min())
    return {"acc_saturated_share": float(np.mean(runs.acc_saturated != 0)),
            "laser_out_of_range_share": float(np.mean(runs.laser_out_of_range != 0)),
            "min_tyre_force_N": least, "tyre_lift_off": bool(least < 0.0)}


def limits_text(summary: pd.DataFrame) -> str:
    """One line on sensor limits and tyre contact over all speeds."""
    if summary.empty:
        return ""
    def worst(col: str, what: str) -> str:
        top = summary[col].max()
        if top == 0:
            return f"{what} in no run"
        return f"{what} in up to {100 * top:.1f} % of runs (at {summary.speed_kmh[summary[col].idxmax()]:g} km/h)"

    lift = summary.speed_kmh[summary.tyre_lift_off]
    tyres = ("a tyre force goes below zero (lift-off, not modelled) at " + ", ".join(f"{v:g}" for v in lift) + " km/h"
             if len(lift) else "tyre forces stay above zero at every speed")
    return (f"sensor limits: {worst('acc_saturated_share', 'accelerometer saturated')}, "
            f"{worst('laser_out_of_range_share', 'laser out of range')}; {tyres}")


SPECTRAL_DRAWS = 50  #: draws per speed whose spectral metrics are computed (in Python)
#: The engine's columns; the standard ones (certification_pct, iri_error_pct)
#: only on a patch long enough for the IRI (rpms.metrics.correlation.MIN_LENGTH_M).
ENGINE_METRICS = ("correlation_pct", "rms_error_mm", "max_error_mm", "certification_pct", "iri_error_pct")


def _speed_study(study: PaperStudy, v: float, algorithm: MeasuringAlgorithm | None = None, draws: int | None = None):
    return study.to_study().replace(speeds_kmh=(float(v),), algorithm=algorithm or study.algorithm,
                                    draws=draws or study.draws)


def run_paper_study(study: PaperStudy | None = None, *, progress: bool = True, threads: int = 0) -> PaperResult:
    """Runs the study on the batch engine (``threads`` workers, 0: all
    cores), one speed at a time, so draw ``i`` is run ``i`` at every speed.
    The engine gives RMS, maximum and correlation for every draw; the
    spectral and waveband metrics are computed for the first
    ``SPECTRAL_DRAWS`` draws. On Ctrl-C the speeds already finished are
    returned (``complete=False``) so nothing computed is lost."""
    from tqdm.auto import tqdm

    study = study or PaperStudy()
    from rpms.study import check_size  # every speed's runs are kept: size them as one study, before any is run
    check_size(_speed_study(study, study.speeds_kmh[0]).replace(speeds_kmh=tuple(study.speeds_kmh)))
    road = study.road()
    rows, run_tables, budget_rows, sweep_rows, examples = [], [], [], [], {}
    bar = tqdm(total=len(study.speeds_kmh) * study.draws, unit="run", disable=not progress,
               desc="rpms paper")
    complete = True
    try:
        for v in study.speeds_kmh:
            res = run_study(_speed_study(study, v), threads=threads, progress=False)
            if not res.complete:
                raise KeyboardInterrupt
            runs = res.runs
            bar.update(study.draws)
            sim = simulate(study.vehicle, road, v, method=study.method, distance=study.length)
            sub = measure_draws(sim, study.sensors, study.algorithm, seed=study.seed,
                                runs=range(min(study.draws, SPECTRAL_DRAWS))).comparisons()
            row = {"speed_kmh": v, "draws": study.draws, "cutoff_wavelength_m": study.algorithm.cutoff_wavelength}
            for metric in METRICS:
                if metric in ENGINE_METRICS:
                    if metric in runs.columns:
                        row.update(_percentiles(runs[metric].to_numpy(), metric))
                else:
                    row.update(_percentiles(np.array([getattr(c, metric) for c in sub]), metric))
            row["spectral_draws"] = len(sub)
            row["reference_rms_mm"] = float(runs.reference_rms_mm.iloc[0])
            row["acc_saturated_runs"] = int(np.count_nonzero(runs.acc_saturated))
            row["laser_out_of_range_runs"] = int(np.count_nonzero(runs.laser_out_of_range))
            budget = {"speed_kmh": v}
            for label, sensors in study.sensors.budget().items():
                one = measure_draws(sim, sensors, study.algorithm, seed=study.seed, runs=[0])
                budget[label] = one.comparisons()[0].rms_error_mm
            row["limits_rms_error_mm"] = budget["all at limits"]
            row.update(_limit_columns(runs, sim))
            budget_rows.append(budget)
            for cut in study.cutoff_sweep:
                alg = dataclasses.replace(study.algorithm, cutoff_wavelength=cut)
                sw = run_study(_speed_study(study, v, alg, min(study.draws, 50)), threads=threads, progress=False).runs
                sweep_rows.append({"speed_kmh": v, "cutoff_wavelength_m": cut,
                                   "rms_error_mm": float(np.median(sw.rms_error_mm)),
                                   "correlation_pct": float(np.median(sw.correlation_pct))})
            examples[v] = simulate_measurement(study.vehicle, road, v, sensors=study.sensors,
                                               algorithm=study.algorithm, seed=study.seed, run=0,
                                               method=study.method, distance=study.length)
            run_tables.append(runs.drop(columns=["case", "vehicle", "road"]))
            rows.append(row)
    except KeyboardInterrupt:
        complete = False
    finally:
        bar.close()
    runs_all = pd.concat(run_tables, ignore_index=True) if run_tables else pd.DataFrame()
    return PaperResult(study, pd.DataFrame(rows), runs_all, pd.DataFrame(budget_rows),
                       pd.DataFrame(sweep_rows), examples, complete)


# --------------------------------------------------------------- output
#: How to read the paper sensors' error budget (report.md).
PAPER_BUDGET_READING = (
    "How to read it. The accelerometer's white noise (sigma per sample, one sample per dx = 1 cm, "
    "so dt = dx / v) double-integrates to a profile error whose PSD in the distance domain is "
    "2 sigma^2 dx / ((2 pi n)^4 v^4): its RMS falls as 1/v^2 (the noise column drops about 100-fold "
    "from 10 to 100 km/h), which is why 10 km/h is the hardest speed. The bias is removed exactly by "
    "the quadratic detrend at constant speed: its column equals the perfect-sensor one. That floor "
    "is not numerical (integration adds under 0.001 mm): a perfect accelerometer on the pitching "
    "body reads (z'' + g) cos(theta), and g (1 - cos(theta)) is a slow drift that a long cut-off "
    "keeps at low speed. The scale errors act on different motions: the accelerometer's on the "
    "body's motion, the laser's on the body-to-road motion. At low speed the body follows the long "
    "waves, so the accelerometer's 2 % acts on most of the profile; at high speed the body is isolated "
    "and the laser's 3 % does. With both errors of one sign they partly cancel (raw = road + e_a z - "
    "e_l (z - road)), which is why 'all at limits' can be below a single term."
)


#: The tables :func:`write_outputs` writes, then its figures (when there are speeds) and the report.
_TABLES = ("summary.csv", "runs.csv", "budget.csv", "cutoff_sweep.csv")
_FIGURES = ("profiles_distance.png", "profiles_time.png", "error_distance.png", "psd.png", "transfer_function.png",
            "speed_vs_error.png", "speed_vs_correlation.png")
#: The output folder's rule (rpms.io.files.Outputs): new, or holding an earlier paper study's outputs only.
FOLDER = Outputs("rpms paper", (*_TABLES, *_FIGURES, "report.md"))


def write_outputs(result: PaperResult, out_dir) -> list[Path]:
    """Writes summary.csv, runs.csv, budget.csv, cutoff_sweep.csv, the
    figures and report.md into the folder ``out_dir``, which must be new or
    hold only an earlier paper study's outputs (:data:`FOLDER`); they are
    written into a staged folder that replaces it whole once complete, by
    one writer at a time (:meth:`rpms.io.files.Outputs.staged`)."""
    from rpms import plotting
    from rpms.plotting import save_figure

    out = Path(out_dir)
    tables = dict(zip(_TABLES, (result.summary, result.runs, result.budget, result.sweep)))
    figures = {}
    if not result.summary.empty:
        picks = [result.examples[v] for v in result.examples if v in (30, 60, 100)] or list(result.examples.values())[:3]
        figures = dict(zip(_FIGURES, (
            lambda: plotting.plot_profiles(picks),
            lambda: plotting.plot_profiles(picks, x="time"),
            lambda: plotting.plot_error([(f"{m.speed_kmh:g} km/h", *m.error()) for m in picks]),
            lambda: picks[len(picks) // 2].plot_psd(),
            lambda: picks[len(picks) // 2].plot_transfer(),
            lambda: plotting.plot_speed_metric(result.summary, "rms_error_mm", label="RMS error (mm)",
                                               paper={k: v[0] for k, v in PAPER_TABLE_4.items()}),
            lambda: plotting.plot_speed_metric(
                result.summary, "correlation_pct", label="correlation (%)",
                paper={10: PAPER_AGREEMENT_10KMH, **{k: v[1] for k, v in PAPER_TABLE_4.items()}}),
        )))
    written = []
    with FOLDER.staged(out) as stage:
        for name, df in tables.items():
            df.to_csv(stage / name, index=False)
            written.append(name)
        for name, draw in figures.items():
            save_figure(draw(), stage / name)
            written.append(name)
        if figures:
            (stage / "report.md").write_text(report_markdown(result))
            written.append("report.md")
    return [out / name for name in written]


def _bracketed(row, metric: str) -> str:
    """``median [p5, p95]`` of a summary row's metric; empty where the
    summary has none (a standard metric on a patch too short for it)."""
    if metric not in row.index or pd.isna(row[metric]):
        return ""
    return f"{row[metric]:.3f} [{row[f'{metric}_p5']:.3f}, {row[f'{metric}_p95']:.3f}]"


def _targets(summary: pd.DataFrame) -> list[str]:
    lines = []
    for _, r in summary.iterrows():
        v = r.speed_kmh
        if v < 20:
            ok = r.correlation_pct >= 98.0
            need = "correlation >= 98 %"
        elif v <= 100:
            ok = r.correlation_pct >= 99.5 and r.rms_error_mm <= 0.3
            need = "correlation >= 99.5 % and RMS <= 0.3 mm"
        else:
            continue
        lines.append(f"| {v:g} | {need} | {r.correlation_pct:.3f} % | {r.rms_error_mm:.3f} mm | {'met' if ok else 'NOT met'} |")
    return lines


def report_markdown(result: PaperResult) -> str:
    s, st = result.summary, result.study
    alg, sen = st.algorithm, st.sensors
    lines = [
        "# rpms: the seed paper's study, reproduced",
        "",
        "" if result.complete else "**Interrupted: only the speeds below were finished.**\n",
        f"Vehicle: the paper's half car. Road: ISO 8608 class {st.road_class}, {st.length:g} m patch "
        f"(road seed {st.road_seed}), the same road at every speed. Sensors: {st.draws} draws per speed "
        f"(seed {st.seed}), accelerometer {sen.accelerometer}, laser {sen.laser}, encoder {sen.encoder}. "
        f"Algorithm: zero-phase Butterworth high-pass, order {alg.order} per pass, cut-off wavelength "
        f"{alg.cutoff_wavelength:g} m, applied identically to the true profile; quadratic detrend in time; "
        f"1 cm grid. Integration: {st.method}.",
        "",
        "Metric definitions: `rpms.metrics.comparison` (RMS and maximum of measured minus reference; Pearson "
        "correlation; spectral error = RMS difference of the amplitude spectra) and `rpms.metrics.correlation` "
        "(certification = the cross-correlation of the IRI-filtered profiles with the amplitude penalty of "
        "AASHTO R 56 / ASTM E950, Karamihas 2004, which Pearson lacks: a profile read 0.7 times too small "
        "scores 70 %, not 100 %; IRI error = 100 (IRI measured - IRI reference) / IRI reference; both need "
        f"more than {correlation.MIN_LENGTH_M:g} m). Medians over the draws, "
        "5th and 95th percentiles in brackets. RMS, maximum, correlation, certification and IRI error come "
        "from the batch engine "
        f"for all {st.draws} draws per speed; the frequency-domain metrics from the first "
        f"{min(st.draws, SPECTRAL_DRAWS)}.",
        "",
        "## Distance domain, beside the paper's Table 4",
        "",
        "| speed km/h | paper error mm | paper correlation | rpms RMS error mm | rpms max error mm | rpms correlation % "
        "| rpms certification % | rpms IRI error % | all errors at limits: RMS mm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in s.iterrows():
        p = PAPER_TABLE_4.get(int(r.speed_kmh))
        pe, pc = (f"{p[0]:.4f}", f"{p[1]:.3f} %") if p else ("", f"{PAPER_AGREEMENT_10KMH} %" if r.speed_kmh == 10 else "")
        lines.append(
            f"| {r.speed_kmh:g} | {pe} | {pc} | {r.rms_error_mm:.3f} [{r.rms_error_mm_p5:.3f}, {r.rms_error_mm_p95:.3f}] "
            f"| {r.max_error_mm:.3f} [{r.max_error_mm_p5:.3f}, {r.max_error_mm_p95:.3f}] "
            f"| {r.correlation_pct:.3f} [{r.correlation_pct_p5:.3f}, {r.correlation_pct_p95:.3f}] "
            f"| {_bracketed(r, 'certification_pct')} | {_bracketed(r, 'iri_error_pct')} | {r.limits_rms_error_mm:.3f} |")
    lines += ["", "## Frequency domain, beside the paper's Table 5", "",
              "| speed km/h | paper error mm | paper correlation | rpms spectral error mm | rpms spectral correlation % | rpms waveband (1-10 m) cross-correlation % |",
              "|---|---|---|---|---|---|"]
    for _, r in s.iterrows():
        p = PAPER_TABLE_5.get(int(r.speed_kmh))
        pe, pc = (f"{p[0]:.4f}", f"{p[1]:.2f} %") if p else ("", "")
        lines.append(f"| {r.speed_kmh:g} | {pe} | {pc} | {r.spectral_error_mm:.3f} | {r.spectral_correlation_pct:.3f} "
                     f"| {r.waveband_correlation_pct:.3f} |")
    lines += ["", "## Sensor limits and tyre contact", "", limits_text(s) + ".", "",
              "| speed km/h | accelerometer saturated % of runs | laser out of range % of runs | least tyre force kN | tyre lift-off |",
              "|---|---|---|---|---|"]
    for _, r in s.iterrows():
        lines.append(f"| {r.speed_kmh:g} | {100 * r.acc_saturated_share:.1f} | {100 * r.laser_out_of_range_share:.1f} "
                     f"| {r.min_tyre_force_N / 1e3:.2f} | {'yes' if r.tyre_lift_off else 'no'} |")
    lines += ["", "## Accuracy targets", "", "| speed km/h | target | median correlation | median RMS | verdict |",
              "|---|---|---|---|---|", *_targets(s)]
    b = result.budget
    lines += ["", "## Error budget: RMS error (mm) with one term alone at its limit (draw 0)", "",
              "| speed km/h | " + " | ".join(c for c in b.columns if c != "speed_kmh") + " |",
              "|---|" + "---|" * (len(b.columns) - 1)]
    for _, r in b.iterrows():
        lines.append(f"| {r.speed_kmh:g} | " + " | ".join(f"{r[c]:.4f}" for c in b.columns if c != "speed_kmh") + " |")
    if st.sensors == Sensors.paper():  # the reading below is of the paper's terms
        lines += ["", PAPER_BUDGET_READING]
    lines += ["", "## Cut-off wavelength", "",
              "Median RMS error (mm) and correlation (%) at other cut-offs (first 50 draws). A longer cut-off "
              "keeps longer waves, where the scale errors act on larger amplitudes.", "",
              "| speed km/h | " + " | ".join(f"{c:g} m" for c in st.cutoff_sweep) + " |",
              "|---|" + "---|" * len(st.cutoff_sweep)]
    sw = result.sweep
    for v in s.speed_kmh:
        cells = []
        for c in st.cutoff_sweep:
            r = sw[(sw.speed_kmh == v) & (sw.cutoff_wavelength_m == c)]
            cells.append(f"{r.rms_error_mm.iloc[0]:.3f} mm / {r.correlation_pct.iloc[0]:.3f} %" if len(r) else "")
        lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
    lines += ["", "## Figures", "",
              "profiles_distance.png, profiles_time.png (seed Fig. 9), error_distance.png (Fig. 10), psd.png "
              "and transfer_function.png (Fig. 11), speed_vs_error.png (Fig. 12), speed_vs_correlation.png "
              "(Fig. 13).", ""]
    return "\n".join(lines)
