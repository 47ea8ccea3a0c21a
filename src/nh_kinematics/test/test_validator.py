"""The one validator of numeric arguments (``nh_kinematics.errors``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nh_kinematics.errors import NhInputError, check_number, check_numbers, sums_finite


class _OtherError(ValueError):
    pass


@pytest.mark.parametrize("value", [1, 2.5, np.float64(3.0), np.int32(4)])
def test_numbers_pass_as_floats(value) -> None:
    out = check_number("g", value)
    assert out == float(value) and type(out) is float


@pytest.mark.parametrize("value, bound, reason", [
    (0.0, "> 0", "must be finite and > 0"),
    (-1e-300, ">= 0", "must be finite and >= 0"),
    (math.nan, "any", "must be finite"),
    (math.inf, "> 0", "must be finite and > 0"),
    (True, "> 0", "is not a number"),
    ("1e-3", "> 0", "is not a number"),
    (None, "> 0", "is not a number"),
    ([1.0], "> 0", "is not a number"),
])
def test_bad_numbers_are_refused_naming_the_quantity(value, bound, reason) -> None:
    with pytest.raises(NhInputError, match=f"car: parameter l={value!r} {reason}".replace(
            "(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        check_number("car: parameter l", value, bound)


def test_zero_is_allowed_by_the_non_negative_bound_and_any_sign_by_any() -> None:
    assert check_number("d", 0.0, ">= 0") == 0.0
    assert check_number("d", -5.0, "any") == -5.0


def test_the_caller_chooses_the_error_class() -> None:
    with pytest.raises(_OtherError, match="plant: dt"):
        check_number("plant: dt", -1.0, error=_OtherError)


def test_per_start_arrays() -> None:
    np.testing.assert_array_equal(check_numbers("k", 2.0, 3), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(check_numbers("k", [1, 2, 3], 3), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(check_numbers("beta", [0.0, 1.0], 2, ">= 0"), [0.0, 1.0])
    with pytest.raises(NhInputError, match=r"k has shape \(2,\), expected \(\) or \(3,\)"):
        check_numbers("k", [1.0, 2.0], 3)
    with pytest.raises(NhInputError, match="k must be finite and > 0"):
        check_numbers("k", [1.0, 0.0, 2.0], 3)
    with pytest.raises(NhInputError, match="must be finite"):
        check_numbers("bias", [math.nan, 1.0], 2, "any")
    with pytest.raises(NhInputError, match="not a number or an array"):
        check_numbers("k", ["a", "b"], 2)


def test_sums_finite_one_vector_and_batches() -> None:
    one, batch = np.array([1.0, -2.0]), np.ones((3, 2))
    assert sums_finite(one) and sums_finite(one, batch)
    for bad in (math.nan, math.inf, -math.inf):
        assert not sums_finite(np.array([1.0, bad]))
        b = batch.copy()
        b[2, 1] = bad
        assert not sums_finite(one, b)
    # overflow of finite values is refused too (the callers then look closer)
    assert not sums_finite(np.array([1e308, 1e308]))
