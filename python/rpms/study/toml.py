"""The study file (TOML): read with every unknown key refused by name, and
written back so that reading it gives the same study (and hash)."""

from __future__ import annotations

import tomllib

import numpy as np

from ..config import algorithm_from, refuse_unknown, sensors_from, sensors_to_dict
from ..vehicles import MODELS
from .description import RoadSpec, SpeedProfile, Study


def _vehicle_from(name: str, table: dict):
    table = dict(table)
    kind = table.pop("model", "half")
    if kind not in MODELS:
        raise ValueError(f"vehicles.{name}.model: expected one of {', '.join(map(repr, MODELS))}, got {kind!r}")
    cls = MODELS[kind]
    refuse_unknown(f"vehicles.{name}.", table, set(cls().parameters()))
    return cls(**table)



def _study_dict(study: Study) -> dict:
    """The study as a TOML-shaped dict (round-trips through from_dict)."""
    s, a = study.sensors, study.algorithm

    alg = {"cutoff_wavelength_m": a.cutoff_wavelength, "order": a.order, "dx_m": a.dx,
           "detrend_degree": a.detrend_degree, "gravity_m_s2": a.gravity}
    if a.lowpass_wavelength is not None:
        alg["lowpass_wavelength_m"] = a.lowpass_wavelength
    if a.padlen is not None:
        alg["padlen"] = a.padlen
    roads = []
    for r in study.roads:
        d = {"name": r.name, "seed": r.seed, "waviness": r.waviness}
        if r.file is not None:
            d = {"name": r.name, "file": r.file}
        elif r.gd_n0 is not None:
            d["gd_n0"] = r.gd_n0
        else:
            d["class"] = r.road_class
        roads.append(d)
    out = {
        "study": {"draws": int(study.draws), "seed": int(study.seed), "speeds_kmh": [float(v) for v in study.speeds_kmh],
                  "length_m": float(study.length), "method": study.method, "plan": study.plan},
        "roads": roads,
        "vehicles": {n: {"model": v.model_kind, **v.parameters()} for n, v in study.vehicles},

        "algorithm": alg,
        **sensors_to_dict(s),
    }
    if study.speed_profiles:  # only when used, so older studies keep their hash
        out["speed_profiles"] = [{"name": p.name, "distance_m": list(p.distance_m), "speed_kmh": list(p.speed_kmh)}
                                 for p in study.speed_profiles]
    return out


def read_toml(path) -> Study:
    """Reads a study file (see ``examples/*.toml``). Layout::

        [study]          draws, seed, speeds_kmh, length_m, method
        [[roads]]        name, class | gd_n0 (+ waviness), seed; or file
        [vehicles.NAME]  model = "half" | "quarter" | "full", and any of its parameters
        [algorithm], [accelerometer], [laser], [encoder], [sensors]  as for rpms paper
    """

    with open(path, "rb") as fh:
        return study_from_dict(tomllib.load(fh))


def study_from_dict(data: dict) -> Study:
    """The study of a TOML-shaped dict; unknown keys are refused by name."""
    refuse_unknown("", data, {"study", "roads", "vehicles", "speed_profiles", "algorithm", "accelerometer",
                              "laser", "encoder", "sensors"})
    study = data.get("study", {})
    keys = {"draws": "draws", "seed": "seed", "speeds_kmh": "speeds_kmh", "length_m": "length", "method": "method",
            "plan": "plan"}
    refuse_unknown("study.", study, set(keys))
    kw = {keys[k]: (tuple(v) if isinstance(v, list) else v) for k, v in study.items()}
    for k, v in kw.items():
        if k in ("draws", "seed") and (isinstance(v, bool) or not isinstance(v, int)):
            raise TypeError(f"study.{k}: expected an integer, got {type(v).__name__}")
    if "roads" in data:
        roads = []
        if not isinstance(data["roads"], list):
            raise TypeError("roads: expected an array of tables ([[roads]])")
        for i, r in enumerate(data["roads"]):
            refuse_unknown(f"roads[{i}].", r, {"name", "class", "gd_n0", "waviness", "seed", "file"})
            roads.append(RoadSpec(name=str(r.get("name", r.get("class", f"road{i}"))),
                                  road_class=r.get("class", None if "gd_n0" in r or "file" in r else "C"), gd_n0=r.get("gd_n0"),
                                  waviness=r.get("waviness", 2.0), seed=r.get("seed", 0), file=r.get("file")))
        kw["roads"] = tuple(roads)
    if "speed_profiles" in data:
        if not isinstance(data["speed_profiles"], list):
            raise TypeError("speed_profiles: expected an array of tables ([[speed_profiles]])")
        profiles = []
        for i, p in enumerate(data["speed_profiles"]):
            refuse_unknown(f"speed_profiles[{i}].", p, {"name", "distance_m", "speed_kmh"})
            for key in ("name", "distance_m", "speed_kmh"):
                if key not in p:
                    raise ValueError(f"speed_profiles[{i}].{key}: missing")
            if not isinstance(p["distance_m"], list) or not isinstance(p["speed_kmh"], list):
                raise TypeError(f"speed_profiles[{i}]: distance_m and speed_kmh must be lists of numbers")
            profiles.append(SpeedProfile(str(p["name"]), tuple(p["distance_m"]), tuple(p["speed_kmh"])))
        kw["speed_profiles"] = tuple(profiles)
    if "vehicles" in data:
        if not isinstance(data["vehicles"], dict):
            raise TypeError("vehicles: expected tables [vehicles.NAME]")
        kw["vehicles"] = tuple((n, _vehicle_from(n, t)) for n, t in data["vehicles"].items())
    if "algorithm" in data:
        kw["algorithm"] = algorithm_from(data["algorithm"])
    if any(k in data for k in ("accelerometer", "laser", "encoder", "sensors")):
        kw["sensors"] = sensors_from(data)
    return Study(**kw)
