"""Reading study settings from TOML tables: every unknown key is refused by
name, units are in the key names, error terms are a number or a
distribution table."""

from __future__ import annotations

import dataclasses
import math

from .measuring import MeasuringAlgorithm
from .sensors import TERMS, Normal, Sensors, Uniform

ALGORITHM_KEYS = {"cutoff_wavelength_m": "cutoff_wavelength", "order": "order",
                  "lowpass_wavelength_m": "lowpass_wavelength", "dx_m": "dx", "detrend_degree": "detrend_degree",
                  "padlen": "padlen", "gravity_m_s2": "gravity"}


def algorithm_from(table: dict) -> MeasuringAlgorithm:
    """``[algorithm]``: cutoff_wavelength_m (default 20), order, lowpass_wavelength_m, dx_m,
    detrend_degree, padlen (samples), gravity_m_s2."""
    refuse_unknown("algorithm.", table, set(ALGORITHM_KEYS))
    kw = {"cutoff_wavelength": 20.0}
    kw.update({ALGORITHM_KEYS[k]: v for k, v in table.items()})
    return MeasuringAlgorithm(**kw)


def refuse_unknown(prefix: str, table, known: set) -> None:
    if not isinstance(table, dict):
        raise TypeError(f"{prefix.rstrip('.') or 'study file'}: expected a table")
    for k in table:
        if k not in known:
            raise ValueError(f"{prefix}{k}: unknown key (known: {', '.join(sorted(known))})")


def term_from(name: str, v):
    if isinstance(v, dict):
        if "uniform" in v:
            refuse_unknown(name + ".", v, {"uniform"})
            lo, hi = v["uniform"]
            return Uniform(lo, hi)
        if "normal" in v:
            refuse_unknown(name + ".", v, {"normal", "low", "high"})
            mean, sd = v["normal"]
            return Normal(mean, sd, v.get("low", -math.inf), v.get("high", math.inf))
        raise ValueError(f"{name}: expected a number, {{uniform = [low, high]}} or {{normal = [mean, sd]}}")
    return v


def _sections() -> dict[str, dict[str, list[dict]]]:
    """The sensor terms by study-file section and key: a key holding a
    pair (``range_m``) lists its terms in element order."""
    out: dict[str, dict[str, list[dict]]] = {}
    for t in TERMS:
        out.setdefault(t["group"], {}).setdefault(t["toml_key"], []).append(t)
    return out


def sensors_from(data: dict) -> Sensors:
    """The sensor sections of a study file (keys of the core's term table;
    unset terms keep :meth:`Sensors.paper`'s values)."""
    base = Sensors.paper()
    changes = {}
    for group, keys in _sections().items():
        table = data.get(group, {})
        refuse_unknown(f"{group}.", table, set(keys))
        fields = {}
        for key, v in table.items():
            terms = keys[key]
            if terms[0]["element"] is not None:
                if not isinstance(v, (list, tuple)) or len(v) != len(terms):
                    raise ValueError(f"{group}.{key}: expected a list of {len(terms)} numbers, got {v!r}")
                fields[terms[0]["field"]] = tuple(v)
            else:
                fields[terms[0]["field"]] = term_from(f"{group}.{key}", v)
        changes[group] = dataclasses.replace(getattr(base, group), **fields)
    sen = data.get("sensors", {})
    refuse_unknown("sensors.", sen, {"position_m"})
    return Sensors(**changes, position=sen.get("position_m"))


def term_to_toml(v):
    """An error term as the study file spells it (the inverse of term_from)."""
    if isinstance(v, Uniform):
        return {"uniform": [v.low, v.high]}
    if isinstance(v, Normal):
        out = {"normal": [v.mean, v.sd]}
        if math.isfinite(v.low):
            out["low"] = v.low
        if math.isfinite(v.high):
            out["high"] = v.high
        return out
    return v


def sensors_to_dict(s: Sensors) -> dict:
    """The sensor sections of a study file (the inverse of sensors_from);
    an optional setting left at None is left out."""
    out = {}
    for group, keys in _sections().items():
        sensor, table = getattr(s, group), {}
        for key, terms in keys.items():
            v = getattr(sensor, terms[0]["field"])
            if v is not None:
                table[key] = list(v) if terms[0]["element"] is not None else term_to_toml(v)
        out[group] = table
    if s.position is not None:
        out["sensors"] = {"position_m": s.position}
    return out
