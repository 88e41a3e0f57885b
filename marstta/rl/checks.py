"""Argument checks of the RL package (the float checks are in :mod:`marstta.core.validation`)."""

from __future__ import annotations


def positive_int(name: str, value: object) -> int:
    """Return ``value`` as int, or raise ValueError naming ``name`` if it is not an int >= 1."""
    if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value \
            or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def non_negative_int(name: str, value: object) -> int:
    """Return ``value`` if it is an int >= 0, else raise ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be an int >= 0, got {value!r}")
    return value
