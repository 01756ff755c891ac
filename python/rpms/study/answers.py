"""Answers from a study's runs: percentiles and tolerance shares per case,
and sensitivity indices of the sensor-error terms."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from ..sensors import Sensors
from .description import sobol_problem


def summarize(runs: pd.DataFrame, tolerances_mm=(1.0, 2.0)) -> pd.DataFrame:
    """Per vehicle, road and speed: the 5th, 50th and 95th percentiles of each
    metric, and the share of runs whose maximum error stays within each
    tolerance (mm; the seed calls 2 mm acceptable)."""
    rows = []
    if "speed_profile" not in runs.columns:
        runs = runs.assign(speed_profile="")
    for (veh, road, speed, profile), g in runs.groupby(["vehicle", "road", "speed_kmh", "speed_profile"], sort=False):
        row = {"vehicle": veh, "road": road, "speed_kmh": speed, "speed_profile": profile, "runs": len(g)}
        for m in ("rms_error_mm", "max_error_mm", "correlation_pct"):
            for p in (5, 50, 95):
                row[f"{m}_p{p}"] = float(np.percentile(g[m], p))
        for tol in tolerances_mm:
            row[f"share_max_error_within_{tol:g}mm"] = float(np.mean(g["max_error_mm"] <= tol))
        rows.append(row)
    return pd.DataFrame(rows)


def sobol_indices(result, metric: str = "rms_error_mm") -> pd.DataFrame:
    """First-order and total Sobol indices (``S1``, ``ST`` with 95 %
    half-widths) of ``metric`` per case, from a study run with
    ``plan="sobol"`` (SALib's Saltelli estimator)."""
    from SALib.analyze import sobol as sobol_analyze

    study, runs = result.study, result.runs
    if study.plan != "sobol":
        raise ValueError("result: Sobol indices need a study run with plan='sobol'")
    if not result.complete:
        raise ValueError("result: the study is not complete; resume it first")
    if metric not in runs.columns:
        raise ValueError(f"metric: no column {metric!r} in the runs table")
    problem = sobol_problem(study.sensors)
    rows = []
    for (veh, road, speed), g in runs.groupby(["vehicle", "road", "speed_kmh"], sort=False):
        y = g.sort_values("draw")[metric].to_numpy(dtype=float)
        res = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=study.seed, print_to_console=False)
        for i, t in enumerate(problem["names"]):
            rows.append({"vehicle": veh, "road": road, "speed_kmh": speed, "metric": metric, "term": t,
                         "S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
                         "ST": float(res["ST"][i]), "ST_conf": float(res["ST_conf"][i])})
    return pd.DataFrame(rows)


def sensitivity(runs: pd.DataFrame, metric: str = "rms_error_mm", *, max_samples: int = 2000,
                seed: int = 0) -> pd.DataFrame:
    """Variance-based sensitivity of ``metric`` to each drawn sensor-error
    term, per vehicle, road and speed, from the study's own random sample
    (SALib's given-data estimators: first-order Sobol index ``S1`` and
    Borgonovo's moment-independent ``delta``, with 95 % bootstrap
    half-widths). Terms held fixed in the study are left out. At most
    ``max_samples`` runs per case are used (the estimators cost grows
    quickly)."""
    from SALib.analyze import delta as salib_delta

    if metric not in runs.columns:
        raise ValueError(f"metric: no column {metric!r} in the runs table")
    terms = [t for t in Sensors.drawn_terms() if runs[t].nunique() > 1]
    if not terms:
        raise ValueError("runs: no sensor-error term varies between runs; nothing to attribute")
    rows = []
    for (veh, road, speed), g in runs.groupby(["vehicle", "road", "speed_kmh"], sort=False):
        if len(g) < 50:
            raise ValueError(f"runs: case {veh}/{road}/{speed:g} km/h has {len(g)} runs; sensitivity needs 50 or more")
        g = g.sample(n=min(len(g), max_samples), random_state=seed) if len(g) > max_samples else g
        x = g[terms].to_numpy(dtype=float)
        problem = {"num_vars": len(terms), "names": terms,
                   "bounds": [[float(c.min()), float(c.max())] for c in x.T]}
        with warnings.catch_warnings():
            # SALib notes when it merges bins on small samples; the
            # bootstrap half-widths already carry that uncertainty.
            warnings.simplefilter("ignore")
            res = salib_delta.analyze(problem, x, g[metric].to_numpy(dtype=float), num_resamples=20,
                                      seed=seed, print_to_console=False)
        for i, t in enumerate(terms):
            rows.append({"vehicle": veh, "road": road, "speed_kmh": speed, "metric": metric, "term": t,
                         "S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
                         "delta": float(res["delta_raw"][i]), "delta_conf": float(res["delta_raw_conf"][i])})
    return pd.DataFrame(rows)
