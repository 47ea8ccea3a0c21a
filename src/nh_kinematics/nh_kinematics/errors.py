"""Exceptions shared by every core package (see docs/CORE_API.md), and the one
validator of numeric arguments (gains, parameters, periods, per-start arrays), and the
per-message hot paths' two checks: one well-formed vector (:func:`is_float_vector`) and
finiteness (:func:`sums_finite`).

Both exceptions derive from ``ValueError`` so callers that only know the standard
library still catch them; messages always name the system and the offending quantity.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np


class NhInputError(ValueError):
    """Bad input: wrong length, non-finite value or invalid parameter."""


class SingularStateError(NhInputError):
    """The state lies outside the chart where the chained form is defined."""


Bound = Literal["> 0", ">= 0", "any"]


def _within(value: float | np.ndarray, bound: Bound) -> bool:
    if bound == "> 0":
        return bool(np.all(value > 0.0))
    if bound == ">= 0":
        return bool(np.all(value >= 0.0))
    return True


def check_number(what: str, value: object, bound: Bound = "> 0",
                 error: type[ValueError] = NhInputError) -> float:
    """``value`` as a float, finite and within ``bound``, else ``error`` naming ``what``.

    ``what`` says whose quantity it is (``"two_wheel: parameter p1"``,
    ``"tracker: sample period dt"``).  Booleans and strings are refused (``True`` is not
    a gain, ``"1e-3"`` is a parameter file's business).
    """
    if isinstance(value, bool | str | bytes):
        raise error(f"{what}={value!r} is not a number")
    try:
        val = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise error(f"{what}={value!r} is not a number") from None
    if not (math.isfinite(val) and _within(val, bound)):
        tail = "" if bound == "any" else f" and {bound}"
        raise error(f"{what}={value!r} must be finite{tail}")
    return val


def check_numbers(what: str, value: object, size: int, bound: Bound = "> 0",
                  error: type[ValueError] = NhInputError) -> np.ndarray:
    """``value`` (a number or ``size`` of them) as a float array of shape ``(size,)``,
    each finite and within ``bound`` (a batch's per-start gains, radii, biases)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what}={value!r} is not a number or an array of numbers") from None
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != size):
        raise error(f"{what} has shape {arr.shape}, expected () or ({size},)")
    arr = np.broadcast_to(arr, (size,)).copy()
    if not (np.all(np.isfinite(arr)) and _within(arr, bound)):
        raise error(f"{what} must be finite" + ("" if bound == "any" else f" and {bound}")
                    + f", got {arr}")
    return arr


_FLOAT64 = np.dtype(np.float64)  # a singleton: ``dtype is _FLOAT64`` is the exact test


def is_float_vector(a: object, size: int) -> bool:
    """``a`` is a float64 numpy vector of length ``size`` (the hot paths' one state, which
    then skips conversion; anything else takes the general, explaining path)."""
    return type(a) is np.ndarray and a.shape == (size,) and a.dtype is _FLOAT64


def sums_finite(*arrays: np.ndarray) -> bool:
    """True if every entry of ``arrays`` is finite, from one sum: a sum is finite iff every
    term is (barring overflow, which callers then refuse or look at closer).  A single
    vector is summed in Python (numpy's sum costs ~1.5 us on a 2-vector, the per-message
    hot path); anything larger by numpy."""
    total = 0.0
    for a in arrays:
        total += sum(a.tolist()) if a.ndim == 1 else a.sum()
    return math.isfinite(total)


__all__ = ["Bound", "NhInputError", "SingularStateError", "check_number", "check_numbers",
           "is_float_vector", "sums_finite"]
