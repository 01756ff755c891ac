"""Answers from a study's runs: percentiles and tolerance shares per case,
and sensitivity indices of the sensor-error terms."""

from __future__ import annotations

import contextlib
import io
import warnings

import numpy as np
import pandas as pd

from rpms import _validation
from rpms.sensors.models import Sensors
from rpms.study.description import sobol_problem


#: Per-run flags whose share of runs the summary gives, with what the share
#: is called: a tyre force at or below zero (the wheel would leave the road,
#: which a linear model does not represent), an accelerometer past its full
#: scale, a laser past its range.
PHYSICS_SHARES = {"lift_off": "share_lift_off", "acc_saturated": "share_acc_saturated",
                  "laser_out_of_range": "share_laser_out_of_range"}


#: The metrics whose 5th, 50th and 95th percentiles the summary gives; the
#: standard ones (certification correlation, IRI error: rpms.metrics.correlation)
#: where the table has them.
SUMMARY_METRICS = ("rms_error_mm", "max_error_mm", "correlation_pct", "certification_pct", "iri_error_pct")
#: The IRI error (%) within which a run counts as agreeing on the IRI (the
#: usual target: within 1 % in 95 % of runs).
IRI_ERROR_TOLERANCE_PCT = 1.0


def _source(runs):
    """Runs to be read by case: a DataFrame, a :class:`StudyResult` (its
    folder's dataset, streamed) or a source of :mod:`rpms.study.dataset`."""
    from rpms.study.dataset import FrameRuns

    if isinstance(runs, pd.DataFrame):
        return FrameRuns(runs)
    if hasattr(runs, "source"):
        return runs.source()
    return runs


def summarize(runs, tolerances_mm=(1.0, 2.0)) -> pd.DataFrame:
    """Per vehicle, road and speed: the 5th, 50th and 95th percentiles of each
    metric (:data:`SUMMARY_METRICS` the table has), the share of runs whose
    maximum error stays within each tolerance (mm; the seed calls 2 mm
    acceptable), with the standard metrics the share whose IRI error stays
    within :data:`IRI_ERROR_TOLERANCE_PCT` (``share_iri_error_within_1pct``),
    and the shares of runs where the physics leaves the model
    (:data:`PHYSICS_SHARES`, for the flags the table has).

    ``runs``: the runs table, or a :class:`~rpms.study.StudyResult`, whose
    folder is read one case and one column at a time (memory for one
    column of one case, not for the study). The percentiles are exact
    either way: the same values, in any order, give the same figures."""
    src = _source(runs)
    flags = [f for f in PHYSICS_SHARES if f in src.columns]
    metrics = [m for m in SUMMARY_METRICS if m in src.columns]
    need = list(dict.fromkeys([*metrics, "max_error_mm", *flags]))
    rows = []
    for (veh, road, speed, profile), n, columns in src.case_column_stream(need):
        # One column at a time, sorted in place: a case of 10^7 runs holds
        # one 80 MB column, not the summary's eight.
        got: dict[str, float] = {}
        for name, x in columns:
            if name == "max_error_mm":
                for tol in tolerances_mm:
                    got[f"share_max_error_within_{tol:g}mm"] = np.count_nonzero(x <= tol) / n
            if name == "iri_error_pct":
                tol = IRI_ERROR_TOLERANCE_PCT
                got[f"share_iri_error_within_{tol:g}pct"] = np.count_nonzero(np.abs(x) <= tol) / n
            if name in PHYSICS_SHARES:
                got[PHYSICS_SHARES[name]] = np.count_nonzero(x > 0) / n
            if name in metrics:
                for p, value in zip((5, 50, 95), np.percentile(x, (5, 50, 95), overwrite_input=True)):
                    got[f"{name}_p{p}"] = float(value)
            del x
        row = {"vehicle": veh, "road": road, "speed_kmh": speed, "speed_profile": profile, "runs": n}
        row.update({f"{m}_p{p}": got[f"{m}_p{p}"] for m in metrics for p in (5, 50, 95)})
        row.update({f"share_max_error_within_{tol:g}mm": got[f"share_max_error_within_{tol:g}mm"]
                    for tol in tolerances_mm})
        if "iri_error_pct" in metrics:
            key = f"share_iri_error_within_{IRI_ERROR_TOLERANCE_PCT:g}pct"
            row[key] = got[key]
        row.update({PHYSICS_SHARES[f]: got[PHYSICS_SHARES[f]] for f in flags})
        rows.append(row)
    return pd.DataFrame(rows)


def _openblas_thread_controls() -> list[tuple]:
    """(get, set) of the number of threads of each OpenBLAS loaded in this
    process (numpy and scipy bundle one each); empty where none is found
    (not Linux, another BLAS)."""
    import ctypes

    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({line.split()[-1] for line in fh if "openblas" in line.lower() and ".so" in line})
    except OSError:
        return []
    controls = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("64_", ""):  # scipy-openblas64 (numpy), scipy-openblas (scipy)
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get is None or put is None:
                get = getattr(lib, "openblas_get_num_threads", None)
                put = getattr(lib, "openblas_set_num_threads", None)
            if get is not None and put is not None:
                controls.append((get, put))
                break
    return controls


@contextlib.contextmanager
def _one_blas_thread():
    """SALib's given-data estimators do thousands of tiny matrix operations
    (a kernel density per bin and resample); OpenBLAS threads cost more than
    they save there, and on a busy machine their waits make it several times
    slower (measured on a shared 2-core machine, one 500-run case: 0.4 to
    0.9 s on one thread, 2 to 5 s on two). The thread counts are put back
    afterwards."""
    controls = _openblas_thread_controls()
    saved = [get() for get, _ in controls]
    for _, put in controls:
        put(1)
    try:
        yield
    finally:
        for (_, put), n in zip(controls, saved):
            put(n)


@contextlib.contextmanager
def _global_numpy_seeded(seed: int):
    """SALib's delta and Sobol estimators draw their bootstraps from numpy's
    global generator unless given a non-zero ``seed``: seeded here for every
    seed (the same as SALib's own seeding for delta's non-zero ones), so that
    a seed of 0 is as reproducible as any, and the caller's global state is
    put back."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


@contextlib.contextmanager
def _quiet_salib():
    """SALib reports notes through warnings it re-enables itself (its
    ``analyze`` calls ``simplefilter("once")`` and replaces
    ``formatwarning``) and through print(): both are caught here and the
    global warning state is put back."""
    formatter = warnings.formatwarning
    try:
        with warnings.catch_warnings(record=True), contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        warnings.formatwarning = formatter


def sobol_indices(result, metric: str = "rms_error_mm") -> pd.DataFrame:
    """First-order and total Sobol indices (``S1``, ``ST`` with 95 %
    half-widths) of ``metric`` per case, from a study run with
    ``plan="sobol"`` (SALib's Saltelli estimator); a folder's runs are read
    one case and column at a time."""
    from SALib.analyze import sobol as sobol_analyze

    study = result.study
    if study.plan != "sobol":
        raise ValueError("result: Sobol indices need a study run with plan='sobol'")
    if not result.complete:
        raise ValueError("result: the study is not complete; resume it first")
    src = _source(result)
    if metric not in src.columns:
        raise ValueError(f"metric: no column {metric!r} in the runs table")
    problem = sobol_problem(study.sensors)
    rows = []
    for (veh, road, speed, _), c in src.case_columns([metric, "draw"]):
        y = c[metric][np.argsort(c["draw"], kind="stable")].astype(float)
        with _quiet_salib(), _global_numpy_seeded(study.seed):
            res = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=study.seed, print_to_console=False)
        for i, t in enumerate(problem["names"]):
            rows.append({"vehicle": veh, "road": road, "speed_kmh": speed, "metric": metric, "term": t,
                         "S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
                         "ST": float(res["ST"][i]), "ST_conf": float(res["ST_conf"][i])})
    return pd.DataFrame(rows)


#: Bootstrap resamples behind the 95 % half-widths of the given-data
#: indices. Borgonovo's delta costs a kernel density estimate per bin, term
#: and resample, so the resamples, not the sample size, set the cost: 10 keep
#: the sensitivity of the 10^6-run paper study under a fifth of its engine
#: time (benches/million_runs.py).
SENSITIVITY_RESAMPLES = 10


def sensitivity(runs, metric: str = "rms_error_mm", *, max_samples: int = 2000,
                seed: int = 0, progress: bool = False) -> pd.DataFrame:
    """Variance-based sensitivity of ``metric`` to each drawn sensor-error
    term, per vehicle, road and speed, from the study's own random sample
    (SALib's given-data estimators: first-order Sobol index ``S1`` and
    Borgonovo's moment-independent ``delta``, with 95 % bootstrap
    half-widths). Terms held fixed in the study are left out. At most
    ``max_samples`` runs per case are used, drawn as
    ``DataFrame.sample(max_samples, random_state=seed)`` draws them (about
    0.25 s per case at 500 on one core; most of it is the density
    estimates of ``delta``, one per bin, term and bootstrap resample).
    ``runs``: the runs table, or a :class:`~rpms.study.StudyResult`, whose
    folder is read for the sampled rows only.
    ``progress`` shows a bar over the cases; SALib's notes are silenced
    (its half-widths already carry the small-sample uncertainty they note)."""
    src = _source(runs)
    if metric not in src.columns:
        raise ValueError(f"metric: no column {metric!r} in the runs table")
    _validation.count("max_samples", max_samples, 50)

    def picks(n: int):
        return None if n <= max_samples else np.random.RandomState(seed).choice(n, size=max_samples, replace=False)

    samples = list(src.case_rows(picks))
    # A drawn term varies in any sample of two runs or more; a fixed one in none.
    terms = [t for t in Sensors.drawn_terms()
             if any(len(g) and np.ptp(g[t].to_numpy()) > 0 for _, g in samples)]
    if not terms:
        raise ValueError("runs: no sensor-error term varies between runs; nothing to attribute")
    with _one_blas_thread():
        return _delta_per_case(samples, metric, terms, seed, progress)


def _delta_per_case(samples, metric, terms, seed, progress) -> pd.DataFrame:
    from SALib.analyze import delta as salib_delta
    from tqdm.auto import tqdm

    rows = []
    for (veh, road, speed, _), g in tqdm(samples, unit="case", disable=not progress, desc="sensitivity"):
        if len(g) < 50:
            raise ValueError(f"runs: case {veh}/{road}/{speed:g} km/h has {len(g)} runs; sensitivity needs 50 or more")
        x = g[terms].to_numpy(dtype=float)
        problem = {"num_vars": len(terms), "names": terms,
                   "bounds": [[float(c.min()), float(c.max())] for c in x.T]}
        with _quiet_salib(), _global_numpy_seeded(seed):
            res = salib_delta.analyze(problem, x, g[metric].to_numpy(dtype=float), num_resamples=SENSITIVITY_RESAMPLES,
                                      seed=seed, print_to_console=False)
        for i, t in enumerate(terms):
            rows.append({"vehicle": veh, "road": road, "speed_kmh": speed, "metric": metric, "term": t,
                         "S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
                         "delta": float(res["delta_raw"][i]), "delta_conf": float(res["delta_raw_conf"][i])})
    return pd.DataFrame(rows)


#: What each physics share means, for the printout and the report.
PHYSICS_MEANING = {
    "share_lift_off": "a tyre force goes to zero or below: the wheel would leave the road, which a linear "
                      "model does not represent, so those runs' errors are not to be trusted",
    "share_acc_saturated": "the accelerometer passes its full scale (its readings are clipped)",
    "share_laser_out_of_range": "the laser passes its measuring range (its readings are clipped)",
}


def physics_warnings(summary: pd.DataFrame) -> list[str]:
    """One line per physics share that is not zero in some case: how many
    runs and cases it hits and what it means."""
    lines = []
    for share, meaning in PHYSICS_MEANING.items():
        if share not in summary.columns:
            continue
        hit = summary[summary[share] > 0]
        if hit.empty:
            continue
        runs = float((hit[share] * hit["runs"]).sum())
        total = float(summary["runs"].sum())
        cases = ", ".join(f"{r.vehicle}/{r.road}/{r.speed_kmh:g} km/h" for r in hit.itertuples())
        lines.append(f"{share}: in {100 * runs / total:.3g} % of runs ({len(hit)} of {len(summary)} cases: "
                     f"{cases}) {meaning}")
    return lines


def _markdown(table: pd.DataFrame, digits: int = 4) -> list[str]:
    def cell(v):
        return f"{v:.{digits}g}" if isinstance(v, (float, np.floating)) else str(v)

    return (["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
            + ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(index=False)])


def study_report(study, summary: pd.DataFrame, indices: pd.DataFrame | None = None) -> str:
    """``report.md`` of a complete study: its identity, the summary per case,
    where the physics leaves the model, and the sensitivity indices."""
    shares = [c for c in PHYSICS_MEANING if c in summary.columns]
    lines = ["# rpms study", "",
             f"{study.n_runs} runs: {study.n_cases} cases x {study.draws_per_case} draws (plan {study.plan}, "
             f"seed {study.seed}, {study.length:g} m per case, integration {study.method}); "
             f"config hash `{study.config_hash()[:16]}`.", "",
             "## Errors per case", "",
             "Percentiles over the runs (p5, p50, p95) and the share of runs whose maximum error stays within "
             "each tolerance; beside Pearson, the certification cross-correlation of the IRI-filtered profiles "
             "and the IRI error (rpms.metrics.correlation), with the share of runs whose IRI error is within 1 %.", ""]
    cols = ["vehicle", "road", "speed_kmh", "speed_profile", "runs", "rms_error_mm_p50", "rms_error_mm_p95",
            "max_error_mm_p95", "correlation_pct_p50", "certification_pct_p5", "certification_pct_p50",
            "iri_error_pct_p5", "iri_error_pct_p95"] + [c for c in summary.columns if c.startswith("share_max")
                                                       or c.startswith("share_iri")]
    lines += _markdown(summary[[c for c in cols if c in summary.columns]])
    lines += ["", "## Where the physics leaves the model", ""]
    warned = physics_warnings(summary)
    lines += [f"- **{w}**" for w in warned] or ["No run lifts a wheel, saturates the accelerometer or leaves "
                                                "the laser's range."]
    if warned:
        lines += ["", *_markdown(summary[["vehicle", "road", "speed_kmh", "speed_profile", *shares]])]
    if indices is not None and not indices.empty:
        index = "ST" if "ST" in indices.columns else "S1"
        top = indices.loc[indices.groupby(["vehicle", "road", "speed_kmh"], sort=False)[index].idxmax()]
        lines += ["", f"## Sensitivity ({index} of {indices.metric.iloc[0]})", "",
                  "The term with the largest index per case (all terms in the CSV beside this file).", "",
                  *_markdown(top[["vehicle", "road", "speed_kmh", "term", index, f"{index}_conf"]])]
    return "\n".join(lines) + "\n"
