"""The study file (TOML): read with every unknown key refused by name, and
written back so that reading it gives the same study (and hash).

Both directions iterate the dataclass fields (:func:`rpms.io.config.table_of`,
:func:`rpms.io.config.fields_from`); :data:`KEYS` holds the only TOML keys
that differ from their field names. Layout::

    [study]                draws, seed, speeds_kmh, length_m, method, plan
    [[roads]]              name, class | gd_n0 (+ waviness), seed; or file
    [[speed_profiles]]     name, distance_m, speed_kmh
    [vehicles.NAME]        model = "half" | "quarter" | "full", and any of its parameters
    [algorithm]            see rpms.io.config.algorithm_from
    [accelerometer], [laser], [encoder], [sensors]   see rpms.io.config.sensors_from
    [calibration.laser], [calibration.accelerometer], [calibration.encoder], [calibration.bounce]
                           the checks run on each device (rpms.protocols.calibration); none: uncalibrated
"""

from __future__ import annotations

import json
import math
import numbers
import re
import tomllib

from rpms.protocols.calibration import Calibration
from rpms.io.config import (algorithm_from, algorithm_to_dict, fields_from, refuse_unknown, sensors_from,
                      sensors_to_dict, table_of)
from rpms.vehicles.models import MODELS
from rpms.study.description import RoadSpec, SpeedProfile, Study

#: TOML key of each field whose key differs from its name (units in the key).
KEYS: dict[type, dict[str, str]] = {Study: {"length": "length_m"}, RoadSpec: {"road_class": "class"},
                                    SpeedProfile: {}}
#: Study fields written as sections of their own (the others go in [study]).
SECTIONS = ("roads", "speed_profiles", "vehicles", "algorithm", "sensors", "calibration")
#: The sensor sections (rpms.io.config.sensors_from / sensors_to_dict).
SENSOR_SECTIONS = ("accelerometer", "laser", "encoder", "sensors")
#: [study] keys that must be TOML integers (a float seed is a typo, not a seed).
_INTEGER_KEYS = ("draws", "seed")


def _vehicle_from(name: str, table: dict):
    table = dict(table)
    kind = table.pop("model", "half")
    if kind not in MODELS:
        raise ValueError(f"vehicles.{name}.model: expected one of {', '.join(map(repr, MODELS))}, got {kind!r}")
    return MODELS[kind](**fields_from(f"vehicles.{name}.", table, MODELS[kind]))


def _study_dict(study: Study) -> dict:
    """The study as a TOML-shaped dict (round-trips through study_from_dict)."""
    out = {"study": table_of(study, KEYS[Study], skip=SECTIONS),
           "roads": [table_of(r, KEYS[RoadSpec]) for r in study.roads]}
    if study.speed_profiles:
        out["speed_profiles"] = [table_of(p, KEYS[SpeedProfile]) for p in study.speed_profiles]
    out["vehicles"] = {n: {"model": v.model_kind, **table_of(v)} for n, v in study.vehicles}
    out["algorithm"] = algorithm_to_dict(study.algorithm)
    out.update(sensors_to_dict(study.sensors))
    if study.calibration is not None:
        # Left out when None, so an uncalibrated study keeps its hash.
        out["calibration"] = study.calibration.to_dict()
    return out


def read_toml(path) -> Study:
    """Reads a study file (see ``examples/*.toml`` and the module docstring)."""
    with open(path, "rb") as fh:
        return study_from_dict(tomllib.load(fh))


def write_toml(study: Study, path) -> None:
    """Writes the study file that :func:`read_toml` reads back as ``study``
    (published atomically: a reader never sees half a file)."""
    from rpms.io.files import publish

    text = dumps(_study_dict(study))
    publish(path, lambda tmp: tmp.write_text(text))


def _tables(name: str, value) -> list:
    if not isinstance(value, list):
        raise TypeError(f"{name}: expected an array of tables ([[{name}]])")
    return value


def study_from_dict(data: dict) -> Study:
    """The study of a TOML-shaped dict; unknown keys are refused by name."""
    refuse_unknown("", data, {"study", "roads", "speed_profiles", "vehicles", "algorithm", "calibration", *SENSOR_SECTIONS})
    table = data.get("study", {})
    kw = fields_from("study.", table, Study, KEYS[Study], skip=SECTIONS)
    for k in _INTEGER_KEYS:
        if k in table and (isinstance(table[k], bool) or not isinstance(table[k], int)):
            raise TypeError(f"study.{k}: expected an integer, got {type(table[k]).__name__}")
    for nm, cls in (("roads", RoadSpec), ("speed_profiles", SpeedProfile)):
        if nm in data:
            kw[nm] = tuple(cls(**fields_from(f"{nm}[{i}].", t, cls, KEYS[cls]))
                           for i, t in enumerate(_tables(nm, data[nm])))
    if "vehicles" in data:
        if not isinstance(data["vehicles"], dict):
            raise TypeError("vehicles: expected tables [vehicles.NAME]")
        kw["vehicles"] = tuple((n, _vehicle_from(n, t)) for n, t in data["vehicles"].items())
    if "algorithm" in data:
        kw["algorithm"] = algorithm_from(data["algorithm"])
    if any(k in data for k in SENSOR_SECTIONS):
        kw["sensors"] = sensors_from(data)
    if "calibration" in data:
        kw["calibration"] = Calibration.from_dict(data["calibration"])
    return Study(**kw)


# ------------------------------------------------------------ TOML text
# The standard library reads TOML but does not write it (and tomli_w is not
# a dependency): this writes the subset the study files use, i.e. tables,
# tables of tables, arrays of tables, inline tables, arrays and scalars.

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def dumps(data: dict) -> str:
    """``data`` (a dict as tomllib returns it) as TOML text that reads back
    equal: ``tomllib.loads(dumps(d)) == d``."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items() if not _is_table(v) and not _is_tables(v)]
    for k, v in data.items():
        if _is_table(v):
            _table(lines, [k], v)
        elif _is_tables(v):
            for item in v:
                lines += ["", f"[[{_key(k)}]]", *(f"{_key(a)} = {_value(b)}" for a, b in item.items())]
    return "\n".join(lines).lstrip("\n") + "\n"


def _is_table(v) -> bool:
    return isinstance(v, dict)


def _is_tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(lines: list, path: list, table: dict) -> None:
    """``[path]`` with its keys; a table whose values are all tables (the
    vehicles) becomes ``[path.name]`` sub-tables, other dicts inline."""
    if table and all(isinstance(v, dict) for v in table.values()):
        for k, v in table.items():
            _table(lines, [*path, k], v)
        return
    lines += ["", "[" + ".".join(map(_key, path)) + "]", *(f"{_key(k)} = {_value(v)}" for k, v in table.items())]


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _string(k)


def _string(s: str) -> str:
    # JSON's escapes are TOML's, except that TOML also wants DEL escaped.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _value(v) -> str:
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        v = float(v)
        if math.isnan(v):
            return "nan"
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"{type(v).__name__}: cannot be written to TOML ({v!r})")
