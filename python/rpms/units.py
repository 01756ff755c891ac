"""The one table of units rpms reads from files and command lines: per
quantity, each unit's factor to SI (s, m, m/s, m/s^2), with the spelled-out
names some profiler software writes.

Used by sensor logs (:mod:`rpms.measuring.logs`), profile files
(:mod:`rpms.io.table`, :mod:`rpms.io.erd`) and road files (:meth:`rpms.Road.from_csv`).
Unit names are matched without regard to case and surrounding spaces.

Sources: the inch (0.0254 m), foot (0.3048 m) and mile (1609.344 m) are
exact by the international yard and pound agreement of 1959; the mph
(0.44704 m/s) follows; g is standard gravity (:data:`G`).
"""

from __future__ import annotations

from rpms import _core

#: Standard gravity, m/s^2 (3rd CGPM, 1901), the core's constant.
G: float = _core.GRAVITY

#: km/h in one m/s (exact: 3600 s/h over 1000 m/km). Speeds are given in
#: km/h and computed in m/s; divide by this, so every module gets the same bits.
KMH_PER_MPS = 3.6

#: Metres per unit of length.
_LENGTH: dict[str, float] = {"m": 1.0, "mm": 1e-3, "in": 0.0254, "ft": 0.3048, "km": 1e3, "mi": 1609.344}

#: Quantity -> unit -> factor to SI. ``elevation`` (elevations and laser
#: heights) leaves out km and mi: an elevation in those units is a mistake.
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3},
    "distance": dict(_LENGTH),
    "elevation": {u: _LENGTH[u] for u in ("m", "mm", "in", "ft")},
    "speed": {"m/s": 1.0, "km/h": 1.0 / KMH_PER_MPS, "mph": 0.44704},
    "acceleration": {"m/s^2": 1.0, "g": G, "mm/s^2": 1e-3},
}

#: Other spellings -> the unit's name in :data:`UNITS`.
ALIASES: dict[str, str] = {
    "meter": "m", "meters": "m", "metre": "m", "metres": "m",
    "millimeter": "mm", "millimeters": "mm", "millimetre": "mm", "millimetres": "mm",
    "inch": "in", "inches": "in",
    "foot": "ft", "feet": "ft",
    "kilometer": "km", "kilometers": "km", "kilometre": "km", "kilometres": "km",
    "mile": "mi", "miles": "mi",
    "sec": "s", "second": "s", "seconds": "s",
    "msec": "ms", "millisecond": "ms", "milliseconds": "ms",
    "kmh": "km/h", "kph": "km/h",
    "m/s2": "m/s^2", "m/s²": "m/s^2", "mm/s2": "mm/s^2", "mm/s²": "mm/s^2",
}


def canonical(unit: str) -> str:
    """The name :data:`UNITS` uses for ``unit`` (lower case, alias resolved);
    unknown names come back lower-cased."""
    u = str(unit).strip().lower().rstrip(".")
    return ALIASES.get(u, u)


def factor(quantity: str, unit: str) -> float | None:
    """SI per ``unit`` of ``quantity``, or None if ``unit`` is not one of its units."""
    return UNITS[quantity].get(canonical(unit))


def names(quantity: str) -> list[str]:
    """The units of ``quantity``, as :data:`UNITS` lists them."""
    return list(UNITS[quantity])


def to_si(name: str, quantity: str, unit: str) -> float:
    """SI per ``unit`` of ``quantity``; ValueError naming the parameter
    ``name`` if the unit is unknown."""
    scale = factor(quantity, unit) if isinstance(unit, str) else None
    if scale is None:
        raise ValueError(f"{name}: unknown unit {unit!r}; expected one of {', '.join(names(quantity))}")
    return scale
