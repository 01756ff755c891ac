"""Argument checks shared by the public API. Each error names the parameter."""

from __future__ import annotations

import numbers
import os
import re
import warnings

import numpy as np


class PlausibilityWarning(UserWarning):
    """A value a real device, vehicle or run could take but rarely does
    (a sensor term beyond its plausible range where an unusual part could
    still sit, see ``rpms.sensors.models.TERMS``; a speed above common
    limits): the result holds, but check that the value is the one meant.
    The message names the value as it was set, the plausible range and
    the reason. A value where no real device could sit is refused instead."""


def real(name: str, value: object) -> float:
    """A real scalar (bools refused): TypeError otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__}")
    return float(value)


def finite(name: str, value: object) -> float:
    v = real(name, value)
    if not np.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    return v


def positive(name: str, value: object) -> float:
    v = finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name}: must be positive, got {v}")
    return v


def non_negative(name: str, value: object) -> float:
    v = finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name}: must not be negative, got {v}")
    return v


def count(name: str, value: object, low: int = 0) -> int:
    """A whole number of at least ``low`` (bools refused): ValueError
    naming ``name`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        what = {0: "a non-negative integer", 1: "a positive integer"}.get(low, f"an integer of {low} or more")
        raise ValueError(f"{name}: must be {what}, got {value!r}")
    return int(value)


#: Speeds, km/h. Inertial profilers are certified and run at traffic speeds
#: (AASHTO R 56 as commonly described: about 25 to 65 mph, 40 to 105 km/h;
#: not verified against its text).
#: Above WARN_SPEED_KMH: beyond 130 km/h, the highest common motorway limit,
#: which a profiler could reach but rarely does (a warning).
WARN_SPEED_KMH = 130.0
#: Above MAX_SPEED_KMH: refused (our choice): no road vehicle that carries a
#: profiler runs a test section faster; at 300 km/h the 1 cm samples already
#: come at 8.3 kHz. A larger figure is a unit slip (m/s, mm/s) or a typo.
MAX_SPEED_KMH = 300.0


def speed_kmh(name: str, value: object) -> float:
    """A vehicle speed, km/h: positive and finite, refused above
    :data:`MAX_SPEED_KMH` and warned about (:class:`PlausibilityWarning`)
    above :data:`WARN_SPEED_KMH`. The one speed check of studies,
    certifications and single runs."""
    v = positive(name, value)
    if v > MAX_SPEED_KMH:
        raise ValueError(f"{name}: {v:g} km/h is beyond any profiler's speed (at most {MAX_SPEED_KMH:g} km/h); "
                         "speeds are in km/h (1 m/s = 3.6 km/h)")
    if v > WARN_SPEED_KMH:
        warnings.warn(f"{name}: {v:g} km/h is above {WARN_SPEED_KMH:g} km/h, faster than profilers usually run "
                      "(speeds are in km/h)", PlausibilityWarning, stacklevel=3)
    return v


def percentage(name: str, value: object) -> float:
    """A percentage threshold from 1 to 100, %: a value below 1 is taken for
    a fraction written where a percentage belongs (0.92 for 92 %) and
    refused with the percentage it likely means; 0 (no threshold) is kept."""
    v = finite(name, value)
    if not 0.0 <= v <= 100.0:
        raise ValueError(f"{name}: must be a percentage from 0 to 100, got {v:g}")
    if 0.0 < v < 1.0:
        raise ValueError(f"{name}: {v:g} is below 1 %; thresholds are percentages: did you mean {100 * v:g} %?")
    return v


def in_table(prefix: str, keys: dict[str, str], build):
    """``build()``, with a ``ValueError`` or ``TypeError`` whose message starts
    with a field's name re-raised naming it as the file spells it:
    ``prefix`` and the field's key (``keys``: field -> key). Errors that
    name something else pass unchanged."""
    try:
        return build()
    except (ValueError, TypeError) as exc:
        head, sep, rest = str(exc).partition(":")
        if sep and head in keys:
            raise type(exc)(f"{prefix}{keys[head]}:{rest}") from None
        raise


def vector(name: str, value: object, *, min_len: int = 1, finite: bool = True) -> np.ndarray:
    """A 1-D float array (a new copy), finite unless ``finite=False`` (NaN
    then marks a missing value, e.g. a laser drop-out)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected an array of numbers ({exc})") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if arr.size < min_len:
        raise ValueError(f"{name}: needs at least {min_len} values, got {arr.size}")
    bad = np.flatnonzero(~np.isfinite(arr)) if finite else ()
    if len(bad):
        raise ValueError(f"{name}: value at index {bad[0]} is not finite ({arr[bad[0]]})")
    return arr


def frozen(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


# ------------------------------------------------------------ memory
#: Environment variable that sets the default memory limit (e.g. "8GB").
MEMORY_LIMIT_ENV = "RPMS_MEMORY_LIMIT"
_SIZE_UNITS = {"b": 1, "kb": 1e3, "mb": 1e6, "gb": 1e9, "tb": 1e12,
               "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


def physical_memory_bytes() -> int | None:
    """This machine's physical memory, bytes (None where it cannot be read)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def memory_limit_bytes(value: object = None, name: str = "memory_limit") -> float:
    """A memory limit in bytes from a number of bytes or a size such as
    ``"4GB"`` / ``"512 MiB"``; None takes ``$RPMS_MEMORY_LIMIT`` or, failing
    that, half the physical memory (so a run that passes the check leaves
    room for the rest of the machine), or 8 GiB where that is unknown."""
    if value is None:
        value = os.environ.get(MEMORY_LIMIT_ENV)
        name = MEMORY_LIMIT_ENV if value is not None else name
    if value is None:
        phys = physical_memory_bytes()
        return float(phys // 2 if phys else 8 * 2**30)
    if isinstance(value, str):
        m = re.fullmatch(r"\s*([0-9.]+(?:e[0-9]+)?)\s*([kmgt]?i?b)?\s*", value.lower())
        if not m:
            raise ValueError(f"{name}: expected a size such as 4GB or 512MiB, got {value!r}")
        number, unit = float(m.group(1)), m.group(2) or "b"
        if unit not in _SIZE_UNITS:
            raise ValueError(f"{name}: unknown unit in {value!r} (use B, kB, MB, GB, TB, KiB, MiB, GiB, TiB)")
        return positive(name, number * _SIZE_UNITS[unit])
    return positive(name, value)


def format_bytes(n: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_memory(name: str, estimate_bytes: float, limit_bytes: float) -> None:
    """Refuses work whose memory estimate exceeds the limit, before any of
    it is allocated: ``ValueError`` naming the parameter that sets the size,
    with the estimate and the limit."""
    if estimate_bytes > limit_bytes:
        raise ValueError(
            f"{name}: needs about {format_bytes(estimate_bytes)} of memory, over the limit of "
            f"{format_bytes(limit_bytes)}; reduce it, or raise the limit (memory_limit=, --memory-limit, "
            f"or ${MEMORY_LIMIT_ENV})")
