"""Input validation: one clear message naming the field and its allowed range."""

from __future__ import annotations

import math

__all__ = ["InputError", "check_number"]


class InputError(ValueError):
    """Bad user input. ``str(err)`` is one line: ``<field>: <what is allowed> (got ...)``."""

    def __init__(self, field: str, allowed: str, value=None):
        self.field = field
        self.allowed = allowed
        self.value = value
        got = "" if value is None else f" (got {value!r})"
        super().__init__(f"{field}: {allowed}{got}")


def _range_text(lo, hi, lo_open, hi_open) -> str:
    if lo is None and hi is None:
        return "must be a finite number"
    left = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
    right = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
    return f"must be a finite number with {left}value{right}"


def check_number(field: str, value, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
    """Return ``value`` as a float, or raise :class:`InputError` naming ``field``.

    Rejects non-numeric values, NaN and infinities, and values outside [lo, hi] (the ends
    excluded where ``lo_open`` / ``hi_open``).
    """
    allowed = _range_text(lo, hi, lo_open, hi_open)
    if isinstance(value, bool):
        raise InputError(field, allowed, value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, allowed, value) from None
    if not math.isfinite(v):
        raise InputError(field, allowed, value)
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise InputError(field, allowed, value)
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise InputError(field, allowed, value)
    return v
