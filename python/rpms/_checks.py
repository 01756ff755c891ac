"""Argument checks shared by the public API. Each error names the parameter."""

from __future__ import annotations

import numbers

import numpy as np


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


def vector(name: str, value: object, *, min_len: int = 1) -> np.ndarray:
    """A finite 1-D float array (a new copy)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected an array of numbers ({exc})") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if arr.size < min_len:
        raise ValueError(f"{name}: needs at least {min_len} values, got {arr.size}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name}: value at index {bad[0]} is not finite ({arr[bad[0]]})")
    return arr


def frozen(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr
