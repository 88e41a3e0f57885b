"""Small checks shared by the parameter objects and the array entry points.

Each raises ``ValueError`` naming the offending field, so that bad input is
reported where it enters instead of deep inside a kernel.
"""

from __future__ import annotations

import json
import math

import numpy as np


def finite(name: str, value: float) -> float:
    """Return ``value`` as float, or raise if it is not a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(name: str, value: float) -> float:
    """Return ``value`` as float, or raise if it is not finite and > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name: str, value: float) -> float:
    """Return ``value`` as float, or raise if it is not finite and >= 0."""
    v = finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def unit_interval(name: str, value: float) -> float:
    """Return ``value`` as float, or raise if it is not in [0, 1]."""
    v = finite(name, value)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value!r}")
    return v


def integer_at_least(name: str, value: int, minimum: int = 1) -> int:
    """Return ``value`` as int, or raise if it is not an integer >= ``minimum``."""
    try:
        ok = not isinstance(value, bool) and int(value) == value
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or int(value) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def odd_window(name: str, value: int) -> int:
    """Return ``value`` as int, or raise if it is not an odd integer >= 3."""
    if isinstance(value, bool) or int(value) != value:
        raise ValueError(f"{name} must be an integer, got {value!r}")
    w = int(value)
    if w < 3 or w % 2 == 0:
        raise ValueError(f"{name} must be odd and >= 3 (cells), got {value!r}")
    return w


def grid_array(name: str, array: np.ndarray, *, allow_nan: bool = True) -> np.ndarray:
    """Return ``array`` as a 2-D float array, or raise on wrong rank, size or non-finite values.

    NaN (unknown) is allowed when ``allow_nan`` is true; infinities never are.
    """
    a = np.asarray(array)
    if a.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (rows, cols), got shape {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{name} must not be empty, got shape {a.shape}")
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be numeric, got dtype {a.dtype}")
    if a.dtype.kind == "f":
        if np.isinf(a).any():
            raise ValueError(f"{name} holds infinite values")
        if not allow_nan and np.isnan(a).any():
            raise ValueError(f"{name} holds NaN values")
    return a


def parse_assignments(items: list[str], flag: str) -> dict:
    """``["a=1", "b=[1, 2]", "c=x"]`` -> ``{"a": 1, "b": [1, 2], "c": "x"}``.

    Values are read as JSON where they are JSON, else kept as strings; the objects
    they are passed to validate them.
    """
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"{flag} expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = json.loads(value)
        except ValueError:
            out[name.strip()] = value
    return out
